"""Reproduce the SL-GAIL paper end to end: train, collect demonstrations, imitate, evaluate, report.

    python -m slgail_paper.reproduce                                   # evaluate the shipped trained-agents/
    python -m slgail_paper.reproduce --train --budget default --jobs 2 # retrain everything (about 25 min a seed)
    python -m slgail_paper.reproduce --train --budget paper --seeds 3  # the paper's episode counts

Stages (``--train``): SAC and SAC-LSTM through the zoo (``sb3_slgail/zoo_configs/``) → demonstrations from each
seed's SAC-LSTM → SAC-GAIL and SL-GAIL on them → every agent and the computed-torque yardstick
evaluated on the paper's protocol in DFENV and DENV → ``results.json``, ``report.md`` (Tables 2–4 with
the paper's numbers, verdicts on its claims), figures (Figs 5–9) and a Rerun recording, in one run
folder. Finished stages are skipped when the command is run again.
"""

from slgail_paper.reproduce.budgets import ALGORITHMS, BUDGETS, LABELS, Budget

__all__ = ["ALGORITHMS", "BUDGETS", "LABELS", "Budget", "main"]
from slgail_paper.reproduce.cli import main  # noqa: E402  (the CLI reads this package's docstring)
