"""The simulated UR5 tool dataset: one recording, its timestamp, and one tool's folder tree.

Every recording is drawn from its own generator,
``SeedSequence([seed, tool_idx, behavior_idx, obj_idx, trial])``, and the conditions shared by
the behaviors of one trial from ``SeedSequence([seed, tool_idx, TRIAL_STREAM, obj_idx, trial])``
(indices into :mod:`tooltransfer.vocabulary`), so any recording can be regenerated alone.
"""

from __future__ import annotations

from datetime import datetime, timedelta, timezone
from functools import lru_cache
from pathlib import Path

import numpy as np

from tooltransfer import vocabulary
from tooltransfer.simulate import signals
from tooltransfer.simulate.behaviors import BEHAVIOR_SPECS, duration_s, trajectory
from tooltransfer.simulate.objects import OBJECT_PROPS
from tooltransfer.simulate.tools import TOOL_PROPS

#: spawn key (in the behavior position) of the per-trial generator
TRIAL_STREAM = 100
#: spawn key of the recording schedule of one tool's trial round
SCHEDULE_STREAM = 200
#: local time of the lab (US Eastern in December)
LAB_TZ = timezone(timedelta(hours=-5))
#: first recording day of each tool, in vocabulary.TOOLS order (December 2022)
FIRST_DAY = {t: 1 + 5 * i for i, t in enumerate(vocabulary.TOOLS)}
ROUNDS_PER_DAY = 4
#: minutes between objects of one round, and between rounds
OBJECT_MINUTES = 6.5
ROUND_MINUTES = 115.0
#: seconds between the end of one behavior and the start of the next one in a trial
BEHAVIOR_GAP_S = 8.0

AUDIO_FILE = Path("audio", "audio.wav")
JOINT_STATES_FILE = Path("joint_states", "joint_states.csv")
WRENCH_FILE = Path("wrench", "wrench.csv")


def _index(kind: str, names: tuple, name: str) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise ValueError(f"unknown {kind} {name!r}; expected one of {', '.join(names)}") from None


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def _check_trial(trial) -> int:
    if isinstance(trial, bool) or not isinstance(trial, (int, np.integer)) or trial < 0:
        raise ValueError(f"trial must be a non-negative integer, got {trial!r}")
    return int(trial)


@lru_cache(maxsize=4096)
def _round_schedule(tool_idx: int, trial: int, seed: int) -> tuple[float, tuple[int, ...], tuple[float, ...]]:
    """(round start offset in minutes, position of each object in the round, jitter s)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, tool_idx, SCHEDULE_STREAM, trial]))
    start = rng.uniform(-10.0, 10.0)
    order = rng.permutation(len(vocabulary.OBJECTS))
    position = np.empty_like(order)
    position[order] = np.arange(order.size)
    jitter = rng.uniform(0.0, 40.0, order.size)
    return float(start), tuple(int(p) for p in position), tuple(float(j) for j in jitter)


def trial_timestamp(tool: str, obj: str, trial: int, seed: int) -> datetime:
    """Local start time (naive, lab time) of one trial of ``obj`` with ``tool``.

    A tool's trials are recorded in rounds (every object once per round, in a seeded order),
    :data:`ROUNDS_PER_DAY` rounds a day from 9:30, starting on the tool's day in Dec 2022.
    """
    ti = _index("tool", vocabulary.TOOLS, tool)
    oi = _index("object", vocabulary.OBJECTS, obj)
    trial, seed = _check_trial(trial), _check_seed(seed)
    start, position, jitter = _round_schedule(ti, trial, seed)
    day, slot = divmod(trial, ROUNDS_PER_DAY)
    base = datetime(2022, 12, FIRST_DAY[tool], 9, 30) + timedelta(days=day)
    minutes = slot * ROUND_MINUTES + start + position[oi] * OBJECT_MINUTES
    return (base + timedelta(minutes=minutes, seconds=jitter[oi])).replace(microsecond=0)


def _behavior_offset_s(behavior: str, length_scale: float) -> float:
    """Seconds from the trial's start to the start of ``behavior`` (behaviors run in order)."""
    t = 3.0
    for b in vocabulary.BEHAVIORS:
        if b == behavior:
            return t
        t += duration_s(b, length_scale) + BEHAVIOR_GAP_S
    raise ValueError(f"unknown behavior {behavior!r}; expected one of {', '.join(vocabulary.BEHAVIORS)}")


