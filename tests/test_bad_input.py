"""The bad-input corpus: each case is built from valid simulated files, then broken one way.

Every case must give one line naming the file (or config key) and what is wrong, stop before
any training, and leave no output (or half-written temporary) behind. The library-level cases
call the very step or planning function the workflow runs; the ``slow`` ones run Snakemake on
the broken input and check what it shows. The messages are those of docs/troubleshooting.md,
which also lists the inputs accepted on purpose (tested here too). The valid archives and
downloads at the end go through to Table I.
"""

import copy
import hashlib
import io
import json
import os
import pickle
import re
import shutil
import tarfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf
import yaml
from conftest import ROOT, load_config, merge, run_process, serve_folder, snakemake_command

from tooltransfer import provenance, validate, vocabulary
from tooltransfer.download import DownloadError, fetch
from tooltransfer.io import raw, store
from tooltransfer.io.raw import RawFormatError
from tooltransfer.io.safe_pickle import UnsafePickleError
from tooltransfer.plan import ConfigError, input_fingerprint, make_plan, validate_config
from tooltransfer.runlog import job_logger
from tooltransfer.steps import data as data_steps
from tooltransfer.steps.features import featurize as featurize_step

TOOL = "metal-scissor"
SLOW, FAST = "2-stirring-slow", "3-stirring-fast"
OBJECTS = ["chickpea", "empty", "metal-nut-bolt", "salt", "water"]
TRIALS = 4
TINY = yaml.safe_load((ROOT / "config" / "tiny.yaml").read_text())
RECIPE = {k: v for k, v in load_config()["features"].items() if k != "overrides"}
# the paper's recipe reads these columns (docs/data.md)
EFFORT_COLS, FORCE_COLS = list(raw.EFFORT_COLUMNS), list(raw.FORCE_COLUMNS)


# ------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """A valid raw dataset: one tool, two behaviors, 5 objects x 4 trials (the tiny grid)."""
    from tooltransfer.simulate import write_tool

    root = tmp_path_factory.mktemp("simulated")
    write_tool(root, TOOL, [SLOW, FAST], OBJECTS, range(TRIALS), seed=0, length_scale=0.04)
    return root


@pytest.fixture
def data(simulated, tmp_path):
    """A fresh copy of the simulated dataset, for one case to break."""
    root = tmp_path / "raw"
    shutil.copytree(simulated, root)
    return root


def recording(root, obj="salt", trial=1, behavior=FAST) -> Path:
    """The behavior folder of one recording."""
    (tdir,) = (root / f"ur5_{TOOL}" / obj).glob(f"trial-{trial}_*")
    return tdir / behavior


def featurize(root, tmp_path, behavior=FAST, min_seconds=0.0):
    """The workflow's featurize step on one context; returns its output path (written or not)."""
    out = tmp_path / "results" / "features" / TOOL / f"{behavior}.npz"
    out.parent.mkdir(parents=True, exist_ok=True)
    log = job_logger(tmp_path / "featurize.log")
    featurize_step(
        raw=[],
        features=out,
        root=root,
        tool=TOOL,
        behavior=behavior,
        objects=OBJECTS,
        modalities=list(vocabulary.MODALITIES),
        recipe=RECIPE,
        min_seconds=min_seconds,
        log=log,
    )
    return out


def one_line(err) -> str:
    text = str(err.value)
    assert "\n" not in text, text
    return text


def assert_nothing_written(tmp_path):
    results = tmp_path / "results"
    written = [p for p in results.rglob("*") if p.is_file()] if results.exists() else []
    assert written == [], written  # neither the output nor a temporary of it


def fails_featurizing(root, tmp_path, pattern, error=RawFormatError, **kwargs):
    with pytest.raises(error) as err:
        featurize(root, tmp_path, **kwargs)
    assert re.fullmatch(pattern, one_line(err)), one_line(err)
    assert_nothing_written(tmp_path)
    return one_line(err)


# --------------------------------------------------------------------------------- audio
def test_valid_simulated_context_featurizes(data, tmp_path):
    out = featurize(data, tmp_path)
    cd = store.load_context(out)
    assert cd.X["audio"].shape == (len(OBJECTS) * TRIALS, 100)


@pytest.mark.parametrize("kind", ["no samples", "zero bytes"])
def test_empty_wav(data, tmp_path, kind):
    wav = recording(data) / raw.AUDIO_FILE
    if kind == "no samples":
        sf.write(wav, np.zeros(0), 16000, subtype="PCM_16", format="WAV")
        expected = rf"{re.escape(str(wav))}: empty audio file \(0 samples\)"
    else:
        wav.write_bytes(b"")
        expected = rf"{re.escape(str(wav))}: unreadable audio file \(.+\)"
    fails_featurizing(data, tmp_path, expected)


def test_truncated_wav(data, tmp_path):
    wav = recording(data) / raw.AUDIO_FILE
    wav.write_bytes(wav.read_bytes()[:2000])
    fails_featurizing(
        data, tmp_path, rf"{re.escape(str(wav))}: truncated wav: header declares \d+ data bytes, file holds 1956"
    )


def test_corrupt_wav(data, tmp_path):
    wav = recording(data) / raw.AUDIO_FILE
    body = bytearray(wav.read_bytes())
    body[:12] = b"not a riff!!"  # header destroyed
    wav.write_bytes(bytes(body))
    fails_featurizing(data, tmp_path, rf"{re.escape(str(wav))}: unreadable audio file \(.+\)")


def test_wav_at_the_wrong_sample_rate(data, tmp_path):
    wav = recording(data) / raw.AUDIO_FILE
    samples, _ = raw.read_wav(wav)
    raw.write_wav(wav, samples, sr=44100)
    fails_featurizing(data, tmp_path, rf"{re.escape(str(wav))}: expected sample rate 16000 Hz, got 44100 Hz")


def test_stereo_wav(data, tmp_path):
    wav = recording(data) / raw.AUDIO_FILE
    samples, sr = raw.read_wav(wav)
    sf.write(wav, np.stack([samples, samples], axis=1), sr, subtype="PCM_16", format="WAV")
    fails_featurizing(data, tmp_path, rf"{re.escape(str(wav))}: expected mono audio, got 2 channels")


def test_wav_with_nan_samples(data, tmp_path):
    wav = recording(data) / raw.AUDIO_FILE
    samples, sr = raw.read_wav(wav)
    samples[5:8] = np.nan
    sf.write(wav, samples, sr, subtype="FLOAT", format="WAV")
    fails_featurizing(data, tmp_path, rf"{re.escape(str(wav))}: 3 NaN/inf samples")


# ----------------------------------------------------------------------------------- csv
def test_truncated_csv(data, tmp_path):
    csv = recording(data) / raw.JOINT_STATES_FILE
    text = csv.read_bytes()
    csv.write_bytes(text[: len(text) - 40])  # cut inside the last line
    # found from the file's tail while planning (its line number would need the whole file)
    fails_featurizing(data, tmp_path, rf"{re.escape(str(csv))}: truncated last line: expected 27 fields, got 23")
    n_lines = text.count(b"\n")
    with pytest.raises(RawFormatError, match=rf"truncated last line {n_lines}: expected 27 fields"):
        raw.read_effort(csv)  # reading it whole names the line


def test_csv_with_a_wrong_header(data, tmp_path):
    csv = recording(data) / raw.WRENCH_FILE
    lines = csv.read_text().split("\n")
    lines[0] = lines[0].replace("/wrench/wrench/force/x", "/wrench/force/x")
    csv.write_text("\n".join(lines))
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(csv))}: header column 3 is '/wrench/force/x', "
        r"expected '/wrench/wrench/force/x'",
    )


def test_csv_with_a_wrong_column_count(data, tmp_path):
    csv = recording(data) / raw.JOINT_STATES_FILE
    lines = csv.read_text().split("\n")
    lines[0] = lines[0].replace("/joint_states/effort.5,", "")  # a 26-column export
    csv.write_text("\n".join(lines))
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(csv))}: expected 27 columns "
        r"\(/joint_states/header/frame_id \.\.\. /joint_states/effort\.5\) "
        r"in the header, got 26",
    )


def test_csv_line_with_an_extra_field(data, tmp_path):
    csv = recording(data) / raw.WRENCH_FILE
    lines = csv.read_text().split("\n")
    lines[3] = lines[3] + "0.5,"
    csv.write_text("\n".join(lines))
    fails_featurizing(data, tmp_path, rf"{re.escape(str(csv))}: line 4: expected 9 fields, got 10")


def _replace_rows(csv, rows, cols, value):
    lines = csv.read_text().split("\n")
    for i in rows:
        fields = lines[1 + i].split(",")
        for c in cols:
            fields[c] = value
        lines[1 + i] = ",".join(fields)
    csv.write_text("\n".join(lines))


