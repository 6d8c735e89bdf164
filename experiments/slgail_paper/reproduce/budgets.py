"""Compute budgets of the reproduce pipeline: how long each training stage runs and how it is watched.

* ``smoke`` — every stage for a few hundred steps on tiny nets and 100-step episodes; checks the
  pipeline end to end in a few minutes (the test suite runs it); its numbers mean nothing.
* ``default`` — the recipe's settings (``sb3_slgail/zoo_configs/``) with step counts that fit about 25 min per
  training seed on a 2-core machine with ``--jobs 2``.
* ``paper`` — the paper's episode counts (Fig. 5: 100 episodes of 3000 steps for every algorithm).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["ALGORITHMS", "GAIL_ALGORITHMS", "LABELS", "Budget", "BUDGETS", "PAPER_EPISODE_STEPS"]

ALGORITHMS: tuple[str, ...] = ("sac", "recurrent_sac", "sac_gail", "slgail")
"""Zoo names of the trained stages, in the paper's order of Tables 2–4 (SAC, SAC-LSTM, SAC-GAIL, SL-GAIL)."""

GAIL_ALGORITHMS: tuple[str, ...] = ("sac_gail", "slgail")

LABELS: dict[str, str] = {"sac": "SAC", "recurrent_sac": "SAC-LSTM", "sac_gail": "SAC-GAIL", "slgail": "SL-GAIL",
                          "computed_torque": "computed torque"}
"""The paper's name of each algorithm (and of the yardstick)."""

PAPER_EPISODE_STEPS = 3000
"""One of the paper's training episodes: 30 s at 10 ms."""


@dataclass(frozen=True)
class Budget:
    """Step counts and supervision settings of one pipeline run.

    :param name: ``smoke``, ``default`` or ``paper``
    :param timesteps: env steps of each algorithm's training (zoo ``-n``)
    :param eval_freq: the zoo's periodic evaluation (``--eval-freq``, env steps): the learning curves
    :param eval_episodes: episodes per periodic evaluation (``--eval-episodes``)
    :param demo_episodes: expert episodes collected from each SAC-LSTM for the GAIL stages
    :param eval_seeds: seeds of the final protocol evaluation of each agent (DENV disturbance draws)
    :param save_freq: the zoo's atomic checkpoints (``--save-freq``, env steps; model, replay buffer and
        statistics): an interrupted stage resumes from its newest one (-1: none, the stage restarts)
    :param params: extra zoo ``-params`` for every algorithm (``key:value`` strings)
    :param recurrent_params: extra ``-params`` for the recurrent algorithms
    :param gail_params: extra ``-params`` for the GAIL algorithms
    :param env_kwargs: extra zoo ``--env-kwargs`` (training episodes only; evaluation is the protocol)
    :param suite_steps: steps of each generalisation-suite case in the report (``None``: the whole 3000)
    """

    name: str
    timesteps: dict[str, int]
    eval_freq: int
    eval_episodes: int
    demo_episodes: int
    eval_seeds: tuple[int, ...] = (0, 1, 2)
    save_freq: int = -1
    params: tuple[str, ...] = ()
    recurrent_params: tuple[str, ...] = ()
    gail_params: tuple[str, ...] = ()
    env_kwargs: tuple[str, ...] = ()
    suite_steps: int | None = None
    description: str = field(default="", compare=False)

    def zoo_params(self, algo: str) -> list[str]:
        """The ``-params`` this budget adds for ``algo``."""
        extra = list(self.params)
        if algo in ("recurrent_sac", "slgail"):
            extra += self.recurrent_params
        if algo in GAIL_ALGORITHMS:
            extra += self.gail_params
        return extra


BUDGETS: dict[str, Budget] = {
    "smoke": Budget(
        name="smoke",
        timesteps={algo: 300 for algo in ALGORITHMS},
        eval_freq=150,
        eval_episodes=1,
        demo_episodes=2,
        eval_seeds=(0,),
        params=("learning_starts:100", "buffer_size:2000", "batch_size:32", "policy_kwargs:dict(net_arch=[32])"),
        recurrent_params=("sequence_length:8", "policy_kwargs:dict(net_arch=[32],lstm_hidden_size=16)"),
        gail_params=("disc_batch_size:32",),
        env_kwargs=("max_episode_steps:100",),
        suite_steps=200,
        description="a few hundred steps on tiny nets: checks the pipeline, not the method",
    ),
    "default": Budget(
        name="default",
        timesteps={"sac": 40_000, "recurrent_sac": 40_000, "sac_gail": 20_000, "slgail": 20_000},
        eval_freq=2000,
        eval_episodes=2,
        demo_episodes=10,
        save_freq=10_000,
        description="about 25 min per training seed on 2 cores with --jobs 2",
    ),
    "paper": Budget(
        name="paper",
        timesteps={algo: 100 * PAPER_EPISODE_STEPS for algo in ALGORITHMS},
        eval_freq=3000,
        eval_episodes=3,
        demo_episodes=20,
        save_freq=15_000,
        description="the paper's 100 episodes of 3000 steps per algorithm",
    ),
}
