"""The evaluation protocol on synthetic contexts with known structure."""

import json

import numpy as np
import pytest

from tooltransfer.evaluation import rows as row_selection
from tooltransfer.evaluation.alignment import align_projection
from tooltransfer.evaluation.classification import classify_projection, run_projection
from tooltransfer.evaluation.params import ProtocolParams
from tooltransfer.evaluation.recognition import fuse_contexts, recognize_context
from tooltransfer.evaluation.rows import classifier_sets, repeat_sets
from tooltransfer.evaluation.splits import Split, released_object_splits
from tooltransfer.io.store import ContextData
from tooltransfer.vocabulary import OBJECTS

FAST = dict(
    # pooled input statistics: the test target is the source turned by 90 degrees, which one
    # shared encoder can align only while the two contexts' inputs stay apart (see
    # test_input_standardisation_decides_what_one_shared_encoder_can_align)
    tl=dict(
        hidden=(64, 32),
        latent_dim=16,
        epochs=30,
        lr=1e-3,
        batch_size=32,
        device="cpu",
        precision="fp32",
        log_every=10,
        standardize="pooled",
    ),
    kema={},
    mlp=dict(mlp_epochs=150, mlp_lr=1e-2),
    svm={},
)
GRID = np.array([(a, b) for a in np.arange(3) * 2.0 for b in np.arange(5) * 2.0])  # 15 objects, 2 properties
TURN = np.array([[0.0, -1.0], [1.0, 0.0]])


def context(seed, transform=None, n_trials=10, noise=0.15):
    """Objects on a 3 x 5 grid of two latent properties, seen through ``transform``.

    "audio" holds the two properties, "force" also their product (a nonlinear sensor).
    """
    rng = np.random.default_rng(seed)
    rows = [(o, t) for o in OBJECTS for t in range(n_trials)]
    base = GRID[[OBJECTS.index(o) for o, _ in rows]] + rng.normal(0, noise, (len(rows), 2))
    X = base if transform is None else transform(base)
    return ContextData(
        {"audio": X, "force": np.column_stack([X, X[:, 0] * X[:, 1] / 10])}, [o for o, _ in rows], [t for _, t in rows]
    )


def turned(X):
    """The target context: the source's sensor space turned by 90 degrees, scaled and shifted."""
    return 1.5 * X @ TURN.T + 20.0


SOURCE, TARGET = "metal-scissor_2-stirring-slow", "plastic-spoon_2-stirring-slow"


def project(
    src,
    tgt,
    params,
    setting="aug",
    modalities=("audio", "force"),
    methods=("tl", "kema"),
    classifiers=("mlp", "svm"),
    log=None,
):
    return run_projection(
        src,
        tgt,
        source=SOURCE,
        target=TARGET,
        setting=setting,
        modalities=list(modalities),
        methods=list(methods),
        classifiers=list(classifiers),
        params=params,
        log=log,
    )


@pytest.fixture(scope="module")
def results():
    """One projection per setting under the default (released) protocol, as its result file holds it."""
    src, tgt = context(1), context(2, turned)
    return {
        s: json.loads(json.dumps(project(src, tgt, ProtocolParams(repeats=2, **FAST), s))) for s in ("aug", "noaug")
    }


@pytest.fixture(scope="module")
def result(results):
    return results["aug"]


def fused(result, classifier, condition):
    return np.mean(
        [
            r["accuracy"]
            for r in result["records"]
            if r["classifier"] == classifier and r["condition"] == condition and r["modality"] == "fused"
        ]
    )


def test_every_record_is_there_once(result):
    keys = [(r["repeat"], r["classifier"], r["condition"], r["modality"]) for r in result["records"]]
    # 2 repeats x 2 classifiers x 5 conditions (both baselines, TL, KEMA faithful and aligned) x 3
    assert len(keys) == len(set(keys)) == 2 * 2 * 5 * 3
    assert result["conditions"] == ["baseline1", "baseline2", "tl", "kema", "kema_aligned"]
    assert result["task"] == "cross_tool" and len(result["splits"]) == 2
    for s in result["splits"]:
        assert len(s["shared"]) == 10 and len(s["novel"]) == 5 and len(s["test_trials"]) == 2