def test_nan_and_inf_rows_are_dropped_per_the_recipe(data, tmp_path):
    rec = recording(data)
    effort_csv, force_csv = rec / raw.JOINT_STATES_FILE, rec / raw.WRENCH_FILE
    effort, force = raw.read_effort(effort_csv), raw.read_force(force_csv)
    bad_e, bad_f = [0, 7, 8], [3, 20]
    _replace_rows(effort_csv, bad_e[:2], [EFFORT_COLS[1]], "nan")
    _replace_rows(effort_csv, bad_e[2:], [EFFORT_COLS[4]], "inf")
    _replace_rows(force_csv, bad_f, [FORCE_COLS[0]], "-inf")
    np.testing.assert_array_equal(raw.read_effort(effort_csv), np.delete(effort, bad_e, axis=0))
    np.testing.assert_array_equal(raw.read_force(force_csv), np.delete(force, bad_f, axis=0))
    cd = store.load_context(featurize(data, tmp_path))  # the context still featurizes
    assert np.isfinite(cd.X["effort"]).all() and np.isfinite(cd.X["force"]).all()


def test_all_nan_csv_is_an_error(data, tmp_path):
    csv = recording(data) / raw.WRENCH_FILE
    n = len(raw.read_force(csv))
    _replace_rows(csv, range(n), [FORCE_COLS[2]], "nan")
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(csv))}: no valid row: all {n} rows hold NaN/inf "
        r"in columns \[3, 4, 5\]",
    )


# -------------------------------------------------------------------------------- layout
def test_missing_trial_folder(data, tmp_path):
    shutil.rmtree(recording(data, "salt", 2).parent)
    obj = data / f"ur5_{TOOL}" / "salt"
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(obj))}: trial 2 missing "
        r"\(found trials 0, 1, 3; chickpea has 0-3\)",
    )


def test_missing_behavior_folder(data, tmp_path):
    bdir = recording(data, "water", 3)
    shutil.rmtree(bdir)
    fails_featurizing(data, tmp_path, rf"{re.escape(str(bdir))}: behavior folder not found")


@pytest.mark.parametrize(
    "modality, file", [("audio", "audio.wav"), ("joint_states", "joint_states.csv"), ("wrench", "wrench.csv")]
)
def test_missing_modality_folder(data, tmp_path, modality, file):
    mdir = recording(data) / modality
    shutil.rmtree(mdir)
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(mdir))}: modality folder not found "
        rf"\({modality}/{re.escape(file)} expected\)",
    )


def test_trial_folder_linked_to_another_trial(data, tmp_path):
    obj = data / f"ur5_{TOOL}" / "salt"
    twin = recording(data, "salt", 2).parent
    shutil.rmtree(twin)
    os.symlink(recording(data, "salt", 1).parent.name, twin)  # trial-2_… -> trial-1_…
    wav = raw.AUDIO_FILE
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(obj / twin.name / FAST / wav))}: the same file as "
        rf"{re.escape(str(recording(data, 'salt', 1) / wav))} \(a link\): one recording "
        r"would count as two trials",
    )


def test_file_linked_to_another_objects_recording(data, tmp_path):
    csv = recording(data, "water", 3) / raw.WRENCH_FILE
    csv.unlink()
    os.link(recording(data, "chickpea", 0) / raw.WRENCH_FILE, csv)  # a hard link: the same file
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(csv))}: the same file as "
        rf"{re.escape(str(recording(data, 'chickpea', 0) / raw.WRENCH_FILE))} .*",
    )


def test_recording_copied_into_another_trial(data, tmp_path):
    """A copy (not a link) is found by its features: identical in every modality."""
    twin = recording(data, "salt", 2)
    shutil.rmtree(twin)
    shutil.copytree(recording(data, "salt", 1), twin)
    where = f"{data / f'ur5_{TOOL}'}/…/{FAST}"
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(where)}: salt trial 1 and salt trial 2 have identical features "
        r"in every modality \(one recording counted twice\?\)",
        error=ConfigError,
    )


def test_constant_sensor_in_every_recording(data, tmp_path):
    for obj in OBJECTS:
        for trial in range(TRIALS):
            csv = recording(data, obj, trial) / raw.WRENCH_FILE
            _replace_rows(csv, range(len(raw.read_force(csv))), FORCE_COLS, "1.5")
    where = f"{data / f'ur5_{TOOL}'}/…/{FAST}"
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(where)}: force features of all 20 recordings are identical "
        r"\(constant: nothing to align or classify\)",
        error=ConfigError,
    )


@pytest.mark.filterwarnings("ignore:n_fft=1024 is too large")  # librosa, on the 1-sample wav stretched anyway
@pytest.mark.parametrize("file, keep, what", [(raw.AUDIO_FILE, 1, "sample"), (raw.JOINT_STATES_FILE, 3, "rows")])
def test_recording_far_shorter_than_its_behavior(data, tmp_path, file, keep, what):
    path = recording(data) / file
    if file == raw.AUDIO_FILE:
        samples, sr = raw.read_wav(path)
        raw.write_wav(path, samples[:keep], sr)
        seconds = keep / sr
    else:
        lines = path.read_text().split("\n")
        path.write_text("\n".join(lines[: 1 + keep]) + "\n")
        seconds = keep / 125
    # half the simulated length (4 % of a real stirring-fast recording's 20.5 s)
    min_seconds = validate.min_recording_seconds(FAST, load_config(TINY))
    assert min_seconds == pytest.approx(0.5 * 20.5 * 0.04)
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(path))}: {keep} {what} \({seconds:.3g} s\), far shorter "
        r"than its behavior: at least 0\.41 s expected \(dataset\.min_length_fraction\)",
        min_seconds=min_seconds,
    )
    # the recipe alone would have stretched it into full-looking features
    cd = store.load_context(featurize(data, tmp_path / "no-minimum"))
    assert np.isfinite(cd.X["audio"]).all() and cd.X["audio"].shape == (20, 100)


def test_recording_lengths_expected_of_real_data(data, tmp_path):
    real = load_config({"dataset": {"source": "raw", "path": str(data)}})
    assert validate.min_recording_seconds(FAST, real) == pytest.approx(0.5 * 20.5)
    assert validate.min_recording_seconds("5-whisk", real) == pytest.approx(0.5 * 90.5)
    off = load_config(real, {"dataset": {"min_length_fraction": 0}})
    assert validate.min_recording_seconds(FAST, off) == 0.0
    featurize(data, tmp_path, min_seconds=validate.min_recording_seconds(FAST, load_config(TINY)))  # all pass


def _set_stamp(csv, row, copy_from):
    """Give data row ``row`` the timestamp of data row ``copy_from``."""
    lines = csv.read_text().split("\n")
    fields, source = lines[1 + row].split(","), lines[1 + copy_from].split(",")
    fields[raw.JOINT_STATES_STAMP] = source[raw.JOINT_STATES_STAMP]
    lines[1 + row] = ",".join(fields)
    csv.write_text("\n".join(lines))


def test_time_reversed_csv_rows(data, tmp_path):
    csv = recording(data) / raw.JOINT_STATES_FILE
    stamps = raw.read_csv_columns(csv, raw.JOINT_STATES_HEADER, [raw.JOINT_STATES_STAMP])[:, 0]
    _set_stamp(csv, 10, 2)  # row 10 now says it was received before row 9
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(csv))}: line 12: timestamp {stamps[2]:.6f} is earlier than "
        rf"{stamps[9]:.6f} on line 11 \(rows out of order\)",
    )


def test_duplicated_csv_timestamps_are_accepted(data, tmp_path):
    """The recorder prints stamps with 6 significant digits: equal stamps are normal."""
    before = store.load_context(featurize(data, tmp_path / "before"))
    csv = recording(data) / raw.JOINT_STATES_FILE
    for row in range(1, 20):
        _set_stamp(csv, row, 0)
    after = store.load_context(featurize(data, tmp_path / "after"))
    np.testing.assert_array_equal(after.X["effort"], before.X["effort"])  # the recipe bins rows, not times


def _copy_tool_with_shifted_trials(data, tool, shift):
    """A second tool: the first's recordings, trial N renamed trial N+shift."""
    dest = data / f"ur5_{tool}"
    shutil.copytree(data / f"ur5_{TOOL}", dest)
    for obj_dir in dest.iterdir():
        for tdir in sorted(obj_dir.iterdir(), key=lambda p: -raw.parse_trial_dir(p.name)):
            stamp = tdir.name.split("_", 1)[1]
            tdir.rename(obj_dir / f"trial-{raw.parse_trial_dir(tdir.name) + shift}_{stamp}")


