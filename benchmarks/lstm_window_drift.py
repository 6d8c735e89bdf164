"""Does training an LSTM clone on short windows, with its own cloning loss, move it off what it learnt?

    python benchmarks/lstm_window_drift.py --demonstrations DEMOS --updates 10000 --every 2500 \\
        --output benchmarks/results/general/lstm_window_drift

The LSTM actor of RecurrentSAC / SL-GAIL is behaviour-cloned on whole demonstration episodes from the zero
state (:func:`sb3_slgail.behavior_cloning.clone_behavior`), but a generator trains it on short windows of
``sequence_length`` steps, each entered from a hidden state stored when the step was collected (by an older
actor) or from zeros with a burn-in. This takes the critic, the discriminator and the replay out of the
question: the clone goes on minimising its own cloning error on the same demonstrations, with the
generator's optimiser settings (Adam, ``--learning-rate``), in one of these regimes:

* ``episodes``: whole episodes from zeros, ``--episodes-per-batch`` per update (the cloning's own regime);
* ``windows_stored``: ``--windows`` windows of ``--sequence-length`` steps, each entered with the state the
  *clone* had at that step (computed once, never refreshed: what stored states are to an actor that moves);
* ``windows_fresh``: the same windows entered with the current actor's state at that step (recomputed every
  ``--refresh`` updates);
* ``windows_zeros_burnin``: from zeros, warmed by the current actor on up to ``--burn-in`` steps before;
* ``windows_zeros``: from zeros, no burn-in.

Every ``--every`` updates the actor is saved as a checkpoint (``rl_model_<N>_steps.zip`` with its
``VecNormalize`` statistics) under ``--runs/<regime>``, its cloning error printed on the held-out episodes run
whole from zeros, and, without ``--no-suite``, scored on the generalisation suite by
``benchmarks/general_curve.py`` into ``--output/<regime>``. The run folders (``--runs``) stay outside the work
tree. Results: ``--output/summary.{json,md}``.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

import phantom_omni  # noqa: E402,F401  (registers the envs)
from phantom_omni.wrappers import RandomTasks  # noqa: E402
from sb3_slgail import RecurrentSAC  # noqa: E402
from sb3_slgail.behavior_cloning import clone_behavior, cloning_error  # noqa: E402
from sb3_slgail.common.recurrent_types import LSTMStates  # noqa: E402
from sb3_slgail.demonstrations import load_demonstrations  # noqa: E402

REGIMES = ("episodes", "windows_stored", "windows_fresh", "windows_zeros_burnin", "windows_zeros")
HERE = Path(__file__).resolve().parent


def make_model(seed: int) -> RecurrentSAC:
    """RecurrentSAC as ``zoo_configs/general/recurrent_sac.yml`` builds it (the actor is all that is used)."""
    wrapper_kwargs = dict(protocol_share=0.1, near_start_share=0.3, disturbance_share=0.3, disturbance_probability=0.2)
    env = make_vec_env("PhantomOmniTracking-v0", seed=seed, env_kwargs={"max_episode_steps": 500},
                       wrapper_class=RandomTasks, wrapper_kwargs=wrapper_kwargs)
    env = VecNormalize(env, norm_obs=True, norm_reward=False)
    return RecurrentSAC("MlpLstmPolicy", env, policy_kwargs=dict(lstm_hidden_size=128, n_lstm_layers=1),
                        learning_rate=3e-4, batch_size=256, sequence_length=16, buffer_size=1000, seed=seed, verbose=0)


def episodes_of(model: RecurrentSAC, demonstrations: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """Normalised observations and rescaled actions of every demonstration episode (as the cloning reads them)."""
    vec_normalize = model.get_vec_normalize_env()
    low, high = model.action_space.low, model.action_space.high
    out = []
    for t in load_demonstrations(demonstrations, model):
        obs = vec_normalize.normalize_obs(np.asarray(t.obs[:-1], dtype=np.float32)).astype(np.float32)
        acts = model.policy.scale_action(np.clip(np.asarray(t.acts), low, high)).astype(np.float32)
        out.append((obs, acts))
    return out


def step_states(actor, episodes: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per episode, the actor's (hidden, cell) state *before* each step, run from zeros: ``(T, layers, H)`` each
    (all episodes side by side, padded at their ends: a step's state depends only on the steps before it)."""
    length = max(len(obs) for obs, _ in episodes)
    obs = np.zeros((len(episodes), length) + episodes[0][0].shape[1:], dtype=np.float32)
    for i, (o, _) in enumerate(episodes):
        obs[i, :len(o)] = o
    o = th.as_tensor(obs, device=actor.device)
    with th.no_grad():
        states = LSTMStates.zeros(actor.n_lstm_layers, len(episodes), actor.lstm_hidden_size, actor.device)
        hidden, cell = [], []
        for t in range(length):
            hidden.append(states.hidden)
            cell.append(states.cell)
            _, _, states = actor.get_action_dist_params(o[:, t:t + 1], states)
        hidden, cell = th.stack(hidden).permute(2, 0, 1, 3).numpy(), th.stack(cell).permute(2, 0, 1, 3).numpy()
    return [(hidden[i, :len(e[0])], cell[i, :len(e[0])]) for i, e in enumerate(episodes)]


