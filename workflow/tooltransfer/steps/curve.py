"""Steps of workflow/rules/curve.smk: the shared-object curve (its alignment and classification
are :mod:`tooltransfer.steps.transfer`'s, with the curve's wildcard)."""

from __future__ import annotations

from .common import _provenance_line, _tapped


def make_curve(*, curve, csv, png, pdf, provenance, log):
    """The shared-object curve (``csv`` and figure) from its per-count, per-projection result files ``curve``."""
    from ..reporting import figures, tables

    entries = []
    records = tables.records_frame(_tapped(curve, entries), modalities=["fused"], fields=("n_shared",))
    line = _provenance_line(provenance, entries)
    summary = tables.curve_summary(records)
    tables.write_csv(csv, summary, line)
    figures.save_figure(figures.curve_figure(summary, footer=line), png, pdf)
    log.info(
        f"shared-object curve from {len(curve)} result files: counts "
        f"{sorted(set(summary['n_shared']))}, tasks {sorted(set(summary['task']))}"
    )