def test_known_answers_on_a_rotated_target(result):
    # the target is the source turned, scaled and shifted: its own classifier is (nearly)
    # perfect (one audio miss in 20 rows on repeat 1's fold), the source's raw classifier is at
    # chance (zero-shot), and TL alignment on the shared objects recovers part of the novel ones
    assert fused(result, "mlp", "baseline1") >= 0.95
    assert fused(result, "mlp", "baseline2") <= 0.3
    assert fused(result, "mlp", "tl") >= fused(result, "mlp", "baseline2") + 0.15
    for r in result["records"]:
        assert 0.0 <= r["accuracy"] <= 1.0


def gained(X):
    """A target that differs from the source by a sensor gain and offset only."""
    return 1.5 * X + 20.0


@pytest.mark.parametrize(
    "transform, standardize, low, high",
    [
        # per-context statistics lay both contexts over each other: a turned copy then asks one
        # encoder to map the same inputs two ways, and the novel objects land on wrong ones
        (turned, "per_context", 0.0, 0.3),
        # ... while a gain and offset is exactly what they remove: the contexts coincide
        (gained, "per_context", 0.9, 1.0),
        # pooled statistics keep the gained target apart from the source: TL must learn the
        # map, and recovers part of the novel objects
        (gained, "pooled", 0.4, 0.8),
    ],
)
def test_input_standardisation_decides_what_one_shared_encoder_can_align(transform, standardize, low, high):
    """Measured here: turned 0.7 pooled (``result``) / 0.1 per context; gained 0.6 / 1.0."""
    params = ProtocolParams(repeats=2, **dict(FAST, tl=dict(FAST["tl"], standardize=standardize)))
    res = project(context(1), context(2, transform), params, methods=("tl",), classifiers=("mlp",))
    assert fused(res, "mlp", "baseline1") >= 0.95
    assert low <= fused(res, "mlp", "tl") <= high


def test_runs_are_deterministic(result):
    again = project(context(1), context(2, turned), ProtocolParams(repeats=2, **FAST))
    assert json.loads(json.dumps(again)) == result