def test_folds_exceed_the_trials_two_contexts_share(data):
    _copy_tool_with_shifted_trials(data, "plastic-spoon", 2)  # trials 2-5, the other tool 0-3
    config = load_config(
        TINY,
        {
            "dataset": {"source": "raw", "path": str(data)},
            "contexts": {"tools": [TOOL, "plastic-spoon"], "behaviors": [FAST]},
            "tasks": ["cross_tool"],
            "protocol": {"folds": 3},
        },
    )
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    assert one_line(err) == (
        f"protocol.folds = 3 exceeds the 2 trials that {TOOL}_{FAST} and plastic-spoon_{FAST} "
        f"share (dataset.path: {data})"
    )


def test_a_tool_lacking_an_object_the_other_has(data):
    _copy_tool_with_shifted_trials(data, "plastic-spoon", 0)
    shutil.rmtree(data / "ur5_plastic-spoon" / "salt")
    config = load_config(
        TINY,
        {
            "dataset": {"source": "raw", "path": str(data)},
            "contexts": {"tools": [TOOL, "plastic-spoon"], "behaviors": [FAST], "objects": None},
            "tasks": ["cross_tool"],
        },
    )
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    assert one_line(err) == (
        f"dataset.path: {data}: plastic-spoon_{FAST} has no object 'salt', which {TOOL}_{FAST} "
        "has; every context needs the same objects (choose them with contexts.objects)"
    )


def test_folds_exceed_the_trials_of_a_raw_context(data):
    with pytest.raises(ConfigError) as err:
        make_plan(load_config(_raw_config(data), {"protocol": {"folds": 5}}))
    assert one_line(err) == f"protocol.folds = 5 exceeds the 4 trials of {TOOL}_{SLOW} (dataset.path: {data})"


def _raw_config(root, **contexts):
    return load_config(
        TINY,
        {
            "dataset": {"source": "raw", "path": str(root)},
            "contexts": {"tools": [TOOL], "behaviors": [SLOW, FAST], **contexts},
        },
    )


def test_unknown_tool_folder_stops_the_plan(data):
    (data / "ur5_metal-spork").mkdir()
    with pytest.raises(ConfigError) as err:
        make_plan(_raw_config(data))
    assert one_line(err) == (
        f"dataset.path: {data / 'ur5_metal-spork'}: unknown tool folder (known: {', '.join(vocabulary.TOOLS)})"
    )


def test_unknown_object_folder(data, tmp_path):
    shutil.copytree(data / f"ur5_{TOOL}" / "salt", data / f"ur5_{TOOL}" / "sand")
    with pytest.raises(ConfigError) as err:
        make_plan(_raw_config(data))
    assert one_line(err) == (
        f"dataset.path: {data / f'ur5_{TOOL}' / 'sand'}: unknown object folder (known: {', '.join(vocabulary.OBJECTS)})"
    )
    fails_featurizing(data, tmp_path, rf"{re.escape(str(data / f'ur5_{TOOL}' / 'sand'))}: unknown object folder .*")


def test_raw_objects_default_to_those_recorded(data):
    plan = make_plan(
        load_config(
            TINY, {"dataset": {"source": "raw", "path": str(data)}, "contexts": {"tools": [TOOL], "objects": None}}
        )
    )
    assert plan.objects == OBJECTS and len(plan.contexts) == 2


# ------------------------------------------------------------------------ features pickle
@pytest.fixture(scope="module")
def features_pickle(simulated, tmp_path_factory):
    """A valid features pickle of the released shape, from the simulated recordings."""
    tmp = tmp_path_factory.mktemp("pickle")
    contexts = {}
    for b in (SLOW, FAST):
        out = tmp / f"{b}.npz"
        featurize_step(
            raw=[],
            features=out,
            root=simulated,
            tool=TOOL,
            behavior=b,
            objects=OBJECTS,
            modalities=list(vocabulary.MODALITIES),
            recipe=RECIPE,
            log=job_logger(tmp / "log"),
        )
        contexts[(TOOL, b)] = store.load_context(out)
    path = tmp / "dataset_discretized.bin"
    store.write_discretized(path, contexts)
    return path


def _features_config(path, **protocol):
    return load_config(
        TINY,
        {
            "dataset": {"source": "features", "path": str(path)},
            "contexts": {"tools": [TOOL], "behaviors": [SLOW, FAST]},
            "protocol": protocol,
        },
    )


def _broken_pickle(features_pickle, tmp_path, mutate):
    ds = store.read_discretized(features_pickle)
    mutate(ds)
    path = tmp_path / "dataset_discretized.bin"
    path.write_bytes(pickle.dumps(ds, protocol=4))
    return path


@pytest.mark.parametrize(
    "mutate, message",
    [
        (
            lambda d: d[FAST][TOOL]["audio"]["water"].__setitem__("X", d[FAST][TOOL]["audio"]["water"]["X"][:, :99]),
            f"dataset['{FAST}']['{TOOL}']['audio']['water']['X']: 99 columns, but 'chickpea' has 100",
        ),
        (
            lambda d: d[FAST][TOOL]["force"]["salt"].__setitem__("X", d[FAST][TOOL]["force"]["salt"]["X"][:3]),
            f"dataset['{FAST}']['{TOOL}']['force']['salt']['Y']: expected shape (3, 1) or (3,), got (4, 1)",
        ),
        (
            lambda d: d[FAST][TOOL]["effort"]["salt"].update(
                X=d[FAST][TOOL]["effort"]["salt"]["X"][:3], Y=d[FAST][TOOL]["effort"]["salt"]["Y"][:3]
            ),
            f"dataset['{FAST}']['{TOOL}']['effort']['salt']['X']: 3 trials, but 'audio' has 4",
        ),
        (
            lambda d: d[SLOW][TOOL]["effort"]["water"].__setitem__("Y", np.zeros((4, 1), dtype=np.int64)),
            f"dataset['{SLOW}']['{TOOL}']['effort']['water']['Y']: expected every label 12 (index of 'water'), got [0]",
        ),
        (
            lambda d: d[SLOW].__setitem__("metal-spork", d[SLOW][TOOL]),
            f"dataset['{SLOW}']['metal-spork']: unknown tool 'metal-spork'; expected one of {', '.join(vocabulary.TOOLS)}",
        ),
    ],
)
def test_features_pickle_with_inconsistent_shapes_or_labels(features_pickle, tmp_path, mutate, message):
    path = _broken_pickle(features_pickle, tmp_path, mutate)
    with pytest.raises(ValueError) as err:
        make_plan(_features_config(path))  # refused while planning: nothing runs
    assert one_line(err) == f"{path}: {message}"


def test_valid_features_pickle_plans(features_pickle):
    plan = make_plan(_features_config(features_pickle))
    assert plan.objects == OBJECTS and plan.modalities == list(vocabulary.MODALITIES)


def _drop(d, *keys):
    node = d
    for k in keys[:-1]:
        node = node[k]
    node.pop(keys[-1])


def _constant(d, behavior, modality):
    for entry in d[behavior][TOOL][modality].values():
        entry["X"] = np.zeros_like(entry["X"])


def _complex(d):
    entry = d[FAST][TOOL]["audio"]["salt"]
    entry["X"] = entry["X"] + 1j


def _fewer_trials(d, obj, n):
    for mod in d[FAST][TOOL].values():
        mod[obj] = {"X": mod[obj]["X"][:n], "Y": mod[obj]["Y"][:n]}


def _narrower(d, behavior, modality, width):
    for entry in d[behavior][TOOL][modality].values():
        entry["X"] = entry["X"][:, :width]


def _duplicate(d):
    for m in vocabulary.MODALITIES:
        d[SLOW][TOOL][m]["water"]["X"] = d[SLOW][TOOL][m]["salt"]["X"]


@pytest.mark.parametrize(
    "mutate, message",
    [
        (
            lambda d: [_drop(d, FAST, TOOL, m, "salt") for m in vocabulary.MODALITIES],
            (
                f"{TOOL}_{FAST} has no object 'salt', which {TOOL}_{SLOW} has; every context needs the same objects "
                "(choose them with contexts.objects)"
            ),
        ),
        (
            lambda d: _fewer_trials(d, "salt", 3),
            f"{TOOL}_{FAST}: 'salt' has 3 trials but 'chickpea' has 4; every object of a context needs the same trials",
        ),
        (
            lambda d: _drop(d, FAST, TOOL, "force"),
            (
                f"{TOOL}_{FAST} has no force features, which {TOOL}_{SLOW} has; Table I and the transfers would mix contexts "
                "with different modalities (choose them with contexts.modalities)"
            ),
        ),
        (
            lambda d: _narrower(d, SLOW, "audio", 99),
            (
                f"audio features have D = 99 in {TOOL}_{SLOW} but D = 100 in {TOOL}_{FAST}, and the projection {TOOL}_{SLOW} "
                f"-> {TOOL}_{FAST} aligns them: it needs one D"
            ),
        ),
        (
            lambda d: _constant(d, FAST, "force"),
            (
                f"dataset['{FAST}']['{TOOL}']: force features of all 20 recordings are identical (constant: nothing to align "
                "or classify)"
            ),
        ),
        (
            _duplicate,
            (
                f"dataset['{SLOW}']['{TOOL}']: salt trial 0 and water trial 0 have identical features in every modality "
                "(one recording counted twice?)"
            ),
        ),
        (_complex, f"dataset['{FAST}']['{TOOL}']['audio']['salt']['X']: expected real numbers, got dtype complex128"),
    ],
    ids=["object", "trials", "modality", "dimension", "constant", "duplicate", "complex"],
)
def test_features_pickle_the_protocol_cannot_run_on(features_pickle, tmp_path, mutate, message):
    path = _broken_pickle(features_pickle, tmp_path, mutate)
    with pytest.raises(ValueError) as err:
        make_plan(_features_config(path))  # refused while planning: before any training
    assert one_line(err) == f"{path}: {message}"


