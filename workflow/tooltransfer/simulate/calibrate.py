"""Developer tool: Table-I-like recognition accuracies (and zero-shot transfer) on simulated data.

Simulates recordings in memory (no files), computes the paper's features with
:mod:`tooltransfer.features`, and runs the Table I protocol per context: 15 objects, 5-fold
cross-validation over the 10 trials (8 train / 2 test per object), training folds augmented
(10 extra trials per object), inputs standardised with training statistics, one MLP per
modality, modalities fused by their classifiers' training accuracies. The bottom row fuses
all behaviors × modalities of a tool. Run ``python -m tooltransfer.simulate.calibrate``.
"""

from __future__ import annotations

import argparse
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd

from tooltransfer import layout

ALL_BEHAVIORS = "All behaviors"


def context_features(tool: str, behavior: str, seed: int = 0, length_scale: float = 0.15,
                     n_trials: int = 10, variability: float = 1.0) -> dict:
    """Features of one simulated context: ``{"X": {modality: (n, D)}, "y": (n,), "trial": (n,)}``."""
    from tooltransfer import features
    from tooltransfer.simulate import simulate_recording

    X = {m: [] for m in layout.MODALITIES}
    y, trials = [], []
    for oi, obj in enumerate(layout.OBJECTS):
        for trial in range(n_trials):
            rec = simulate_recording(tool, behavior, obj, trial, seed, length_scale, variability)
            X["audio"].append(features.audio_features(rec["audio"].astype(np.float32), rec["sr"]))
            X["effort"].append(features.effort_features(rec["joint_states"]["effort"]))
            X["force"].append(features.force_features(rec["wrench"]["force"]))
            y.append(oi)
            trials.append(trial)
    return {"X": {m: np.vstack(v) for m, v in X.items()}, "y": np.array(y), "trial": np.array(trials)}


def _mlp(seed: int, hidden=(100,), max_iter: int = 500, lr: float = 1e-4):
    from sklearn.neural_network import MLPClassifier

    return MLPClassifier(hidden_layer_sizes=hidden, max_iter=max_iter, learning_rate_init=lr,
                         random_state=seed)


