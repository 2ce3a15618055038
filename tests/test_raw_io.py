from datetime import datetime

import numpy as np
import pytest
import soundfile as sf

from tooltransfer.io import raw
from tooltransfer.io.raw import RawFormatError

STIRRING = "2-stirring-slow"


def _joint_states(path, n=5, effort=None):
    stamps = 1671479447.25 + np.arange(n) / 125
    pos = np.arange(n * 6, dtype=float).reshape(n, 6) / 7
    eff = pos * 3 if effort is None else effort
    raw.write_joint_states(path, stamps, pos, -pos, eff)
    return eff


# ---------------------------------------------------------------------------------------- csv
def test_joint_states_text_is_the_recorder_format(tmp_path):
    p = tmp_path / "joint_states.csv"
    eff = np.full((2, 6), 1.0 / 3.0)
    raw.write_joint_states(p, [1671479447.5, 1671479447.508], np.zeros((2, 6)), np.zeros((2, 6)), eff)
    lines = p.read_text().splitlines()
    assert len(lines) == 3
    header = lines[0].split(",")
    assert len(header) == 28 and header[-1] == ""  # 27 columns + trailing comma
    assert header[0] == "/joint_states/header/frame_id"
    assert header[1:7] == [f"/joint_states/name.{i}" for i in range(6)]
    assert header[7:9] == ["/joint_states/header/seq", "/joint_states/header/stamp"]
    assert header[9] == "/joint_states/position.0" and header[15] == "/joint_states/velocity.0"
    assert header[21:27] == [f"/joint_states/effort.{i}" for i in range(6)]
    row = lines[2].split(",")
    assert row[-1] == "" and len(row) == 28
    assert row[1:7] == list(raw.JOINT_NAMES)
    assert row[7] == "1"  # seq
    assert row[8] == "1671479447.508000000"  # sec.nsec
    assert row[21:27] == ["0.333333"] * 6  # 6 significant digits


def test_effort_round_trip_to_six_significant_digits(tmp_path):
    p = tmp_path / "j.csv"
    rng = np.random.default_rng(0)
    eff = rng.normal(scale=3.0, size=(40, 6)) * 10.0 ** rng.integers(-6, 4, size=(40, 6))
    _joint_states(p, 40, eff)
    got = raw.read_effort(p)
    assert got.shape == (40, 6) and got.dtype == np.float64
    np.testing.assert_allclose(got, eff, rtol=5e-6)
    assert not np.array_equal(got, eff)  # really rounded, not stored in full


def test_wrench_text_and_force_columns(tmp_path):
    p = tmp_path / "wrench.csv"
    force = np.array([[1.0, -2.5, 290.123456], [0.0, 1e-7, -3.0]])
    raw.write_wrench(p, [10.0, 10.008], force, np.full((2, 3), 9.0))
    lines = p.read_text().splitlines()
    assert lines[0] == ",".join(raw.WRENCH_HEADER) + ","
    assert lines[0].startswith("/wrench/header/frame_id,/wrench/header/seq,/wrench/header/stamp,")
    assert lines[1].endswith(",1,-2.5,290.123,9,9,9,")
    np.testing.assert_allclose(raw.read_force(p), [[1.0, -2.5, 290.123], [0.0, 1e-7, -3.0]])


def test_nan_and_inf_rows_are_dropped(tmp_path):
    p = tmp_path / "j.csv"
    eff = np.arange(24, dtype=float).reshape(4, 6)
    eff[1, 2] = np.nan
    eff[3, 0] = np.inf
    _joint_states(p, 4, eff)
    np.testing.assert_array_equal(raw.read_effort(p), eff[[0, 2]])


def test_empty_field_counts_as_nan(tmp_path):
    p = tmp_path / "w.csv"
    raw.write_wrench(p, [0.0, 1.0], [[1, 2, 3], [4, 5, 6]], np.zeros((2, 3)))
    lines = p.read_text().splitlines()
    cells = lines[1].split(",")
    cells[4] = ""
    p.write_text("\n".join([lines[0], ",".join(cells), lines[2]]) + "\n")
    np.testing.assert_array_equal(raw.read_force(p), [[4, 5, 6]])


def test_all_rows_invalid_is_an_error(tmp_path):
    p = tmp_path / "j.csv"
    _joint_states(p, 3, np.full((3, 6), np.nan))
    with pytest.raises(RawFormatError, match=r"j\.csv: no valid row"):
        raw.read_effort(p)


def test_wrong_header_is_an_error(tmp_path):
    p = tmp_path / "j.csv"
    _joint_states(p)
    with pytest.raises(RawFormatError, match=r"j\.csv: expected 9 columns .* got 27"):
        raw.read_force(p)  # a joint_states file where a wrench file belongs
    text = p.read_text().replace("/joint_states/effort.3", "/joint_states/effort.x", 1)
    p.write_text(text)
    with pytest.raises(RawFormatError, match=r"header column 24 is '/joint_states/effort.x'"):
        raw.read_effort(p)


