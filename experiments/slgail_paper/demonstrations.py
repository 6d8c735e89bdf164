"""Record expert demonstrations on the paper's env from an agent spec, in imitation's format.

    python -m slgail_paper.demonstrations --agent computed_torque --episodes 5 --output demos/ct
    python -m slgail_paper.demonstrations --agent recurrent_sac:logs/recurrent_sac/PhantomOmniTracking-v0_1 --output demos/rsac

``--agent`` is ``computed_torque``, ``ALGO:ZIP`` or ``ALGO:ZOO_RUN_FOLDER`` (see :mod:`slgail_paper.agents`);
the set is written by :func:`sb3_slgail.demonstrations.save_demonstrations`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from phantom_omni.controllers import ComputedTorqueController
from phantom_omni.wrappers import TrainingStarts, split_legacy_env_kwargs

from sb3_slgail.cli import OneLineArgumentParser, one_line_errors
from sb3_slgail.demonstrations import collect_demonstrations, save_demonstrations
from slgail_paper.agents import load_agent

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
    parser.add_argument("--output", type=Path, required=True)
    parser.add_argument("--verbose", action="store_true",
                        help="on an error, the traceback instead of one line (also: SB3_SLGAIL_TRACEBACK=1)")
    args = parser.parse_args(argv)
    with one_line_errors(args.verbose, status=2):
        _record(args)


def _record(args: argparse.Namespace) -> None:
    agent = load_agent(args.agent, env_id=args.env)
    env_kwargs, starts = split_legacy_env_kwargs({**agent.env_kwargs, **(args.env_kwargs or {})})
    env_wrapper = (lambda env: TrainingStarts(env, **starts)) if starts else None
    policy = agent.policy
    if args.agent == "computed_torque":
        policy = ComputedTorqueController.for_env(gym.make(args.env, **env_kwargs))
    trajectories = collect_demonstrations(policy, args.env, args.episodes, args.seed, env_kwargs, agent.vec_normalize_path,
                                          env_wrapper=env_wrapper)
    out = save_demonstrations(trajectories, args.output, gym.make(args.env, **env_kwargs), args.env, env_kwargs)
    returns = [float(np.sum(t.rews)) for t in trajectories]
    print(f"saved {len(trajectories)} episodes ({sum(len(t.acts) for t in trajectories)} transitions) to {out}; "
          f"return mean {np.mean(returns):.2f} ± {np.std(returns):.2f}")


if __name__ == "__main__":
    main()