def whole_episode_error(actor, episodes: list[tuple[np.ndarray, np.ndarray]]) -> float:
    """Cloning error on episodes run whole from zeros, as the policy runs (teacher-forced observations)."""
    with th.no_grad():
        total, n = 0.0, 0
        for obs, acts in episodes:
            states = LSTMStates.zeros(actor.n_lstm_layers, 1, actor.lstm_hidden_size, actor.device)
            err = cloning_error(actor, th.as_tensor(obs)[None], th.as_tensor(acts)[None], states)
            total, n = total + float(err.sum()), n + err.numel()
    return total / n


def window_batch(episodes, rng, n_windows: int, length: int, burn_in: int):
    """``n_windows`` (episode, start) pairs with a whole window inside the episode."""
    chosen = []
    for _ in range(n_windows):
        e = int(rng.integers(len(episodes)))
        start = int(rng.integers(0, len(episodes[e][0]) - length + 1))
        chosen.append((e, start))
    obs = np.stack([episodes[e][0][s:s + length] for e, s in chosen])
    acts = np.stack([episodes[e][1][s:s + length] for e, s in chosen])
    burn = np.array([min(burn_in, s) for _, s in chosen])
    prefix = np.zeros((n_windows, max(1, burn_in)) + obs.shape[2:], dtype=np.float32)
    for i, (e, s) in enumerate(chosen):
        if burn[i]:
            prefix[i, :burn[i]] = episodes[e][0][s - burn[i]:s]
    return chosen, obs, acts, prefix, burn


def entry_states(regime: str, actor, chosen, states_table, prefix, burn) -> LSTMStates:
    n = len(chosen)
    zeros = LSTMStates.zeros(actor.n_lstm_layers, n, actor.lstm_hidden_size, actor.device)
    if regime in ("windows_stored", "windows_fresh"):
        hidden = np.stack([states_table[e][0][s] for e, s in chosen], axis=1)
        cell = np.stack([states_table[e][1][s] for e, s in chosen], axis=1)
        return LSTMStates(th.as_tensor(hidden), th.as_tensor(cell))
    if regime == "windows_zeros_burnin":
        return actor.warm_up(th.as_tensor(prefix), th.as_tensor(burn), zeros)
    return zeros