def test_folds_exceed_the_trials_of_a_features_file(features_pickle):
    with pytest.raises(ConfigError) as err:
        make_plan(_features_config(features_pickle, folds=5))
    assert one_line(err) == f"protocol.folds = 5 exceeds the 4 trials of {TOOL}_{SLOW} ({features_pickle})"


def test_configured_contexts_and_modalities_absent_from_the_data_are_named(features_pickle, tmp_path):
    """Left out with a warning and in every table's provenance, never silently."""
    path = _broken_pickle(features_pickle, tmp_path, lambda d: [d.pop(FAST)] + [d[SLOW][TOOL].pop("force")])
    config = _features_config(path)
    plan = make_plan(config)
    assert plan.contexts == [f"{TOOL}_{SLOW}"] and plan.modalities == ["audio", "effort"]
    assert plan.left_out == (f"{TOOL}_{FAST}", "force")
    assert validate.left_out_warning(plan, config) == (
        f"tooltransfer: warning: {path} holds no {TOOL}_{FAST}, force: left out of this run (configured in "
        "contexts.tools/behaviors/modalities; named in the tables' provenance)"
    )
    prov = provenance.make_provenance(config, "tiny", "features", left_out=plan.left_out)
    assert prov["left_out"] == [f"{TOOL}_{FAST}", "force"]
    assert provenance.describe(prov).endswith(f" · not in the data: {TOOL}_{FAST}, force")
    assert "left_out" not in provenance.make_provenance(config, "tiny", "features")  # nothing left out


class _Payload:
    def __init__(self, fn, *args):
        self.fn, self.args = fn, args

    def __reduce__(self):
        return self.fn, self.args


def _evil_pickle(features_pickle, tmp_path):
    """The valid pickle with one label replaced by a call of os.system that creates a marker."""
    import os

    marker = tmp_path / "pwned"
    path = _broken_pickle(
        features_pickle,
        tmp_path,
        lambda d: d[FAST][TOOL]["audio"]["salt"].__setitem__("Y", _Payload(os.system, f"touch {marker}")),
    )
    return path, marker


def test_pickle_that_runs_code_is_refused(features_pickle, tmp_path):
    path, marker = _evil_pickle(features_pickle, tmp_path)
    with pytest.raises(UnsafePickleError) as err:
        make_plan(_features_config(path))
    assert re.fullmatch(
        rf"{re.escape(str(path))}: refused global (os|posix)\.system \(only numpy arrays, "
        r"dtypes, scalars and builtin containers may be unpickled\)",
        one_line(err),
    )
    assert not marker.exists()
    pickle.loads(path.read_bytes())  # sanity: a plain unpickler would have run it
    assert marker.exists()


# ------------------------------------------------------------------------------ download
def make_archive(root, path):
    """A .zip or .tar(.gz) of the raw dataset at ``root`` (its ur5_<tool> folders at the top)."""
    members = sorted((root / f"ur5_{TOOL}").rglob("*"))
    if path.name.endswith(".zip"):
        with zipfile.ZipFile(path, "w") as zf:
            for p in members:
                zf.write(p, p.relative_to(root))
    else:
        with tarfile.open(path, "w:gz" if path.name.endswith(".gz") else "w") as tf:
            tf.add(root / f"ur5_{TOOL}", arcname=f"ur5_{TOOL}")
    return path


@pytest.fixture
def served(simulated, tmp_path):
    """An HTTP server on localhost serving a zip of the simulated dataset."""
    folder = tmp_path / "served"
    folder.mkdir()
    archive = make_archive(simulated, folder / "ur5-tools.zip")
    with serve_folder(folder) as (base, _):
        yield f"{base}/ur5-tools.zip", hashlib.sha256(archive.read_bytes()).hexdigest()


WRONG_SHA = "0" * 64


def test_download_with_a_different_checksum(served, tmp_path):
    url, actual = served
    dest = tmp_path / "resources" / "download" / "ur5-tools.zip"
    with pytest.raises(DownloadError) as err:
        fetch(url, WRONG_SHA, dest)
    assert one_line(err) == f"{dest}: checksum mismatch for {url}: expected sha256 {WRONG_SHA}, got {actual}"
    assert list(dest.parent.iterdir()) == []  # neither the file nor its .part
    assert fetch(url, actual, dest) == dest  # the right checksum is accepted


# -------------------------------------------------------------------------------- config
@pytest.mark.parametrize(
    "overlay, message",
    [
        ({"protocol": {"repeats": "ten"}}, "config protocol.repeats: 'ten' is not of type 'integer'"),
        ({"tl": {"epochs": 1.5}}, "config tl.epochs: 1.5 is not of type 'integer'"),
        (
            {"tasks": ["cross_tool", "cross_everything"]},
            "config tasks[1]: 'cross_everything' is not one of ['cross_tool', 'cross_behavior', 'all_pairs', 'multi_source']",
        ),
        ({"methods": ["tl", "PCA"]}, "config methods[1]: 'PCA' does not match '^[a-z][a-z0-9_]*$'"),
        ({"protocol": {"repeats": 0}}, "config protocol.repeats: 0 is less than the minimum of 1"),
        (
            {"contexts": {"tools": ["golden-spoon"]}},
            f"config contexts.tools[0]: 'golden-spoon' is not one of {list(vocabulary.TOOLS)}",
        ),
        ({"dataset": {"source": "features"}}, "config dataset.path: None is not of type 'string'"),
        ({"surprise": 1}, "config: Additional properties are not allowed ('surprise' was unexpected)"),
    ],
)
def test_invalid_config_values_name_the_key(overlay, message):
    with pytest.raises(ConfigError) as err:
        validate_config(load_config(TINY, overlay))
    assert one_line(err) == message


def test_a_method_neither_shipped_nor_plugged_in_is_refused_at_planning():
    from tooltransfer.plan import check_methods

    config = load_config(TINY, {"methods": ["tl", "pca"]})
    validate_config(config)  # a well-formed name: the plan knows the methods
    with pytest.raises(ConfigError) as err:
        check_methods(config)
    assert one_line(err) == (
        "config methods: 'pca' is neither a shipped method (tl, kema, coral, procrustes) nor named in plugins"
    )
    config = load_config(TINY, {"methods": ["tl", "mine"], "plugins": {"mine": "nowhere.py:example"}})
    with pytest.raises(ConfigError) as err:
        check_methods(config)
    assert one_line(err) == "config plugins.mine: nowhere.py: no such file"


@pytest.mark.parametrize("shared", [5, 4])
def test_more_shared_objects_than_leave_two_novel(shared):
    config = load_config(TINY, {"protocol": {"shared_objects": shared}})
    validate_config(config)  # the schema cannot know: the plan does
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    assert one_line(err) == (
        f"protocol.shared_objects = {shared} must leave at least 2 of the 5 objects used "
        "(contexts.objects) novel: the transfer classifiers need 2 classes"
    )
    make_plan(load_config(TINY, {"protocol": {"shared_objects": 3}}))  # 2 novel: fine


def test_more_shared_objects_than_a_features_file_holds(features_pickle, tmp_path):
    keep = OBJECTS[:3]
    path = _broken_pickle(
        features_pickle,
        tmp_path,
        lambda d: [
            mods[m].pop(o)
            for tools in d.values()
            for mods in tools.values()
            for m in mods
            for o in OBJECTS
            if o not in keep
        ],
    )
    config = load_config(_features_config(path, shared_objects=3), {"contexts": {"objects": None}})
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    assert one_line(err) == (
        f"protocol.shared_objects = 3 must leave at least 2 of the 3 objects used (in {path}) "
        "novel: the transfer classifiers need 2 classes"
    )


