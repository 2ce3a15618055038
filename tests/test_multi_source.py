"""Multi-source transfer: the groups of a run, the N-context TL alignment and its classification."""

import json

import numpy as np
import pytest
from test_protocol import FAST, SOURCE, TARGET, context, turned

from tooltransfer.evaluation import multi_source
from tooltransfer.evaluation.alignment import align_projection
from tooltransfer.evaluation.classification import classify_projection
from tooltransfer.evaluation.multi_source import align_group, group_rows, pool_contexts
from tooltransfer.evaluation.params import AUGMENTED, ProtocolParams
from tooltransfer.methods import triplet
from tooltransfer.plan import ConfigError, Group, plan_groups
from tooltransfer.reporting import tables
from tooltransfer.vocabulary import OBJECTS, projection_task

SECOND = "metal-whisk_2-stirring-slow"  # a second source with the target's behavior
MODS = ["audio", "force"]
GRID6 = [
    f"{t}_{b}" for t in ("metal-scissor", "plastic-spoon") for b in ("2-stirring-slow", "3-stirring-fast", "6-poke")
]
DEFAULT = {"groups": ["same_tool"], "targets": None, "settings": ["aug"], "classifier": "mlp"}


@pytest.fixture(scope="module")
def params():
    return ProtocolParams(repeats=2, **FAST)


@pytest.fixture(scope="module")
def contexts():
    return context(1), context(4), context(2, turned)  # two sources of one sensor space, noise apart


def group(contexts, params, n_sources=2, setting="aug"):
    srcs, tgt = list(contexts[:n_sources]), contexts[2]
    names = [SOURCE, SECOND][:n_sources]
    lat = align_group(srcs, tgt, sources=names, target=TARGET, setting=setting, modalities=MODS, params=params)
    return lat, pool_contexts(srcs, *group_rows(srcs, tgt)), tgt


# ------------------------------------------------------------------ groups of a run
def test_the_default_grid_gets_a_same_tool_group_per_context_and_no_same_behavior_group():
    groups, note = plan_groups(GRID6, DEFAULT, ["aug", "noaug"], ["mlp", "svm"])
    assert note is None and len(groups) == 6
    assert groups[0] == Group("same_tool", GRID6[0], (GRID6[1], GRID6[2]))
    assert all(g.target not in g.sources and len(g.sources) == 2 for g in groups)
    # two tools: every target has a single other tool with its behavior, so no group at all
    groups, note = plan_groups(GRID6, dict(DEFAULT, groups=["same_behavior"]), ["aug"], ["mlp"])
    assert groups == [] and "no target of this run has two or more sources" in note


def test_targets_and_explicit_groups():
    explicit = {"target": GRID6[0], "sources": [GRID6[3], GRID6[4]]}
    cfg = dict(DEFAULT, groups=["same_tool", explicit], targets=[GRID6[5]])
    groups, _ = plan_groups(GRID6, cfg, ["aug"], ["mlp"])
    assert groups == [
        Group("same_tool", GRID6[5], (GRID6[3], GRID6[4])),
        Group("explicit", GRID6[0], (GRID6[3], GRID6[4])),
    ]
    assert groups[1].id == f"{GRID6[3]}+{GRID6[4]}"


@pytest.mark.parametrize(
    "change, message",
    [
        (
            {"targets": ["wooden-fork_6-poke"]},
            "multi_source.targets[0]: wooden-fork_6-poke is not one of the run's contexts",
        ),
        ({"settings": ["noaug"]}, "multi_source.settings: noaug is not one of settings ['aug']"),
        ({"classifier": "knn"}, "multi_source.classifier: knn is not one of classifiers ['mlp']"),
        (
            {"groups": [{"target": GRID6[0], "sources": [GRID6[0], GRID6[1]]}]},
            f"multi_source.groups[0]: sources must be distinct contexts other than the target {GRID6[0]}",
        ),
        (
            {"groups": [{"target": GRID6[0], "sources": [GRID6[1], GRID6[2]]}] * 2},
            f"multi_source.groups[1]: a second explicit group for target {GRID6[0]}",
        ),
    ],
)
def test_bad_groups_name_the_key(change, message):
    with pytest.raises(ConfigError) as err:
        plan_groups(GRID6, dict(DEFAULT, **change), ["aug"], ["mlp"])
    assert str(err.value) == message


