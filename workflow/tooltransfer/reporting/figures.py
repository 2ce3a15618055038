"""The paper's figures: illustrative example (Fig. 2), context map (Fig. 3), feature examples.

Figures are built on :class:`matplotlib.figure.Figure` (no pyplot state), sized for a paper
column (3.5 in; Fig. 2 spans both columns like the paper's ``figure*``), with fonts of at
least 7 pt. Every figure takes a ``footer`` (the provenance line) drawn at its bottom.
:func:`save_figure` writes a PNG (300 dpi) and a PDF atomically.

Decisions:

* Fig. 2: each PCA is fitted on the points drawn (the selected objects); the latent panel is
  one PCA fitted jointly on the stacked source and target latents, so both contexts share its
  axes (the paper plots "the first 2 dimensions" of a 125-D latent; its first two raw
  coordinates carry no special meaning, the leading principal components do).
* Fig. 3: PCA of the rows (source contexts) of the AΔ matrix. A missing projection (NaN) is
  imputed with the mean of the observed entries of its column (the target's mean AΔ), or 0
  if the column has none; the footer then says how many were imputed.
"""

from __future__ import annotations

import contextlib
import textwrap
from pathlib import Path

import matplotlib as mpl
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from sklearn.decomposition import PCA

from ..io.atomic import atomic_path
from ..vocabulary import (
    BEHAVIORS,
    MODALITIES,
    OBJECTS,
    TOOLS,
    behavior_label,
    split_context,
    tool_label,
)
from .tables import context_short_label

COLUMN_WIDTH = 3.5  # in
TEXT_WIDTH = 7.16  # in
FONT_SIZE = 7  # pt
FOOTER_SIZE = 7  # pt
DPI = 300

BEHAVIOR_MARKERS = {
    "1-look": "P",
    "2-stirring-slow": "o",
    "3-stirring-fast": "s",
    "4-stirring-twist": "D",
    "5-whisk": "^",
    "6-poke": "v",
}
CONTEXT_MARKERS = ("o", "^")
MODALITY_CMAPS = {"audio": "magma", "effort": "viridis", "force": "cividis"}
MODALITY_YLABELS = {"audio": "Audio\nfreq. bin", "effort": "Effort\njoint", "force": "Force\naxis"}
MODALITY_UNITS = {"audio": "dB", "effort": "Nm", "force": "N"}
FORCE_AXES = ("x", "y", "z")

__all__ = [
    "fig2_illustrative", "fig3_context_map", "features_figure", "curve_figure", "save_figure",
    "context_title", "select_example", "read_illustrative", "impute_delta_matrix",
]  # fmt: skip


@contextlib.contextmanager
def _style():
    """Paper-sized fonts and a clean seaborn look for everything created inside."""
    rc = {
        "font.size": FONT_SIZE,
        "axes.titlesize": FONT_SIZE + 1,
        "axes.labelsize": FONT_SIZE,
        "xtick.labelsize": FONT_SIZE,
        "ytick.labelsize": FONT_SIZE,
        "legend.fontsize": FONT_SIZE,
        "legend.title_fontsize": FONT_SIZE,
        "axes.linewidth": 0.6,
        "xtick.major.width": 0.6,
        "ytick.major.width": 0.6,
        "xtick.major.size": 2.5,
        "ytick.major.size": 2.5,
        "lines.markersize": 4,
        "pdf.fonttype": 42,
        "svg.fonttype": "none",
    }
    with sns.axes_style("ticks"), mpl.rc_context(rc):
        yield


def _wrap_footer(footer: str, width: float) -> list[str]:
    """``footer`` broken at its " · " separators into lines that fit ``width`` inches."""
    max_chars = max(20, int(width * 72 / (0.56 * FOOTER_SIZE)))
    lines: list[str] = []
    for part in footer.split(" · "):
        if lines and len(lines[-1]) + 3 + len(part) <= max_chars:
            lines[-1] += " · " + part
        else:
            lines.append(part)
    return lines