def test_kema_k_beyond_what_its_padding_allows():
    with pytest.raises(ConfigError) as err:
        make_plan(load_config(TINY, {"kema": {"k": 11}}))
    assert one_line(err) == (
        "kema.k = 11 must be at most 10: a domain smaller than 11 rows is padded to 11, as the "
        "authors' code does, and the kNN graph needs k + 1 rows"
    )
    make_plan(load_config(TINY, {"kema": {"k": 11}, "methods": ["tl"]}))  # no KEMA: no limit
    make_plan(load_config(TINY, {"kema": {"k": 10}}))


def test_feature_overrides_that_change_one_contexts_dimension():
    config = load_config(TINY, {"features": {"overrides": {f"{TOOL}_{FAST}": {"time_bins": 20}}}})
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    assert one_line(err) == (
        f"features.overrides: audio features have D = 200 in {TOOL}_{FAST} but D = 100 in "
        f"plastic-spoon_{FAST}, and the projection {TOOL}_{FAST} -> plastic-spoon_{FAST} aligns "
        "them: it needs one D"
    )


def test_feature_overrides_of_a_behavior_in_a_cross_tool_run():
    """Contexts that no projection pairs may differ in D (each has its own Table I entry)."""
    longer = {f"{tool}_{FAST}": {"time_bins": 20} for tool in TINY["contexts"]["tools"]}
    plan = make_plan(load_config(TINY, {"features": {"overrides": longer}, "tasks": ["cross_tool"]}))
    assert len(plan.contexts) == 4
    with pytest.raises(ConfigError, match=r"and the projection .* aligns them: it needs one D"):
        make_plan(load_config(TINY, {"features": {"overrides": longer}, "tasks": ["cross_behavior"]}))


# ------------------------------------------------------------- through the real workflow
def snakemake(workdir, overlay, *args):
    """Snakemake on the tiny config plus ``overlay`` in ``workdir``; (exit status, output).

    The simulated recordings last 4 % of the real ones: as raw data they are accepted here
    (``dataset.min_length_fraction: 0``), else they would be refused as cut short.
    """
    Path(workdir).mkdir(parents=True, exist_ok=True)
    overlay = merge({"dataset": {"min_length_fraction": 0}}, copy.deepcopy(overlay))
    Path(workdir, "case.yaml").write_text(yaml.safe_dump(overlay))
    cmd = [
        *snakemake_command(workdir, ROOT / "config" / "tiny.yaml", Path(workdir, "case.yaml")),
        "--cores",
        "2",
        *args,
    ]
    res = run_process(cmd, capture_output=True, text=True)
    return res.returncode, res.stdout + res.stderr


def assert_stopped_cleanly(workdir, out, line):
    """Snakemake failed, showed ``line`` on a line of its own, trained nothing, left no temporaries."""
    assert line in out.splitlines(), out[-4000:]
    assert not (workdir / "results" / "transfer").exists() and not (workdir / "results" / "recognition").exists()
    hidden = [p for p in Path(workdir).rglob(".*") if ".snakemake" not in p.parts]
    assert hidden == [], hidden


RAW_GRID = {"contexts": {"tools": [TOOL], "behaviors": [SLOW, FAST]}, "tasks": ["cross_behavior"], "settings": ["aug"]}


@pytest.mark.slow
def test_workflow_stops_on_a_truncated_wav_before_any_job(data, tmp_path):
    wav = recording(data) / raw.AUDIO_FILE
    wav.write_bytes(wav.read_bytes()[:2000])
    work = tmp_path / "work"
    rc, out = snakemake(work, {**RAW_GRID, "dataset": {"source": "raw", "path": str(data)}})
    assert rc != 0
    # found while Snakemake plans (headers are checked when the recordings are listed)
    assert_stopped_cleanly(
        work, out, f"  RawFormatError: {wav}: truncated wav: header declares 26368 data bytes, file holds 1956"
    )
    assert not (work / "results").exists()


@pytest.mark.slow
def test_workflow_stops_on_an_all_nan_csv(data, tmp_path):
    """A fault found only by reading a file whole: the featurize job fails with one line."""
    lines = []
    for behavior in (SLOW, FAST):  # the same recording in both contexts: no job can train
        csv = recording(data, "chickpea", 0, behavior) / raw.WRENCH_FILE
        n = len(raw.read_force(csv))
        _replace_rows(csv, range(n), [FORCE_COLS[0]], "nan")
        lines.append(f"ERROR: {csv}: no valid row: all {n} rows hold NaN/inf in columns [3, 4, 5]")
    work = tmp_path / "work"
    rc, out = snakemake(work, {**RAW_GRID, "dataset": {"source": "raw", "path": str(data)}})
    assert rc != 0
    shown = [ln for ln in out.splitlines() if ln.startswith("ERROR: ")]
    assert shown and set(shown) <= set(lines), out[-4000:]
    assert_stopped_cleanly(work, out, shown[0])
    assert not list((work / "results").rglob("*.npz"))  # failed jobs leave no output
    assert "Traceback" in (work / "logs" / "featurize" / TOOL / f"{SLOW}.log").read_text()  # details in the log


@pytest.mark.slow
def test_workflow_stops_on_a_missing_trial_before_any_job(data, tmp_path):
    shutil.rmtree(recording(data, "salt", 2).parent)
    work = tmp_path / "work"
    rc, out = snakemake(work, {**RAW_GRID, "dataset": {"source": "raw", "path": str(data)}})
    assert rc != 0
    obj = data / f"ur5_{TOOL}" / "salt"
    # found while planning, from the folder names alone
    assert_stopped_cleanly(work, out, f"dataset.path: {obj}: trial 2 missing (found trials 0, 1, 3; chickpea has 0-3)")
    assert not (work / "results").exists()


@pytest.mark.slow
def test_workflow_refuses_a_pickle_that_runs_code(features_pickle, tmp_path):
    path, marker = _evil_pickle(features_pickle, tmp_path)
    work = tmp_path / "work"
    rc, out = snakemake(work, {**RAW_GRID, "dataset": {"source": "features", "path": str(path)}})
    assert rc != 0
    assert re.search(rf"^{re.escape(str(path))}: refused global (os|posix)\.system ", out, re.M), out[-3000:]
    assert_stopped_cleanly(work, out, next(ln for ln in out.splitlines() if ln.startswith(f"{path}: refused")))
    assert not marker.exists() and not (work / "results").exists()


@pytest.mark.slow
def test_workflow_stops_on_an_invalid_config_value(tmp_path):
    rc, out = snakemake(tmp_path, {"protocol": {"repeats": 0}})
    assert rc != 0
    assert_stopped_cleanly(tmp_path, out, "config protocol.repeats: 0 is less than the minimum of 1")
    assert not (tmp_path / "results").exists() and not (tmp_path / "resources").exists()


@pytest.mark.slow
def test_workflow_stops_on_a_download_with_a_different_checksum(served, tmp_path):
    url, actual = served
    work = tmp_path / "work"
    rc, out = snakemake(
        work, {**RAW_GRID, "dataset": {"source": "download", "url": url, "sha256": WRONG_SHA, "format": "raw"}}
    )
    assert rc != 0
    dest = Path("resources/download/ur5-tools.zip")
    assert_stopped_cleanly(
        work, out, f"ERROR: {dest}: checksum mismatch for {url}: expected sha256 {WRONG_SHA}, got {actual}"
    )
    assert not (work / dest).exists() and not (work / "results").exists()


# ------------------------------------------------- valid archives and downloads, through to Table I
TABLE1 = "results/tables/table1_recognition.csv"
ONE_CONTEXT = {"contexts": {"tools": [TOOL], "behaviors": [FAST]}}


def assert_table1(work, source):
    """Table I holds the context and the all-behaviors row, each an accuracy in 0-100 %."""
    import pandas as pd

    lines = (work / TABLE1).read_text().splitlines()
    assert lines[0].startswith(f"# provenance: real data ({source}) · "), lines[0]
    table = pd.read_csv(work / TABLE1, comment="#")
    assert [tuple(r) for r in table[["tool", "behavior"]].itertuples(index=False)] == [(TOOL, FAST), (TOOL, "all")]
    assert table["accuracy_percent"].between(0, 100).all()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5-tools.zip", "ur5-tools.tar.gz"])
def test_raw_archive_goes_through_to_table1(simulated, tmp_path, name):
    archive = make_archive(simulated, tmp_path / name)
    work = tmp_path / "work"
    rc, out = snakemake(work, {**ONE_CONTEXT, "dataset": {"source": "raw", "path": str(archive)}}, TABLE1)
    assert rc == 0, out[-4000:]
    assert_table1(work, "raw")
    assert (work / "resources" / "raw" / "unpacked" / f"ur5_{TOOL}").is_dir()


