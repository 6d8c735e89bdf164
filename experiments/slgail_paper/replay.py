"""Replay trained policies and the computed-torque controller side by side in one Rerun recording.

    python -m slgail_paper.replay sac:logs/sac/PhantomOmniTracking-v0_1 --controller --output replay.rrd
    python -m slgail_paper.replay SAC=model.zip LSTM=recurrent_sac:other.zip --envs DENV --seed 3
    rerun replay.rrd

Each AGENT is ``[LABEL=]SPEC`` with SPEC as in :mod:`slgail_paper.agents` (``computed_torque``,
``ALGO:ZIP`` or ``ALGO:ZOO_RUN_FOLDER``); the ``ALGO:`` part may be left out when it can be told
from the path (a zoo run folder ``logs/<algo>/<env>_<n>/`` or a zip inside one) or from the zip's
policy class. Every agent runs one deterministic protocol episode per environment, all with the same
seed, and is logged under ``<label>/<env>`` (layout in :mod:`sb3_slgail.rerun_logging`).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import zipfile
from pathlib import Path

from sb3_slgail import rerun_logging
from sb3_slgail.cli import OneLineArgumentParser, one_line, one_line_errors
from sb3_slgail.registry import ALGORITHMS
from slgail_paper.agents import load_agent
from slgail_paper.evaluate import parse_agent
from slgail_paper.evaluation import ENVIRONMENTS, rollout

os.environ.setdefault("OMP_NUM_THREADS", "1")


def infer_spec(spec: str) -> str:
    """``spec`` with its ``ALGO:`` prefix filled in when it is a bare path; unchanged otherwise."""

    if spec == "computed_torque" or ":" in spec:
        return spec
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"agent {spec!r} is neither 'computed_torque', 'ALGO:PATH' nor an existing path")
    run_dir = path if path.is_dir() else path.parent
    for folder in (run_dir.parent, run_dir.parent.parent):
        if folder.name in ALGORITHMS:
            return f"{folder.name}:{spec}"
    if path.is_file():
        try:
            with zipfile.ZipFile(path) as archive:
                module = json.loads(archive.read("data"))["policy_class"]["__module__"]
        except (zipfile.BadZipFile, KeyError, ValueError) as exc:
            raise ValueError(f"{path} is not an SB3 model zip ({type(exc).__name__}: {exc})") from exc
        for part in module.split("."):
            if part in ALGORITHMS:
                return f"{part}:{spec}"
    raise ValueError(f"cannot tell the algorithm of {spec}; write it as ALGO:{spec}")


def main(argv: list[str] | None = None) -> Path | None:
    """Run the CLI; returns the ``.rrd`` written (``None`` when streaming to a viewer)."""

    parser = OneLineArgumentParser(prog="python -m slgail_paper.replay", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("agents", nargs="*", metavar="AGENT", help="[LABEL=]SPEC of a trained model")
    parser.add_argument("--controller", action="store_true", help="add the computed-torque controller")
    parser.add_argument("--envs", nargs="+", default=["DFENV", "DENV"], choices=sorted(ENVIRONMENTS))
    parser.add_argument("--seed", type=int, default=0, help="seed of every episode (disturbance draws)")
    parser.add_argument("--output", "-o", type=Path, default=Path("replay.rrd"), help=".rrd file to write")
    parser.add_argument("--viewer-url", default=None,
                        help="stream to a running viewer instead (e.g. rerun+http://127.0.0.1:9876/proxy)")
    parser.add_argument("--best", action="store_true", help="use best_model.zip of zoo run folders")
    parser.add_argument("--trail-length", type=int, default=100, help="past tip positions in the trail")
    parser.add_argument("--verbose", action="store_true",
                        help="on an error, the traceback instead of one line (also: SB3_SLGAIL_TRACEBACK=1)")
    args = parser.parse_args(argv)
    with one_line_errors(args.verbose, status=2):
        return _replay(parser, args)


def _replay(parser: argparse.ArgumentParser, args: argparse.Namespace) -> Path | None:
    import torch

    torch.set_num_threads(1)

    specs = [parse_agent(a) for a in args.agents] + ([(None, "computed_torque")] if args.controller else [])
    if not specs:
        parser.error("give at least one AGENT or --controller")
    agents = [load_agent(infer_spec(spec), label) for label, spec in specs]
    labels = [a.label for a in agents]
    if len(set(labels)) != len(labels):
        parser.exit(2, f"error: agent labels must be unique, got {labels}; name them with LABEL=SPEC\n")

    prefixes = [rerun_logging.entity_path(a.label, env) for a in agents for env in args.envs]
    recording = rerun_logging.open_recording(None if args.viewer_url else str(args.output), args.viewer_url,
                                             blueprint=rerun_logging.rollout_blueprint(prefixes))
    prefix = iter(prefixes)
    for agent in agents:
        for env in args.envs:
            try:
                episode = rollout(agent.policy, ENVIRONMENTS[env], [args.seed], agent.env_kwargs,
                                  agent.vec_normalize_path, deterministic=True)
            except Exception as exc:  # a bad vecnormalize.pkl or a policy that does not fit the env
                raise ValueError(f"cannot run {agent.label} ({agent.source}) in {env}: {one_line(exc)}") from exc
            rerun_logging.log_rollout(recording, next(prefix), episode.episode(), label=f"{agent.label} {env}",
                                      trail_length=args.trail_length)
            aae = episode.metrics()[0].aae * 1000
            print(f"{agent.label} {env}: AAE x/y/z = {aae[0]:.2f}/{aae[1]:.2f}/{aae[2]:.2f} mm, "
                  f"return {episode.rewards[0].sum():.1f}", file=sys.stderr)
    recording.flush()
    recording.disconnect()
    if args.viewer_url:
        return None
    print(f"wrote {args.output}; open it with: rerun {args.output}", file=sys.stderr)
    return args.output


if __name__ == "__main__":
    main()
