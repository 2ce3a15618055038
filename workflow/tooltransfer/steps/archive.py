"""Steps of workflow/rules/archive.smk: the reproducibility archive of a run."""

from __future__ import annotations

from pathlib import Path

from .. import arithmetic


def make_archive(*, results, data, archive, config, provenance, repo, configfiles, overrides, log):
    """The reproducibility archive ``archive`` of a run (:mod:`tooltransfer.archive`).

    ``data`` are the run's raw-data manifests (simulated) or its input files themselves;
    ``configfiles``/``overrides``: the run's config files and ``--config`` values.
    """
    from ..archive import write_archive
    from ..code import check_code, code_digest
    from ..reporting.tables import read_json

    kinds = {"transfer": "results/transfer/", "recognition": "results/recognition/"}
    arith = {}
    for kind, folder in kinds.items():
        files = [p for p in results if p.startswith(folder) and p.endswith(".json") and "/all_behaviors/" not in p]
        if files:
            arith[kind] = arithmetic.common((p, read_json(p).get("arithmetic")) for p in files)
            check_code(((p, read_json(p).get("code")) for p in files), code_digest(repo))

    inputs = []
    for p in data:
        if str(p).endswith(".manifest.tsv"):
            lines = Path(p).read_text().splitlines()[1:]
            inputs.extend(line.split("\t")[0] for line in lines)
        inputs.append(p)
    prefix = Path(archive).name.removesuffix(".tar.gz")
    manifest = write_archive(
        archive,
        results,
        inputs,
        config,
        provenance,
        repo,
        prefix,
        configfiles=configfiles,
        overrides=overrides,
        arithmetic=arith,
    )
    log.info(
        f"archive {archive}: {len(manifest['results'])} result files, {manifest['n_input_files']} "
        f"input checksums, code {manifest['code']}"
    )