@pytest.mark.slow
def test_download_of_a_raw_archive_goes_through_to_table1(served, tmp_path):
    url, sha = served
    work = tmp_path / "work"
    killed = [work / "resources" / "download" / ".ur5-tools.zip.part", work / "resources" / "raw" / "unpacked.partial"]
    killed[1].mkdir(parents=True)  # what a killed download and a killed unpack left: removed when the run starts
    (killed[1] / "ur5_metal-scissor").mkdir()
    killed[0].parent.mkdir(parents=True)
    killed[0].write_bytes(b"half")
    rc, out = snakemake(
        work, {**ONE_CONTEXT, "dataset": {"source": "download", "url": url, "sha256": sha, "format": "raw"}}, TABLE1
    )
    assert rc == 0, out[-4000:]
    assert not any(p.exists() for p in killed)
    assert "tooltransfer: removed the partial download of resources/download/ur5-tools.zip" in out
    assert_table1(work, "download")
    assert hashlib.sha256((work / "resources" / "download" / "ur5-tools.zip").read_bytes()).hexdigest() == sha
    assert "checksum verified" in (work / "logs" / "download" / "download.log").read_text()


@pytest.mark.slow
def test_workflow_warns_of_configured_contexts_the_data_lack(features_pickle, tmp_path):
    path = _broken_pickle(features_pickle, tmp_path, lambda d: d.pop(FAST))
    work = tmp_path / "work"
    rc, out = snakemake(work, {**RAW_GRID, "dataset": {"source": "features", "path": str(path)}}, "-n", TABLE1)
    assert rc == 0, out[-3000:]
    line = (
        f"tooltransfer: warning: {path} holds no {TOOL}_{FAST}: left out of this run (configured in "
        "contexts.tools/behaviors/modalities; named in the tables' provenance)"
    )
    assert line in out.splitlines(), out[-3000:]


@pytest.mark.slow
def test_unpacked_archive_is_checked_before_any_featurize_job(simulated, tmp_path):
    archive = make_archive(simulated, tmp_path / "ur5-tools.tar")
    work = tmp_path / "work"
    rc, out = snakemake(
        work, {**ONE_CONTEXT, "dataset": {"source": "raw", "path": str(archive)}, "protocol": {"folds": 5}}, TABLE1
    )
    assert rc != 0
    line = f"protocol.folds = 5 exceeds the 4 trials of {TOOL}_{FAST} (dataset.path: resources/raw/unpacked)"
    assert f"  ConfigError: {line}" in out.splitlines(), out[-3000:]  # as Snakemake shows an input function's
    assert not (work / "results").exists()  # no featurize job ran


# ------------------------------------------------------------------ packaging of a valid dataset
def _zip_tree(root, path, prefix="", extra=()):
    """A zip of every file under ``root`` (names prefixed), plus ``extra`` (name, bytes) members."""
    with zipfile.ZipFile(path, "w") as zf:
        for p in sorted(root.rglob("*")):
            if p.is_file():
                zf.write(p, prefix + str(p.relative_to(root)))
        for name, data in extra:
            zf.writestr(name, data)
    return path


def _unpack(archive, dest, **bounds):
    from tooltransfer.io.unpack import unpack_archive

    return unpack_archive(archive, dest, **{"max_members": 10**6, "max_bytes": 10**10, **bounds})


@pytest.mark.parametrize("wrapper", ["ur5_tool_dataset/", "ur5-tools/inner/", ""])
def test_archive_inside_wrapping_folders_unpacks(simulated, tmp_path, wrapper):
    archive = _zip_tree(simulated, tmp_path / "ur5.zip", prefix=wrapper)
    dest = _unpack(archive, tmp_path / "unpacked")
    assert sorted(p.name for p in dest.iterdir()) == [f"ur5_{TOOL}"]
    assert not (tmp_path / "unpacked.partial").exists()


def test_desktop_zip_with_archiver_cruft_unpacks(simulated, tmp_path):
    cruft = [
        ("__MACOSX/ur5-tools/._ur5_metal-scissor", b"\0\5\26\7"),
        ("ur5-tools/.DS_Store", b"Bud1"),
        (f"ur5-tools/ur5_{TOOL}/.DS_Store", b"Bud1"),
        (f"ur5-tools/ur5_{TOOL}/salt/.DS_Store", b"Bud1"),
    ]
    archive = _zip_tree(simulated, tmp_path / "ur5.zip", prefix="ur5-tools/", extra=cruft)
    dest = _unpack(archive, tmp_path / "unpacked")
    assert [p.name for p in dest.iterdir()] == [f"ur5_{TOOL}"]
    assert not [p for p in dest.rglob("*") if p.name in (".DS_Store", "__MACOSX") or p.name.startswith("._")]
    assert len(raw.scan_context(dest, TOOL, FAST)) == len(OBJECTS) * TRIALS


@pytest.mark.parametrize(
    ("kind", "member", "link", "message"),
    [
        ("zip", "top/../../evil.wav", None, "refusing unsafe member path 'top/../../evil.wav'"),
        ("zip", "/etc/evil.wav", None, "refusing unsafe member path '/etc/evil.wav'"),
        ("zip", "../.hidden", None, "refusing unsafe member path '../.hidden'"),
        ("tar", "top/../../evil.wav", None, "refusing unsafe member path 'top/../../evil.wav'"),
        ("tar", "/tmp/evil.wav", None, "refusing unsafe member path '/tmp/evil.wav'"),
        ("tar", "top/ur5_x/link", "../../../etc/passwd", "refusing member 'top/ur5_x/link': its link"),
        ("tar", "top/ur5_x/abs", "/etc/passwd", "refusing member 'top/ur5_x/abs': its link '/etc/passwd'"),
    ],
)
def test_archive_members_leaving_the_folder_are_refused_by_name(simulated, tmp_path, kind, member, link, message):
    """A ``..``, absolute or escaping-link member is refused naming it, never dropped as cruft."""
    archive = tmp_path / f"ur5.{kind}"
    if kind == "zip":
        archive = _zip_tree(simulated, archive, prefix="top/", extra=[(member, b"x")])
    else:
        with tarfile.open(archive, "w") as tf:
            tf.add(simulated, arcname="top")
            info = tarfile.TarInfo(member)
            if link is None:
                info.size = 1
                tf.addfile(info, io.BytesIO(b"x"))
            else:
                info.type, info.linkname = tarfile.SYMTYPE, link
                tf.addfile(info)
    with pytest.raises(ValueError) as err:
        _unpack(archive, tmp_path / "unpacked")
    assert one_line(err).startswith(f"{archive}: {message}")
    assert sorted(p.name for p in tmp_path.iterdir()) == [archive.name]


def test_raw_folder_inside_a_wrapping_folder_plans(data, tmp_path):
    outer = tmp_path / "download" / "ur5_tool_dataset"
    outer.mkdir(parents=True)
    data.rename(outer / "inner")
    (outer.parent / ".DS_Store").write_bytes(b"Bud1")
    plan = make_plan(_raw_config(outer.parent))
    assert plan.raw_root == str(outer / "inner") and len(plan.contexts) == 2