def _fit_predict(X_train, y_train, X_test, seed, n_aug, clf_params):
    """Standardise with training statistics, fit, return (test probabilities, train accuracy)."""
    from sklearn.exceptions import ConvergenceWarning

    from tooltransfer.augment import augment

    if n_aug:
        X_train, y_train = augment(X_train, y_train, n_aug, np.random.default_rng(seed))
    mu, sd = X_train.mean(axis=0), X_train.std(axis=0)
    sd[sd == 0] = 1.0
    clf = _mlp(seed, **clf_params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        clf.fit((X_train - mu) / sd, y_train)
    proba = np.zeros((X_test.shape[0], len(layout.OBJECTS)))
    proba[:, clf.classes_] = clf.predict_proba((X_test - mu) / sd)
    return proba, float(clf.score((X_train - mu) / sd, y_train))


def fuse(probas, weights) -> np.ndarray:
    """Argmax of probabilities weighted by training accuracy (uniform if every weight is 0)."""
    w = np.asarray(weights, dtype=float)
    if not (w > 0).any():
        w = np.ones_like(w)
    return np.argmax(sum(wi * p for wi, p in zip(w, probas) if wi > 0), axis=1)


def folds(n_trials: int = 10, n_folds: int = 5) -> list[np.ndarray]:
    """Test trials of each fold: consecutive pairs 0-1, 2-3, … (each trial tested once)."""
    return np.array_split(np.arange(n_trials), n_folds)


def _context_cv(args) -> dict:
    tool, behavior, seed, length_scale, n_trials, n_folds, n_aug, variability, clf_params = args
    data = context_features(tool, behavior, seed, length_scale, n_trials, variability)
    out = {"tool": tool, "behavior": behavior, "y": data["y"], "trial": data["trial"], "folds": []}
    for k, test_trials in enumerate(folds(n_trials, n_folds)):
        test = np.isin(data["trial"], test_trials)
        fold = {"test": test, "proba": {}, "train_acc": {}}
        for m in layout.MODALITIES:
            X = data["X"][m]
            p, acc = _fit_predict(X[~test], data["y"][~test], X[test], seed * 1000 + k, n_aug, clf_params)
            fold["proba"][m], fold["train_acc"][m] = p, acc
        out["folds"].append(fold)
    return out


def _map(fn, jobs, n_jobs):
    if n_jobs == 1:
        return [fn(j) for j in jobs]
    with ProcessPoolExecutor(max_workers=n_jobs) as ex:
        return list(ex.map(fn, jobs))


def table1_quick(tools=layout.TOOLS, behaviors=layout.INTERACTIVE_BEHAVIORS, seed: int = 0,
                 length_scale: float = 0.15, n_trials: int = 10, n_folds: int = 5, n_aug: int = 10,
                 variability: float = 1.0, n_jobs: int = 2, per_modality: bool = False,
                 **clf_params) -> pd.DataFrame:
    """Recognition accuracy (%) per behavior (rows, plus "All behaviors") and tool (columns).

    With ``per_modality`` the rows are (behavior, modality) pairs instead, "fused" included.
    """
    jobs = [(t, b, seed, length_scale, n_trials, n_folds, n_aug, variability, clf_params)
            for t in tools for b in behaviors]
    results = _map(_context_cv, jobs, n_jobs)
    rows = {}
    by_tool: dict[str, list] = {t: [] for t in tools}
    for r in results:
        by_tool[r["tool"]].append(r)
        accs = {m: [] for m in (*layout.MODALITIES, "fused")}
        for fold in r["folds"]:
            yt = r["y"][fold["test"]]
            for m in layout.MODALITIES:
                accs[m].append(np.mean(fold["proba"][m].argmax(axis=1) == yt))
            pred = fuse([fold["proba"][m] for m in layout.MODALITIES],
                        [fold["train_acc"][m] for m in layout.MODALITIES])
            accs["fused"].append(np.mean(pred == yt))
        for m, a in accs.items():
            rows[(r["behavior"], m, r["tool"])] = 100 * float(np.mean(a))
    for tool, rs in by_tool.items():
        accs = []
        for k in range(n_folds):
            yt = rs[0]["y"][rs[0]["folds"][k]["test"]]
            probas = [r["folds"][k]["proba"][m] for r in rs for m in layout.MODALITIES]
            weights = [r["folds"][k]["train_acc"][m] for r in rs for m in layout.MODALITIES]
            accs.append(np.mean(fuse(probas, weights) == yt))
        rows[(ALL_BEHAVIORS, "fused", tool)] = 100 * float(np.mean(accs))
    s = pd.Series(rows)
    s.index.names = ["behavior", "modality", "tool"]
    table = s.unstack("tool")[list(tools)]
    order = [*behaviors, ALL_BEHAVIORS]
    table = table.reindex(sorted(table.index, key=lambda i: (order.index(i[0]),
                                 (*layout.MODALITIES, "fused").index(i[1]))))
    if per_modality:
        return table
    return table.xs("fused", level="modality")


def _transfer_job(args) -> list[dict]:
    pairs, seed, length_scale, n_trials, n_folds, variability, clf_params = args
    cache: dict = {}

    def get(ctx):
        if ctx not in cache:
            cache[ctx] = context_features(*layout.split_context(ctx), seed, length_scale, n_trials, variability)
        return cache[ctx]

    rows = []
    for src, tgt in pairs:
        a, b = get(src), get(tgt)
        for m in layout.MODALITIES:
            within, own, train_stats = [], [], []
            for k, test_trials in enumerate(folds(n_trials, n_folds)):
                test_a, test_b = np.isin(a["trial"], test_trials), np.isin(b["trial"], test_trials)
                Xa, Xb = a["X"][m], b["X"][m]
                p, _ = _fit_predict(Xa[~test_a], a["y"][~test_a], Xa[test_a], seed + k, 0, clf_params)
                within.append(np.mean(p.argmax(1) == a["y"][test_a]))
                # zero-shot: the source's classifier on the target's test trials
                p, _ = _fit_predict(Xa[~test_a], a["y"][~test_a], Xb[test_b], seed + k, 0, clf_params)
                train_stats.append(np.mean(p.argmax(1) == b["y"][test_b]))
                za = (Xa - Xa.mean(0)) / np.where(Xa.std(0) > 0, Xa.std(0), 1)
                zb = (Xb - Xb.mean(0)) / np.where(Xb.std(0) > 0, Xb.std(0), 1)
                p, _ = _fit_predict(za[~test_a], a["y"][~test_a], zb[test_b], seed + k, 0, clf_params)
                own.append(np.mean(p.argmax(1) == b["y"][test_b]))
            rows.append({"source": src, "target": tgt, "task": layout.projection_task(src, tgt),
                         "modality": m, "within_source": 100 * np.mean(within),
                         "zero_shot_train_stats": 100 * np.mean(train_stats),
                         "zero_shot_own_stats": 100 * np.mean(own)})
    return rows


def transfer_quick(pairs, seed: int = 0, length_scale: float = 0.15, n_trials: int = 10,
                   n_folds: int = 5, variability: float = 1.0, n_jobs: int = 2,
                   **clf_params) -> pd.DataFrame:
    """Zero-shot accuracy (%) of a source context's classifier on a target context, per modality.

    Two standardisations: the source's training statistics, and each context's own.
    """
    pairs = list(pairs)
    chunks = [pairs[i::n_jobs] for i in range(n_jobs)] if n_jobs > 1 else [pairs]
    jobs = [(c, seed, length_scale, n_trials, n_folds, variability, clf_params) for c in chunks if c]
    return pd.DataFrame([row for rows in _map(_transfer_job, jobs, n_jobs) for row in rows])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tools", nargs="*", default=list(layout.TOOLS))
    ap.add_argument("--behaviors", nargs="*", default=list(layout.INTERACTIVE_BEHAVIORS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--length-scale", type=float, default=0.15)
    ap.add_argument("--variability", type=float, default=1.0)
    ap.add_argument("--n-aug", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--per-modality", action="store_true")
    ap.add_argument("--transfer", action="store_true", help="also a zero-shot transfer check")
    a = ap.parse_args(argv)
    pd.set_option("display.width", 200)
    t = table1_quick(a.tools, a.behaviors, a.seed, a.length_scale, n_aug=a.n_aug,
                     variability=a.variability, n_jobs=a.jobs, per_modality=a.per_modality)
    print(t.round(1).to_string())
    if a.transfer:
        b0 = a.behaviors[0]
        pairs = [(layout.context_id(s, b0), layout.context_id(d, b0)) for s in a.tools for d in a.tools if s != d][:6]
        t0 = a.tools[0]
        pairs += [(layout.context_id(t0, s), layout.context_id(t0, d)) for s in a.behaviors
                  for d in a.behaviors if s != d][:6]
        tr = transfer_quick(pairs, a.seed, a.length_scale, variability=a.variability, n_jobs=a.jobs)
        print(tr.groupby(["task", "modality"])[["within_source", "zero_shot_train_stats",
                                                 "zero_shot_own_stats"]].mean().round(1).to_string())


if __name__ == "__main__":
    main()
