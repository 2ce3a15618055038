"""Read and write the raw UR5 tool dataset: folder layout, ``audio.wav``, ``joint_states.csv``
and ``wrench.csv`` (see ``docs/data.md``).

Every reader validates what it reads and raises :class:`RawFormatError` with one line
``"<path>: <what is wrong>"``.
"""

from __future__ import annotations

import io
import os
import re
import stat
import struct
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np

from tooltransfer import vocabulary
from tooltransfer.errors import one_line
from tooltransfer.io.atomic import atomic_path

#: joint order of the ``name.*`` / ``position.*`` / ``velocity.*`` / ``effort.*`` columns
JOINT_NAMES = (
    "elbow_joint",
    "shoulder_lift_joint",
    "shoulder_pan_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
JOINT_STATES_HEADER = (
    ("/joint_states/header/frame_id",)
    + tuple(f"/joint_states/name.{i}" for i in range(6))
    + ("/joint_states/header/seq", "/joint_states/header/stamp")
    + tuple(f"/joint_states/{q}.{i}" for q in ("position", "velocity", "effort") for i in range(6))
)
WRENCH_HEADER = (
    "/wrench/header/frame_id",
    "/wrench/header/seq",
    "/wrench/header/stamp",
    "/wrench/wrench/force/x",
    "/wrench/wrench/force/y",
    "/wrench/wrench/force/z",
    "/wrench/wrench/torque/x",
    "/wrench/wrench/torque/y",
    "/wrench/wrench/torque/z",
)
EFFORT_COLUMNS = tuple(range(21, 27))
FORCE_COLUMNS = (3, 4, 5)
#: the ``header/stamp`` (receive time) column of each file
JOINT_STATES_STAMP, WRENCH_STAMP = 8, 2

AUDIO_FILE = Path("audio", "audio.wav")
JOINT_STATES_FILE = Path("joint_states", "joint_states.csv")
WRENCH_FILE = Path("wrench", "wrench.csv")
TOOL_PREFIX = "ur5_"

_TRIAL_RE = re.compile(r"^trial-([0-9]+)(?:_.*)?$")  # ASCII digits only (\d would take '٣')
#: what desktop archivers and file browsers add beside the data: ignored wherever it is found
CRUFT_NAMES = ("__MACOSX", ".DS_Store", "Thumbs.db", "desktop.ini")


class RawFormatError(ValueError):
    """A raw dataset file or folder does not have the expected format."""


# --------------------------------------------------------------------------------------- audio
def write_wav(path, samples, sr: int = 16000) -> None:
    """Write mono 16-bit PCM ``samples`` (floats, clipped to [-1, 1]) at rate ``sr``."""
    import soundfile as sf

    samples = np.clip(np.asarray(samples, dtype=np.float64), -1.0, 1.0)
    if samples.ndim != 1:
        raise ValueError(f"{path}: samples must be 1-D (mono), got shape {samples.shape}")
    with atomic_path(path) as tmp:
        sf.write(tmp, samples, int(sr), subtype="PCM_16", format="WAV")


def _wav_declared_bytes(path: Path) -> tuple[int, int] | None:
    """(declared data-chunk bytes, bytes present) of a RIFF/WAVE file, or None if not found.

    Streaming recorders may leave the size 0 or 0xFFFFFFFF; those are reported as None.
    """
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(12)
        if len(head) < 12 or head[:4] != b"RIFF" or head[8:12] != b"WAVE":
            return None
        pos = 12
        while pos + 8 <= size:
            fh.seek(pos)
            chunk = fh.read(8)
            if len(chunk) < 8:
                return None
            cid, csize = chunk[:4], struct.unpack("<I", chunk[4:])[0]
            if cid == b"data":
                if csize in (0, 0xFFFFFFFF):
                    return None
                return csize, size - pos - 8
            pos += 8 + csize + (csize & 1)
    return None


#: a float wav's samples beyond this many times full scale (±1) are not a recording
MAX_WAV_PEAK = 10.0


def check_wav_header(path, expected_sr: int | None = 16000, max_seconds: float | None = None) -> None:
    """The checks of :func:`read_wav` that need only the header (cheap: no samples decoded);
    with ``max_seconds``, also a recording longer than that."""
    import soundfile as sf

    path = Path(path)
    try:
        info = sf.info(path)
        declared = _wav_declared_bytes(path)
    except (RuntimeError, OSError) as err:  # soundfile.LibsndfileError is a RuntimeError
        raise RawFormatError(f"{path}: unreadable audio file ({one_line(err)})") from None
    if declared is not None and declared[0] > declared[1]:
        raise RawFormatError(
            f"{path}: truncated wav: header declares {declared[0]} data bytes, file holds {declared[1]}"
        )
    if info.channels != 1:
        raise RawFormatError(f"{path}: expected mono audio, got {info.channels} channels")
    if expected_sr is not None and info.samplerate != expected_sr:
        raise RawFormatError(f"{path}: expected sample rate {expected_sr} Hz, got {info.samplerate} Hz")
    if info.frames == 0:
        raise RawFormatError(f"{path}: empty audio file (0 samples)")
    if max_seconds is not None and info.frames / info.samplerate > max_seconds:
        raise RawFormatError(
            f"{path}: {info.frames / info.samplerate:.3g} s long, many times longer than its behavior: at most "
            f"{max_seconds:.3g} s expected (dataset.max_length_factor)"
        )


def read_wav(path, expected_sr: int | None = 16000) -> tuple[np.ndarray, int]:
    """Read a mono wav as float32 samples in [-1, 1] and its rate.

    Raises :class:`RawFormatError` for an unreadable or truncated file, no samples, more
    than one channel, or a rate other than ``expected_sr`` (``None`` accepts any rate).
    """
    import soundfile as sf

    path = Path(path)
    check_wav_header(path, expected_sr)
    try:
        samples, sr = sf.read(path, dtype="float32", always_2d=False)
    except (RuntimeError, OSError) as err:
        raise RawFormatError(f"{path}: unreadable audio file ({one_line(err)})") from None
    if samples.size == 0:
        raise RawFormatError(f"{path}: empty audio file (0 samples)")
    if not np.isfinite(samples).all():
        raise RawFormatError(f"{path}: {int((~np.isfinite(samples)).sum())} NaN/inf samples")
    peak = float(np.abs(samples).max())
    if peak > MAX_WAV_PEAK:
        raise RawFormatError(
            f"{path}: peak sample {peak:.3g}, far beyond full scale (a float wav holds samples in [-1, 1]; "
            f"at most {MAX_WAV_PEAK:g} accepted)"
        )
    return np.ascontiguousarray(samples.reshape(-1)), int(sr)


# ----------------------------------------------------------------------------------------- csv
def _stamp_columns(stamps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split float seconds into (sec, nsec) integers, nsec rounded to whole microseconds.

    (A float64 epoch time resolves ~0.2 µs; finer digits would be rounding noise.)
    """
    stamps = np.asarray(stamps, dtype=np.float64)
    sec = np.floor(stamps)
    nsec = np.rint((stamps - sec) * 1e6) * 1000.0
    carry = nsec >= 1e9
    sec, nsec = sec + carry, np.where(carry, 0.0, nsec)
    return sec.astype(np.int64), nsec.astype(np.int64)


def _write_csv(path, header, prefix_text: str, stamps, values: np.ndarray) -> None:
    """Write rows ``prefix_text, seq, sec.nsec, values...,`` under ``header`` (trailing commas)."""
    n, k = values.shape
    sec, nsec = _stamp_columns(stamps)
    cells = np.empty((n, 3 + k), dtype=object)
    cells[:, 0] = np.arange(n)
    cells[:, 1] = sec
    cells[:, 2] = nsec
    cells[:, 3:] = values
    row = prefix_text.replace("%", "%%") + "%d,%d.%09d," + "%.6g," * k + "\n"
    text = ",".join(header) + ",\n" + (row * n) % tuple(cells.ravel().tolist())
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def _as_rows(name: str, a, n: int, k: int, path) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.shape != (n, k):
        raise ValueError(f"{path}: {name} must have shape ({n}, {k}), got {a.shape}")
    return a


def write_joint_states(path, stamps, position, velocity, effort, frame_id: str = "base") -> None:
    """Write ``joint_states.csv`` in the recorder's format (27 columns, 6 significant digits).

    ``stamps`` (n,) in seconds; ``position``, ``velocity``, ``effort`` (n, 6) in
    :data:`JOINT_NAMES` order.
    """
    stamps = np.asarray(stamps, dtype=np.float64).reshape(-1)
    n = stamps.shape[0]
    values = np.hstack(
        [_as_rows(q, a, n, 6, path) for q, a in (("position", position), ("velocity", velocity), ("effort", effort))]
    )
    _write_csv(path, JOINT_STATES_HEADER, f"{frame_id}," + ",".join(JOINT_NAMES) + ",", stamps, values)


def write_wrench(path, stamps, force, torque, frame_id: str = "tool0_controller") -> None:
    """Write ``wrench.csv`` in the recorder's format (9 columns, 6 significant digits).

    ``stamps`` (n,) in seconds; ``force`` (n, 3) in N and ``torque`` (n, 3) in N·m.
    """
    stamps = np.asarray(stamps, dtype=np.float64).reshape(-1)
    n = stamps.shape[0]
    values = np.hstack([_as_rows("force", force, n, 3, path), _as_rows("torque", torque, n, 3, path)])
    _write_csv(path, WRENCH_HEADER, f"{frame_id},", stamps, values)


def _split_fields(line: bytes) -> list[str]:
    fields = line.rstrip(b"\r").decode("utf-8", errors="replace").split(",")
    if fields and fields[-1] == "":
        fields = fields[:-1]  # the recorder's trailing comma
    return fields


def _check_header_line(path: Path, line: bytes, header) -> None:
    got = _split_fields(line)
    if len(got) != len(header):
        raise RawFormatError(
            f"{path}: expected {len(header)} columns ({header[0]} ... {header[-1]}) in the header, got {len(got)}"
        )
    for i, (g, e) in enumerate(zip(got, header)):
        if g.strip() != e:
            raise RawFormatError(f"{path}: header column {i} is {g.strip()!r}, expected {e!r}")


def check_csv_header(path, header, tail_bytes: int = 8192) -> None:
    """The cheap checks of :func:`read_csv_columns`: the header, and the last line not cut.

    Reads the first line and the last ``tail_bytes`` only; the lines in between are checked
    when the file is read.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            first = fh.readline().rstrip(b"\n")
            fh.seek(max(size - tail_bytes, 0))
            tail = fh.read()
    except OSError as err:
        raise RawFormatError(f"{path}: unreadable file ({one_line(err)})") from None
    if not first.strip():
        raise RawFormatError(f"{path}: empty file")
    _check_header_line(path, first, header)
    lines = tail.split(b"\n")
    while lines and not lines[-1].strip():
        lines.pop()
    whole = size <= tail_bytes  # then ``lines`` are all the file's lines, the header first
    if whole and len(lines) < 2:
        raise RawFormatError(f"{path}: no data rows")
    last = lines[-1]
    if last.rstrip(b"\r").count(b",") != first.rstrip(b"\r").count(b","):
        where = f"truncated last line {len(lines)}" if whole else "truncated last line"
        raise RawFormatError(f"{path}: {where}: expected {len(header)} fields, got {len(_split_fields(last))}")


def read_csv_columns(path, header, columns, stamp_column: int | None = None) -> np.ndarray:
    """The numeric ``columns`` of a recorder CSV with ``header``, non-finite rows dropped.

    Raises :class:`RawFormatError` for a wrong header, a line with the wrong number of
    fields (a truncated last line included, named by its line number), non-numeric
    values, or no row left with finite values; with ``stamp_column``, also for a timestamp
    earlier than the one before it (rows out of order). Equal timestamps are accepted: the
    recorder prints them with 6 significant digits, so consecutive rows often share one.
    """
    import pandas as pd

    path = Path(path)
    ncols = len(header)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise RawFormatError(f"{path}: unreadable file ({one_line(err)})") from None
    if not data.strip():
        raise RawFormatError(f"{path}: empty file")
    lines = data.split(b"\n")
    if lines[-1].strip() == b"":
        lines.pop()
    _check_header_line(path, lines[0], header)
    body = lines[1:]
    if not body:
        raise RawFormatError(f"{path}: no data rows")
    # every line ends like the header: with the recorder's trailing comma (ncols commas) or
    # without (ncols - 1); a line cut inside its last value thus shows one comma short
    commas = lines[0].rstrip(b"\r").count(b",")
    counts = np.fromiter((ln.count(b",") for ln in body), dtype=np.int64, count=len(body))
    bad = np.flatnonzero(counts != commas)
    if bad.size:
        i = int(bad[0])
        what = "truncated last line" if i == len(body) - 1 else "line"
        raise RawFormatError(f"{path}: {what} {i + 2}: expected {ncols} fields, got {len(_split_fields(body[i]))}")
    wanted = sorted({*columns, *([] if stamp_column is None else [stamp_column])})
    try:
        frame = pd.read_csv(
            io.BytesIO(b"\n".join(body)),
            header=None,
            names=list(range(commas + 1)),
            usecols=wanted,
            dtype=np.float64,
            engine="c",
            skip_blank_lines=False,
        )
    except (ValueError, pd.errors.ParserError) as err:
        raise RawFormatError(f"{path}: non-numeric value in columns {wanted} ({one_line(err)})") from None
    if stamp_column is not None:
        _check_stamp_order(path, frame[stamp_column].to_numpy(dtype=np.float64))
    values = frame[list(columns)].to_numpy(dtype=np.float64)
    values = values[np.isfinite(values).all(axis=1)]
    if values.shape[0] == 0:
        raise RawFormatError(f"{path}: no valid row: all {len(body)} rows hold NaN/inf in columns {list(columns)}")
    return values


def _check_stamp_order(path, stamps: np.ndarray) -> None:
    """Refuse a timestamp earlier than the previous one (finite stamps only; ties are fine)."""
    rows = np.flatnonzero(np.isfinite(stamps))
    back = np.flatnonzero(np.diff(stamps[rows]) < 0)
    if back.size:
        prev, row = rows[back[0]], rows[back[0] + 1]
        raise RawFormatError(
            f"{path}: line {row + 2}: timestamp {stamps[row]:.6f} is earlier than "
            f"{stamps[prev]:.6f} on line {prev + 2} (rows out of order)"
        )


def read_effort(path) -> np.ndarray:
    """Joint efforts (motor currents, A) of ``joint_states.csv``: (n, 6), NaN/inf rows dropped."""
    return read_csv_columns(path, JOINT_STATES_HEADER, EFFORT_COLUMNS, JOINT_STATES_STAMP)


def read_force(path) -> np.ndarray:
    """Forces (N; x, y, z) of ``wrench.csv``: (n, 3), NaN/inf rows dropped."""
    return read_csv_columns(path, WRENCH_HEADER, FORCE_COLUMNS, WRENCH_STAMP)


# -------------------------------------------------------------------------------------- layout
def trial_dir_name(trial: int, when: datetime) -> str:
    """Folder name of one trial: ``"trial-<N>_<dd-mm-YYYY-HH-MM-SS>"``."""
    return f"trial-{int(trial)}_{when:%d-%m-%Y-%H-%M-%S}"


def parse_trial_dir(name: str) -> int:
    """Trial number of a trial folder name (the ``trial-<N>`` part before ``_``)."""
    m = _TRIAL_RE.match(name)
    if not m:
        raise RawFormatError(f"{name}: not a trial folder name 'trial-<N>_<dd-mm-YYYY-HH-MM-SS>'")
    return int(m.group(1))


@dataclass(frozen=True)
class TrialFiles:
    """The three files the paper uses of one recording (one object, trial, tool, behavior)."""

    object: str
    trial: int
    audio: Path
    effort: Path
    force: Path


def is_cruft(name: str) -> bool:
    """Whether an entry is hidden or an archiver's addition (``__MACOSX``, ``.DS_Store``, ``._x``)."""
    return name.startswith(".") or name in CRUFT_NAMES


def _subdirs(path: Path) -> list[os.DirEntry]:
    try:
        with os.scandir(path) as it:
            return [e for e in it if not is_cruft(e.name) and e.is_dir()]
    except FileNotFoundError:
        raise RawFormatError(f"{path}: folder not found") from None
    except NotADirectoryError:
        raise RawFormatError(f"{path}: not a folder") from None


def _trial_dirs(obj_dir: Path) -> list[tuple[int, Path]]:
    """(trial, folder) of an object folder, sorted by trial; duplicates are an error."""
    seen: dict[int, Path] = {}
    for e in _subdirs(obj_dir):
        m = _TRIAL_RE.match(e.name)
        if not m:
            raise RawFormatError(f"{obj_dir / e.name}: not a trial folder 'trial-<N>_<dd-mm-YYYY-HH-MM-SS>'")
        t = int(m.group(1))
        if t in seen:
            raise RawFormatError(f"{obj_dir / e.name}: trial {t} also recorded in {seen[t].name}")
        seen[t] = obj_dir / e.name
    return sorted(seen.items())


def _object_dirs(tool_dir: Path, objects) -> list[str]:
    present = {e.name for e in _subdirs(tool_dir)}
    unknown = sorted(present - set(vocabulary.OBJECTS))
    if unknown:
        raise RawFormatError(f"{tool_dir / unknown[0]}: unknown object folder (known: {', '.join(vocabulary.OBJECTS)})")
    if objects is None:
        return [o for o in vocabulary.OBJECTS if o in present]
    for o in objects:
        if o not in vocabulary.OBJECTS:
            raise RawFormatError(f"{tool_dir / o}: unknown object {o!r}")
        if o not in present:
            raise RawFormatError(f"{tool_dir / o}: object folder not found")
    return sorted(set(objects), key=vocabulary.OBJECTS.index)


def format_trials(trials) -> str:
    """Trial numbers as text: ``"0-9"`` for a run of three or more, else ``"0, 2"``."""
    trials = sorted(trials)
    if trials and trials == list(range(trials[0], trials[-1] + 1)) and len(trials) > 2:
        return f"{trials[0]}-{trials[-1]}"
    return ", ".join(map(str, trials)) or "none"


def _check_trial_sets(tool_dir: Path, per_object: dict[str, list[int]]) -> None:
    """Every object of a tool must hold the same trials (the real dataset: trial-0 ... trial-9)."""
    sets = {o: frozenset(t) for o, t in per_object.items()}
    if len(set(sets.values())) <= 1:
        return
    counts: dict[frozenset, int] = {}
    for t in sets.values():
        counts[t] = counts.get(t, 0) + 1
    ref = max(counts, key=lambda t: (counts[t], len(t)))  # the most common set (ties: the largest)
    ref_obj = next(o for o, t in sets.items() if t == ref)
    for obj, trials in sets.items():
        if trials == ref:
            continue
        missing, extra = sorted(ref - trials), sorted(trials - ref)
        if missing:
            raise RawFormatError(
                f"{tool_dir / obj}: trial {missing[0]} missing (found trials {format_trials(trials)}; "
                f"{ref_obj} has {format_trials(ref)})"
            )
        raise RawFormatError(
            f"{tool_dir / obj}: trial {extra[0]} has no counterpart (found trials {format_trials(trials)}; "
            f"{ref_obj} has {format_trials(ref)})"
        )


def _missing_file_error(bdir: Path, f: Path) -> RawFormatError:
    """The most useful name for a missing file: its behavior folder, modality folder or itself."""
    if not bdir.is_dir():
        return RawFormatError(f"{bdir}: behavior folder not found")
    if not f.parent.is_dir():
        return RawFormatError(f"{f.parent}: modality folder not found ({f.parent.name}/{f.name} expected)")
    return RawFormatError(f"{f}: missing file")


def _check_distinct(f: Path, bdir: Path, seen: dict) -> None:
    """``f`` is a regular file, and no other recording's file (a symlink or hard link to it)."""
    try:
        st = os.stat(f)
    except (FileNotFoundError, NotADirectoryError):
        raise _missing_file_error(bdir, f) from None
    if not stat.S_ISREG(st.st_mode):
        raise _missing_file_error(bdir, f)
    first = seen.setdefault((st.st_dev, st.st_ino), f)
    if first != f:
        raise RawFormatError(f"{f}: the same file as {first} (a link): one recording would count as two trials")


def tool_trials(root, tool: str, objects=None) -> dict[str, list[int]]:
    """Each object's trial numbers under ``root/ur5_<tool>``, from folder names only (cheap).

    Unknown object folders, malformed trial folder names and objects whose trials differ
    raise :class:`RawFormatError`, as :func:`scan_context` does.
    """
    tool_dir = Path(root) / f"{TOOL_PREFIX}{tool}"
    per_object = {obj: [t for t, _ in _trial_dirs(tool_dir / obj)] for obj in _object_dirs(tool_dir, objects)}
    _check_trial_sets(tool_dir, per_object)
    return per_object


def scan_context(
    root,
    tool: str,
    behavior: str,
    objects=None,
    check_headers: bool = True,
    expected_sr: int | None = 16000,
    max_seconds: float | None = None,
) -> list[TrialFiles]:
    """The recordings of one (tool, behavior) context under ``root``, sorted by (object, trial).

    ``objects`` restricts to those objects (each must be present); by default every object
    folder present. Unknown tool/object folders, objects whose trials differ, and missing
    behavior folders, modality folders or files raise :class:`RawFormatError`, and so does a
    file that is another recording's (a trial folder linked to another trial); so do, with
    ``check_headers``, the faults visible without reading the recordings whole (a wav's
    header: unreadable, truncated, empty, not mono, not ``expected_sr``, longer than
    ``max_seconds``; a CSV's header and its last line cut short). The workflow scans while it plans, so these stop it before any job.
    """
    root = Path(root)
    if tool not in vocabulary.TOOLS:
        raise RawFormatError(f"{root / (TOOL_PREFIX + tool)}: unknown tool {tool!r}")
    if behavior not in vocabulary.BEHAVIORS:
        raise RawFormatError(f"{root / (TOOL_PREFIX + tool)}: unknown behavior {behavior!r}")
    tool_dir = root / f"{TOOL_PREFIX}{tool}"
    out: list[TrialFiles] = []
    per_object: dict[str, list[int]] = {}
    seen: dict[tuple[int, int], Path] = {}  # (device, inode) -> the file first found there
    for obj in _object_dirs(tool_dir, objects):
        trials = _trial_dirs(tool_dir / obj)
        if not trials:
            raise RawFormatError(f"{tool_dir / obj}: no trial-<N>_<dd-mm-YYYY-HH-MM-SS> folder")
        per_object[obj] = [t for t, _ in trials]
        for trial, tdir in trials:
            bdir = tdir / behavior
            files = [bdir / AUDIO_FILE, bdir / JOINT_STATES_FILE, bdir / WRENCH_FILE]
            for f in files:
                _check_distinct(f, bdir, seen)
            if check_headers:
                check_wav_header(files[0], expected_sr, max_seconds)
                check_csv_header(files[1], JOINT_STATES_HEADER)
                check_csv_header(files[2], WRENCH_HEADER)
            out.append(TrialFiles(obj, trial, *files))
    _check_trial_sets(tool_dir, per_object)
    return out


def _wav_shape(path: Path):
    """``(frames, samplerate, channels)`` from a wav's header, None if it cannot be read."""
    import soundfile as sf

    try:
        info = sf.info(str(path))
    except (RuntimeError, OSError):
        return None  # reported when the recording is read
    return info.frames, info.samplerate, info.channels


def _samples_digest(path: Path, frames: int | None = None) -> bytes:
    """sha256 of a wav's decoded samples (the first ``frames``, or all): the same for one
    recording re-encoded without loss (PCM_16 as PCM_24, as float)."""
    import hashlib

    import soundfile as sf

    samples, _ = sf.read(str(path), frames=-1 if frames is None else frames, dtype="float64", always_2d=True)
    return hashlib.sha256(np.ascontiguousarray(samples).tobytes()).digest()


def check_distinct_contexts(root, contexts, objects=None) -> None:
    """Refuse one recording in two contexts: a tool folder linked to another's (the same files)
    or copied (a wav with the same samples, whatever its encoding). Cheap: ``stat`` and the
    header of every file; only wavs whose length another context's wav shares are decoded
    (their first 16,384 frames, then whole where those agree).

    ``contexts``: (tool, behavior) pairs; a context that cannot be listed is skipped (its
    listing says why). Raises :class:`RawFormatError` naming both files.
    """
    inodes: dict[tuple[int, int], tuple[str, Path]] = {}
    by_length: dict[tuple, list[tuple[str, Path]]] = {}
    for tool, behavior in contexts:
        context = vocabulary.context_id(tool, behavior)
        try:
            files = scan_context(root, tool, behavior, objects, check_headers=False)
        except RawFormatError:
            continue  # reported, as ever, when the context's recordings are listed
        for tf in files:
            for f in (tf.audio, tf.effort, tf.force):
                st = os.stat(f)
                first = inodes.setdefault((st.st_dev, st.st_ino), (context, f))
                if first[0] != context:
                    raise _twin_error(f, context, first, "a link")
                if f is tf.audio:
                    shape = _wav_shape(f)
                    if shape is not None:
                        by_length.setdefault(shape, []).append((context, f))
    for group in by_length.values():
        if len({c for c, _ in group}) < 2:
            continue
        seen: dict[bytes, tuple[str, Path]] = {}
        for context, f in group:
            first = seen.setdefault(_samples_digest(f, 1 << 14), (context, f))
            if first[0] != context and _samples_digest(f) == _samples_digest(first[1]):
                how = "a copy" if f.stat().st_size == first[1].stat().st_size else "a copy, re-encoded"
                raise _twin_error(f, context, first, how)


def _twin_error(f: Path, context: str, first: tuple[str, Path], how: str) -> RawFormatError:
    return RawFormatError(
        f"{f}: the same recording as {first[1]} ({how}): {context} and {first[0]} would hold one "
        "recording twice, and a projection between them would align a context with itself"
    )


def check_root(root, tools=None) -> set[str]:
    """Folder names under a raw dataset ``root``, without reading recordings (cheap).

    ``ur5_<tool>`` folders with an unknown tool and object folders with an unknown name
    (inside the ``tools`` given, default every tool folder) raise :class:`RawFormatError`.
    Returns the objects that have a folder under any of those tools.
    """
    root = Path(root)
    found: set[str] = set()
    for tool in _tool_folders(root):
        if tools is None or tool in tools:
            found.update(_object_dirs(root / f"{TOOL_PREFIX}{tool}", None))
    return found


def _entries(path: Path) -> list[os.DirEntry]:
    """The entries of ``path`` that are not :func:`is_cruft` (none for a missing folder)."""
    try:
        with os.scandir(path) as it:
            return [e for e in it if not is_cruft(e.name)]
    except (FileNotFoundError, NotADirectoryError):
        return []


def dataset_root(path) -> Path:
    """The folder holding the ``ur5_<tool>`` folders: ``path`` itself, or the folder inside a
    chain of single wrapping folders (``ur5-tools/``, ``ur5_tool_dataset/``, …; archiver cruft
    ignored) that holds them. Where no such folder is found, ``path`` (its checks then say why).
    """
    path = Path(path)
    entries = _entries(path)
    if any(e.name.startswith(TOOL_PREFIX) and e.name[len(TOOL_PREFIX) :] in vocabulary.TOOLS for e in entries):
        return path
    if len(entries) != 1 or not entries[0].is_dir():
        return path
    inner = dataset_root(entries[0].path)
    return inner if any(e.name.startswith(TOOL_PREFIX) for e in _entries(inner)) else path


def _tool_folders(root: Path) -> list[str]:
    """Tools of the ``ur5_<tool>`` folders under ``root``; an unknown tool raises RawFormatError."""
    tools = []
    for e in _subdirs(root):
        if not e.name.startswith(TOOL_PREFIX):
            folded = e.name.casefold()
            if folded.startswith(TOOL_PREFIX) and folded[len(TOOL_PREFIX) :] in vocabulary.TOOLS:
                exact = TOOL_PREFIX + folded[len(TOOL_PREFIX) :]
                raise RawFormatError(
                    f"{root / e.name}: a tool folder in other case: tool folders are named in lower case "
                    f"({exact}{', which is also there' if (root / exact).is_dir() else ''})"
                )
            continue
        tool = e.name[len(TOOL_PREFIX) :]
        if tool not in vocabulary.TOOLS:
            raise RawFormatError(f"{root / e.name}: unknown tool folder (known: {', '.join(vocabulary.TOOLS)})")
        tools.append(tool)
    return tools


def scan_raw(root) -> dict[tuple[str, str], list[TrialFiles]]:
    """Every (tool, behavior) context recorded under ``root`` -> its :func:`scan_context` list.

    Folders ``ur5_<tool>`` with an unknown tool, unknown object or behavior folders, and
    missing files raise :class:`RawFormatError`; other top-level entries are ignored.
    """
    root = Path(root)
    found: dict[tuple[str, str], list[TrialFiles]] = {}
    tools = _tool_folders(root)
    if not tools:
        raise RawFormatError(f"{root}: no ur5_<tool> folder found")
    for tool in sorted(tools, key=vocabulary.TOOLS.index):
        tool_dir = root / f"{TOOL_PREFIX}{tool}"
        behaviors: set[str] = set()
        for obj in _object_dirs(tool_dir, None):
            for _, tdir in _trial_dirs(tool_dir / obj):
                for b in _subdirs(tdir):
                    if b.name not in vocabulary.BEHAVIORS:
                        raise RawFormatError(f"{tdir / b.name}: unknown behavior folder")
                    behaviors.add(b.name)
        for behavior in sorted(behaviors, key=vocabulary.BEHAVIORS.index):
            found[(tool, behavior)] = scan_context(root, tool, behavior)
    return found


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split())
