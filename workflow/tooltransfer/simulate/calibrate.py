"""Developer tool: Table-I-like recognition accuracies (and zero-shot transfer) on simulated data.

Simulates recordings in memory (no files), computes the paper's features with
:mod:`tooltransfer.features`, and runs the project's own Table I code
(:func:`tooltransfer.protocol.recognize_context`, :func:`~tooltransfer.protocol.fuse_contexts`):
15 objects, 5-fold cross-validation over the 10 trials (8 train / 2 test per object), training
folds augmented, inputs standardised with training statistics, one MLP per modality, fused by
training accuracy; the bottom row fuses all behaviors × modalities of a tool.
Run ``python -m tooltransfer.simulate.calibrate --help``.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd

from tooltransfer import vocabulary

ALL_BEHAVIORS = "All behaviors"


def context_data(tool: str, behavior: str, seed: int = 0, length_scale: float = 0.15,
                 n_trials: int = 10, variability: float = 1.0, objects=vocabulary.OBJECTS):
    """Features of one simulated context as a :class:`tooltransfer.io.store.ContextData`."""
    from tooltransfer import features
    from tooltransfer.io.store import ContextData
    from tooltransfer.simulate import simulate_recording

    X = {m: [] for m in vocabulary.MODALITIES}
    names, trials = [], []
    for obj in objects:
        for trial in range(n_trials):
            rec = simulate_recording(tool, behavior, obj, trial, seed, length_scale, variability)
            X["audio"].append(features.audio_features(rec["audio"].astype(np.float32), rec["sr"]))
            X["effort"].append(features.effort_features(rec["joint_states"]["effort"]))
            X["force"].append(features.force_features(rec["wrench"]["force"]))
            names.append(obj)
            trials.append(trial)
    return ContextData({m: np.vstack(v) for m, v in X.items()}, np.array(names), np.array(trials))


def _context_job(args):
    return (args[0], args[1]), context_data(*args)


def simulate_contexts(contexts, seed: int = 0, length_scale: float = 0.15, n_trials: int = 10,
                      variability: float = 1.0, n_jobs: int = 2) -> dict:
    """``{(tool, behavior): ContextData}`` for each (tool, behavior) in ``contexts``."""
    jobs = [(t, b, seed, length_scale, n_trials, variability) for t, b in contexts]
    if n_jobs == 1:
        return dict(map(_context_job, jobs))
    with ProcessPoolExecutor(max_workers=n_jobs) as ex:
        return dict(ex.map(_context_job, jobs))


def table1_quick(tools=vocabulary.TOOLS, behaviors=vocabulary.INTERACTIVE_BEHAVIORS, seed: int = 0,
                 length_scale: float = 0.15, n_trials: int = 10, variability: float = 1.0,
                 n_jobs: int = 2, per_modality: bool = False, data: dict | None = None,
                 device="cpu") -> pd.DataFrame:
    """Recognition accuracy (%) per behavior (rows, then "All behaviors") and tool (columns).

    With ``per_modality`` the rows are (behavior, modality) pairs, "fused" included. ``data``
    reuses features from :func:`simulate_contexts`.
    """
    from tooltransfer.protocol import ProtocolParams, fuse_contexts, recognize_context

    if data is None:
        data = simulate_contexts([(t, b) for t in tools for b in behaviors], seed, length_scale,
                                 n_trials, variability, n_jobs)
    params = ProtocolParams(seed=seed)
    rows = {}
    for tool in tools:
        folds = []
        for b in behaviors:
            r = recognize_context(data[(tool, b)], modalities=vocabulary.MODALITIES, params=params,
                                  context=vocabulary.context_id(tool, b), device=device)
            for m in (*vocabulary.MODALITIES, "fused"):
                rows[(b, m, tool)] = 100 * float(np.mean([x["accuracy"] for x in r["records"] if x["modality"] == m]))
            folds.append(r["folds"])
        rows[(ALL_BEHAVIORS, "fused", tool)] = 100 * fuse_contexts(folds, r["objects"])["accuracy"]
    s = pd.Series(rows)
    s.index.names = ["behavior", "modality", "tool"]
    table = s.unstack("tool")[list(tools)]
    order, mods = [*behaviors, ALL_BEHAVIORS], (*vocabulary.MODALITIES, "fused")
    table = table.reindex(sorted(table.index, key=lambda i: (order.index(i[0]), mods.index(i[1]))))
    return table if per_modality else table.xs("fused", level="modality")


def _zscore(X):
    sd = X.std(axis=0)
    return (X - X.mean(axis=0)) / np.where(sd > 0, sd, 1.0)


def transfer_quick(data: dict, pairs, seed: int = 0, n_folds: int = 5, device="cpu") -> pd.DataFrame:
    """Zero-shot accuracy (%) of a source context's MLP on a target context, per modality.

    For each fold the MLP is trained on the source's training trials and tested on the
    target's test trials (the paper's baseline 2), with inputs standardised either by the
    source's training statistics ("zero_shot") or each context by its own ("zero_shot_own");
    "within_target" is the target's own classifier on the same test trials (baseline 1).
    ``pairs`` are ((tool, behavior), (tool, behavior)) keys of ``data``.
    """
    from tooltransfer import classify
    from tooltransfer.splits import trial_folds

    rows = []
    for src, tgt in pairs:
        a, b = data[src], data[tgt]
        ya = np.array([vocabulary.OBJECTS.index(o) for o in a.object])
        yb = np.array([vocabulary.OBJECTS.index(o) for o in b.object])
        folds = trial_folds(a.trial, n_folds)
        for m in vocabulary.MODALITIES:
            train_sets, tests, kinds = [], [], []
            for f, test_trials in enumerate(folds):
                ta, tb = np.isin(a.trial, test_trials), np.isin(b.trial, test_trials)
                za, zb = _zscore(a.X[m]), _zscore(b.X[m])
                for kind, (Xtr, ytr, Xte) in {
                    "within_target": (b.X[m][~tb], yb[~tb], b.X[m][tb]),
                    "zero_shot": (a.X[m][~ta], ya[~ta], b.X[m][tb]),
                    "zero_shot_own": (za[~ta], ya[~ta], zb[tb]),
                }.items():
                    train_sets.append((Xtr, ytr))
                    tests.append((Xte, yb[tb]))
                    kinds.append(kind)
            preds = classify.fit_predict("mlp", train_sets, [t[0] for t in tests],
                                         [seed * 7919 + i for i in range(len(kinds))], device=device)
            acc = {k: [] for k in dict.fromkeys(kinds)}
            for k, p, (_, y) in zip(kinds, preds, tests):
                acc[k].append(np.mean(p.predict() == y))
            rows.append({"source": vocabulary.context_id(*src), "target": vocabulary.context_id(*tgt),
                         "task": vocabulary.projection_task(vocabulary.context_id(*src), vocabulary.context_id(*tgt)),
                         "modality": m, **{k: 100 * float(np.mean(v)) for k, v in acc.items()}})
    return pd.DataFrame(rows)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tools", nargs="*", default=list(vocabulary.TOOLS))
    ap.add_argument("--behaviors", nargs="*", default=list(vocabulary.INTERACTIVE_BEHAVIORS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--length-scale", type=float, default=0.15)
    ap.add_argument("--variability", type=float, default=1.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--per-modality", action="store_true")
    ap.add_argument("--transfer", type=int, default=0, metavar="N",
                    help="also zero-shot transfer on N random cross-tool and N cross-behavior pairs")
    a = ap.parse_args(argv)
    pd.set_option("display.width", 200)
    data = simulate_contexts([(t, b) for t in a.tools for b in a.behaviors], a.seed, a.length_scale,
                             variability=a.variability, n_jobs=a.jobs)
    table = table1_quick(a.tools, a.behaviors, a.seed, per_modality=a.per_modality, data=data)
    print(table.round(1).to_string())
    if a.transfer:
        keys = list(data)
        rng = np.random.default_rng(a.seed)
        pairs = []
        for task in ("cross_tool", "cross_behavior"):
            cand = [(s, t) for s in keys for t in keys
                    if s != t and vocabulary.projection_task(vocabulary.context_id(*s), vocabulary.context_id(*t)) == task]
            pairs += [cand[i] for i in rng.permutation(len(cand))[: a.transfer]]
        tr = transfer_quick(data, pairs, a.seed)
        cols = ["within_target", "zero_shot", "zero_shot_own"]
        print(tr.groupby(["task", "modality"])[cols].mean().round(1).to_string())


if __name__ == "__main__":
    main()