@pytest.mark.parametrize("setting", ["aug", "noaug"])
def test_one_repeats_sets_rebuilt_from_the_result_file(results, setting):
    """The released protocol, row by row: what the result file says entered each set, against
    what the library rebuilds from its split and against the released harness's counts."""
    res = results[setting]
    n_aug = 10 if setting == "aug" else 0
    drawn = ["input"] if n_aug else []
    trials = list(range(10))
    assert res["protocol"]["variant"] == "released" and res["protocol"]["object_splits_used"] == "released"
    src, tgt = context(1), context(2, turned)
    assert any(len({tuple(f["test"]) for f in sp["modality_folds"].values()}) > 1 for sp in res["splits"])
    for r, (sp, rows) in enumerate(zip(res["splits"], res["rows"])):
        shared, novel = map(set, released_object_splits()[r])
        assert sp["object_fold"] == r and set(sp["shared"]) == shared and set(sp["novel"]) == novel
        train_trials, test_trials = sp["train_trials"], set(sp["test_trials"])
        assert len(train_trials) == 8 and len(test_trials) == 2
        # the harness's trial fold: one per modality; the split's own fields are the first's,
        # whose rows the file records
        assert list(sp["modality_folds"]) == res["modalities"] == ["audio", "force"]
        assert sp["modality_folds"]["audio"] == {"train": sp["train_trials"], "test": sp["test_trials"]}
        for m, fold in sp["modality_folds"].items():
            own = classifier_sets(src, tgt, Split.from_dict(sp), m, objects=res["objects"])
            assert (
                sorted(set(own["baseline1"].trial)) == fold["train"]
                and sorted(set(own["target_test"].trial)) == fold["test"]
            )

        rebuilt = repeat_sets(
            src,
            tgt,
            Split.from_dict(sp),
            "audio",
            objects=res["objects"],
            trials=trials,
            setting=setting,
            source=SOURCE,
            target=TARGET,
            params=ProtocolParams(repeats=2, **FAST),
            repeat=r,
        )
        for name, key in (("alignment_source", "align_source"), ("alignment_target", "align_target")):
            assert rows[name] == rebuilt[key].composition(res["objects"], drawn)
        for cond in ("baseline1", "baseline2"):
            assert rows["train"][cond] == rebuilt[cond].composition(res["objects"])

        # alignment data: every source object's 10 trials, augmented rows for the novel ones only
        align_s = rows["alignment_source"]["objects"]
        assert set(align_s) == set(OBJECTS)
        assert all(c == {"trials": trials, "augmented": n_aug if o in novel else 0} for o, c in align_s.items())
        align_t = rows["alignment_target"]["objects"]
        assert set(align_t) == shared and all(c == {"trials": trials, "augmented": n_aug} for c in align_t.values())
        # transfer: every source row of the novel objects that entered the alignment, 20 (aug) or 10 each
        for cond in ("tl", "kema", "kema_aligned"):
            tr = rows["train"][cond]
            assert tr["augmented_in"] == drawn and set(tr["objects"]) == novel
            for c in tr["objects"].values():
                assert c == {"trials": trials, "augmented": n_aug} and len(c["trials"]) + c["augmented"] == 10 + n_aug
        # baselines: the 8 training trials of each novel object, never augmented
        for cond in ("baseline1", "baseline2"):
            b = rows["train"][cond]
            assert b["augmented_in"] == [] and set(b["objects"]) == novel
            assert all(c == {"trials": train_trials, "augmented": 0} for c in b["objects"].values())
        # the test rows, and no target test trial in any alignment or training set
        assert set(rows["test"]["objects"]) == novel
        assert all(c["trials"] == sp["test_trials"] for c in rows["test"]["objects"].values())
        for target_set in (rows["alignment_target"], rows["train"]["baseline1"]):
            for o, c in target_set["objects"].items():
                assert o not in novel or not test_trials & set(c["trials"])


def test_equalized_variant_keeps_the_earlier_protocols_sets():
    params = ProtocolParams.for_variant("equalized", repeats=2, **FAST)
    res = project(context(1), context(2, turned), params, methods=["kema"], classifiers=["svm"])
    assert res["protocol"]["variant"] == "equalized" and res["protocol"]["object_splits_used"] == "seeded"
    for sp, rows in zip(res["splits"], res["rows"]):
        assert sp["object_fold"] is None
        # every source object augmented in the alignment data
        assert all(c["augmented"] == 10 for c in rows["alignment_source"]["objects"].values())
        # transfer: the 8 training trials, augmented in latent space; baselines augmented too
        tr = rows["train"]["kema"]
        assert tr["augmented_in"] == ["latent"]
        assert all(c == {"trials": sp["train_trials"], "augmented": 10} for c in tr["objects"].values())
        for cond in ("baseline1", "baseline2"):
            assert rows["train"][cond]["augmented_in"] == ["input"]
            assert all(c["augmented"] == 10 for c in rows["train"][cond]["objects"].values())


def test_released_splits_that_cannot_apply_fall_back_to_seeded_with_a_log_line():
    few = OBJECTS[:5]

    def subset(c):
        keep = np.isin(c.object, few)
        return ContextData({m: x[keep] for m, x in c.X.items()}, np.asarray(c.object)[keep], np.asarray(c.trial)[keep])

    lines = []
    res = project(
        subset(context(1)),
        subset(context(2, turned)),
        ProtocolParams(repeats=2, shared_objects=3, **FAST),
        modalities=["audio"],
        methods=["kema"],
        classifiers=["svm"],
        log=lines.append,
    )
    assert res["protocol"]["protocol.object_splits"] == "released" and res["protocol"]["object_splits_used"] == "seeded"
    assert all(s["object_fold"] is None and len(s["novel"]) == 2 for s in res["splits"])
    assert (
        sum(
            "the released splits cannot apply (the run's 5 objects are not the 15" in x and "seeded splits used" in x
            for x in lines
        )
        == 1
    )