def test_truncated_last_line_is_an_error_naming_it(tmp_path):
    p = tmp_path / "j.csv"
    _joint_states(p, 5)
    text = p.read_text()
    p.write_text(text[: len(text) - 40])  # cut inside the last row
    with pytest.raises(RawFormatError, match=r"j\.csv: truncated last line 6: expected 27 fields, got \d+"):
        raw.read_effort(p)


def test_line_cut_inside_its_last_value_is_an_error(tmp_path):
    p = tmp_path / "w.csv"
    raw.write_wrench(p, [0.0, 1.0], [[1, 2, 3], [4, 5, 6]], [[0, 0, 0], [0.5, 0.25, 0.125]])
    text = p.read_text()
    assert text.endswith(",0.125,\n")
    p.write_text(text[: -len("5,\n")])  # "...,0.12": all fields there but the trailing comma
    with pytest.raises(RawFormatError, match=r"w\.csv: truncated last line 3: expected 9 fields"):
        raw.read_force(p)


def test_lines_without_trailing_commas_are_accepted(tmp_path):
    p = tmp_path / "w.csv"
    raw.write_wrench(p, [0.0, 1.0], [[1, 2, 3], [4, 5, 6]], np.zeros((2, 3)))
    p.write_text("\r\n".join(ln[:-1] for ln in p.read_text().splitlines()) + "\r\n")
    np.testing.assert_array_equal(raw.read_force(p), [[1, 2, 3], [4, 5, 6]])


def test_line_with_extra_fields_is_an_error(tmp_path):
    p = tmp_path / "w.csv"
    raw.write_wrench(p, [0.0, 1.0, 2.0], np.ones((3, 3)), np.ones((3, 3)))
    lines = p.read_text().splitlines()
    lines[2] += "7,8,"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(RawFormatError, match=r"w\.csv: line 3: expected 9 fields, got 11"):
        raw.read_force(p)


def test_header_only_and_empty_files_are_errors(tmp_path):
    p = tmp_path / "w.csv"
    p.write_text(",".join(raw.WRENCH_HEADER) + ",\n")
    with pytest.raises(RawFormatError, match="no data rows"):
        raw.read_force(p)
    p.write_text("")
    with pytest.raises(RawFormatError, match="empty file"):
        raw.read_force(p)


def test_non_numeric_value_is_an_error(tmp_path):
    p = tmp_path / "w.csv"
    raw.write_wrench(p, [0.0], [[1, 2, 3]], [[0, 0, 0]])
    p.write_text(p.read_text().replace(",1,2,3,", ",1,abc,3,"))
    with pytest.raises(RawFormatError, match=r"w\.csv: non-numeric value"):
        raw.read_force(p)


# ---------------------------------------------------------------------------------------- wav
def test_wav_round_trip_is_16_bit_mono(tmp_path):
    p = tmp_path / "audio.wav"
    x = 0.5 * np.sin(2 * np.pi * 440 * np.arange(1600) / 16000)
    x[3] = 2.0  # clipped
    raw.write_wav(p, x)
    info = sf.info(p)
    assert (info.channels, info.samplerate, info.subtype) == (1, 16000, "PCM_16")
    y, sr = raw.read_wav(p)
    assert sr == 16000 and y.dtype == np.float32 and y.shape == (1600,)
    np.testing.assert_allclose(y, np.clip(x, -1, 1), atol=1.0 / 32767)


def test_stereo_wav_is_an_error(tmp_path):
    p = tmp_path / "a.wav"
    sf.write(p, np.zeros((100, 2)), 16000, subtype="PCM_16")
    with pytest.raises(RawFormatError, match=r"a\.wav: expected mono audio, got 2 channels"):
        raw.read_wav(p)


def test_empty_wav_is_an_error(tmp_path):
    p = tmp_path / "a.wav"
    sf.write(p, np.zeros(0), 16000, subtype="PCM_16")
    with pytest.raises(RawFormatError, match=r"a\.wav: empty audio file"):
        raw.read_wav(p)


def test_wrong_rate_wav_is_an_error(tmp_path):
    p = tmp_path / "a.wav"
    raw.write_wav(p, np.zeros(100), sr=44100)
    with pytest.raises(RawFormatError, match=r"a\.wav: expected sample rate 16000 Hz, got 44100 Hz"):
        raw.read_wav(p)
    assert raw.read_wav(p, expected_sr=None)[1] == 44100


def test_unreadable_and_truncated_wav_are_errors(tmp_path):
    p = tmp_path / "a.wav"
    p.write_bytes(b"not a wav file at all")
    with pytest.raises(RawFormatError, match=r"a\.wav: unreadable audio file"):
        raw.read_wav(p)
    raw.write_wav(p, np.zeros(1000))
    data = p.read_bytes()
    p.write_bytes(data[:-500])
    with pytest.raises(RawFormatError, match=r"a\.wav: truncated wav"):
        raw.read_wav(p)


