"""The update steps' numbers are pinned: K gradient steps on a fixed replay buffer and fixed seeds give
the losses and parameters recorded before the GAIL classes were restructured (discriminator step and
relabelling as explicit steps of ``train``), for every algorithm and discriminator schedule.

The replay buffer is filled with synthetic transitions (no env rollout), so only the update code and
the network initialisation (fixed by the model's seed) determine the numbers.
"""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import configure

from pendulum_expert import PendulumExpert
from sb3_slgail import SACGAIL, SLGAIL, RecurrentSAC
from sb3_slgail.demonstrations import collect_demonstrations

SMALL_NET = {"net_arch": [32, 32]}
RECURRENT_NET = {"net_arch": [32, 32], "lstm_hidden_size": 16}
N_TRANSITIONS = 400
GRADIENT_STEPS = 30
TOLERANCE = {"rtol": 1e-5, "atol": 1e-6}

CASES = {
    "recurrent_sac": (RecurrentSAC, "MlpLstmPolicy", RECURRENT_NET, {"sequence_length": 8, "batch_size": 64}),
    "sac_gail": (SACGAIL, "MlpPolicy", SMALL_NET, {"batch_size": 64, "disc_batch_size": 64}),
    "sac_gail_gp_two_updates": (SACGAIL, "MlpPolicy", SMALL_NET,
                                {"batch_size": 64, "disc_batch_size": 64, "gradient_penalty": 10.0, "n_disc_updates": 2}),
    "sac_gail_other_disc_batch": (SACGAIL, "MlpPolicy", SMALL_NET, {"batch_size": 64, "disc_batch_size": 48,
                                                                    "disc_train_freq": 2}),
    "slgail": (SLGAIL, "MlpLstmPolicy", RECURRENT_NET, {"sequence_length": 8, "batch_size": 64, "disc_batch_size": 64}),
    "slgail_gp_two_updates": (SLGAIL, "MlpLstmPolicy", RECURRENT_NET,
                              {"sequence_length": 8, "batch_size": 64, "disc_batch_size": 32, "gradient_penalty": 10.0,
                               "n_disc_updates": 2, "disc_train_freq": 3}),
}


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=2, seed=0)


def fill_replay_buffer(model, n_transitions: int) -> None:
    """Synthetic Pendulum-shaped transitions in episodes of 50 steps, from a fixed numpy generator."""
    rng = np.random.default_rng(123)
    buffer = model.replay_buffer
    for t in range(n_transitions):
        obs = rng.normal(size=(1, 3)).astype(np.float32)
        next_obs = rng.normal(size=(1, 3)).astype(np.float32)
        action = rng.uniform(-1, 1, size=(1, 1)).astype(np.float32)
        reward = rng.normal(size=(1,)).astype(np.float32)
        done = np.array([t % 50 == 49])
        buffer.add(obs, next_obs, action, reward, done, [{}])


def parameter_sum(module: th.nn.Module) -> float:
    return sum(float(p.detach().double().sum()) for p in module.parameters())


def pinned_numbers(name: str, demos) -> dict:
    cls, policy, net, kwargs = CASES[name]
    extra = {"demonstrations": demos} if cls is not RecurrentSAC else {}
    model = cls(policy, "Pendulum-v1", learning_starts=0, policy_kwargs=net, seed=7, device="cpu", **kwargs, **extra)
    model.set_logger(configure(None, []))
    fill_replay_buffer(model, N_TRANSITIONS)
    np.random.seed(11)
    th.manual_seed(11)
    model.train(gradient_steps=GRADIENT_STEPS, batch_size=model.batch_size)
    logged = {key: float(value) for key, value in model.logger.name_to_value.items()
              if key.startswith(("train/actor_loss", "train/critic_loss", "train/ent_coef", "disc/"))}
    sums = {"actor": parameter_sum(model.actor), "critic": parameter_sum(model.critic)}
    if hasattr(model, "adversarial"):
        sums["discriminator"] = parameter_sum(model.adversarial.reward_net)
    return {"logged": logged, "parameter_sums": sums}