@pytest.mark.parametrize("variant", ["released", "equalized"])
def test_no_augmentation_or_classifier_ever_sees_a_target_test_trial_of_a_novel_object(monkeypatch, variant):
    # feature 0 encodes where a row comes from: 1e5 * context + 100 * trial + object
    def tagged(ctx, seed, transform=None):
        c = context(seed, transform)
        code = 1e5 * ctx + 100 * c.trial + np.array([OBJECTS.index(o) for o in c.object])
        c.X = {m: np.column_stack([code, x]) for m, x in c.X.items()}
        return c

    src, tgt = tagged(0, 1), tagged(1, 2, turned)
    seen = []
    real = row_selection.augment

    def spy(X, y, n_extra, rng, ddof=0, labels=None):
        seen.append(np.asarray(X)[:, 0].copy())
        return real(X, y, n_extra, rng, ddof=ddof, labels=labels)

    monkeypatch.setattr(row_selection, "augment", spy)
    res = run_projection(
        src,
        tgt,
        source="metal-scissor_2-stirring-slow",
        target="plastic-spoon_2-stirring-slow",
        setting="aug",
        modalities=["audio"],
        methods=["kema"],
        classifiers=["svm"],
        params=ProtocolParams.for_variant(variant, repeats=3, **FAST),
    )
    # calls: two alignment sets per repeat, then three classifier sets (b1, b2, kema) per repeat
    # (under released the classifier sets pass through with nothing to draw)
    assert len(seen) == 3 * (2 + 3)
    for r, s in enumerate(res["splits"]):
        forbidden = {1e5 + 100 * t + OBJECTS.index(o) for o in s["novel"] for t in s["test_trials"]}
        for codes in [seen[2 * r], seen[2 * r + 1], *seen[6 + 3 * r : 9 + 3 * r]]:
            assert not forbidden & set(codes.tolist())
        # the target's alignment data hold its shared objects only
        target_align = {c for c in seen[2 * r + 1].tolist() if c >= 1e5}
        assert {OBJECTS[int(c) % 100] for c in target_align} == set(s["shared"])
        # the classifiers' rows: 8 trials per novel object for the baselines; the transfer
        # classifier's 20 (every alignment row of the novel objects) or 8 (training trials)
        assert [len(x) for x in seen[6 + 3 * r : 9 + 3 * r]] == [40, 40, 100 if variant == "released" else 40]


def test_classifying_cached_latents_equals_the_whole_projection(tmp_path, result):
    """Alignment and classification as two jobs, through the latent file, give the same result."""
    from tooltransfer.evaluation.latent import Latents
    from tooltransfer.io.results import read_npz, write_npz

    src, tgt = context(1), context(2, turned)
    params = ProtocolParams(repeats=2, **FAST)
    lat = align_projection(
        src,
        tgt,
        source=SOURCE,
        target=TARGET,
        setting="aug",
        modalities=["audio", "force"],
        methods=["tl", "kema"],
        params=params,
    )
    # per method, repeat and modality: 20 rows per novel object (10 trials + 10 drawn), 2 test trials each
    assert {k: len(v[0]) for k, v in lat.train.items()} == {
        (m, r, mo): 100 for m in ("tl", "kema") for r in range(2) for mo in ("audio", "force")
    }
    assert all(len(x) == 10 for x in lat.test.values()) and len(lat.test) == 3 * 2 * 2
    write_npz(tmp_path / "l.npz", **lat.to_arrays())
    back = Latents.from_arrays(read_npz(tmp_path / "l.npz"))
    res = classify_projection(src, tgt, back, classifiers=["mlp", "svm"], params=params)
    assert json.loads(json.dumps(res)) == result


