"""Record expert demonstrations on the paper's env from an agent spec, in imitation's format.

    python -m slgail_paper.demonstrations --agent computed_torque --episodes 5 --output demos/ct
    python -m slgail_paper.demonstrations --agent recurrent_sac:logs/recurrent_sac/PhantomOmniTracking-v0_1 --output demos/rsac

    python -m slgail_paper.demonstrations --agent computed_torque --env-wrapper '"phantom_omni.wrappers.RandomTasks"' \
        --env-kwargs '{"max_episode_steps": 500}' --episodes 40 --output demos/ct_general

``--agent`` is ``computed_torque``, ``ALGO:ZIP`` or ``ALGO:ZOO_RUN_FOLDER`` (see :mod:`slgail_paper.agents`);
the set is written by :func:`sb3_slgail.demonstrations.save_demonstrations`. The episodes are those the
agent's run trained on (the ``env_kwargs`` and ``env_wrapper`` of its ``config.yml``: training starts, a task
distribution), or those ``--env-wrapper`` names (rl-zoo's ``env_wrapper`` syntax as JSON; ``null``: the
protocol's own episodes).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
from phantom_omni.controllers import ComputedTorqueController
from phantom_omni.wrappers import TrainingStarts, split_legacy_env_kwargs

from sb3_slgail.cli import OneLineArgumentParser, one_line_errors
from sb3_slgail.demonstrations import collect_demonstrations, save_demonstrations
from slgail_paper.agents import load_agent, make_env_wrapper

__all__ = ["main"]


def main(argv: list[str] | None = None) -> None:
    parser = OneLineArgumentParser(prog="python -m slgail_paper.demonstrations", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--agent", required=True, help="computed_torque, ALGO:ZIP or ALGO:ZOO_RUN_FOLDER")
    parser.add_argument("--env", default="PhantomOmniTracking-v0")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-kwargs", type=json.loads, default=None,
                        help="JSON env options (override the agent's); the former curriculum options "
                             "(random_reference_phase, start_near_reference, initial_noise, ...) go to TrainingStarts")
    parser.add_argument("--env-wrapper", type=json.loads, default=argparse.SUPPRESS, metavar="JSON",
                        help="the episodes' wrapper in rl-zoo's env_wrapper syntax, e.g. "
                             "'{\"phantom_omni.wrappers.RandomTasks\": {}}' (null: none); default: the agent's run's "
                             "env_wrapper (config.yml), i.e. the episodes it was trained on")
    parser.add_argument("--output", type=Path, required=True)
    parser.add_argument("--verbose", action="store_true",
                        help="on an error, the traceback instead of one line (also: SB3_SLGAIL_TRACEBACK=1)")
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    with one_line_errors(args.verbose, status=2):
        _record(args, command=shlex.join(["python", "-m", "slgail_paper.demonstrations", *argv]))


def _record(args: argparse.Namespace, command: str) -> None:
    agent = load_agent(args.agent, env_id=args.env)
    env_kwargs, starts = split_legacy_env_kwargs({**agent.env_kwargs, **(args.env_kwargs or {})})
    spec = getattr(args, "env_wrapper", agent.env_wrapper)
    if starts and spec:
        raise ValueError(f"the curriculum options {sorted(starts)} and env_wrapper {spec!r} both set the episodes' "
                         "starts: give one of them")
    env_wrapper = (lambda env: TrainingStarts(env, **starts)) if starts else make_env_wrapper(spec)
    policy = agent.policy
    if args.agent == "computed_torque":
        policy = ComputedTorqueController.for_env(gym.make(args.env, **env_kwargs))
    trajectories = collect_demonstrations(policy, args.env, args.episodes, args.seed, env_kwargs, agent.vec_normalize_path,
                                          env_wrapper=env_wrapper)
    recording_env = env_wrapper(gym.make(args.env, **env_kwargs)) if env_wrapper else gym.make(args.env, **env_kwargs)
    out = save_demonstrations(trajectories, args.output, recording_env, args.env, env_kwargs,
                              provenance={"command": command})
    returns = [float(np.sum(t.rews)) for t in trajectories]
    print(f"saved {len(trajectories)} episodes ({sum(len(t.acts) for t in trajectories)} transitions) to {out}; "
          f"return mean {np.mean(returns):.2f} ± {np.std(returns):.2f}")


if __name__ == "__main__":
    main()
