"""Fetch the dataset from a URL, verified against a required sha256."""

from __future__ import annotations

import contextlib
import re
import time
from pathlib import Path

from .io.atomic import replace
from .io.fingerprint import sha256_file as sha256sum

#: where a user finds the dataset when it cannot be downloaded
MANUAL_SOURCE = "the Tufts Box folder linked on https://github.com/gtatiya/Tool-Knowledge-Transfer"

_HEX64 = re.compile(r"^[0-9a-f]{64}$")


class DownloadError(RuntimeError):
    """A download failed or its checksum did not match."""


def verify(path, sha256: str) -> None:
    """Refuse ``path`` unless its content has ``sha256`` (a downloaded file, re-checked by every job
    that uses it: it may have been altered since it was downloaded)."""
    expected = _normalise_hash(sha256)
    actual = sha256sum(path)
    if actual != expected:
        raise DownloadError(
            f"{path}: content sha256 {actual} differs from dataset.sha256 {expected} (altered since it was "
            "downloaded?); delete it to download it again"
        )


def _normalise_hash(sha256: str) -> str:
    h = str(sha256 or "").strip().lower().removeprefix("sha256:")
    if not _HEX64.match(h):
        raise ValueError(f"sha256 must be 64 hex digits, got {sha256!r}")
    return h


def _reason(err: BaseException) -> str:
    text = " ".join(str(err).split())
    m = re.search(r"\[Errno -?\d+\] [^'\")]+", text)
    if m:
        return m.group(0).strip()
    text = text or type(err).__name__
    return text if len(text) <= 200 else text[:197] + "..."


class _Deadline(TimeoutError):
    pass


def _stream(url: str, part: Path, timeout: float, deadline: float | None) -> None:
    """GET ``url`` into ``part``; each read waits at most ``timeout`` s, the whole at most ``deadline`` s."""
    import requests

    end = None if deadline is None else time.monotonic() + float(deadline)
    with requests.get(url, stream=True, timeout=timeout) as resp:
        resp.raise_for_status()
        with open(part, "wb") as fh:
            while block := resp.raw.read1(1 << 16, decode_content=True):
                fh.write(block)
                if end is not None and time.monotonic() > end:
                    raise _Deadline(f"not finished within dataset.download_deadline_s = {deadline:g} s")


def remove_partial(dest) -> bool:
    """Remove the temporary file of a download to ``dest`` that was killed; whether there was one."""
    part = _partial(Path(dest))
    try:
        part.unlink()
    except FileNotFoundError:
        return False
    return True


def _partial(dest: Path) -> Path:
    return dest.with_name(f".{dest.name}.part")


def fetch(url: str, sha256: str, dest, timeout: float = 60.0, deadline: float | None = None) -> Path:
    """Download ``url`` to ``dest`` unless ``dest`` already holds content with ``sha256``.

    The download goes to a temporary file beside ``dest`` and is renamed onto it only if its
    sha256 matches. Each read waits at most ``timeout`` seconds, the whole download at most
    ``deadline`` seconds (``None``: no limit). Raises :class:`DownloadError` (one line) on a
    network failure, the deadline, or a checksum mismatch; nothing is left at ``dest`` by a
    failed download.
    """
    expected = _normalise_hash(sha256)
    dest = Path(dest)
    if dest.is_file() and sha256sum(dest) == expected:
        return dest
    dest.parent.mkdir(parents=True, exist_ok=True)
    part = _partial(dest)
    try:
        remove_partial(dest)
        try:
            _stream(url, part, timeout, deadline)
        except Exception as err:  # requests' connection/HTTP errors, OSError, the deadline
            raise DownloadError(
                f"could not download {url} ({_reason(err)}); download the dataset by hand from "
                f"{MANUAL_SOURCE} and put it at {dest} (sha256 {expected})"
            ) from None
        actual = sha256sum(part)
        if actual != expected:
            raise DownloadError(f"{dest}: checksum mismatch for {url}: expected sha256 {expected}, got {actual}")
        replace(part, dest)
    finally:
        with contextlib.suppress(FileNotFoundError):
            part.unlink()
    return dest