# ------------------------------------------------------------------------------------- layout
def test_trial_dir_name_round_trip():
    name = raw.trial_dir_name(3, datetime(2022, 12, 19, 19, 50, 47))
    assert name == "trial-3_19-12-2022-19-50-47"
    assert raw.parse_trial_dir(name) == 3
    assert raw.parse_trial_dir("trial-12_01-01-2023-00-00-00") == 12
    with pytest.raises(RawFormatError, match="not a trial folder"):
        raw.parse_trial_dir("trail-3_19-12-2022")


def _record(root, tool, obj, trial, behavior, second=0):
    d = root / f"ur5_{tool}" / obj / raw.trial_dir_name(trial, datetime(2022, 12, 19, 19, 50, second)) / behavior
    raw.write_wav(d / "audio" / "audio.wav", np.zeros(10))
    _joint_states(d / "joint_states" / "joint_states.csv", 2)
    raw.write_wrench(d / "wrench" / "wrench.csv", [0.0, 1.0], np.ones((2, 3)), np.ones((2, 3)))
    return d


@pytest.fixture
def tree(tmp_path):
    for obj in ("salt", "cane-sugar"):
        for trial in (1, 0, 10):
            for behavior in (STIRRING, "6-poke"):
                _record(tmp_path, "metal-scissor", obj, trial, behavior, second=trial)
    _record(tmp_path, "wooden-fork", "water", 0, "6-poke")
    (tmp_path / "README.txt").write_text("not a folder")
    return tmp_path


def test_scan_context_sorted_by_object_index_then_trial(tree):
    files = raw.scan_context(tree, "metal-scissor", STIRRING)
    assert [(f.object, f.trial) for f in files] == [
        ("cane-sugar", 0),
        ("cane-sugar", 1),
        ("cane-sugar", 10),
        ("salt", 0),
        ("salt", 1),
        ("salt", 10),
    ]
    f = files[0]
    assert f.audio == tree / "ur5_metal-scissor/cane-sugar/trial-0_19-12-2022-19-50-00" / STIRRING / "audio/audio.wav"
    assert f.effort.name == "joint_states.csv" and f.force.name == "wrench.csv"
    assert [x.object for x in raw.scan_context(tree, "metal-scissor", STIRRING, objects=["salt"])] == ["salt"] * 3


def test_scan_raw_finds_every_context(tree):
    found = raw.scan_raw(tree)
    assert sorted(found) == [("metal-scissor", STIRRING), ("metal-scissor", "6-poke"), ("wooden-fork", "6-poke")]
    assert len(found[("metal-scissor", "6-poke")]) == 6
    assert [(f.object, f.trial) for f in found[("wooden-fork", "6-poke")]] == [("water", 0)]


def test_scan_missing_file_names_it(tree):
    victim = raw.scan_context(tree, "metal-scissor", STIRRING)[4].force
    victim.unlink()
    with pytest.raises(RawFormatError, match=f"{victim}: missing file"):
        raw.scan_context(tree, "metal-scissor", STIRRING)


def test_scan_missing_behavior_folder_names_it(tree):
    with pytest.raises(RawFormatError, match=r"trial-0_[0-9-]+/3-stirring-fast: behavior folder not found"):
        raw.scan_context(tree, "metal-scissor", "3-stirring-fast")


def test_scan_unknown_object_and_tool_folders(tree):
    (tree / "ur5_metal-scissor" / "sand").mkdir()
    with pytest.raises(RawFormatError, match=r"ur5_metal-scissor/sand: unknown object folder"):
        raw.scan_context(tree, "metal-scissor", STIRRING)
    (tree / "ur5_metal-scissor" / "sand").rmdir()
    (tree / "ur5_metal-spork").mkdir()
    with pytest.raises(RawFormatError, match=r"ur5_metal-spork: unknown tool folder"):
        raw.scan_raw(tree)
    with pytest.raises(RawFormatError, match="unknown tool 'metal-spork'"):
        raw.scan_context(tree, "metal-spork", STIRRING)


def test_scan_bad_trial_folder_and_duplicate_trial(tree):
    obj = tree / "ur5_wooden-fork" / "water"
    (obj / "notes").mkdir()
    with pytest.raises(RawFormatError, match=r"water/notes: not a trial folder"):
        raw.scan_context(tree, "wooden-fork", "6-poke")
    (obj / "notes").rmdir()
    (obj / "trial-0_20-12-2022-10-00-00").mkdir()
    with pytest.raises(RawFormatError, match="trial 0 also recorded in"):
        raw.scan_context(tree, "wooden-fork", "6-poke")


def test_scan_requested_object_absent(tree):
    with pytest.raises(RawFormatError, match=r"ur5_wooden-fork/salt: object folder not found"):
        raw.scan_context(tree, "wooden-fork", "6-poke", objects=["salt"])
    with pytest.raises(RawFormatError, match=r"folder not found"):
        raw.scan_context(tree, "plastic-knife", "6-poke")
