"""The evaluation protocol on synthetic contexts with known structure."""

import numpy as np
import pytest

from tooltransfer import protocol
from tooltransfer.io.store import ContextData
from tooltransfer.layout import OBJECTS
from tooltransfer.protocol import ProtocolParams, fuse_contexts, recognize_context, run_projection

FAST = dict(
    tl=dict(hidden=(64, 32), latent_dim=16, epochs=30, lr=1e-3, batch_size=32, device="cpu", precision="fp32",
            log_every=10),
    kema={}, mlp=dict(mlp_epochs=150, mlp_lr=1e-2), svm={},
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
    return ContextData({"audio": X, "force": np.column_stack([X, X[:, 0] * X[:, 1] / 10])},
                       [o for o, _ in rows], [t for _, t in rows])


def turned(X):
    """The target context: the source's sensor space turned by 90 degrees, scaled and shifted."""
    return 1.5 * X @ TURN.T + 20.0


@pytest.fixture(scope="module")
def result():
    src, tgt = context(1), context(2, turned)
    params = ProtocolParams(repeats=2, **FAST)
    return run_projection(src, tgt, source="metal-scissor_2-stirring-slow", target="plastic-spoon_2-stirring-slow",
                          setting="aug", modalities=["audio", "force"], methods=["tl", "kema"],
                          classifiers=["mlp", "svm"], params=params)


def fused(result, classifier, condition):
    return np.mean([r["accuracy"] for r in result["records"]
                    if r["classifier"] == classifier and r["condition"] == condition and r["modality"] == "fused"])


def test_every_record_is_there_once(result):
    keys = [(r["repeat"], r["classifier"], r["condition"], r["modality"]) for r in result["records"]]
    assert len(keys) == len(set(keys)) == 2 * 2 * 4 * 3
    assert result["task"] == "cross_tool" and len(result["splits"]) == 2
    for s in result["splits"]:
        assert len(s["shared"]) == 10 and len(s["novel"]) == 5 and len(s["test_trials"]) == 2


def test_known_answers_on_a_rotated_target(result):
    # the target is the source turned, scaled and shifted: its own classifier is perfect, the
    # source's raw classifier is at chance (zero-shot), and TL alignment on the shared objects
    # recovers part of the novel ones
    assert fused(result, "mlp", "baseline1") == 1.0
    assert fused(result, "mlp", "baseline2") <= 0.3
    assert fused(result, "mlp", "tl") >= fused(result, "mlp", "baseline2") + 0.15
    for r in result["records"]:
        assert 0.0 <= r["accuracy"] <= 1.0


def test_runs_are_deterministic(result):
    src, tgt = context(1), context(2, turned)
    again = run_projection(src, tgt, source="metal-scissor_2-stirring-slow", target="plastic-spoon_2-stirring-slow",
                           setting="aug", modalities=["audio", "force"], methods=["tl", "kema"],
                           classifiers=["mlp", "svm"], params=ProtocolParams(repeats=2, **FAST))
    assert again == result


def test_no_augmentation_or_classifier_ever_sees_a_target_test_trial_of_a_novel_object(monkeypatch):
    # feature 0 encodes where a row comes from: 1e5 * context + 100 * trial + object
    def tagged(ctx, seed, transform=None):
        c = context(seed, transform)
        code = (1e5 * ctx + 100 * c.trial + np.array([OBJECTS.index(o) for o in c.object]))
        c.X = {m: np.column_stack([code, x]) for m, x in c.X.items()}
        return c

    src, tgt = tagged(0, 1), tagged(1, 2, turned)
    seen = []
    real = protocol.augment

    def spy(X, y, n_extra, rng, ddof=0):
        seen.append(np.asarray(X)[:, 0].copy())
        return real(X, y, n_extra, rng, ddof=ddof)

    monkeypatch.setattr(protocol, "augment", spy)
    res = run_projection(src, tgt, source="metal-scissor_2-stirring-slow", target="plastic-spoon_2-stirring-slow",
                         setting="aug", modalities=["audio"], methods=["kema"], classifiers=["svm"],
                         params=ProtocolParams(repeats=3, **FAST))
    # calls: two alignment sets per repeat, then three classifier sets (b1, b2, kema) per repeat
    assert len(seen) == 3 * (2 + 3)
    for r, s in enumerate(res["splits"]):
        forbidden = {1e5 + 100 * t + OBJECTS.index(o) for o in s["novel"] for t in s["test_trials"]}
        for codes in [seen[2 * r], seen[2 * r + 1], *seen[6 + 3 * r: 9 + 3 * r]]:
            assert not forbidden & set(codes.tolist())
        # the target's alignment data hold its shared objects only
        target_align = {c for c in seen[2 * r + 1].tolist() if c >= 1e5}
        assert {OBJECTS[int(c) % 100] for c in target_align} == set(s["shared"])


def test_recognition_and_all_behaviors_fusion():
    params = ProtocolParams(**FAST)
    a = recognize_context(context(1, noise=0.1), modalities=["audio", "force"], params=params, context="a_2-x")
    b = recognize_context(context(2, noise=1.5), modalities=["audio", "force"], params=params, context="b_2-x")
    assert len([r for r in a["records"] if r["modality"] == "fused"]) == 5
    assert a["accuracy"] > 0.9 and b["accuracy"] < a["accuracy"]
    both = fuse_contexts([a["folds"], b["folds"]], list(OBJECTS))
    assert both["accuracy"] >= b["accuracy"]
    assert len(both["records"]) == 5