def test_a_groups_task_is_the_one_its_projections_share():
    assert projection_task(f"{GRID6[1]}+{GRID6[2]}", GRID6[0]) == "cross_behavior"
    assert projection_task(f"{SECOND}+{GRID6[3]}", GRID6[0]) == "cross_tool"
    assert projection_task(f"{GRID6[1]}+{GRID6[3]}", GRID6[0]) == "other"


# ------------------------------------------------------------------ triplets over N contexts
def test_triplets_over_several_contexts_pair_objects_across_them_and_anchor_in_every_source():
    """The alignment stacks every source on the source side of :func:`triplet.draw_triplets`."""
    y1, y2, yt = np.repeat(np.arange(5), 4), np.repeat(np.arange(5), 4), np.repeat(np.arange(3), 4)
    blocks = np.repeat([0, 1, 2], [len(y1), len(y2), len(yt)])  # context of each stacked row
    y = np.concatenate([y1, y2, yt])
    ys = np.concatenate([y1, y2])
    seen = set()
    for seed in range(20):
        a, p, n = triplet.draw_triplets(ys, yt, np.random.default_rng(seed))
        np.testing.assert_array_equal(a, np.arange(len(ys)))  # every row of both sources anchors once
        assert np.all(y[p] == y[a]) and np.all(p != a) and np.all(y[n] != y[a])
        seen |= set(zip(blocks[a], blocks[p]))
    # positives reach from each source into the other and into the target, never the target as anchor
    assert {(0, 1), (1, 0), (0, 2), (1, 2), (0, 0), (1, 1)} <= seen and not any(b == 2 for b, _ in seen)


# ------------------------------------------------------------------ alignment and classification
def test_a_group_of_one_source_is_the_single_source_projection_bitwise(contexts, params):
    src, _, tgt = contexts
    single = align_projection(
        src, tgt, source=SOURCE, target=TARGET, setting="aug", modalities=MODS, methods=["tl"], params=params
    )
    lat, pooled, _ = group(contexts, params, n_sources=1)
    assert lat.meta["source"] == SOURCE and lat.meta["splits"] == single.meta["splits"]
    assert lat.train.keys() == single.train.keys() and lat.test.keys() == single.test.keys()
    for k, (X, y, trial) in single.train.items():
        for a, b in zip((X, y, trial), lat.train[k]):
            assert a.dtype == b.dtype and np.array_equal(a, b)
    for k, X in single.test.items():
        assert np.array_equal(X, lat.test[k])
    one = classify_projection(src, tgt, single, classifiers=["mlp", "svm"], params=params)
    grouped = classify_projection(pooled, tgt, lat, classifiers=["mlp", "svm"], params=params)
    assert grouped["records"] == one["records"]


def test_the_transfer_classifier_trains_on_every_sources_novel_rows(contexts, params):
    lat, pooled, tgt = group(contexts, params)
    assert lat.meta["methods"] == ["tl"] and lat.meta["sources"] == [SOURCE, SECOND]
    per_source = 5 * 20  # 5 novel objects x (10 trials + 10 drawn), as a single-source projection
    for r, split in enumerate(lat.meta["splits"]):
        novel = [OBJECTS.index(o) for o in split["novel"]]
        X, y, trial = lat.train["tl", r, "audio"]
        assert X.shape == (2 * per_source, FAST["tl"]["latent_dim"])
        # source order: the first source's rows, then the second's, each 20 rows per novel object
        for half in (slice(0, per_source), slice(per_source, None)):
            assert sorted(np.unique(y[half])) == novel and all(np.sum(y[half] == o) == 20 for o in novel)
            assert np.sum(trial[half] == AUGMENTED) == 5 * 10
        comp = lat.meta["alignment_rows"][r]["alignment_sources"]
        assert list(comp) == [SOURCE, SECOND] and all(
            c["objects"][split["novel"][0]]["augmented"] == 10 for c in comp.values()
        )
        assert lat.test["tl", r, "audio"].shape == (5 * 2, FAST["tl"]["latent_dim"])  # the target's 2 test trials
    res = classify_projection(pooled, tgt, lat, classifiers=["mlp"], params=params)
    rows = res["rows"][0]
    some = lat.meta["splits"][0]["novel"][0]
    assert rows["train"]["tl"]["objects"][some]["augmented"] == 20  # 10 drawn rows of each source
    assert len(rows["train"]["baseline2"]["objects"][some]["trials"]) == 2 * 8  # 8 training trials of each
    assert len(rows["train"]["baseline1"]["objects"][some]["trials"]) == 8  # the target's own
    assert res["task"] == "cross_tool" and res["conditions"] == ["baseline1", "baseline2", "tl"]


