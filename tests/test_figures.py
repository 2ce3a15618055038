"""Figures from tiny synthetic inputs: layout, data placement, legibility, and the files."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.legend import Legend
from matplotlib.text import Text

from tooltransfer.reporting import figures
from tooltransfer.vocabulary import INTERACTIVE_BEHAVIORS, OBJECTS, TOOLS, contexts

FOOTER = "SIMULATED data · config default (3f2a1b…) · 2 repeats · seed 0"


def visible_texts(fig):
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


def assert_legible(fig, min_pt=7):
    texts = visible_texts(fig)
    assert len(texts) > 10
    small = [(t.get_text(), t.get_fontsize()) for t in texts if t.get_fontsize() < min_pt]
    assert not small


def assert_saved(tmp_path, fig, name):
    png, pdf = figures.save_figure(fig, tmp_path / f"{name}.png", tmp_path / f"{name}.pdf")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000
    assert pdf.read_bytes()[:4] == b"%PDF"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(f".{name}")) == []
    return png


def clustered(rng, n_obj, n_trials, dim, scale=4.0):
    centres = rng.normal(size=(n_obj, dim)) * scale
    y = np.repeat(np.arange(n_obj), n_trials)
    return centres[y] + rng.normal(size=(len(y), dim)), y


def test_fig2_panels_objects_and_markers(tmp_path):
    rng = np.random.default_rng(0)
    sX, y = clustered(rng, 15, 3, 12)
    tX, _ = clustered(rng, 15, 3, 12)
    ls, _ = clustered(rng, 15, 3, 20)
    lt = ls + 0.1 * rng.normal(size=ls.shape)
    names = np.asarray(OBJECTS)[y]
    fig = figures.fig2_illustrative(sX, names, tX, y, ls, lt, n_objects=4, footer=FOOTER)
    axes = fig.axes
    assert len(axes) == 3
    # 4 objects: one scatter per object and context in each panel
    assert [len(ax.collections) for ax in axes] == [4, 4, 8]
    assert sum(len(c.get_offsets()) for c in axes[0].collections) == 4 * 3
    legend_labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert legend_labels == list(OBJECTS[:4]) + ["source", "target"]
    assert FOOTER in [t.get_text() for t in fig.texts]
    assert_legible(fig)
    assert_saved(tmp_path, fig, "fig2")


def assert_no_overlaps(fig):
    """Titles, axis labels, the footer and the legends: no two overlap, and each title stays
    within its panel's width."""
    fig.draw_without_rendering()
    r = fig.canvas.get_renderer()
    texts = [t for ax in fig.axes for t in (ax.title, ax._left_title, ax.xaxis.label, ax.yaxis.label)]
    texts += list(fig.texts)
    boxes = [(t.get_text(), t.get_window_extent(r)) for t in texts if t.get_visible() and t.get_text()]
    boxes += [(f"legend {leg.get_title().get_text()}", leg.get_window_extent(r)) for leg in fig.legends]
    for i, (a, ba) in enumerate(boxes):
        for b, bb in boxes[i + 1 :]:
            w = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
            h = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
            assert not (w > 0.5 and h > 0.5), f"{a!r} overlaps {b!r}"
    for ax in fig.axes:
        for t in (ax.title, ax._left_title):
            if t.get_text():
                assert t.get_window_extent(r).x1 <= ax.get_window_extent(r).x1 + 1, t.get_text()


def test_fig2_long_titles_wrap_and_nothing_overlaps():
    """The paper's context names are long: the titles wrap inside their panels and clear the
    legends (the title of panel C used to run into the object legend)."""
    rng = np.random.default_rng(2)
    sX, y = clustered(rng, 6, 4, 10)
    lat, _ = clustered(rng, 6, 4, 8)
    titles = ("(A) Plastic-Spoon Stirring-Slow", "(B) Plastic-Spoon Stirring-Fast", "(C) shared latent space (effort)")
    fig = figures.fig2_illustrative(sX, y, sX, y, lat, lat, titles=titles, footer=FOOTER)
    assert_no_overlaps(fig)
    shown = [ax._left_title.get_text() for ax in fig.axes]
    assert [" ".join(t.split()) for t in shown] == list(titles)  # wrapped at spaces, words kept