def _new_figure(width: float, height: float, footer: str) -> Figure:
    """A constrained-layout figure with a strip at the bottom reserved for ``footer``."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)  # a canvas that can measure text
    if footer:
        lines = _wrap_footer(footer, width)
        line_h = FOOTER_SIZE * 1.3 / 72.0 / height  # one line of footer text, in figure units
        strip = line_h * (len(lines) + 0.6)
        fig.get_layout_engine().set(rect=(0.0, strip, 1.0, 1.0 - strip))
        fig.text(
            0.5, strip / 2, "\n".join(lines), ha="center", va="center", fontsize=FOOTER_SIZE,
            color="0.35", linespacing=1.2,
        )  # fmt: skip
    return fig


def context_title(context: str, letter: str | None = None, sep: str = "\n") -> str:
    """``"(A) Metal-Scissor\\nStirring-Fast"`` for ``"metal-scissor_3-stirring-fast"``."""
    tool, behavior = split_context(context)
    text = f"{tool_label(tool)}{sep}{behavior_label(behavior)}"
    return f"({letter}) {text}" if letter else text


# ----------------------------------------------------------------------------- Fig. 2
def _as_names(y, object_names, what: str) -> np.ndarray:
    y = np.asarray(y)
    if y.ndim != 1:
        raise ValueError(f"{what}: expected a 1-D array of object labels, got shape {y.shape}")
    if np.issubdtype(y.dtype, np.integer):
        names = np.asarray(object_names)
        if y.size and (y.min() < 0 or y.max() >= len(names)):
            raise ValueError(f"{what}: integer label outside 0..{len(names) - 1}")
        return names[y]
    return y.astype(str)


def _pca2(X: np.ndarray, what: str, random_state: int = 0):
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[0] < 2 or X.shape[1] < 2:
        raise ValueError(f"{what}: need at least 2 rows and 2 columns for a 2-D PCA, got {X.shape}")
    if not np.isfinite(X).all():
        raise ValueError(f"{what}: contains NaN or infinite values")
    pca = PCA(n_components=2, random_state=random_state)
    return pca.fit_transform(X), pca.explained_variance_ratio_


def fig2_illustrative(
    source_X,
    source_y,
    target_X,
    target_y,
    latent_source,
    latent_target,
    object_names=OBJECTS,
    n_objects: int = 6,
    objects=None,
    titles=("(A) Source context", "(B) Target context", "(C) Shared latent space"),
    context_labels=("source", "target"),
    footer: str = "",
    width: float = TEXT_WIDTH,
    height: float = 2.5,
) -> Figure:
    """Fig. 2: 2-D PCA of the original source features, of the original target features and
    (jointly) of both contexts' latent features, for ``n_objects`` objects.

    ``source_y`` / ``target_y`` are object names or indices into ``object_names``;
    ``objects`` picks the objects shown (default: the first ``n_objects`` of
    ``object_names`` present in both contexts). Colour = object, marker = context.
    """
    sy = _as_names(source_y, object_names, "source_y")
    ty = _as_names(target_y, object_names, "target_y")
    for X, y, what in (
        (source_X, sy, "source_X"),
        (target_X, ty, "target_X"),
        (latent_source, sy, "latent_source"),
        (latent_target, ty, "latent_target"),
    ):
        if len(X) != len(y):
            raise ValueError(f"{what}: {len(X)} rows but {len(y)} object labels")
    if objects is None:
        both = set(sy) & set(ty)
        order = [str(o) for o in object_names if str(o) in both] + sorted(both - {str(o) for o in object_names})
        objects = order[:n_objects]
    objects = [str(o) for o in objects]
    missing = [o for o in objects if o not in set(sy) or o not in set(ty)]
    if missing:
        raise ValueError(f"objects: {', '.join(missing)} not present in both contexts")
    if not objects:
        raise ValueError("objects: no object is present in both contexts")
    s_keep, t_keep = np.isin(sy, objects), np.isin(ty, objects)
    sy, ty = sy[s_keep], ty[t_keep]
    src, src_var = _pca2(np.asarray(source_X)[s_keep], "source_X")
    tgt, tgt_var = _pca2(np.asarray(target_X)[t_keep], "target_X")
    latent = np.vstack([np.asarray(latent_source)[s_keep], np.asarray(latent_target)[t_keep]])
    lat, lat_var = _pca2(latent, "latent features")
    lat_s, lat_t = lat[: len(sy)], lat[len(sy) :]

    with _style():
        colours = dict(zip(objects, sns.color_palette("colorblind", len(objects))))
        fig = _new_figure(width, height, footer)
        axes = fig.subplots(1, 3)
        panels = (
            [(src, sy, CONTEXT_MARKERS[0])],
            [(tgt, ty, CONTEXT_MARKERS[1])],
            [(lat_s, sy, CONTEXT_MARKERS[0]), (lat_t, ty, CONTEXT_MARKERS[1])],
        )
        title_texts = []
        for ax, title, layers, var in zip(axes, titles, panels, (src_var, tgt_var, lat_var)):
            for Z, y, marker in layers:
                for o in objects:
                    m = y == o
                    ax.scatter(
                        Z[m, 0], Z[m, 1], s=14, marker=marker, color=colours[o],
                        edgecolors="white", linewidths=0.3, alpha=0.9,
                    )  # fmt: skip
            title_texts.append((ax, ax.set_title(title, loc="left")))
            ax.set_xlabel(f"PC 1 ({100 * var[0]:.0f}%)")
            ax.set_ylabel(f"PC 2 ({100 * var[1]:.0f}%)")
            ax.tick_params(labelsize=FONT_SIZE)
            sns.despine(ax=ax)
        obj_handles = [Line2D([], [], ls="", marker="o", color=colours[o], label=o, markersize=5) for o in objects]
        ctx_handles = [
            Line2D([], [], ls="", marker=mk, color="0.4", label=lab, markersize=5)
            for mk, lab in zip(CONTEXT_MARKERS, context_labels)
        ]
        common = dict(frameon=False, handletextpad=0.3, alignment="left")
        fig.legend(handles=obj_handles, title="Object", loc="outside right upper", **common)
        fig.legend(handles=ctx_handles, title="Context", loc="outside right lower", **common)
        _fit_titles(fig, title_texts)
    return fig


def _fit_titles(fig: Figure, titles, max_lines: int = 3) -> None:
    """Wrap each ``(axes, title Text)``'s title at spaces until it is no wider than its axes, so a long title
    (a context's full name) can never run into the next panel or the legend beside it.
    Titles are measured after the layout (legends included) is settled."""
    for _ in range(max_lines):
        fig.draw_without_rendering()
        renderer = fig.canvas.get_renderer()
        changed = False
        for ax, title in titles:
            text = title.get_text()
            width, room = title.get_window_extent(renderer).width, ax.get_window_extent(renderer).width
            if width <= room or text.count("\n") + 1 >= max_lines:
                continue
            longest = max(len(line) for line in text.split("\n"))
            chars = max(6, int(longest * room / width))
            wrapped = "\n".join(
                textwrap.fill(line, chars, break_on_hyphens=False, break_long_words=False) for line in text.split("\n")
            )
            if wrapped != text:
                title.set_text(wrapped)
                changed = True
        if not changed:
            return


# ----------------------------------------------------------------------------- Fig. 3
def impute_delta_matrix(matrix: pd.DataFrame) -> tuple[pd.DataFrame, int]:
    """NaN entries replaced by the mean of the observed off-diagonal entries of their column
    (0 if none); returns the filled matrix and the number of entries imputed."""
    values = matrix.to_numpy(dtype=float).copy()
    n = values.shape[0]
    off = ~np.eye(n, dtype=bool)
    missing = np.isnan(values)
    for j in range(n):
        observed = values[off[:, j] & ~missing[:, j], j]
        values[missing[:, j], j] = observed.mean() if observed.size else 0.0
    return pd.DataFrame(values, index=matrix.index, columns=matrix.columns), int(missing.sum())


def _place_labels(points: np.ndarray, half_sizes: np.ndarray, marker=0.012, gap: float = 0.004) -> np.ndarray:
    """Label centres (axes units): for each point, the nearest free spot around it (above,
    right, left, below, then diagonals, at growing distances) whose box overlaps no marker and
    no label placed before; the most crowded points are labelled first. Two labels then swap
    spots where that brings both nearer their points and both still fit."""
    n = len(points)
    marker = np.broadcast_to(np.asarray(marker, dtype=float), (2,))
    dirs = np.array([(0, 1), (1, 0), (-1, 0), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)], float)
    step = half_sizes.max(axis=0)
    crowd = (np.abs(points[:, None] - points[None]) < 4 * step).all(axis=2).sum(axis=1)
    boxes_c, boxes_h = list(points), [marker] * n  # markers are obstacles too
    out = points + np.column_stack([np.zeros(n), half_sizes[:, 1] + marker[1] + gap])
    for i in np.argsort(-crowd, kind="stable"):
        h = half_sizes[i]
        base = h + marker + gap
        found = False
        for r in range(16):
            for d in dirs:
                c = points[i] + d * (base + r * step * np.array([0.5, 1.0]))
                if ((c < h) | (c > 1 - h)).any():
                    continue
                cs, hs = np.asarray(boxes_c), np.asarray(boxes_h)
                if not ((np.abs(cs - c) < hs + h).all(axis=1)).any():
                    out[i], found = c, True
                    break
            if found:
                break
        boxes_c.append(out[i])
        boxes_h.append(h)
    # swap two labels' spots where that brings both nearer and both still fit (uncrosses lines)

    def fits(k, c, skip):
        others = [m for m in range(n) if m not in skip]
        cs = np.vstack([points, out[others]])
        hs = np.vstack([np.broadcast_to(marker, (n, 2)), half_sizes[others]])
        inside = ((c >= half_sizes[k]) & (c <= 1 - half_sizes[k])).all()
        return inside and not (np.abs(cs - c) < hs + half_sizes[k]).all(axis=1).any()

    for _ in range(3):
        for i in range(n):
            for j in range(i + 1, n):
                now = np.hypot(*(out[i] - points[i])) + np.hypot(*(out[j] - points[j]))
                swapped = np.hypot(*(out[j] - points[i])) + np.hypot(*(out[i] - points[j]))
                apart = not (np.abs(out[i] - out[j]) < half_sizes[i] + half_sizes[j]).all()
                if swapped < now - 1e-9 and fits(i, out[j], (i, j)) and fits(j, out[i], (i, j)) and apart:
                    out[[i, j]] = out[[j, i]]
    return out


def fig3_context_map(
    delta_matrix: pd.DataFrame,
    footer: str = "",
    labels: bool = True,
    width: float = COLUMN_WIDTH,
    height: float = 4.6,
    method_label: str | None = None,
) -> Figure:
    """Fig. 3: 2-D PCA of the rows of the AΔ matrix; one point per context, colour = tool,
    marker = behavior, each labelled with its tool and behavior initials; ``method_label``
    titles the map of a method other than TL (the paper's)."""
    if not isinstance(delta_matrix, pd.DataFrame):
        raise TypeError(f"delta_matrix: expected a DataFrame, got {type(delta_matrix).__name__}")
    if list(delta_matrix.index) != list(delta_matrix.columns):
        raise ValueError("delta_matrix: rows and columns must list the same contexts in order")
    contexts = [str(c) for c in delta_matrix.index]
    parts = [split_context(c) for c in contexts]
    filled, n_imputed = impute_delta_matrix(delta_matrix)
    Z, var = _pca2(filled.to_numpy(), "delta_matrix")
    if n_imputed:
        note = f"{n_imputed} missing projection{'s' if n_imputed > 1 else ''} imputed"
        footer = f"{footer} · {note}" if footer else note
    tools = [t for t in TOOLS if t in {p[0] for p in parts}]
    tools += sorted({p[0] for p in parts} - set(tools))
    behaviors = [b for b in BEHAVIORS if b in {p[1] for p in parts}]
    behaviors += sorted({p[1] for p in parts} - set(behaviors))
    extra = ["X", "*", "h", "p", "<", ">"]
    markers = {b: BEHAVIOR_MARKERS.get(b) or extra[i % len(extra)] for i, b in enumerate(behaviors)}

    with _style():
        colours = dict(zip(tools, sns.color_palette("colorblind", len(tools))))
        fig = _new_figure(width, height, footer)
        rows = max(len(tools), len(behaviors)) + 1.5  # legend lines, title included
        legend_h = rows * FONT_SIZE * 1.45 / 72.0
        ax, lax = fig.subplots(2, 1, height_ratios=[max(height - legend_h - 0.5, 1.0), legend_h])
        lax.axis("off")
        for (tool, behavior), (x, y) in zip(parts, Z):
            ax.scatter(
                x, y, s=22, marker=markers[behavior], color=colours[tool], edgecolors="black",
                linewidths=0.3, zorder=3,
            )  # fmt: skip
        pad = 0.1 * (np.ptp(Z, axis=0) + 1e-12)
        ax.set_xlim(Z[:, 0].min() - pad[0], Z[:, 0].max() + pad[0])
        ax.set_ylim(Z[:, 1].min() - pad[1], Z[:, 1].max() + pad[1])
        ax.set_xlabel(f"PC 1 ({100 * var[0]:.0f}%)")
        ax.set_ylabel(f"PC 2 ({100 * var[1]:.0f}%)")
        if method_label:
            ax.set_title(f"AΔ of {method_label}", fontsize=FONT_SIZE)
        sns.despine(ax=ax)
        tool_handles = [
            Line2D(
                [],
                [],
                ls="",
                marker="o",
                color=colours[t],
                markersize=5,
                label=f"{tool_label(t)} ({context_short_label(t + '_x').split('-')[0]})",
            )  # fmt: skip
            for t in tools
        ]
        beh_handles = [
            Line2D(
                [],
                [],
                ls="",
                marker=markers[b],
                color="0.45",
                markeredgecolor="black",
                markeredgewidth=0.3,
                markersize=5,
                label=f"{behavior_label(b)} ({context_short_label('x_' + b).split('-')[1]})",
            )  # fmt: skip
            for b in behaviors
        ]
        common = dict(frameon=False, handletextpad=0.2, borderaxespad=0.0, alignment="left")
        first = lax.legend(handles=tool_handles, title="Tool (colour)", loc="upper left", **common)
        lax.add_artist(first)
        lax.legend(handles=beh_handles, title="Behavior (marker)", loc="upper right", **common)
        if labels:  # placed last, once the layout (legends included) is settled
            fig.draw_without_rendering()
            renderer = fig.canvas.get_renderer()
            bbox = ax.get_window_extent(renderer)
            texts = [context_short_label(c) for c in contexts]
            half = []
            for text in texts:  # measured label sizes, in axes units
                probe = ax.text(0.5, 0.5, text, fontsize=FONT_SIZE, transform=ax.transAxes)
                ext = probe.get_window_extent(renderer)
                probe.remove()
                half.append([0.5 * ext.width / bbox.width + 0.004, 0.5 * ext.height / bbox.height])
            half = np.array(half)
            marker = 0.5 * np.sqrt(22) / 72 * fig.dpi / np.array([bbox.width, bbox.height])
            pts = ax.transLimits.transform(Z)
            pos = _place_labels(pts, half, marker=marker)
            for text, p, q, h in zip(texts, pts, pos, half):
                far = (np.abs(q - p) > h + marker + 0.006).any()  # not next to its point
                ax.annotate(
                    text, xy=p, xycoords="axes fraction", xytext=q, textcoords="axes fraction",
                    ha="center", va="center", fontsize=FONT_SIZE, zorder=4,
                    arrowprops=dict(arrowstyle="-", lw=0.4, color="0.5", shrinkA=0, shrinkB=2)
                    if far else None,
                )  # fmt: skip
    return fig


# ----------------------------------------------------------------------------- features
def _fit_title(title: str, width_in: float, size: float = FONT_SIZE) -> str:
    """``title`` with lines wrapped at spaces to fit ``width_in`` inches."""
    max_chars = max(6, int(width_in * 72 / (0.58 * size)))
    return "\n".join(
        textwrap.fill(line, max_chars, break_on_hyphens=False, break_long_words=False) or line
        for line in str(title).split("\n")
    )


def select_example(X: dict, objects, trials, object_name: str, trial: int | None = None) -> dict:
    """The feature vectors ``{modality: (D,)}`` of one trial of one object in a context
    (``trial`` default: the object's lowest-numbered trial)."""
    objects, trials = np.asarray(objects).astype(str), np.asarray(trials)
    rows = np.flatnonzero(objects == object_name)
    if rows.size == 0:
        raise ValueError(f"object_name: {object_name!r} has no rows in this context")
    if trial is None:
        row = rows[np.argmin(trials[rows])]
    else:
        hit = rows[trials[rows] == trial]
        if hit.size == 0:
            raise ValueError(f"trial: object {object_name!r} has no trial {trial}")
        row = hit[0]
    return {m: np.asarray(x)[row] for m, x in X.items()}


def features_figure(
    panels,
    footer: str = "",
    n_time_bins: int = 10,
    modalities=MODALITIES,
    units=MODALITY_UNITS,
    width: float = COLUMN_WIDTH,
    height: float = 3.9,
) -> Figure:
    """Discretized features of one object, one column per context and one row per modality.

    ``panels``: list of ``(title, {modality: vector})``, vectors time-major flattened
    (index = t * D + d). Audio shows time × frequency bin (low frequencies at the bottom),
    effort time × joint, force time × axis; each row shares one colour scale and colourbar.
    """
    panels = list(panels)
    if not panels:
        raise ValueError("panels: empty")
    present = [m for m in modalities if all(m in vecs for _, vecs in panels)]
    if not present:
        raise ValueError(f"panels: no modality of {tuple(modalities)} is present in every panel")
    grids = {}
    for m in present:
        grids[m] = []
        for title, vecs in panels:
            v = np.asarray(vecs[m], dtype=float).ravel()
            if v.size % n_time_bins:
                raise ValueError(
                    f"panels[{title!r}][{m!r}]: {v.size} values is not a multiple of {n_time_bins} time bins"
                )
            grids[m].append(v.reshape(n_time_bins, -1).T)  # (D, T): feature on y, time on x

    with _style():
        fig = _new_figure(width, height, footer)
        axes = fig.subplots(len(present), len(panels), squeeze=False)
        for r, m in enumerate(present):
            finite = np.concatenate([g[np.isfinite(g)] for g in grids[m]])
            vmin, vmax = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
            for c, ((title, _), g) in enumerate(zip(panels, grids[m])):
                ax = axes[r, c]
                im = ax.imshow(
                    g, origin="lower", aspect="auto", cmap=MODALITY_CMAPS.get(m, "viridis"),
                    vmin=vmin, vmax=vmax, interpolation="nearest",
                    extent=(0.5, n_time_bins + 0.5, -0.5, g.shape[0] - 0.5),
                )  # fmt: skip
                ax.set_xticks([1, n_time_bins // 2, n_time_bins])
                d = g.shape[0]
                if m == "force" and d == len(FORCE_AXES):
                    ax.set_yticks(range(d), FORCE_AXES)
                elif d <= 6:
                    ax.set_yticks(range(d), [str(i + 1) for i in range(d)])
                else:
                    ax.set_yticks([0, d - 1], ["1", str(d)])
                if c == 0:
                    ax.set_ylabel(MODALITY_YLABELS.get(m, m))
                else:
                    ax.tick_params(labelleft=False)
                if r == 0:
                    ax.set_title(_fit_title(title, 0.75 * width / len(panels)), fontsize=FONT_SIZE)
                if r == len(present) - 1:
                    ax.set_xlabel("time bin")
                else:
                    ax.tick_params(labelbottom=False)
            cb = fig.colorbar(im, ax=list(axes[r, :]), fraction=0.05, pad=0.02, aspect=12)
            cb.set_label(units.get(m, ""), fontsize=FONT_SIZE)
            cb.ax.tick_params(labelsize=FONT_SIZE, width=0.5, length=2)
            cb.outline.set_linewidth(0.5)
    return fig


# ----------------------------------------------------------------------------- curve
CURVE_LABELS = {
    "baseline1": "Baseline 1",
    "baseline2": "Baseline 2",
    "tl": "Transfer (TL)",
    "kema": "Transfer (KEMA)",
    "kema_aligned": "Transfer (KEMA, signs aligned)",
}
CURVE_STYLES = {"baseline1": ("0.2", "--"), "baseline2": ("0.55", ":")}
TASK_TITLES = {"cross_tool": "Cross-tool", "cross_behavior": "Cross-behavior", "other": "Other"}


def curve_figure(summary: pd.DataFrame, footer: str = "", width: float = TEXT_WIDTH, height: float = 2.6) -> Figure:
    """The shared-object curve: fused accuracy (mean ± std band) against the number of shared
    objects the alignment saw, one panel per task, one line per condition.

    ``summary``: :func:`tooltransfer.reporting.tables.curve_summary` (fractions; plotted in percent).
    """
    need = {"task", "n_shared", "condition", "mean", "std", "n_projections"}
    if not need <= set(summary.columns):
        raise ValueError(f"summary: missing column(s) {', '.join(sorted(need - set(summary.columns)))}")
    if summary.empty:
        raise ValueError("summary: no curve points")
    tasks = list(dict.fromkeys(summary["task"]))
    conds = list(dict.fromkeys(summary["condition"]))
    with _style():
        palette = iter(sns.color_palette("colorblind", len(conds)))
        styles = {c: CURVE_STYLES.get(c) or (next(palette), "-") for c in conds}
        fig = _new_figure(width, height, footer)
        axes = np.atleast_1d(fig.subplots(1, len(tasks), sharey=True, squeeze=False)[0])
        for ax, task in zip(axes, tasks):
            part = summary[summary["task"] == task]
            for c in conds:
                line = part[part["condition"] == c].sort_values("n_shared")
                if line.empty:
                    continue
                colour, ls = styles[c]
                x, m, sd = line["n_shared"].to_numpy(), 100 * line["mean"].to_numpy(), 100 * line["std"].to_numpy()
                ax.plot(x, m, ls=ls, color=colour, marker="o", markersize=2.5, lw=1.0, label=CURVE_LABELS.get(c, c))
                ax.fill_between(x, m - np.nan_to_num(sd), m + np.nan_to_num(sd), color=colour, alpha=0.15, lw=0)
            n = int(part["n_projections"].max())
            ax.set_title(f"{TASK_TITLES.get(task, task)} ({n} projection{'s' if n != 1 else ''})")
            ax.set_xlabel("Shared objects in the alignment")
            ax.set_xticks(sorted(set(part["n_shared"].astype(int))))
            sns.despine(ax=ax)
        axes[0].set_ylabel("Fused accuracy (%)")
        axes[-1].legend(frameon=False, loc="best", fontsize=FONT_SIZE - 1)
    return fig


# ----------------------------------------------------------------------------- I/O
def save_figure(fig: Figure, png, pdf, dpi: int = DPI) -> tuple[Path, Path]:
    """Atomically write the figure to ``png`` (``dpi``) and ``pdf``; returns both paths."""
    paths = (Path(png), Path(pdf))
    with _style():
        with atomic_path(paths[0]) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
        with atomic_path(paths[1]) as tmp:
            fig.savefig(tmp, format="pdf", metadata={"CreationDate": None})
    return paths


def read_illustrative(path) -> dict:
    """The illustrative-latents npz as a dict (arrays; ``source``/``target``/``modality`` str)."""
    path = Path(path)
    need = (
        "source_X", "source_object", "target_X", "target_object", "latent_source",
        "latent_target",
    )  # fmt: skip
    from ..io.results import read_npz

    out = read_npz(path)
    missing = [k for k in need if k not in out]
    if missing:
        raise ValueError(f"{path}: missing array(s) {', '.join(missing)}")
    for k in ("source", "target", "modality"):
        if k in out:
            out[k] = str(out[k])
    for k in ("source_object", "target_object"):
        out[k] = out[k].astype(str)
    return out
