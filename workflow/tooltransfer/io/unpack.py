"""Unpack a .zip/.tar(.gz) of the raw layout into a folder, safely and within bounds.

Unsafe member paths (absolute, ``..``, links out of the folder) are refused; archiver cruft
(``__MACOSX/``, ``.DS_Store``, ``._*``) is not unpacked; the dataset's root is found inside any
single wrapping folder (:func:`tooltransfer.io.raw.dataset_root`) and its folder names are
checked before it replaces the destination, so a refused archive leaves nothing behind.
"""

from __future__ import annotations

import shutil
import tarfile
import zipfile
from pathlib import Path, PurePosixPath, PureWindowsPath

from .raw import RawFormatError, check_root, dataset_root, is_cruft


def partial_path(dest) -> Path:
    """Where :func:`unpack_archive` unpacks before renaming onto ``dest`` (removed on failure)."""
    dest = Path(dest)
    return dest.with_name(dest.name + ".partial")


def _is_cruft_member(name: str) -> bool:
    return any(is_cruft(part) for part in PurePosixPath(name).parts)


def _escapes(path: str) -> bool:
    """Whether a member path (or a link target, from the archive's top) leaves the archive's
    top folder: absolute, a drive, or more ``..`` than folders above it."""
    if PurePosixPath(path).is_absolute() or PureWindowsPath(path).anchor:
        return True
    depth = 0
    for part in PurePosixPath(path.replace("\\", "/")).parts:
        depth += -1 if part == ".." else part != "."
        if depth < 0:
            return True
    return False


def _check_member(archive, name: str, link: str | None = None, *, hard: bool = False) -> None:
    """Refuse, naming it, a member whose path or link target escapes the unpacking folder
    (checked before archiver cruft is dropped: a ``..`` member is not cruft)."""
    if ".." in PurePosixPath(name.replace("\\", "/")).parts or _escapes(name):
        raise ValueError(f"{archive}: refusing unsafe member path {name!r}")
    if link is not None:
        target = link if hard else str(PurePosixPath(name).parent / link)
        if PurePosixPath(link).is_absolute() or _escapes(target):
            raise ValueError(f"{archive}: refusing member {name!r}: its link {link!r} points out of the archive")


def _check_bounds(archive, n_members: int, n_bytes: int, max_members: int, max_bytes: int, max_ratio=None) -> None:
    if n_members > max_members:
        raise ValueError(
            f"{archive}: {n_members} members, more than dataset.max_unpacked_members = {max_members} allows"
        )
    if n_bytes > max_bytes:
        raise ValueError(
            f"{archive}: unpacks to {n_bytes} bytes, more than dataset.max_unpacked_bytes = {max_bytes} allows"
        )
    size = Path(archive).stat().st_size
    if max_ratio is not None and n_bytes > max_ratio * max(size, 1):
        raise ValueError(
            f"{archive}: unpacks to {n_bytes} bytes, {n_bytes / max(size, 1):.0f} times its own {size}, more than "
            f"dataset.max_unpacked_ratio = {max_ratio:g} allows"
        )


def _extract_zip(archive, tmp: Path, max_members: int, max_bytes: int, max_ratio=None) -> None:
    with zipfile.ZipFile(archive) as zf:
        for m in zf.infolist():
            _check_member(archive, m.filename)
        members = [m for m in zf.infolist() if not _is_cruft_member(m.filename)]
        # a member's declared size bounds what zipfile writes of it
        _check_bounds(archive, len(members), sum(m.file_size for m in members), max_members, max_bytes, max_ratio)
        for m in members:
            zf.extract(m, tmp)


def _extract_tar(archive, tmp: Path, max_members: int, max_bytes: int, max_ratio=None) -> None:
    with tarfile.open(archive) as tf:
        for m in tf.getmembers():
            _check_member(archive, m.name, m.linkname if m.issym() or m.islnk() else None, hard=m.islnk())
        members = [m for m in tf.getmembers() if not _is_cruft_member(m.name)]
        n_bytes = sum(m.size for m in members if m.isfile())
        _check_bounds(archive, len(members), n_bytes, max_members, max_bytes, max_ratio)
        tf.extractall(tmp, members=members, filter="data")


def unpack_archive(archive, dest, *, max_members: int, max_bytes: int, max_ratio: float | None = None) -> Path:
    """Unpack ``archive`` so that ``dest`` holds its ``ur5_<tool>`` folders; returns ``dest``.

    ``max_ratio``: the most bytes it may unpack to per byte of its own (None: no such bound).
    Raises ValueError with one line naming the archive (unreadable, unsafe, beyond the bounds,
    no ``ur5_<tool>`` folder, an unknown tool or object folder); ``dest`` is then untouched
    and nothing unpacked is left.
    """
    from .locks import fenced

    dest = Path(dest)
    tmp = partial_path(dest)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        try:
            if str(archive).lower().endswith(".zip"):
                _extract_zip(archive, tmp, max_members, max_bytes, max_ratio)
            else:
                _extract_tar(archive, tmp, max_members, max_bytes, max_ratio)
        except (tarfile.TarError, zipfile.BadZipFile, EOFError) as err:
            raise ValueError(f"{archive}: not a readable archive ({' '.join(str(err).split())})") from None
        except OSError as err:  # a full disk, a read error: named, not a bare [Errno 28]
            raise ValueError(f"{archive}: unpacking into {tmp} failed ({err.strerror or err})") from None
        root = dataset_root(tmp)
        if not any(p.name.startswith("ur5_") for p in root.iterdir()):
            raise ValueError(f"{archive}: no ur5_<tool> folder at its top level or inside a single wrapping folder")
        try:
            check_root(root)
        except RawFormatError as err:  # named by the member's path inside the archive
            raise ValueError(f"{archive}: {str(err).replace(str(tmp) + '/', '')}") from None
        with fenced(dest):  # a superseded run's job leaves a later run's folder alone
            shutil.rmtree(dest, ignore_errors=True)
            root.rename(dest)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dest
