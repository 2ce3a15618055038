"""Steps of workflow/rules/tables.smk: Table I, the transfer summary and the tables made from it."""

from __future__ import annotations

from .common import _provenance_line, _tapped


def _write_tables(built: dict, paths: dict, line: str):
    """Write each table of ``built`` to its (csv, md, tex) ``paths[name]``, labelled ``tab:<name>``."""
    from ..reporting import tables

    for name, table in built.items():
        csv, md, tex = paths[name]
        tables.write_table(table, csv=csv, markdown=md, latex=tex, label=f"tab:{name}", provenance=line)


def make_table1(
    *,
    recognition,
    all_behaviors,
    table1_recognition_csv,
    table1_recognition_md,
    table1_recognition_tex,
    provenance,
    log,
):
    """Table I (recognition per context, and per tool over all behaviors) as CSV, Markdown and LaTeX."""
    from ..reporting import tables

    contexts = tables.read_recognition(recognition)
    table = tables.table1(contexts, tables.read_recognition(all_behaviors))
    paths = {"table1_recognition": (table1_recognition_csv, table1_recognition_md, table1_recognition_tex)}
    line = _provenance_line(provenance, [(p, d.get("arithmetic")) for p, d in zip(recognition, contexts)])
    _write_tables({"table1_recognition": table}, paths, line)
    log.info(f"Table I from {len(recognition)} contexts and {len(all_behaviors)} tools")


def summarize_transfer(*, transfer, summary, provenance, log):
    """The transfer summary ``summary`` (one tidy CSV, fractions) of the per-projection result files ``transfer``."""
    from ..reporting import tables

    entries = []
    frame = tables.transfer_summary(tables.records_frame(_tapped(transfer, entries)))
    tables.write_summary(summary, frame, _provenance_line(provenance, entries))
    log.info(f"transfer summary of {len(transfer)} projection files: {len(frame)} rows")


def make_transfer_tables(
    *,
    summary,
    table2_transfer_csv,
    table2_transfer_md,
    table2_transfer_tex,
    table3_delta_csv,
    table3_delta_md,
    table3_delta_tex,
    ablations_csv,
    ablations_md,
    ablations_tex,
    fusion_csv,
    fusion_md,
    fusion_tex,
    delta_matrix_csv,
    contexts,
    provenance,
    std_ddof,
    n_novel,
    chance_alpha,
    log,
    methods=(),
    labels=None,
    delta_matrix_methods=(),
):
    """Tables II and III, the ablations, the fusion rules and the AΔ matrix from the transfer summary.

    ``std_ddof`` is the ddof of every ± (a std over projections); a condition not above chance
    (1 / ``n_novel``) at level ``chance_alpha`` is marked in the tables and logged as a warning.
    The provenance line is the summary's (it names the arithmetic of the results);
    ``provenance``, the run's, is what the report's captions read. ``methods``/``labels``: the
    configured methods in order and how to print them; ``delta_matrix_methods``: the AΔ
    matrices of the methods beyond the paper's, one per method in ``methods``' order.
    """
    from ..methods import beyond_paper
    from ..reporting import tables

    line = tables.read_provenance_line(summary)
    frame = tables.read_summary(summary)
    built = tables.transfer_tables(
        frame, ddof=std_ddof, chance=1.0 / n_novel, alpha=chance_alpha, methods=list(methods), labels=labels
    )
    for warning in tables.chance_conditions(built["ablations"], built["fusion"]):
        log.warning(warning)
    paths = {
        "table2_transfer": (table2_transfer_csv, table2_transfer_md, table2_transfer_tex),
        "table3_delta": (table3_delta_csv, table3_delta_md, table3_delta_tex),
        "ablations": (ablations_csv, ablations_md, ablations_tex),
        "fusion": (fusion_csv, fusion_md, fusion_tex),
    }
    _write_tables(built, paths, line)
    projections = tables.projection_summary(frame)
    tables.write_csv(delta_matrix_csv, tables.delta_matrix(projections, list(contexts)), line)
    for method, path in zip(beyond_paper(methods), delta_matrix_methods, strict=True):
        tables.write_csv(path, tables.delta_matrix(projections, list(contexts), method=method), line)
    log.info(f"tables from the summary's {len(frame)} rows: {', '.join(built)} + delta_matrix ({line})")