def test_every_fusion_rule_gets_its_records(result):
    src, tgt = context(1), context(2, turned)
    lat = align_projection(
        src,
        tgt,
        source=SOURCE,
        target=TARGET,
        setting="aug",
        modalities=["audio"],
        methods=["kema"],
        params=ProtocolParams(repeats=2, **FAST),
    )
    res = classify_projection(
        src,
        tgt,
        lat,
        classifiers=["svm"],
        params=ProtocolParams(repeats=2, **FAST),
        fusion=["train_accuracy", "uniform", "test_accuracy"],
    )
    assert res["fusion"] == ["train_accuracy", "uniform", "test_accuracy"]
    by = {}
    for r in res["records"]:
        by.setdefault(r["modality"], []).append(r)
    assert set(by) == {"audio", "fused", "fused:uniform", "fused:test_accuracy"}
    assert {r["fusion"] for r in by["fused:uniform"]} == {"uniform"} and "fusion" not in by["audio"][0]
    # one modality: training-accuracy and uniform fusion are that modality's own prediction
    own = {(r["repeat"], r["condition"]): r["accuracy"] for r in by["audio"]}
    for name in ("fused", "fused:uniform"):
        assert {(r["repeat"], r["condition"]): r["accuracy"] for r in by[name]} == own
    with pytest.raises(ValueError, match="must hold 'train_accuracy'"):
        classify_projection(
            src, tgt, lat, classifiers=["svm"], params=ProtocolParams(repeats=2, **FAST), fusion=["uniform"]
        )


def test_the_curve_aligns_with_the_first_shared_objects_only():
    src, tgt = context(1), context(2, turned)
    params = ProtocolParams(repeats=2, **FAST)
    full = align_projection(
        src, tgt, source=SOURCE, target=TARGET, setting="noaug", modalities=["audio"], methods=["kema"], params=params
    )
    lat = align_projection(
        src,
        tgt,
        source=SOURCE,
        target=TARGET,
        setting="noaug",
        modalities=["audio"],
        methods=["kema"],
        params=params,
        n_shared=3,
    )
    assert lat.meta["n_shared"] == 3 and full.meta["n_shared"] == 10
    for a, b, rows in zip(full.meta["splits"], lat.meta["splits"], lat.meta["alignment_rows"]):
        assert b["shared"] == a["shared"][:3] and b["novel"] == a["novel"] and b["test_trials"] == a["test_trials"]
        assert set(rows["alignment_target"]["objects"]) == set(a["shared"][:3])
        assert set(rows["alignment_source"]["objects"]) == set(OBJECTS)  # the source keeps every object
    res = classify_projection(src, tgt, lat, classifiers=["svm"], params=params)
    assert res["n_shared"] == 3 and res["splits"][0]["shared"] == full.meta["splits"][0]["shared"][:3]
    with pytest.raises(ValueError, match="n_shared: 11 is not between 1 and protocol.shared_objects = 10"):
        align_projection(
            src,
            tgt,
            source=SOURCE,
            target=TARGET,
            setting="noaug",
            modalities=["audio"],
            methods=["kema"],
            params=params,
            n_shared=11,
        )


def test_recognition_and_all_behaviors_fusion():
    params = ProtocolParams(**FAST)
    a = recognize_context(context(1, noise=0.1), modalities=["audio", "force"], params=params, context="a_2-x")
    b = recognize_context(context(2, noise=1.5), modalities=["audio", "force"], params=params, context="b_2-x")
    assert len([r for r in a["records"] if r["modality"] == "fused"]) == 5
    assert a["accuracy"] > 0.9 and b["accuracy"] < a["accuracy"]
    both = fuse_contexts([a["folds"], b["folds"]], list(OBJECTS))
    assert both["accuracy"] >= b["accuracy"]
    assert len(both["records"]) == 5