def test_fig2_latent_pca_is_joint_and_objects_checked():
    rng = np.random.default_rng(1)
    sX, y = clustered(rng, 6, 4, 5)
    lat, _ = clustered(rng, 6, 4, 8)
    # the target's latents are the source's shifted: a joint PCA keeps the shift visible
    fig = figures.fig2_illustrative(sX, y, sX, y, lat, lat + 100.0, n_objects=6)
    ax = fig.axes[2]
    src = np.vstack([c.get_offsets() for c in ax.collections[:6]])
    tgt = np.vstack([c.get_offsets() for c in ax.collections[6:]])
    assert abs(src[:, 0].mean() - tgt[:, 0].mean()) > 50
    with pytest.raises(ValueError, match="not present in both"):
        figures.fig2_illustrative(sX, y, sX[y < 5], y[y < 5], lat, lat[y < 5], objects=[OBJECTS[5]])
    with pytest.raises(ValueError, match="latent_target: 23 rows but 24"):
        figures.fig2_illustrative(sX, y, sX, y, lat, lat[:-1])


def delta_matrix(rng, missing=()):
    ctx = contexts(TOOLS, INTERACTIVE_BEHAVIORS)
    beh = np.array([c.split("_")[1] for c in ctx])
    m = 0.2 * (beh[:, None] != beh[None, :]) + 0.05 * rng.normal(size=(30, 30))
    np.fill_diagonal(m, 0.0)
    for i, j in missing:
        m[i, j] = np.nan
    return pd.DataFrame(m, index=ctx, columns=ctx)


def test_fig3_points_labels_and_legends(tmp_path):
    dm = delta_matrix(np.random.default_rng(2), missing=[(0, 1), (3, 4)])
    fig = figures.fig3_context_map(dm, footer=FOOTER)
    ax = fig.axes[0]
    assert sum(len(c.get_offsets()) for c in ax.collections) == 30
    labels = sorted(a.get_text() for a in ax.texts)
    assert len(labels) == 30 and "MS-SS" in labels and "WF-P" in labels
    legends = [c for c in fig.axes[1].get_children() if isinstance(c, Legend)]
    assert sorted(leg.get_title().get_text() for leg in legends) == ["Behavior (marker)", "Tool (colour)"]
    entries = [t.get_text() for leg in legends for t in leg.get_texts()]
    assert "Wooden-Chopstick (WC)" in entries and "Stirring-Twist (ST)" in entries and len(entries) == 11
    footer = " ".join(t.get_text() for t in fig.texts)
    assert "2 missing projections imputed" in footer and "SIMULATED data" in footer
    assert_legible(fig)
    assert_saved(tmp_path, fig, "fig3")


def test_fig3_requires_square_matrix():
    dm = delta_matrix(np.random.default_rng(3))
    with pytest.raises(ValueError, match="same contexts in order"):
        figures.fig3_context_map(dm.iloc[:, ::-1])


def test_impute_delta_matrix_column_mean():
    ctx = ["metal-scissor_6-poke", "metal-whisk_6-poke", "plastic-knife_6-poke"]
    m = pd.DataFrame([[0, 0.2, np.nan], [0.4, 0, 0.6], [np.nan, np.nan, 0]], index=ctx, columns=ctx)
    filled, n = figures.impute_delta_matrix(m)
    assert n == 3
    assert filled.iloc[2, 0] == 0.4  # mean of the observed off-diagonal entries of column 0
    assert filled.iloc[2, 1] == 0.2
    assert filled.iloc[0, 2] == 0.6
    assert np.isnan(m.iloc[0, 2])  # input untouched


def test_placed_labels_clear_each_other_and_the_markers():
    pts = np.full((6, 2), 0.5) + np.linspace(0, 0.01, 6)[:, None]
    half = np.full((6, 2), [0.04, 0.02])
    marker = np.array([0.012, 0.012])
    pos = figures._place_labels(pts, half, marker=marker)
    for i in range(6):
        assert (np.abs(pos[i] - pts) >= half[i] + marker).any(axis=1).all()
        for j in range(i + 1, 6):
            assert (np.abs(pos[i] - pos[j]) >= half[i] + half[j]).any()
    # an isolated point keeps its label right above it
    lone = figures._place_labels(np.array([[0.5, 0.5]]), half[:1], marker=marker, gap=0.0)
    assert lone[0] == pytest.approx([0.5, 0.5 + 0.02 + 0.012])


