"""The simulator: determinism, layout and formats, durations, physics with known answers."""

from __future__ import annotations

from datetime import datetime

import numpy as np
import pytest

from tooltransfer import vocabulary
from tooltransfer.io import raw
from tooltransfer.simulate import (
    BEHAVIOR_SPECS,
    OBJECT_PROPS,
    TOOL_PROPS,
    duration_s,
    simulate_recording,
    trial_paths,
    trial_timestamp,
    write_tool,
)

# the recording lengths of docs/data.md (s)
TABLE_LENGTHS = {
    "1-look": 1.25,
    "2-stirring-slow": 50.5,
    "3-stirring-fast": 20.5,
    "4-stirring-twist": 75.5,
    "5-whisk": 90.5,
    "6-poke": 50.9,
}

# Plausible bounds per behavior: dataset_metadata.json's min/max over the real dataset,
# widened by a margin (the simulator need not match the real extremes exactly).
# (position min, position max) per joint, max |velocity| per joint, effort and force min/max.
META = {
    "2-stirring-slow": dict(
        pos=(
            [2.16771, -0.91687, -0.88809, 3.56144, -4.25114, 3.9033],
            [2.35933, -0.54456, -0.59393, 3.98707, -4.08695, 4.18943],
        ),
        vel=[0.084, 0.086, 0.066, 0.072, 0.061, 0.078],
        eff=(-1.12, 3.59),
        force=(-85.2, 130.5),
    ),
    "3-stirring-fast": dict(
        pos=(
            [2.16683, -0.91762, -0.88917, 3.56126, -4.25175, 3.90321],
            [2.35985, -0.54423, -0.59383, 3.98724, -4.08698, 4.19025],
        ),
        vel=[0.261, 0.259, 0.200, 0.082, 0.122, 0.210],
        eff=(-6.31, 6.97),
        force=(-257.7, 291.8),
    ),
    "4-stirring-twist": dict(
        pos=(
            [2.18031, -0.90282, -0.8749, 3.56494, -4.24309, 3.16859],
            [2.34618, -0.55397, -0.60584, 3.98492, -4.09271, 5.1129],
        ),
        vel=[0.066, 0.065, 0.038, 0.064, 0.072, 1.533],
        eff=(-4.20, 4.27),
        force=(-117.5, 127.3),
    ),
    "5-whisk": dict(
        pos=(
            [2.17869, -0.90506, -0.87777, 3.56447, -4.24518, 3.91459],
            [2.34731, -0.55307, -0.60457, 3.98535, -4.09227, 4.18019],
        ),
        vel=[0.410, 0.399, 0.382, 0.133, 0.229, 0.392],
        eff=(-0.89, 3.75),
        force=(-78.7, 55.9),
    ),
    "6-poke": dict(
        pos=(
            [2.16701, -0.91055, -0.88872, 3.30932, -4.25155, 3.86888],
            [2.35973, -0.38433, -0.56221, 3.98606, -4.07166, 4.19006],
        ),
        vel=[0.136, 0.206, 0.126, 0.214, 0.072, 0.140],
        eff=(-1.22, 3.76),
        force=(-183.5, 134.3),
    ),
}


def rec(tool="plastic-spoon", behavior="3-stirring-fast", obj="cane-sugar", trial=0, seed=0, length_scale=0.05):
    return simulate_recording(tool, behavior, obj, trial, seed, length_scale)


def _arrays(r):
    js, w = r["joint_states"], r["wrench"]
    return [
        r["audio"],
        js["stamps"],
        js["position"],
        js["velocity"],
        js["effort"],
        w["stamps"],
        w["force"],
        w["torque"],
    ]


# ------------------------------------------------------------------------------ determinism
def test_same_seed_same_recording_and_independent_of_order():
    a = rec(seed=3, trial=4)
    rec(obj="salt", seed=3, trial=5)  # another recording in between changes nothing
    b = rec(seed=3, trial=4)
    for x, y in zip(_arrays(a), _arrays(b)):
        np.testing.assert_array_equal(x, y)


def test_different_seed_or_trial_different_recording():
    a = rec(seed=0)
    for other in (rec(seed=1), rec(trial=1)):
        assert not np.array_equal(a["audio"], other["audio"])
        assert not np.array_equal(a["joint_states"]["effort"][:20], other["joint_states"]["effort"][:20])
        assert not np.array_equal(a["wrench"]["force"][:20], other["wrench"]["force"][:20])


def test_bad_arguments_raise_one_clear_line():
    with pytest.raises(ValueError, match="unknown tool 'spork'"):
        rec(tool="spork")
    with pytest.raises(ValueError, match="unknown object"):
        rec(obj="sand")
    with pytest.raises(ValueError, match="unknown behavior"):
        rec(behavior="7-shake")
    with pytest.raises(ValueError, match="seed"):
        rec(seed=-1)
    with pytest.raises(ValueError, match="length_scale"):
        rec(length_scale=0)
    with pytest.raises(ValueError, match="one tool name"):
        trial_paths("/nowhere", ["metal-whisk"], ["6-poke"], ["salt"], [0], 0)
    with pytest.raises(ValueError, match="objects must be a list"):
        trial_paths("/nowhere", "metal-whisk", ["6-poke"], "salt", [0], 0)


