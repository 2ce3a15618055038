"""Steps of workflow/rules/data.smk: the raw recordings, simulated, downloaded or unpacked."""

from __future__ import annotations

import time
from pathlib import Path


def simulate_tool(*, manifest, root, tool, behaviors, objects, trials, seed, length_scale, arithmetic_mode=None, log):
    """Write the simulated raw recordings of one tool, then the manifest of the files written;
    ``arithmetic_mode``: the run's (a rerun trigger: the simulator computes in it)."""
    from ..io.atomic import write_text
    from ..simulate import write_tool

    t0 = time.perf_counter()
    paths = write_tool(root, tool, behaviors, objects, range(trials), seed, length_scale)
    write_text(manifest, "path\tbytes\n" + "".join(f"{p}\t{Path(p).stat().st_size}\n" for p in paths))
    log.info(
        f"simulated ur5_{tool}: {len(behaviors)} behaviors x {len(objects)} objects x "
        f"{trials} trials in {time.perf_counter() - t0:.1f} s (length_scale {length_scale})"
    )


def download(*, dataset, url, sha256, log, deadline_s=None):
    """Fetch the dataset file to ``dataset``, verified against its sha256, abandoned after ``deadline_s``."""
    from ..download import fetch

    log.info(f"downloading {url} -> {dataset}")
    fetch(url, sha256, Path(dataset), deadline=deadline_s)
    log.info("checksum verified")


def unpack_raw(*, archive, raw, max_members, max_bytes, log, max_ratio=None, sha256=None, fingerprint=None):
    """Unpack a .zip/.tar(.gz) of the raw layout into the folder ``raw``
    (:func:`tooltransfer.io.unpack.unpack_archive`: its ``ur5_<tool>`` folders found inside any
    single wrapping folder, archiver cruft left out, at most ``max_members`` members and
    ``max_bytes`` bytes, at most ``max_ratio`` times the archive's own size). ``sha256``: the archive's required checksum (a download), verified
    first; ``fingerprint``: its content's, as planning saw it (a rerun trigger only).
    """
    from ..io.unpack import unpack_archive

    if sha256:
        from ..download import verify

        verify(archive, sha256)
    unpack_archive(archive, raw, max_members=max_members, max_bytes=max_bytes, max_ratio=max_ratio)
    log.info(f"unpacked {archive} into {raw}")
