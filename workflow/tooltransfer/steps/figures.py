"""Steps of workflow/rules/figures.smk: Figs. 2 and 3 and the features figure."""

from __future__ import annotations

import json

from .. import arithmetic
from .common import _provenance_line, load_features


def fig2_illustrative(*, illustrative, png, pdf, n_objects, provenance, log):
    """Fig. 2: original source, original target and shared latent features in 2-D."""
    from ..reporting import figures

    d = figures.read_illustrative(illustrative)
    if "arithmetic" not in d:
        raise ValueError(f"{illustrative}: no 'arithmetic' entry (made before the arithmetic was recorded: rerun it)")
    line = _provenance_line(provenance, [(illustrative, json.loads(str(d["arithmetic"])))])
    fig = figures.fig2_illustrative(
        d["source_X"],
        d["source_object"],
        d["target_X"],
        d["target_object"],
        d["latent_source"],
        d["latent_target"],
        n_objects=n_objects,
        titles=(
            f"(A) {figures.context_title(str(d['source']), sep=' ')}",
            f"(B) {figures.context_title(str(d['target']), sep=' ')}",
            f"(C) shared latent space ({d['modality']})",
        ),
        footer=line,
    )
    figures.save_figure(fig, png, pdf)
    log.info(f"Fig. 2 written to {png} and {pdf}")


def fig3_context_map(*, summary, png, pdf, contexts, provenance, log, method=None, labels=None):
    """Fig. 3: 2-D PCA of the contexts' AΔ rows (the AΔ matrix of the transfer summary ``summary``;
    of TL, the paper's, or of ``method``, printed as ``labels`` says), with the summary's
    provenance line (``provenance``, the run's, is what the report's caption reads)."""
    from ..reporting import figures, tables

    projections = tables.projection_summary(tables.read_summary(summary))
    matrix = tables.delta_matrix(projections, list(contexts), **({"method": method} if method else {}))
    footer = tables.read_provenance_line(summary)
    label = (labels or {}).get(method, method) if method else None
    figures.save_figure(figures.fig3_context_map(matrix, footer=footer, method_label=label), png, pdf)
    log.info(f"Fig. 3 written to {png} and {pdf} ({matrix.shape[0]} contexts)")


def features_figure(*, features, png, pdf, contexts, object_name, provenance, log):
    """Discretized audio/effort/force of one object in several contexts (one ``features`` file each)."""
    from ..provenance import describe
    from ..reporting import figures

    panels = []
    for letter, (ctx, path) in zip("ABCDEFGH", zip(contexts, features)):
        c = load_features(path)
        panels.append((figures.context_title(ctx, letter), figures.select_example(c.X, c.object, c.trial, object_name)))
    line = describe({**provenance, "arithmetic": arithmetic.label(arithmetic.record()["arithmetic"])})
    figures.save_figure(figures.features_figure(panels, footer=line), png, pdf)
    log.info(f"features figure of {object_name} in {', '.join(contexts)} written to {png} and {pdf}")