def simulate_recording(
    tool: str, behavior: str, obj: str, trial: int, seed: int, length_scale: float = 1.0, variability: float = 1.0
) -> dict:
    """One simulated recording of ``behavior`` on ``obj`` with ``tool``.

    Returns ``{"audio": float64 (n,) in [-1, 1], "sr": 16000, "joint_states": {"stamps" (n,),
    "position", "velocity", "effort" (n, 6)}, "wrench": {"stamps" (m,), "force", "torque"
    (m, 3)}}``. Stamps are epoch seconds. ``length_scale`` shortens the recording (a
    time-lapse with the same waypoints); ``variability`` scales trial-to-trial spread and noise.
    """
    ti = _index("tool", vocabulary.TOOLS, tool)
    bi = _index("behavior", vocabulary.BEHAVIORS, behavior)
    oi = _index("object", vocabulary.OBJECTS, obj)
    trial, seed = _check_trial(trial), _check_seed(seed)
    if not length_scale > 0:
        raise ValueError(f"length_scale must be > 0, got {length_scale!r}")
    if not variability >= 0:
        raise ValueError(f"variability must be >= 0, got {variability!r}")
    o, t = OBJECT_PROPS[obj], TOOL_PROPS[tool]
    rng_trial = np.random.default_rng(np.random.SeedSequence([seed, ti, TRIAL_STREAM, oi, trial]))
    rng = np.random.default_rng(np.random.SeedSequence([seed, ti, bi, oi, trial]))
    state = signals.draw_conditions(rng_trial, rng, o, variability)
    motion = trajectory(behavior, length_scale)
    inter = signals.interact(motion, o, t, state, rng)
    load = signals.transmit(inter.force + inter.spikes, t)
    torque = signals.transmit(inter.torque[:, None], t)[:, 0]
    position, velocity, effort = signals.joint_states(motion, load, torque, t, state, rng, variability)
    force, tq = signals.wrench(motion, load, torque, t, state, rng, variability)
    sound = signals.audio(motion, inter, velocity, o, t, BEHAVIOR_SPECS[behavior], state, rng)
    start = trial_timestamp(tool, obj, trial, seed).replace(tzinfo=LAB_TZ).timestamp()
    t0 = start + _behavior_offset_s(behavior, length_scale)
    j_idx, j_stamps = signals.stamps(motion.t_nom.shape[0], t0, rng)
    w_idx, w_stamps = signals.stamps(motion.t_nom.shape[0], t0 + rng.uniform(0.0, 0.004), rng)
    return {
        "audio": sound,
        "sr": signals.SAMPLE_RATE,
        "joint_states": {
            "stamps": j_stamps,
            "position": position[j_idx],
            "velocity": velocity[j_idx],
            "effort": effort[j_idx],
        },
        "wrench": {"stamps": w_stamps, "force": force[w_idx], "torque": tq[w_idx]},
    }


def _trial_dir(root: Path, tool: str, obj: str, trial: int, seed: int) -> Path:
    from tooltransfer.io.raw import trial_dir_name

    return root / f"ur5_{tool}" / obj / trial_dir_name(trial, trial_timestamp(tool, obj, trial, seed))


def _check_names(tool, behaviors, objects, trials):
    """The arguments as lists, each name validated."""
    if not isinstance(tool, str):
        raise ValueError(f"tool must be one tool name (str), got {tool!r}")
    _index("tool", vocabulary.TOOLS, tool)
    for what, x in (("behaviors", behaviors), ("objects", objects)):
        if isinstance(x, str):
            raise ValueError(f"{what} must be a list of names, not the single str {x!r}")
    behaviors, objects, trials = list(behaviors), list(objects), [_check_trial(t) for t in trials]
    for b in behaviors:
        _index("behavior", vocabulary.BEHAVIORS, b)
    for o in objects:
        _index("object", vocabulary.OBJECTS, o)
    return behaviors, objects, trials


def trial_paths(root, tool: str, behaviors, objects, trials, seed: int) -> list[Path]:
    """Every file :func:`write_tool` writes for these arguments, in writing order (no I/O)."""
    behaviors, objects, trials = _check_names(tool, behaviors, objects, trials)
    root = Path(root)
    out = []
    for obj in objects:
        for trial in trials:
            tdir = _trial_dir(root, tool, obj, trial, seed)
            for b in behaviors:
                out += [tdir / b / AUDIO_FILE, tdir / b / JOINT_STATES_FILE, tdir / b / WRENCH_FILE]
    return out


def write_recording(bdir: Path, rec: dict) -> None:
    """Write one recording's three files under its behavior folder ``bdir``."""
    from tooltransfer.io import raw

    js, wr = rec["joint_states"], rec["wrench"]
    raw.write_wav(bdir / AUDIO_FILE, rec["audio"], sr=rec["sr"])
    raw.write_joint_states(bdir / JOINT_STATES_FILE, js["stamps"], js["position"], js["velocity"], js["effort"])
    raw.write_wrench(bdir / WRENCH_FILE, wr["stamps"], wr["force"], wr["torque"])


def write_tool(
    root, tool: str, behaviors, objects, trials, seed: int, length_scale: float = 1.0, variability: float = 1.0
) -> list[Path]:
    """Simulate and write every recording of ``tool`` under ``root`` in the real layout.

    ``root/ur5_<tool>/<object>/trial-<N>_<dd-mm-YYYY-HH-MM-SS>/<behavior>/{audio/audio.wav,
    joint_states/joint_states.csv, wrench/wrench.csv}``, each file written atomically.
    Returns the paths written (those of :func:`trial_paths`).
    """
    behaviors, objects, trials = _check_names(tool, behaviors, objects, trials)
    root = Path(root)
    for obj in objects:
        for trial in trials:
            tdir = _trial_dir(root, tool, obj, trial, seed)
            for b in behaviors:
                rec = simulate_recording(tool, b, obj, trial, seed, length_scale, variability)
                write_recording(tdir / b, rec)
    return trial_paths(root, tool, behaviors, objects, trials, seed)