def test_refused_archive_leaves_nothing(simulated, tmp_path):
    archive = _zip_tree(simulated, tmp_path / "ur5.zip", prefix="top/", extra=[("top/ur5_metal-spork/x", b"")])
    dest = tmp_path / "unpacked"
    with pytest.raises(ValueError) as err:
        _unpack(archive, dest)
    assert one_line(err) == (
        f"{archive}: top/ur5_metal-spork: unknown tool folder (known: {', '.join(vocabulary.TOOLS)})"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ur5.zip"]


@pytest.mark.parametrize("kind", ["zip", "tar"])
def test_archive_beyond_the_unpacking_bounds_is_refused(simulated, tmp_path, kind):
    archive = make_archive(simulated, tmp_path / ("ur5.zip" if kind == "zip" else "ur5.tar"))
    n_files = sum(1 for p in simulated.rglob("*") if p.is_file())
    size = sum(p.stat().st_size for p in simulated.rglob("*") if p.is_file())
    dest = tmp_path / "unpacked"
    with pytest.raises(ValueError) as err:
        _unpack(archive, dest, max_bytes=size - 1)
    assert one_line(err) == (
        f"{archive}: unpacks to {size} bytes, more than dataset.max_unpacked_bytes = {size - 1} allows"
    )
    with pytest.raises(ValueError, match=r"members, more than dataset.max_unpacked_members = 10 allows$"):
        _unpack(archive, dest, max_members=10)
    assert sorted(p.name for p in tmp_path.iterdir()) == [archive.name]
    _unpack(archive, dest, max_bytes=size, max_members=n_files + 1000)  # folders count in a tar
    assert (dest / f"ur5_{TOOL}").is_dir()


def test_an_archive_expanding_far_beyond_its_size_is_refused(simulated, tmp_path):
    archive = make_archive(simulated, tmp_path / "ur5.tar.gz")
    size = archive.stat().st_size
    n_bytes = sum(p.stat().st_size for p in simulated.rglob("*") if p.is_file())
    ratio = n_bytes / size
    assert 1 < ratio < 20  # recordings compress a little: the default bound passes them
    with pytest.raises(ValueError) as err:
        _unpack(archive, tmp_path / "unpacked", max_ratio=ratio / 2)
    assert one_line(err).startswith(f"{archive}: unpacks to {n_bytes} bytes, {ratio:.0f} times its own {size}")
    assert one_line(err).endswith(f"more than dataset.max_unpacked_ratio = {ratio / 2:g} allows")
    assert sorted(p.name for p in tmp_path.iterdir()) == [archive.name]
    _unpack(archive, tmp_path / "unpacked", max_ratio=20)
    bomb = tmp_path / "bomb.zip"  # 50 MB of zeros in some 50 kB, under the byte and member bounds
    with zipfile.ZipFile(bomb, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(f"ur5_{TOOL}/salt/zeros.bin", bytes(50 << 20))
    with pytest.raises(ValueError, match=r"times its own \d+, more than dataset.max_unpacked_ratio = 20 allows$"):
        _unpack(bomb, tmp_path / "unpacked2", max_ratio=20)
    assert not (tmp_path / "unpacked2").exists()


# ------------------------------------------------------------------ inputs judged by content
def test_fingerprint_is_cached_while_the_file_is_unchanged(tmp_path):
    from tooltransfer.io.fingerprint import fingerprint

    path, cache = tmp_path / "dataset.zip", tmp_path / "cache.json"
    path.write_bytes(b"first archive")
    assert fingerprint(path, cache) == hashlib.sha256(b"first archive").hexdigest()
    entries = json.loads(cache.read_text())
    entries[str(path.resolve())]["sha256"] = "c" * 64  # the cache, not the file, answers now
    cache.write_text(json.dumps(entries))
    assert fingerprint(path, cache) == "c" * 64
    before = path.stat()
    path.write_bytes(b"other archive")  # same size, content replaced ...
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns - 10**9))  # ... with an older mtime (cp -p)
    assert fingerprint(path, cache) == hashlib.sha256(b"other archive").hexdigest()
    cache.write_text("{not json")  # a broken cache is rebuilt
    assert fingerprint(path, cache) == hashlib.sha256(b"other archive").hexdigest()


def test_a_download_altered_after_verification_is_refused(served, tmp_path):
    url, sha = served
    dest = tmp_path / "resources" / "download" / "ur5-tools.zip"
    fetch(url, sha, dest)
    dest.write_bytes(dest.read_bytes()[:-1] + b"!")
    actual = hashlib.sha256(dest.read_bytes()).hexdigest()
    with pytest.raises(DownloadError) as err:  # the job using it checks it again
        data_steps.unpack_raw(
            archive=dest, raw=tmp_path / "unpacked", max_members=10**6, max_bytes=10**10, sha256=sha, log=None
        )
    assert one_line(err) == (
        f"{dest}: content sha256 {actual} differs from dataset.sha256 {sha} (altered since it was "
        "downloaded?); delete it to download it again"
    )
    assert not (tmp_path / "unpacked").exists()
    config = load_config(TINY, {"dataset": {"source": "download", "url": url, "sha256": sha}})
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        plan = make_plan(config)
        with pytest.raises(ConfigError) as err:  # and so does planning
            input_fingerprint(plan, config, cache=tmp_path / "cache.json")
    finally:
        os.chdir(cwd)
    assert one_line(err) == (
        f"dataset.sha256: resources/download/ur5-tools.zip has content sha256 {actual}, not {sha} "
        "(altered since it was downloaded?); delete it to download it again"
    )


def test_a_local_features_pickle_of_other_content_than_its_sha256_is_refused(features_pickle, tmp_path):
    good = hashlib.sha256(features_pickle.read_bytes()).hexdigest()
    config = _features_config(features_pickle)
    config["dataset"]["sha256"] = good
    plan = make_plan(config)
    assert input_fingerprint(plan, config, cache=tmp_path / "cache.json") == good
    config["dataset"]["sha256"] = "0" * 64
    with pytest.raises(ConfigError) as err:
        input_fingerprint(plan, config, cache=tmp_path / "cache.json")
    assert one_line(err) == (
        f"dataset.sha256: {features_pickle} has content sha256 {good}, not {'0' * 64} (another file, or "
        "altered?); put the file the config names there, or correct dataset.sha256"
    )


