"""Fetch the dataset from a URL, verified against a required sha256."""

from __future__ import annotations

import contextlib
import hashlib
import re
from pathlib import Path

from .io.atomic import replace

#: where a user finds the dataset when it cannot be downloaded
MANUAL_SOURCE = "the Tufts Box folder linked on https://github.com/gtatiya/Tool-Knowledge-Transfer"

_HEX64 = re.compile(r"^[0-9a-f]{64}$")


class DownloadError(RuntimeError):
    """A download failed or its checksum did not match."""


def sha256sum(path) -> str:
    """Hex sha256 of a file's content."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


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


def fetch(url: str, sha256: str, dest, timeout: float = 60.0) -> Path:
    """Download ``url`` to ``dest`` unless ``dest`` already holds content with ``sha256``.

    The download goes to a temporary file beside ``dest`` and is renamed onto it only if its
    sha256 matches. Raises :class:`DownloadError` (one line) on a network failure or a
    checksum mismatch; nothing is left at ``dest`` by a failed download.
    """
    import pooch

    expected = _normalise_hash(sha256)
    dest = Path(dest)
    if dest.is_file() and sha256sum(dest) == expected:
        return dest
    dest.parent.mkdir(parents=True, exist_ok=True)
    part = dest.with_name(f".{dest.name}.part")
    logger = pooch.get_logger()
    level = logger.level
    logger.setLevel("WARNING")
    try:
        with contextlib.suppress(FileNotFoundError):
            part.unlink()
        try:
            pooch.retrieve(
                url,
                known_hash=None,
                path=part.parent,
                fname=part.name,
                progressbar=False,
                downloader=pooch.HTTPDownloader(progressbar=False, timeout=timeout),
            )
        except Exception as err:  # requests' connection/HTTP errors, OSError, pooch's ValueError
            raise DownloadError(
                f"could not download {url} ({_reason(err)}); download the dataset by hand from "
                f"{MANUAL_SOURCE} and put it at {dest} (sha256 {expected})"
            ) from None
        actual = sha256sum(part)
        if actual != expected:
            raise DownloadError(f"{dest}: checksum mismatch for {url}: expected sha256 {expected}, got {actual}")
        replace(part, dest)
    finally:
        logger.setLevel(level)
        with contextlib.suppress(FileNotFoundError):
            part.unlink()
    return dest
