"""Kill a training at a point the test names: ``train.py`` in a driver that ends the process with
``os._exit`` (no cleanup, as a SIGKILL) right before or right after ``os.replace`` renames a named file
into place (:func:`sb3_slgail.files.atomic_write` writes every checkpoint and final file that way).

``FAULT_EXIT_BEFORE_REPLACE_OF=<suffix>``: exit when the temporary file of the first target ending with
``<suffix>`` is complete, before its rename; ``FAULT_EXIT_AFTER_REPLACE_OF=<suffix>``: exit right after it.
"""

from __future__ import annotations

KILLED_STATUS = 137

DRIVER = f"""
import os, sys
replace = os.replace
def replace_then_maybe_exit(src, dst):
    name = os.fspath(dst)
    if name.endswith(os.environ.get("FAULT_EXIT_BEFORE_REPLACE_OF", "\\0")):
        os._exit({KILLED_STATUS})
    replace(src, dst)
    if name.endswith(os.environ.get("FAULT_EXIT_AFTER_REPLACE_OF", "\\0")):
        os._exit({KILLED_STATUS})
os.replace = replace_then_maybe_exit
from slgail_paper.zoo import train
train(sys.argv[1:])
"""
"""``python -c DRIVER <train.py arguments>``."""