# ------------------------------------------------------------------------- layout, formats
def test_write_tool_layout_formats_and_trial_paths(tmp_path):
    tool, behaviors, objects, trials, seed, scale = (
        "metal-whisk",
        ["1-look", "6-poke"],
        ["salt", "water"],
        [0, 3],
        7,
        0.02,
    )
    expected = trial_paths(tmp_path, tool, behaviors, objects, trials, seed)
    written = write_tool(tmp_path, tool, behaviors, objects, iter(trials), seed, length_scale=scale)
    assert written == expected
    on_disk = sorted(p for p in tmp_path.rglob("*") if p.is_file())
    assert on_disk == sorted(expected)  # nothing else (no temporary files) left behind
    assert len(expected) == len(behaviors) * len(objects) * len(trials) * 3
    for p in expected:
        rel = p.relative_to(tmp_path).parts
        assert rel[0] == f"ur5_{tool}" and rel[1] in objects and rel[3] in behaviors
        assert raw.parse_trial_dir(rel[2]) in trials
    # the real readers accept every file, and the values are those simulated
    for tf in raw.scan_context(tmp_path, tool, "6-poke"):
        r = simulate_recording(tool, "6-poke", tf.object, tf.trial, seed, scale)
        samples, sr = raw.read_wav(tf.audio)
        assert sr == 16000 and samples.shape == r["audio"].shape
        np.testing.assert_allclose(samples, r["audio"], atol=1.0 / 32767 + 1e-6)
        np.testing.assert_allclose(raw.read_effort(tf.effort), r["joint_states"]["effort"], rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(raw.read_force(tf.force), r["wrench"]["force"], rtol=1e-5, atol=1e-4)
    assert len(raw.scan_context(tmp_path, tool, "1-look")) == len(objects) * len(trials)


def test_trial_paths_is_pure(tmp_path):
    root = tmp_path / "never-created"
    paths = [
        p
        for tool in vocabulary.TOOLS
        for p in trial_paths(root, tool, vocabulary.BEHAVIORS, vocabulary.OBJECTS, range(10), 0)
    ]
    assert len(paths) == len(set(paths)) == 6 * 6 * 15 * 10 * 3
    assert not root.exists()


def test_trial_timestamps_plausible_and_deterministic():
    for tool in vocabulary.TOOLS:
        stamps = [trial_timestamp(tool, o, t, 0) for o in vocabulary.OBJECTS for t in range(10)]
        assert all(s.year == 2022 and s.month == 12 for s in stamps)
        assert len(set(stamps)) == len(stamps)
        assert (max(stamps) - min(stamps)).days <= 4  # one tool's trials span a few days
        # every object is explored once per round: trial t of every object before trial t+1
        for t in range(9):
            assert max(trial_timestamp(tool, o, t, 0) for o in vocabulary.OBJECTS) < min(
                trial_timestamp(tool, o, t + 1, 0) for o in vocabulary.OBJECTS
            )
    assert trial_timestamp("wooden-fork", "salt", 2, 5) == trial_timestamp("wooden-fork", "salt", 2, 5)
    assert isinstance(trial_timestamp("wooden-fork", "salt", 2, 5), datetime)


# ------------------------------------------------------------------------------- durations
# every behavior shortened, and the two short ones at full length
@pytest.mark.parametrize(
    "behavior, scale", [(b, 0.1) for b in vocabulary.BEHAVIORS] + [("1-look", 1.0), ("3-stirring-fast", 1.0)]
)
def test_durations_follow_the_table(behavior, scale):
    r = rec(behavior=behavior, length_scale=scale)
    expected = max(TABLE_LENGTHS[behavior] * scale, 0.32)
    assert duration_s(behavior, scale) == pytest.approx(expected)
    assert len(r["audio"]) / 16000 == pytest.approx(expected, rel=0.02)
    for stream in (r["joint_states"], r["wrench"]):
        st = stream["stamps"]
        assert np.all(np.diff(st) > 0)
        assert st[-1] - st[0] == pytest.approx(expected, rel=0.03, abs=0.02)
        # 125 Hz with ~0.5 % of frames dropped (Binomial), ~124.4 Hz effective
        n = 125 * expected
        assert len(st) == pytest.approx(0.995 * n, abs=2 + 4 * np.sqrt(0.005 * n))


def test_shortest_recording_keeps_enough_frames():
    for behavior in vocabulary.BEHAVIORS:
        r = rec(behavior=behavior, length_scale=1e-4)
        assert len(r["joint_states"]["stamps"]) >= 20 and len(r["wrench"]["stamps"]) >= 20
        assert len(r["audio"]) >= 0.3 * 16000


# -------------------------------------------------------------------------------- physics
def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.parametrize("behavior", ["2-stirring-slow", "3-stirring-fast", "5-whisk", "6-poke"])
def test_empty_is_much_quieter_than_metal_nut_bolt(behavior):
    for tool in ("metal-scissor", "plastic-spoon"):
        empty = np.median([_rms(rec(tool, behavior, "empty", t, length_scale=0.1)["audio"]) for t in range(5)])
        nuts = np.median([_rms(rec(tool, behavior, "metal-nut-bolt", t, length_scale=0.1)["audio"]) for t in range(5)])
        assert nuts > 3.0 * empty  # > ~10 dB


def _dominant_hz(x, rate):
    x = x - np.polyval(np.polyfit(np.arange(len(x)), x, 1), np.arange(len(x)))
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    spec[0] = 0
    return np.fft.rfftfreq(len(x), 1 / rate)[np.argmax(spec)]


@pytest.mark.parametrize(
    "behavior, scale", [("2-stirring-slow", 0.15), ("3-stirring-fast", 0.15), ("3-stirring-fast", 1.0)]
)
def test_stirring_is_periodic_with_five_turns(behavior, scale):
    spec = BEHAVIOR_SPECS[behavior]
    motion_s = spec.motion_s * scale
    turn_hz = spec.turns / motion_s
    assert spec.turns == 5
    r = rec("plastic-spoon", behavior, "cane-sugar", length_scale=scale)
    pause = int(round(spec.pause_s * scale * 124.4))
    for name, x in (("force", r["wrench"]["force"]), ("effort", r["joint_states"]["effort"])):
        x = x[pause:]
        # the channel that moves most within the motion
        ch = int(np.argmax(x.std(axis=0)))
        assert _dominant_hz(x[:, ch], 124.4) == pytest.approx(turn_hz, rel=0.1), name


def test_twist_alternates_wrist_3_by_one_radian():
    r = rec("wooden-fork", "4-stirring-twist", "wheat", length_scale=0.2)
    w3 = r["joint_states"]["position"][:, 5]
    rest = np.median(w3[:5])
    assert w3.max() - rest == pytest.approx(1.0, abs=0.05)
    assert rest - w3.min() == pytest.approx(1.0, abs=0.05)
    side = np.sign(w3 - rest)[np.abs(w3 - rest) > 0.5]
    assert np.count_nonzero(np.diff(side)) == BEHAVIOR_SPECS["4-stirring-twist"].n_moves - 1


@pytest.mark.parametrize("tool", ["plastic-spoon", "metal-scissor"])
def test_poke_shows_ten_impacts_in_force(tool):
    r = rec(tool, "6-poke", "cane-sugar", length_scale=0.15)
    fz = r["wrench"]["force"][:, 2]
    cycle = len(fz) / 10.1  # frames per poke
    base = np.median(fz[: int(0.15 * cycle)])  # above the surface at the start
    low = np.flatnonzero(fz < base - 0.5 * (base - fz.min()))
    # pressing episodes: runs of low frames, merging gaps shorter than a quarter poke
    episodes = 1 + np.count_nonzero(np.diff(low) > cycle / 4)
    assert episodes == 10


def test_value_ranges_are_plausible():
    for behavior, m in META.items():
        pos_lo, pos_hi = np.array(m["pos"][0]) - 0.3, np.array(m["pos"][1]) + 0.3
        for tool in ("metal-scissor", "plastic-spoon", "wooden-chopstick"):
            for obj in ("empty", "salt", "metal-nut-bolt", "water", "glass-bead"):
                r = rec(tool, behavior, obj, length_scale=0.1)
                js, f = r["joint_states"], r["wrench"]["force"]
                assert np.all(np.abs(r["audio"]) <= 1.0) and np.all(np.isfinite(r["audio"]))
                assert np.all((js["position"] >= pos_lo) & (js["position"] <= pos_hi)), (behavior, tool, obj)
                assert np.all(np.abs(js["velocity"]) <= 2.0 * np.array(m["vel"]) + 0.05), (behavior, tool, obj)
                lo, hi = m["eff"]
                assert js["effort"].min() >= lo - 1.5 and js["effort"].max() <= hi + 1.5, (behavior, tool, obj)
                lo, hi = m["force"]
                assert f.min() >= 1.5 * lo - 20 and f.max() <= 1.5 * hi + 20, (behavior, tool, obj)


def test_tool_resonance_shifts_the_audio_spectrum():
    """A metal tool's high modes show in the spectrum; a plastic tool's do not."""

    def band_ratio(tool):
        x = np.concatenate([rec(tool, "3-stirring-fast", "glass-bead", t, length_scale=0.2)["audio"] for t in range(3)])
        p = np.abs(np.fft.rfft(x)) ** 2
        f = np.fft.rfftfreq(len(x), 1 / 16000)
        return p[(f > 4000) & (f < 4600)].sum() / p[(f > 1000) & (f < 3000)].sum()

    assert band_ratio("metal-scissor") > 2.0 * band_ratio("plastic-spoon")


def test_properties_cover_every_name():
    assert tuple(sorted(OBJECT_PROPS)) == vocabulary.OBJECTS
    assert tuple(sorted(TOOL_PROPS)) == vocabulary.TOOLS
    assert tuple(BEHAVIOR_SPECS) == vocabulary.BEHAVIORS
    assert OBJECT_PROPS["empty"].kind == "none"
    assert OBJECT_PROPS["water"].is_liquid and OBJECT_PROPS["salt"].is_granular