def test_features_figure_orientation_and_scales(tmp_path):
    audio = np.arange(100.0)  # index = t * 10 + f
    effort = np.arange(60.0) * -1
    force = np.arange(30.0) + 0.5
    panels = [
        (figures.context_title("metal-scissor_3-stirring-fast", "A"), {"audio": audio, "effort": effort, "force": force}),
        (figures.context_title("plastic-spoon_3-stirring-fast", "B"), {"audio": audio + 10, "effort": effort, "force": force}),
        (figures.context_title("metal-scissor_6-poke", "C"), {"audio": audio, "effort": effort, "force": force}),
    ]  # fmt: skip
    fig = figures.features_figure(panels, footer=FOOTER)
    grid = [ax for ax in fig.axes if ax.images]
    assert len(grid) == 9
    img = grid[0].images[0]
    shown = np.asarray(img.get_array())
    # time on x, frequency on y with the lowest bin at the bottom (origin lower)
    assert shown.shape == (10, 10) and img.origin == "lower"
    assert shown[0, 1] == audio[1 * 10 + 0] and shown[3, 0] == audio[0 * 10 + 3]
    assert np.asarray(grid[3].images[0].get_array()).shape == (6, 10)
    assert np.asarray(grid[6].images[0].get_array()).shape == (3, 10)
    # one colour scale per modality across contexts
    assert grid[0].images[0].get_clim() == grid[1].images[0].get_clim() == (0.0, 109.0)
    assert grid[0].get_title() == "(A)\nMetal-Scissor\nStirring-Fast"
    assert_legible(fig)
    assert_saved(tmp_path, fig, "features")
    with pytest.raises(ValueError, match="not a multiple of 10"):
        figures.features_figure([("x", {"audio": np.zeros(99)})])


def test_select_example_and_context_title():
    X = {"effort": np.arange(12.0).reshape(4, 3)}
    objects = np.array(["salt", "metal-nut-bolt", "metal-nut-bolt", "salt"])
    trials = np.array([0, 5, 2, 1])
    ex = figures.select_example(X, objects, trials, "metal-nut-bolt")
    assert ex["effort"].tolist() == [6.0, 7.0, 8.0]  # lowest trial (2)
    assert figures.select_example(X, objects, trials, "salt", trial=1)["effort"].tolist() == [9.0, 10.0, 11.0]
    with pytest.raises(ValueError, match="no rows"):
        figures.select_example(X, objects, trials, "water")
    assert figures.context_title("wooden-fork_5-whisk", sep=" ") == "Wooden-Fork Whisk"


def test_read_illustrative(tmp_path):
    p = tmp_path / "illustrative.npz"
    arrays = dict(
        source_X=np.zeros((3, 2)), source_object=np.array(["a", "b", "c"]), target_X=np.ones((3, 2)),
        target_object=np.array(["a", "b", "c"]), latent_source=np.zeros((3, 4)), latent_target=np.zeros((3, 4)),
        source=np.array("plastic-spoon_2-stirring-slow"), target=np.array("plastic-spoon_3-stirring-fast"),
        modality=np.array("effort"),
    )  # fmt: skip
    np.savez(p, **arrays)
    d = figures.read_illustrative(p)
    assert d["modality"] == "effort" and d["source"] == "plastic-spoon_2-stirring-slow"
    assert d["target_object"].tolist() == ["a", "b", "c"]
    np.savez(p, source_X=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="missing array"):
        figures.read_illustrative(p)


def test_curve_figure_one_panel_per_task_one_line_per_condition(tmp_path):
    rows = [
        {
            "task": t,
            "n_shared": n,
            "condition": c,
            "n_projections": 1,
            "n_values": 2,
            "mean": 0.1 * n if c == "tl" else 0.5,
            "std": 0.05,
        }
        for t in ("cross_tool", "cross_behavior")
        for n in (1, 2, 3)
        for c in ("baseline1", "baseline2", "tl")
    ]
    fig = figures.curve_figure(pd.DataFrame(rows), footer="SIMULATED data")
    axes = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in axes] == ["Cross-tool (1 projection)", "Cross-behavior (1 projection)"]
    for ax in axes:
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        assert set(lines) == {"Baseline 1", "Baseline 2", "Transfer (TL)"}
        np.testing.assert_allclose(lines["Transfer (TL)"].get_ydata(), [10.0, 20.0, 30.0])
        np.testing.assert_array_equal(lines["Transfer (TL)"].get_xdata(), [1, 2, 3])
    png, pdf = figures.save_figure(fig, tmp_path / "curve.png", tmp_path / "curve.pdf")
    assert png.stat().st_size > 0 and pdf.stat().st_size > 0
    with pytest.raises(ValueError, match="no curve points"):
        figures.curve_figure(pd.DataFrame(columns=["task", "n_shared", "condition", "mean", "std", "n_projections"]))