def train_regime(regime: str, clone: RecurrentSAC, train, validation, args, save) -> list[dict]:
    actor = copy.deepcopy(clone.actor)
    actor.set_training_mode(True)
    optimizer = th.optim.Adam(actor.parameters(), lr=args.learning_rate)
    rng = np.random.default_rng(args.seed)
    clone_states = step_states(clone.actor, train) if regime == "windows_stored" else None
    fresh_states = None
    points = [{"updates": 0, "whole_episode_error": whole_episode_error(actor, validation), "window_error": None}]
    started = time.perf_counter()
    window_errors = []
    for update in range(1, args.updates + 1):
        if regime == "episodes":
            index = rng.choice(len(train), size=args.episodes_per_batch, replace=False)
            obs = th.as_tensor(np.stack([train[i][0] for i in index]))
            acts = th.as_tensor(np.stack([train[i][1] for i in index]))
            states = LSTMStates.zeros(actor.n_lstm_layers, len(index), actor.lstm_hidden_size, actor.device)
        else:
            if regime == "windows_fresh" and (update - 1) % args.refresh == 0:
                fresh_states = step_states(actor, train)
            chosen, obs, acts, prefix, burn = window_batch(train, rng, args.windows, args.sequence_length, args.burn_in)
            table = clone_states if regime == "windows_stored" else fresh_states
            states = entry_states(regime, actor, chosen, table, prefix, burn)
            obs, acts = th.as_tensor(obs), th.as_tensor(acts)
        loss = cloning_error(actor, obs, acts, states).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        window_errors.append(loss.item())
        if update % args.every == 0:
            point = {"updates": update, "whole_episode_error": whole_episode_error(actor, validation),
                     "window_error": float(np.mean(window_errors[-args.every:])),
                     "seconds": time.perf_counter() - started}
            points.append(point)
            print(f"{regime} {update}: train loss {point['window_error']:.5f}, held-out whole-episode error "
                  f"{point['whole_episode_error']:.5f} ({point['seconds']:.0f} s)", flush=True)
            save(actor, update)
    return points


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--demonstrations", required=True)
    parser.add_argument("--regimes", nargs="+", default=list(REGIMES), choices=REGIMES)
    parser.add_argument("--updates", type=int, default=10_000)
    parser.add_argument("--every", type=int, default=2500)
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    parser.add_argument("--windows", type=int, default=16, help="windows per update (batch 256 = 16 × 16 steps)")
    parser.add_argument("--sequence-length", type=int, default=16)
    parser.add_argument("--burn-in", type=int, default=16)
    parser.add_argument("--refresh", type=int, default=100, help="windows_fresh: updates between state refreshes")
    parser.add_argument("--episodes-per-batch", type=int, default=1, help="episodes: whole episodes per update")
    parser.add_argument("--validation-share", type=float, default=0.1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs", type=Path, default=Path("/tmp/lstm_window_drift"))
    parser.add_argument("--output", type=Path, required=True)
    parser.add_argument("--no-suite", action="store_true")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    th.manual_seed(args.seed)

    model = make_model(args.seed)
    result = clone_behavior(model, args.demonstrations, epochs=100, fit_log_std=True, freeze_normalization=True,
                            seed=args.seed)
    print(f"cloned in {result.seconds:.0f} s: held-out error {result.validation_loss[-1]:.5f}", flush=True)
    episodes = episodes_of(model, args.demonstrations)
    order = np.random.default_rng(args.seed).permutation(len(episodes))
    n_val = max(1, int(round(args.validation_share * len(episodes))))
    validation = [episodes[i] for i in order[:n_val]]
    train = [episodes[i] for i in order[n_val:]]
    vec_normalize = model.get_vec_normalize_env()

    summary = {"command": "python benchmarks/lstm_window_drift.py " + shlex.join(argv or sys.argv[1:]),
               "clone_seconds": result.seconds, "regimes": {}}
    args.output.mkdir(parents=True, exist_ok=True)
    for regime in args.regimes:
        folder = args.runs / regime
        folder.mkdir(parents=True, exist_ok=True)

        def save(actor, update, folder=folder):
            model.actor.load_state_dict(actor.state_dict())
            model.save(folder / f"rl_model_{update}_steps.zip")
            vec_normalize.save(str(folder / f"rl_model_vecnormalize_{update}_steps.pkl"))

        original = copy.deepcopy(model.actor.state_dict())
        if regime == args.regimes[0]:  # the clone itself, scored once
            save(copy.deepcopy(model.actor), 0)
        points = train_regime(regime, model, train, validation, args, save)
        model.actor.load_state_dict(original)
        summary["regimes"][regime] = {"points": points}
        if not args.no_suite:
            out = args.output / regime
            subprocess.run([sys.executable, str(HERE / "general_curve.py"), str(folder), "--algo", "recurrent_sac",
                            "--label", f"LSTM clone, {regime}", "--every", str(args.every), "--output", str(out)],
                           check=True, stdout=subprocess.DEVNULL)
        (args.output / "summary.json").write_text(json.dumps(summary, indent=1))
    if not args.no_suite:
        attach_suite(summary, args.output)
    write_summary(summary, args.output)


def attach_suite(summary: dict, output: Path) -> None:
    """Each point's suite cells and protocol DENV AAE from ``output/<regime>/curve.json`` (the clone, update 0, is
    scored in the first regime's folder only)."""
    clone = None
    for regime, entry in summary["regimes"].items():
        curve = json.loads((output / regime / "curve.json").read_text())
        scored = {p["steps"]: p for p in curve["points"]}
        clone = scored.get(0, clone)
        scored.setdefault(0, clone)
        for p in entry["points"]:
            point = scored.get(p["updates"])
            p["cells"] = None if point is None else point["within_target"][0]
            p["protocol_denv_aae"] = None if point is None else point["protocol_denv_aae"]


def write_summary(summary: dict, output: Path) -> None:
    """``summary.json`` and ``summary.md``."""
    (output / "summary.json").write_text(json.dumps(summary, indent=1))
    lines = ["# An LSTM clone trained further on its own cloning loss, by training regime", "",
             f"`{summary['command']}`", "",
             "Held-out error: squared error of tanh μ on the held-out demonstration episodes run whole from zeros. "
             "Cells: AAE cells of the generalisation suite's 66 within issue 22's target. Protocol DENV: AAE X / Y / Z "
             "in mm.", "",
             "| regime | updates | train loss | held-out whole-episode error | cells | protocol DENV |",
             "|---|---|---|---|---|---|"]
    for regime, entry in summary["regimes"].items():
        for p in entry["points"]:
            train_loss = "–" if p["window_error"] is None else f"{p['window_error']:.5f}"
            denv = p.get("protocol_denv_aae")
            denv = "–" if denv is None else " / ".join(f"{v * 1e3:.1f}" for v in denv)
            lines.append(f"| {regime} | {p['updates']} | {train_loss} | {p['whole_episode_error']:.5f} | "
                         f"{'–' if p.get('cells') is None else p['cells']} | {denv} |")
    (output / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