def test_the_development_split_pins_its_files_content():
    config = yaml.safe_load((ROOT / "config" / "real_audio_dev.yaml").read_text())
    path = ROOT / config["dataset"]["path"]
    assert config["dataset"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_raw_folders_content_digest_follows_its_recordings_not_their_mtimes(data, tmp_path):
    from tooltransfer.io.fingerprint import tree_digest

    files = sorted(p for p in (data / f"ur5_{TOOL}").rglob("*") if p.is_file())
    cache = tmp_path / "cache.json"
    first = tree_digest(data, files, cache)
    assert tree_digest(data, files, cache) == first
    wav = recording(data, "chickpea", 0) / raw.AUDIO_FILE
    before = wav.stat()
    samples, sr = raw.read_wav(wav)
    raw.write_wav(wav, samples[::-1], sr)  # another recording ...
    os.utime(wav, ns=(before.st_atime_ns, before.st_mtime_ns))  # ... with the old mtime kept (cp -p)
    assert tree_digest(data, files, cache) != first


@pytest.mark.slow
def test_an_archive_replaced_with_an_older_mtime_replans(simulated, tmp_path):
    archive = make_archive(simulated, tmp_path / "ur5-tools.zip")
    work = tmp_path / "work"
    overlay = {**ONE_CONTEXT, "dataset": {"source": "raw", "path": str(archive)}}
    rc, out = snakemake(work, overlay, "resources/raw/unpacked")
    assert rc == 0, out[-3000:]
    rc, out = snakemake(work, overlay, "-n", "resources/raw/unpacked")
    assert rc == 0 and "Nothing to be done" in out, out[-3000:]
    old = archive.stat()
    with zipfile.ZipFile(archive, "a") as zf:  # another archive (one more file) ...
        zf.writestr(f"ur5_{TOOL}/README.txt", "notes")
    os.utime(archive, ns=(old.st_atime_ns, old.st_mtime_ns - 10**9))  # ... older than the unpacked copy
    rc, out = snakemake(work, overlay, "-n", "resources/raw/unpacked")
    assert rc == 0 and "checkpoint unpack_raw:" in out and "Params have changed" in out, out[-3000:]


# ------------------------------------------------------------ one recording in two contexts
def _two_tools(data, how):
    other = data / "ur5_plastic-spoon"
    if how == "link":
        other.symlink_to(data / f"ur5_{TOOL}", target_is_directory=True)
    else:
        shutil.copytree(data / f"ur5_{TOOL}", other)
    return load_config(
        TINY,
        {
            "dataset": {"source": "raw", "path": str(data)},
            "contexts": {"tools": [TOOL, "plastic-spoon"], "behaviors": [FAST]},
            "tasks": ["cross_tool"],
        },
    )


@pytest.mark.parametrize("how", ["link", "copy"])
def test_a_tool_folder_linked_or_copied_to_another_tools_is_refused(data, how):
    config = _two_tools(data, how)
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    (first,) = recording(data, "chickpea", 0).parent.parent.glob("trial-0_*")
    a = first / FAST / raw.AUDIO_FILE
    b = data / "ur5_plastic-spoon" / a.relative_to(data / f"ur5_{TOOL}")
    assert one_line(err) == (
        f"dataset.path: {b}: the same recording as {a} (a {how}): plastic-spoon_{FAST} and {TOOL}_{FAST} "
        "would hold one recording twice, and a projection between them would align a context with itself"
    )


def test_a_tool_folder_of_another_tools_recordings_re_encoded_is_refused(data):
    import soundfile as sf

    config = _two_tools(data, "copy")
    for wav in (data / "ur5_plastic-spoon").rglob("audio.wav"):  # the same samples, 24-bit
        samples, sr = sf.read(wav, dtype="int16")
        sf.write(wav, samples, sr, subtype="PCM_24")
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    assert "(a copy, re-encoded): plastic-spoon_3-stirring-fast and " in one_line(err)


def test_two_tools_recorded_apart_plan(data):
    config = _two_tools(data, "copy")
    for wav in (data / "ur5_plastic-spoon").rglob("audio.wav"):  # recorded apart: other samples
        samples, sr = raw.read_wav(wav)
        raw.write_wav(wav, samples[::-1], sr)
    assert len(make_plan(config).projections(["cross_tool"])) == 2


def test_a_features_context_copied_into_another_is_refused(features_pickle, tmp_path):
    path = _broken_pickle(features_pickle, tmp_path, lambda d: d[FAST].__setitem__(TOOL, copy.deepcopy(d[SLOW][TOOL])))
    with pytest.raises(ConfigError) as err:
        make_plan(_features_config(path))
    assert one_line(err) == (
        f"{path}: dataset['{FAST}']['{TOOL}'] chickpea trial 0 and dataset['{SLOW}']['{TOOL}'] chickpea trial 0 "
        "have identical features in every modality (one context's recordings copied into another?)"
    )


# ------------------------------------------------------------ failures a plan can foresee
def test_a_task_without_a_projection_is_refused():
    from tooltransfer.plan import check_tasks, skipped_tasks

    config = load_config(TINY, {"contexts": {"tools": [TOOL]}, "tasks": ["cross_tool", "cross_behavior"]})
    plan = make_plan(config)
    with pytest.raises(ConfigError) as err:
        check_tasks(plan, config["tasks"], config)
    assert one_line(err) == (
        f"tasks: cross_tool has no projection on this run's contexts ({', '.join(plan.contexts)}): it needs "
        "two tools recorded in one behavior; remove it from tasks or add contexts"
    )
    check_tasks(plan, ["cross_behavior"], config)
    assert skipped_tasks(plan, config["tasks"], config) == []


def test_a_task_the_data_leave_without_a_projection_is_skipped_with_a_note():
    """Configured contexts that have a projection, data that hold one tool: skipped, not refused."""
    import dataclasses

    from tooltransfer.plan import check_tasks, skipped_tasks

    config = load_config(TINY, {"tasks": ["cross_tool", "cross_behavior"]})
    full = make_plan(config)
    plan = dataclasses.replace(full, tools=[TOOL], contexts=[c for c in full.contexts if c.startswith(TOOL + "_")])
    assert plan.projections(["cross_tool"]) == [] and plan.projections(["cross_behavior"])
    check_tasks(plan, config["tasks"], config)
    assert skipped_tasks(plan, config["tasks"], config) == [
        "tooltransfer: note: task cross_tool is skipped: the data hold no projection for it (it needs two tools "
        f"recorded in one behavior; the run's contexts: {', '.join(plan.contexts)})"
    ]
    assert skipped_tasks(full, config["tasks"], config) == []


@pytest.mark.slow
def test_workflow_refuses_a_task_without_a_projection_before_any_job(tmp_path):
    overlay = {"contexts": {"tools": [TOOL]}, "tasks": ["cross_tool"]}
    rc, out = snakemake(tmp_path, overlay, "-n")
    assert rc != 0
    assert "  ConfigError: tasks: cross_tool has no projection on this run's contexts" in out, out[-3000:]
    rc, out = snakemake(tmp_path, overlay, "-n", TABLE1)  # Table I alone needs no projection
    assert rc == 0, out[-3000:]


def test_figures_the_run_cannot_draw_are_skipped_with_a_note(features_pickle, tmp_path):
    from tooltransfer.plan import figures_plan

    def one_column(d):
        for b in (SLOW, FAST):
            for entry in d[b][TOOL]["audio"].values():
                entry["X"] = entry["X"][:, :1]  # one value per recording: no time bins

    path = _broken_pickle(features_pickle, tmp_path, one_column)
    config = load_config(
        _features_config(path),
        {"figures": {"features_contexts": [f"{TOOL}_{FAST}"], "illustrative_source": f"plastic-spoon_{SLOW}"}},
    )
    contexts, fig2, notes = figures_plan(make_plan(config), config)
    assert contexts == [] and not fig2
    assert notes == [
        f"tooltransfer: note: the features figure is skipped: audio features of {TOOL}_{FAST} have D = 1, "
        "not time-binned in 10 bins (features.time_bins)",
        f"tooltransfer: note: Fig. 2 is skipped: figures.illustrative_source plastic-spoon_{SLOW} is not in this run",
    ]
    config = load_config(_features_config(features_pickle), {"figures": {"features_contexts": [f"{TOOL}_{FAST}"]}})
    assert figures_plan(make_plan(config), config)[0] == [f"{TOOL}_{FAST}"]


# ------------------------------------------------------------ physically implausible data
def test_float_wav_far_beyond_full_scale(data, tmp_path):
    wav = recording(data) / raw.AUDIO_FILE
    samples, sr = raw.read_wav(wav)
    sf.write(wav, samples * 1000, sr, subtype="FLOAT", format="WAV")
    peak = float(np.abs(samples).max()) * 1000
    fails_featurizing(
        data,
        tmp_path,
        rf"{re.escape(str(wav))}: peak sample {peak:.3g}, far beyond full scale "
        r"\(a float wav holds samples in \[-1, 1\]; at most 10 accepted\)",
    )
    sf.write(wav, samples * 1.5, sr, subtype="FLOAT", format="WAV")  # a little over full scale: a recording
    featurize(data, tmp_path)


def test_recording_many_times_longer_than_its_behavior(data):
    wav = recording(data) / raw.AUDIO_FILE
    samples, sr = raw.read_wav(wav)
    raw.write_wav(wav, np.tile(samples, 6), sr)  # 6 times the simulated stirring-fast
    config = load_config(TINY)  # simulated lengths: 4 % of the real ones
    most = validate.max_recording_seconds(FAST, config)
    assert most == pytest.approx(5 * 20.5 * 0.04)
    assert validate.max_recording_seconds("5-whisk", load_config({"dataset": {"source": "raw"}})) == 5 * 90.5
    with pytest.raises(RawFormatError) as err:  # found while listing the recordings, from the header
        raw.scan_context(data, TOOL, FAST, max_seconds=most)
    assert one_line(err) == (
        f"{wav}: {6 * samples.size / sr:.3g} s long, many times longer than its behavior: at most {most:.3g} s "
        "expected (dataset.max_length_factor)"
    )
    raw.scan_context(data, TOOL, FAST, max_seconds=7 * samples.size / sr)


def test_features_of_absurd_magnitude_are_refused(features_pickle, tmp_path):
    path = _broken_pickle(
        features_pickle, tmp_path, lambda d: d[FAST][TOOL]["force"]["salt"]["X"].__setitem__((2, 1), 1e298)
    )
    with pytest.raises(ConfigError) as err:
        make_plan(_features_config(path))
    assert one_line(err) == (
        f"{path}: dataset['{FAST}']['{TOOL}']: force features of salt trial 2 reach 1e+298, beyond any "
        "sensor's range (at most 1e+06 in magnitude accepted)"
    )


@pytest.mark.parametrize("overrides", [False, True])
def test_more_frequency_bins_than_mel_bands_is_refused(overrides):
    recipe = {"freq_bins": 100}
    features = {"overrides": {f"{TOOL}_{FAST}": recipe}} if overrides else recipe
    with pytest.raises(ConfigError) as err:
        make_plan(load_config(TINY, {"features": features, "tasks": ["cross_behavior"]}))
    key = f"features.overrides.{TOOL}_{FAST}" if overrides else "features"
    assert one_line(err) == (
        f"{key}: freq_bins = 100 exceeds n_mels = 60: a frequency bin averages consecutive mel bands, so "
        "bins beyond the bands would repeat them"
    )


# ------------------------------------------------------------ names only one byte apart
def test_a_tool_folder_in_upper_case_is_refused(data):
    shutil.copytree(data / f"ur5_{TOOL}", data / f"UR5_{TOOL.upper()}")
    with pytest.raises(ConfigError) as err:
        make_plan(_raw_config(data))
    assert one_line(err) == (
        f"dataset.path: {data / f'UR5_{TOOL.upper()}'}: a tool folder in other case: tool folders are named "
        f"in lower case (ur5_{TOOL}, which is also there)"
    )


def test_a_trial_number_in_non_ascii_digits_is_refused(data):
    tdir = recording(data, "salt", 3).parent
    odd = tdir.with_name(tdir.name.replace("trial-3", "trial-\u0663"))  # ARABIC-INDIC DIGIT THREE
    tdir.rename(odd)
    with pytest.raises(ConfigError) as err:
        make_plan(_raw_config(data))
    assert one_line(err) == f"dataset.path: {odd}: not a trial folder 'trial-<N>_<dd-mm-YYYY-HH-MM-SS>'"
    with pytest.raises(RawFormatError, match="not a trial folder name"):
        raw.parse_trial_dir(odd.name)


def test_logging_settings_are_no_alignment_rerun_trigger():
    from tooltransfer.plan import align_config

    base = load_config(TINY)
    chatty = load_config(TINY, {"tl": {"log_every": 7}})
    assert align_config(chatty) == align_config(base) and "log_every" not in align_config(base)["tl"]
    assert align_config(load_config(TINY, {"tl": {"epochs": 4}})) != align_config(base)