PINNED: dict = {'recurrent_sac': {'logged': {'train/actor_loss': -0.5482865909735362,
                              'train/critic_loss': 1.2328476846218108,
                              'train/ent_coef': 0.995662385225296,
                              'train/ent_coef_learning_rate': 0.0003,
                              'train/ent_coef_loss': -0.007191113231237977},
                   'parameter_sums': {'actor': 4.399877167859813, 'critic': 14.458769919037877}},
 'sac_gail': {'logged': {'disc/acc_expert': 0.7713541666666667,
                         'disc/acc_gen': 0.74375,
                         'disc/logit_expert': 0.1951330681021015,
                         'disc/logit_gen': -0.21780837054053942,
                         'disc/loss': 0.6121776282787323,
                         'disc/reward_mean': -0.21780837054053942,
                         'train/actor_loss': -0.49277705053488413,
                         'train/critic_loss': 0.4613187958796819,
                         'train/ent_coef': 0.995650980869929,
                         'train/ent_coef_loss': -0.007059184271687021},
              'parameter_sums': {'actor': -1.9414365663105855,
                                 'critic': 4.010211531829555,
                                 'discriminator': -26.910390536562772}},
 'sac_gail_gp_two_updates': {'logged': {'disc/acc_expert': 0.027864583333333335,
                                        'disc/acc_gen': 0.4984375,
                                        'disc/grad_penalty': 0.10566750694221506,
                                        'disc/logit_expert': -0.263672062009573,
                                        'disc/logit_gen': 0.003514638605217139,
                                        'disc/loss': 1.8701332092285157,
                                        'disc/reward_mean': 0.003514638605217139,
                                        'train/actor_loss': -0.49132989744345346,
                                        'train/critic_loss': 1.1581996460755666,
                                        'train/ent_coef': 0.9956559022267659,
                                        'train/ent_coef_loss': -0.007041827375845363},
                             'parameter_sums': {'actor': -2.008968395770353,
                                                'critic': 4.871895556338131,
                                                'discriminator': -26.377612632262753}},
 'sac_gail_other_disc_batch': {'logged': {'disc/acc_expert': 0.5958333323399226,
                                          'disc/acc_gen': 0.7569444457689921,
                                          'disc/logit_expert': 0.042966197400043406,
                                          'disc/logit_gen': -0.13076392064491907,
                                          'disc/loss': 0.6554471095403035,
                                          'disc/reward_mean': -0.13076392064491907,
                                          'train/actor_loss': -0.49940676291783653,
                                          'train/critic_loss': 0.36951475640137993,
                                          'train/ent_coef': 0.9956535041332245,
                                          'train/ent_coef_loss': -0.007053130465404441},
                               'parameter_sums': {'actor': -1.998070024914341,
                                                  'critic': 4.606694248002896,
                                                  'discriminator': -25.90857379915542}},
 'slgail': {'logged': {'disc/acc_expert': 0.8723958333333334,
                       'disc/acc_gen': 0.665625,
                       'disc/logit_expert': 0.2553819343447685,
                       'disc/logit_gen': -0.28194970842450856,
                       'disc/loss': 0.5978342125813166,
                       'disc/reward_mean': -0.28194970842450856,
                       'train/actor_loss': -0.530709969997406,
                       'train/critic_loss': 0.5155053208271663,
                       'train/ent_coef': 0.9956642528374989,
                       'train/ent_coef_learning_rate': 0.0003,
                       'train/ent_coef_loss': -0.007142297661630437},
            'parameter_sums': {'actor': 4.38736493702163,
                               'critic': 13.760360278203734,
                               'discriminator': -7.500646232278086}},
 'slgail_gp_two_updates': {'logged': {'disc/acc_expert': 0.5875,
                                      'disc/acc_gen': 0.5546875,
                                      'disc/grad_penalty': 0.2874424006789923,
                                      'disc/logit_expert': 0.07073441632092,
                                      'disc/logit_gen': -0.02773246937431395,
                                      'disc/loss': 3.562606763839722,
                                      'disc/reward_mean': -0.02773246937431395,
                                      'train/actor_loss': -0.5403519799311955,
                                      'train/critic_loss': 0.4877072354157766,
                                      'train/ent_coef': 0.9956701715787252,
                                      'train/ent_coef_learning_rate': 0.0003,
                                      'train/ent_coef_loss': -0.007130313412441562},
                           'parameter_sums': {'actor': 4.343214293199708,
                                              'critic': 14.651411311904667,
                                              'discriminator': -5.957162118080305}}}


@pytest.mark.parametrize("name", sorted(CASES))
def test_update_numbers_are_unchanged(name, demos):
    numbers = pinned_numbers(name, demos)
    expected = PINNED[name]
    assert set(expected["logged"]) <= set(numbers["logged"])
    for group in ("logged", "parameter_sums"):
        for key, value in expected[group].items():
            assert numbers[group][key] == pytest.approx(value, rel=TOLERANCE["rtol"], abs=TOLERANCE["atol"]), (group, key)


if __name__ == "__main__":  # print the numbers to pin
    import pprint

    from pendulum_expert import PendulumExpert as _Expert  # noqa: F401

    th.set_num_threads(1)
    demonstrations = collect_demonstrations(PendulumExpert(), "Pendulum-v1", n_episodes=2, seed=0)
    pprint.pprint({name: pinned_numbers(name, demonstrations) for name in sorted(CASES)}, width=120)
