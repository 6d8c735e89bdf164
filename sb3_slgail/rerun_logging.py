"""Log manipulator tracking episodes to Rerun: one entity subtree per episode, sent in columns.

Used by :class:`sb3_slgail.callbacks.RerunCallback` (training episodes) and by the paper experiment's
replays (evaluation rollouts). An episode (:class:`TrackingEpisode`) logged under ``prefix`` holds::

    prefix/world               ViewCoordinates (z up, metres; the arm's base is the origin), static
    prefix/world/arm           LineStrips3D   the arm's links (base – … – tip), per step, if known
    prefix/world/tip           Points3D       tip x, per step
    prefix/world/tip_trail     LineStrips3D   the tip's last ``trail_length`` positions, per step
    prefix/world/target        Points3D       reference point x_d, per step
    prefix/world/target_curve  LineStrips3D   the whole reference curve of the episode, static
    prefix/error               Scalars        e = x − x_d per axis (m), per step
    prefix/error_norm          Scalars        ‖e‖ (m), per step
    prefix/torque              Scalars        applied torque per joint (N·m), per step
    prefix/disturbance         Scalars        1 while the disturbance τ_d acts, else 0, per step
    prefix/reward              Scalars        reward, per step

Per-step rows carry the timelines ``step`` (0 … T−1) and ``sim_time`` (simulated seconds), plus any
extra sequence timelines given (the callback adds ``training_step``). Everything goes through
``send_columns``: one call per entity per rollout, no per-step logging.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

__all__ = [
    "APPLICATION_ID",
    "STEP_TIMELINE",
    "SIM_TIME_TIMELINE",
    "TRAINING_STEP_TIMELINE",
    "WORLD_ENTITIES",
    "SERIES_ENTITIES",
    "TrackingEpisode",
    "open_recording",
    "log_rollout",
    "log_scalars",
    "rollout_blueprint",
    "entity_path",
]

APPLICATION_ID = "sb3_slgail"
STEP_TIMELINE = "step"
SIM_TIME_TIMELINE = "sim_time"
TRAINING_STEP_TIMELINE = "training_step"

WORLD_ENTITIES: tuple[str, ...] = ("world/arm", "world/tip", "world/tip_trail", "world/target")
"""Per-step 3-D entities of a rollout, relative to its prefix."""

SERIES_ENTITIES: tuple[str, ...] = ("error", "error_norm", "torque", "disturbance", "reward")
"""Per-step time-series entities of a rollout, relative to its prefix."""

_ARM_COLOR = (170, 170, 180)
_TIP_COLOR = (255, 140, 30)
_TARGET_COLOR = (60, 200, 90)
_EYE_POSITION = (0.48, -0.28, 0.12)  # the same camera in every 3-D view, looking past the arm at its workspace
_EYE_TARGET = (0.1, 0.08, 0.0)


def entity_path(*parts: str) -> str:
    """Join free-form names (labels, SB3 logger keys) into an entity path, escaping each part."""
    return "/".join(rr.escape_entity_path_part(p) for part in parts for p in part.split("/") if p)


def open_recording(path: str | None = None, viewer_url: str | None = None, application_id: str = APPLICATION_ID,
                   blueprint: rrb.Blueprint | None = None) -> rr.RecordingStream:
    """A new recording stream writing to the ``.rrd`` file ``path``, or streaming to a running viewer.

    :param path: ``.rrd`` file to write (its folder is created)
    :param viewer_url: gRPC URL of a running viewer (``rerun`` prints it, e.g.
        ``rerun+http://127.0.0.1:9876/proxy``); used instead of ``path``
    :param application_id: Rerun application id (blueprints are stored per application)
    :param blueprint: default blueprint
    """
    if (path is None) == (viewer_url is None):
        raise ValueError("give exactly one of path (an .rrd file) and viewer_url")
    recording = rr.RecordingStream(application_id)
    if viewer_url is not None:
        recording.connect_grpc(viewer_url, default_blueprint=blueprint)
    else:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        recording.save(path, default_blueprint=blueprint)
    return recording


@dataclass
class TrackingEpisode:
    """Per-step records of one tracking episode of T steps (metres, seconds, the env's torque units).

    :param tip: end-effector position x, (T, 3)
    :param target: reference position x_d, (T, 3)
    :param errors: tracking error e = x − x_d, (T, 3)
    :param torques: applied joint torques, (T, n_joints)
    :param disturbance: disturbance torques (zeros where none acts), (T, n_joints)
    :param rewards: reward of each step, (T,)
    :param times: simulated time after each step, (T,)
    :param links: the arm's polyline (base, …, tip) at each step, (T, n_points, 3), or ``None``
    """

    tip: np.ndarray
    target: np.ndarray
    errors: np.ndarray
    torques: np.ndarray
    disturbance: np.ndarray
    rewards: np.ndarray
    times: np.ndarray
    links: np.ndarray | None = None


def log_rollout(
    recording: rr.RecordingStream,
    prefix: str,
    episode: TrackingEpisode,
    label: str | None = None,
    extra_timelines: Mapping[str, np.ndarray] | None = None,
    trail_length: int = 100,
) -> None:
    """Send ``episode`` under the entity ``prefix`` (layout in the module docstring).

    :param recording: where to send it
    :param prefix: entity path of the episode's subtree
    :param episode: its per-step records
    :param label: name shown in the plot legends (default: ``prefix``)
    :param extra_timelines: more sequence timelines, name → one integer per step
    :param trail_length: number of past tip positions in the trail
    """
    if trail_length < 1:
        raise ValueError(f"trail_length must be >= 1, got {trail_length}")
    label = label or prefix
    tip = np.asarray(episode.tip, dtype=np.float64)
    target = np.asarray(episode.target, dtype=np.float64)
    n_steps = tip.shape[0]
    indexes = [
        rr.TimeColumn(STEP_TIMELINE, sequence=np.arange(n_steps)),
        rr.TimeColumn(SIM_TIME_TIMELINE, duration=np.asarray(episode.times)[:n_steps]),
    ]
    for name, values in (extra_timelines or {}).items():
        if len(values) != n_steps:
            raise ValueError(f"timeline {name!r} has {len(values)} values for {n_steps} steps")
        indexes.append(rr.TimeColumn(name, sequence=np.asarray(values, dtype=np.int64)))

    def send(entity: str, columns) -> None:
        recording.send_columns(f"{prefix}/{entity}", indexes=indexes, columns=columns)

    padded = np.concatenate([np.repeat(tip[:1], trail_length - 1, axis=0), tip])
    trail = np.lib.stride_tricks.sliding_window_view(padded, (trail_length, 3))[:, 0]  # (T, trail_length, 3)

    recording.log(f"{prefix}/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if episode.links is not None:
        recording.log(f"{prefix}/world/arm", rr.LineStrips3D.from_fields(colors=_ARM_COLOR, radii=0.006), static=True)
        send("world/arm", rr.LineStrips3D.columns(strips=np.asarray(episode.links, dtype=np.float64)))
    recording.log(f"{prefix}/world/tip", rr.Points3D.from_fields(colors=_TIP_COLOR, radii=0.009), static=True)
    recording.log(f"{prefix}/world/tip_trail", rr.LineStrips3D.from_fields(colors=_TIP_COLOR, radii=0.002), static=True)
    recording.log(f"{prefix}/world/target", rr.Points3D.from_fields(colors=_TARGET_COLOR, radii=0.009), static=True)
    recording.log(f"{prefix}/world/target_curve", rr.LineStrips3D([target], colors=_TARGET_COLOR, radii=0.0015),
                  static=True)
    send("world/tip", rr.Points3D.columns(positions=tip))
    send("world/tip_trail", rr.LineStrips3D.columns(strips=trail))
    send("world/target", rr.Points3D.columns(positions=target))

    torques = np.asarray(episode.torques)
    joints = range(1, torques.shape[1] + 1)
    series = {
        "error": (episode.errors, [f"{label} e_x", f"{label} e_y", f"{label} e_z"]),
        "error_norm": (np.linalg.norm(episode.errors, axis=1), [f"{label} ‖e‖"]),
        "torque": (torques, [f"{label} τ{j}" for j in joints]),
        "disturbance": (np.any(np.asarray(episode.disturbance) != 0, axis=1).astype(np.float64), [f"{label} τ_d on"]),
        "reward": (episode.rewards, [f"{label} r"]),
    }
    for entity, (values, names) in series.items():
        # plotting thousands of steps per pixel column: keep the on/off flag's peaks instead of averaging them
        aggregation = "Max" if entity == "disturbance" else None
        recording.log(f"{prefix}/{entity}", rr.SeriesLines(names=names, aggregation_policy=aggregation), static=True)
        send(entity, rr.Scalars.columns(scalars=values))


def log_scalars(recording: rr.RecordingStream, root: str, step: int, values: Mapping[str, float]) -> None:
    """Send one value per key (e.g. SB3 logger keys ``train/actor_loss``) at ``training_step = step``."""
    index = [rr.TimeColumn(TRAINING_STEP_TIMELINE, sequence=[int(step)])]
    for key, value in values.items():
        recording.send_columns(entity_path(root, key), indexes=index, columns=rr.Scalars.columns(scalars=[value]))


def rollout_blueprint(prefixes: Sequence[str], scalar_paths: Sequence[str] = ()) -> rrb.Blueprint:
    """3-D views of the rollouts side by side, beside time-series panels that overlay them.

    :param prefixes: entity prefixes of the rollouts (one 3-D view each)
    :param scalar_paths: entity paths of training scalars, one small panel each (in a second tab)
    """
    if not prefixes:
        raise ValueError("need at least one rollout prefix")
    eye = rrb.EyeControls3D(position=_EYE_POSITION, look_target=_EYE_TARGET, eye_up=(0.0, 0.0, 1.0))
    views_3d = [rrb.Spatial3DView(origin=f"{p}/world", name=p, eye_controls=eye) for p in prefixes]
    space = views_3d[0] if len(views_3d) == 1 else rrb.Grid(*views_3d)

    whole_episode = rrb.TimeAxis(view_range=rr.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                                                         end=rrb.TimeRangeBoundary.infinite()))

    def panel(name: str, entity: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=name, origin="/", contents=[f"+ {p}/{entity}" for p in prefixes],
                                  axis_x=whole_episode)

    rollout_panels = rrb.Vertical(
        panel("tracking error ‖e‖ (m)", "error_norm"),
        panel("tracking error per axis (m)", "error"),
        panel("torque (N·m)", "torque"),
        panel("disturbance on/off", "disturbance"),
        panel("reward", "reward"),
        name="rollout",
    )
    side = rollout_panels
    if scalar_paths:
        training = rrb.Grid(*[rrb.TimeSeriesView(name=p, origin=p) for p in scalar_paths], name="training")
        side = rrb.Tabs(rollout_panels, training)
    return rrb.Blueprint(
        rrb.Horizontal(space, side, column_shares=[3, 2]),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=STEP_TIMELINE, state="collapsed"),
    )
