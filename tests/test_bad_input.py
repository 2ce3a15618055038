"""The bad-input corpus: each case is built from valid simulated files, then broken one way.

Every case must give one line naming the file (or config key) and what is wrong, stop before
any training, and leave no output (or half-written temporary) behind. The library-level cases
call the very step or planning function the workflow runs; the ``slow`` ones run Snakemake on
the broken input and check what it shows. The messages are those of the README's
Troubleshooting section.
"""

import hashlib
import pickle
import re
import shutil
import subprocess
import threading
import zipfile
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf
import yaml
from conftest import ROOT, load_config, snakemake_command

from tooltransfer import layout
from tooltransfer.download import DownloadError, fetch
from tooltransfer.io import raw, store
from tooltransfer.io.raw import RawFormatError
from tooltransfer.io.safe_pickle import UnsafePickleError
from tooltransfer.plan import ConfigError, make_plan, validate_config
from tooltransfer.runlog import job_logger
from tooltransfer.steps import featurize_context

TOOL = "metal-scissor"
SLOW, FAST = "2-stirring-slow", "3-stirring-fast"
OBJECTS = ["chickpea", "empty", "metal-nut-bolt", "salt", "water"]
TRIALS = 4
TINY = yaml.safe_load((ROOT / "config" / "tiny.yaml").read_text())
RECIPE = {k: v for k, v in load_config()["features"].items() if k != "overrides"}
# the paper's recipe reads these columns (raw_format.md)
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


def featurize(root, tmp_path, behavior=FAST):
    """The workflow's featurize step on one context; returns its output path (written or not)."""
    out = tmp_path / "results" / "features" / TOOL / f"{behavior}.npz"
    out.parent.mkdir(parents=True, exist_ok=True)
    log = job_logger(tmp_path / "featurize.log")
    featurize_context(root, TOOL, behavior, OBJECTS, list(layout.MODALITIES), RECIPE, out, log=log)
    return out


def one_line(err) -> str:
    text = str(err.value)
    assert "\n" not in text, text
    return text


def assert_nothing_written(tmp_path):
    results = tmp_path / "results"
    written = [p for p in results.rglob("*") if p.is_file()] if results.exists() else []
    assert written == [], written  # neither the output nor a temporary of it


def fails_featurizing(root, tmp_path, pattern):
    with pytest.raises(RawFormatError) as err:
        featurize(root, tmp_path)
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
        f"dataset.path: {data / 'ur5_metal-spork'}: unknown tool folder (known: {', '.join(layout.TOOLS)})"
    )


def test_unknown_object_folder(data, tmp_path):
    shutil.copytree(data / f"ur5_{TOOL}" / "salt", data / f"ur5_{TOOL}" / "sand")
    with pytest.raises(ConfigError) as err:
        make_plan(_raw_config(data))
    assert one_line(err) == (
        f"dataset.path: {data / f'ur5_{TOOL}' / 'sand'}: unknown object folder (known: {', '.join(layout.OBJECTS)})"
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
        featurize_context(
            simulated, TOOL, b, OBJECTS, list(layout.MODALITIES), RECIPE, out, log=job_logger(tmp / "log")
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
            f"dataset['{SLOW}']['metal-spork']: unknown tool 'metal-spork'; expected one of {', '.join(layout.TOOLS)}",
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
    assert plan.objects == OBJECTS and plan.modalities == list(layout.MODALITIES)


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
class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture
def served(simulated, tmp_path):
    """An HTTP server on localhost serving a zip of the simulated dataset."""
    folder = tmp_path / "served"
    folder.mkdir()
    archive = folder / "ur5-tools.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        for p in sorted((simulated / f"ur5_{TOOL}").rglob("*")):
            zf.write(p, p.relative_to(simulated))
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), partial(_QuietHandler, directory=str(folder)))
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    try:
        yield (
            f"http://127.0.0.1:{httpd.server_address[1]}/ur5-tools.zip",
            hashlib.sha256(archive.read_bytes()).hexdigest(),
        )
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=5)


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
        ({"methods": ["tl", "pca"]}, "config methods[1]: 'pca' is not one of ['tl', 'kema']"),
        ({"protocol": {"repeats": 0}}, "config protocol.repeats: 0 is less than the minimum of 1"),
        (
            {"contexts": {"tools": ["golden-spoon"]}},
            f"config contexts.tools[0]: 'golden-spoon' is not one of {list(layout.TOOLS)}",
        ),
        ({"dataset": {"source": "features"}}, "config dataset.path: None is not of type 'string'"),
        ({"surprise": 1}, "config: Additional properties are not allowed ('surprise' was unexpected)"),
    ],
)
def test_invalid_config_values_name_the_key(overlay, message):
    with pytest.raises(ConfigError) as err:
        validate_config(load_config(TINY, overlay))
    assert one_line(err) == message


def test_more_shared_objects_than_exist():
    config = load_config(TINY, {"protocol": {"shared_objects": 5}})
    validate_config(config)  # the schema cannot know: the plan does
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    assert one_line(err) == ("protocol.shared_objects = 5 must be smaller than the 5 objects used (contexts.objects)")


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
    assert one_line(err) == f"protocol.shared_objects = 3 must be smaller than the 3 objects used (in {path})"


# ------------------------------------------------------------- through the real workflow
def snakemake(workdir, overlay, *args):
    """Snakemake on the tiny config plus ``overlay`` in ``workdir``; (exit status, output)."""
    Path(workdir).mkdir(parents=True, exist_ok=True)
    Path(workdir, "case.yaml").write_text(yaml.safe_dump(overlay))
    cmd = [
        *snakemake_command(workdir, ROOT / "config" / "tiny.yaml", Path(workdir, "case.yaml")),
        "--cores",
        "2",
        *args,
    ]
    res = subprocess.run(cmd, capture_output=True, text=True)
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
    assert_stopped_cleanly(
        work, out, f"  RawFormatError: {obj}: trial 2 missing (found trials 0, 1, 3; chickpea has 0-3)"
    )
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
