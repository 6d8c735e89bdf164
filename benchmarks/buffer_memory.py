"""Peak memory of the sequence replay buffer at two sizes, against its documented formula.

    python benchmarks/buffer_memory.py --sizes 100000 400000

For each size a fresh process imports what training imports, fills a ``SequenceReplayBuffer`` with the
plant's shapes (24-dim observations, 3-dim actions, the stored (h, c) of one 128-unit LSTM layer, as the
Table A2 RecurrentSAC/SLGAIL configs) through ``add``, samples from it, then pickles it as
``save_replay_buffer`` does; a second fresh process loads the file back. The resident-set growth over
the process's baseline is read from ``/proc/self/status`` (``VmHWM``: the peak) and compared with
``SequenceReplayBuffer.expected_nbytes`` (the docstring's formula). Writes
``benchmarks/results/buffer_memory.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Dict

RESULTS = Path(__file__).resolve().parent / "results"
OBS_DIM, ACTION_DIM, HIDDEN, LAYERS, STATES = 24, 3, 128, 1, 2


def _status_kib(key: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    raise KeyError(key)


def _child_fill(size: int, path: str) -> Dict[str, int]:
    import numpy as np
    import torch  # noqa: F401 - imported by training too, part of the baseline
    from gymnasium import spaces

    from sb3_slgail.common.sequence_buffer import SequenceReplayBuffer

    baseline = _status_kib("VmRSS")
    buffer = SequenceReplayBuffer(
        size, spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32), spaces.Box(-1, 1, (ACTION_DIM,), np.float32),
        device="cpu", sequence_length=16,
    )
    rng = np.random.default_rng(0)
    chunk = 1024
    obs = rng.normal(size=(chunk + 1, 1, OBS_DIM)).astype(np.float32)
    actions = rng.uniform(-1, 1, (chunk, 1, ACTION_DIM)).astype(np.float32)
    rewards = rng.normal(size=(chunk, 1)).astype(np.float32)
    states = rng.normal(size=(chunk, 1, STATES, LAYERS, HIDDEN)).astype(np.float32)
    dones = (np.arange(chunk) % 500 == 499)[:, None]
    for step in range(size):
        i = step % chunk
        buffer.add(obs[i], obs[i + 1], actions[i], rewards[i], dones[i], [{}], hidden_state=states[i])
    after_fill = _status_kib("VmHWM")
    for _ in range(20):
        buffer.sample(256)
    after_sample = _status_kib("VmHWM")
    with open(path, "wb") as file:  # what save_replay_buffer does (SB3's save_to_pkl)
        import pickle

        pickle.dump(buffer, file, protocol=pickle.HIGHEST_PROTOCOL)
    after_save = _status_kib("VmHWM")
    return {"baseline_kib": baseline, "peak_after_fill_kib": after_fill, "peak_after_sample_kib": after_sample,
            "peak_after_save_kib": after_save, "file_bytes": os.path.getsize(path)}


def _child_load(path: str) -> Dict[str, int]:
    import torch  # noqa: F401
    from stable_baselines3.common.save_util import load_from_pkl

    import sb3_slgail.common.sequence_buffer  # noqa: F401

    baseline = _status_kib("VmRSS")
    buffer = load_from_pkl(path)
    assert buffer.full or buffer.pos > 0
    return {"baseline_kib": baseline, "peak_after_load_kib": _status_kib("VmHWM")}


def _run_child(*args: str) -> Dict[str, int]:
    out = subprocess.run([sys.executable, __file__, "--child", *args], check=True, capture_output=True, text=True,
                         env={**os.environ, "OMP_NUM_THREADS": "1"})
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 400_000])
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        mode, *rest = args.child
        print(json.dumps(_child_fill(int(rest[0]), rest[1]) if mode == "fill" else _child_load(rest[0])))
        return

    from sb3_slgail.common.sequence_buffer import SequenceReplayBuffer

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes:
            path = str(Path(tmp) / f"buffer_{size}.pkl")
            fill, load = _run_child("fill", str(size), path), _run_child("load", path)
            os.unlink(path)
            expected = SequenceReplayBuffer.expected_nbytes(size, OBS_DIM, ACTION_DIM, STATES * LAYERS * HIDDEN)
            growth = lambda peak, base: (peak - base) * 1024  # noqa: E731 - bytes above the baseline
            rows.append({
                "buffer_size": size, "expected_bytes": expected,
                "peak_after_fill_bytes": growth(fill["peak_after_fill_kib"], fill["baseline_kib"]),
                "peak_after_sample_bytes": growth(fill["peak_after_sample_kib"], fill["baseline_kib"]),
                "peak_during_save_bytes": growth(fill["peak_after_save_kib"], fill["baseline_kib"]),
                "peak_during_load_bytes": growth(load["peak_after_load_kib"], load["baseline_kib"]),
                "file_bytes": fill["file_bytes"],
            })
    small, large = rows[0], rows[-1]
    added_steps = large["buffer_size"] - small["buffer_size"]
    slope = (large["peak_after_fill_bytes"] - small["peak_after_fill_bytes"]) / added_steps
    per_step = SequenceReplayBuffer.expected_nbytes(1, OBS_DIM, ACTION_DIM, STATES * LAYERS * HIDDEN)

    mib = lambda value: f"{value / 2**20:,.1f}"  # noqa: E731
    lines = [
        "# Sequence replay buffer memory (peak resident set above the process baseline)", "",
        f"Command: `python benchmarks/buffer_memory.py --sizes {' '.join(map(str, args.sizes))}`", "",
        f"Plant shapes: {OBS_DIM}-dim observations, {ACTION_DIM}-dim actions, stored (h, c) of {LAYERS} LSTM layer of "
        f"{HIDDEN} units. Documented: `SequenceReplayBuffer.expected_nbytes` = buffer_size × (8·{OBS_DIM} + 4·{ACTION_DIM} "
        f"+ 13 + 4·{STATES * LAYERS * HIDDEN}) = buffer_size × {per_step} bytes.", "",
        "| buffer_size | documented MiB | peak after fill MiB | ratio | + 20 samples MiB | during save MiB | during load MiB | file MiB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['buffer_size']:,} | {mib(row['expected_bytes'])} | {mib(row['peak_after_fill_bytes'])} | "
            f"{row['peak_after_fill_bytes'] / row['expected_bytes']:.3f} | {mib(row['peak_after_sample_bytes'])} | "
            f"{mib(row['peak_during_save_bytes'])} | {mib(row['peak_during_load_bytes'])} | {mib(row['file_bytes'])} |"
        )
    lines += ["", f"Growth per stored step between the two sizes: {slope:,.1f} bytes (documented: {per_step} bytes, "
              f"ratio {slope / per_step:.3f}). Saving pickles the arrays without copying them; loading holds one copy."]
    report = "\n".join(lines) + "\n"
    print(report)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "buffer_memory.md").write_text(report)
    (RESULTS / "buffer_memory.json").write_text(json.dumps(
        {"rows": rows, "bytes_per_step_documented": per_step, "bytes_per_step_measured": slope,
         "python": platform.python_version(), "machine": platform.machine()}, indent=1))


if __name__ == "__main__":
    main()