def test_two_sources_into_a_turned_target_transfer_well_above_chance(contexts, params):
    """Trains and scores (measured here: 0.7, as the better single source; the other gives 0.5)."""
    lat, pooled, tgt = group(contexts, params)
    res = json.loads(json.dumps(classify_projection(pooled, tgt, lat, classifiers=["mlp"], params=params)))
    fused = {c: np.mean([r["accuracy"] for r in res["records"] if r["condition"] == c and r["modality"] == "fused"])
             for c in res["conditions"]}  # fmt: skip
    assert fused["baseline1"] >= 0.9  # the target knows its own objects
    assert fused["tl"] >= 0.5  # chance is 0.2 (5 novel objects)


def test_pooling_refuses_contexts_of_different_widths(contexts):
    a, _, _ = contexts
    narrow = type(a)({"audio": a.X["audio"][:, :1]}, a.object, a.trial)
    with pytest.raises(ValueError, match="modality audio: feature widths differ"):
        pool_contexts([a, narrow], *group_rows([a, narrow], a), names=["a", "b"])


# ------------------------------------------------------------------ the table
def records(source, target, accs):
    return {"source": source, "target": target, "setting": "aug", "task": projection_task(source, target),
            "records": [{"repeat": r, "classifier": "mlp", "condition": c, "modality": "fused", "accuracy": v}
                        for c, values in accs.items() for r, v in enumerate(values)]}  # fmt: skip


def test_multi_source_table_against_the_best_and_the_mean_single_source(tmp_path):
    t, s1, s2 = GRID6[0], GRID6[1], GRID6[2]
    paths = {}
    for name, data in {
        "multi": dict(records(f"{s1}+{s2}", t, {"tl": (0.8, 0.6), "baseline1": (1.0, 0.9), "baseline2": (0.3, 0.1)}),
                      group="same_tool"),
        "a": records(s1, t, {"tl": (0.5, 0.3)}),
        "b": records(s2, t, {"tl": (0.6, 0.6)}),
    }.items():  # fmt: skip
        paths[name] = tmp_path / f"{name}.json"
        paths[name].write_text(json.dumps(data))
    multi = tables.load_transfer_records([paths["multi"]], fields=("group",))
    single = tables.load_transfer_records([paths["a"], paths["b"]])
    tab = tables.multi_source_table(multi, single)
    assert len(tab) == 1
    row = tab.iloc[0]
    assert (row.group, row.target, row.task, row.n_sources, row.best_source) == (
        "same_tool",
        t,
        "cross_behavior",
        2,
        s2,
    )
    assert row.multi == pytest.approx(0.7) and row.best_single == pytest.approx(0.6)
    assert row.mean_single == pytest.approx(0.5) and row.multi_minus_mean == pytest.approx(0.2)
    assert row.baseline1 == pytest.approx(0.95) and row.baseline2 == pytest.approx(0.2)
    md = tables.to_markdown(tab)
    assert "| same_tool | aug | MS-SS | MS-SF, MS-P | 70.0 | 60.0 (MS-P) | 50.0 | 10.0 | 20.0 | 95.0 | 20.0 |" in md
    tex = tables.to_latex(tab)
    assert "Multi $-$ best" in tex and "−" not in tex and r"same\_tool & aug & MS-SS & MS-SF, MS-P & 70.0" in tex
    long = tables.to_long(tab)
    assert long.loc[0, "multi_minus_best_percent"] == pytest.approx(10.0)
    with pytest.raises(ValueError, match=f"no tl \\(mlp\\) of {s2} -> {t} \\[aug\\]"):
        tables.multi_source_table(multi, tables.load_transfer_records([paths["a"]]))


def test_kema_is_not_a_multi_source_method():
    assert multi_source.METHODS == ("tl",)
