"""Steps of workflow/rules/features.smk: a context's features, computed from its raw recordings or
imported from a discretized pickle."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import arithmetic, vocabulary


def featurize(
    *,
    raw,
    features,
    root,
    tool,
    behavior,
    objects,
    modalities,
    recipe,
    min_seconds=0.0,
    arithmetic_mode=None,
    content=None,
    log,
):
    """Discretized features of one context from its raw recordings under ``root`` (none shorter than
    ``min_seconds``), written to ``features``. ``raw``: the context's files as the DAG sees them;
    ``arithmetic_mode``: the run's (a rerun trigger; the file records the arithmetic it was made in);
    ``content``: the recordings' content digest (a rerun trigger).

    Features with nothing to learn (a constant modality, one recording twice) are refused.
    """
    from ..features import featurize_trials
    from ..io.raw import scan_context
    from ..io.store import save_context
    from ..validate import check_features

    t0 = time.perf_counter()
    trials = scan_context(root, tool, behavior, objects)
    feats = featurize_trials(trials, modalities, recipe, min_seconds)
    check_features(feats["X"], feats["object"], feats["trial"], f"{Path(root) / f'ur5_{tool}'}/…/{behavior}")
    save_context(features, feats["X"], feats["object"], feats["trial"], meta=arithmetic.record())
    dims = {m: x.shape[1] for m, x in feats["X"].items()}
    log.info(f"{tool} {behavior}: {len(trials)} trials -> {dims} in {time.perf_counter() - t0:.1f} s")


def import_features(*, pickle, features, contexts, objects, modalities, folds, log, sha256=None, fingerprint=None):
    """Per-context feature files (``features``, one per context) from a released (or compatible)
    discretized pickle (copied, not computed: they record no arithmetic).

    The data are checked as planning checks a local pickle (a downloaded one is first seen here,
    and verified against its ``sha256``); ``fingerprint``: the pickle's content sha256 as
    planning saw it (a rerun trigger only).
    """
    from ..io.store import load_discretized, save_context
    from ..validate import check_data

    if sha256:
        from ..download import verify

        verify(pickle, sha256)
    data = load_discretized(pickle)
    check_data(data, contexts, objects, modalities, [], folds, str(pickle))
    for context, out in zip(contexts, features):
        cd = data[vocabulary.split_context(context)]
        keep = np.isin(cd.object, objects)
        X = {m: cd.X[m][keep] for m in modalities if m in cd.X}
        save_context(out, X, cd.object[keep], cd.trial[keep])
        log.info(f"{context}: {int(keep.sum())} rows, {', '.join(f'{m} D={x.shape[1]}' for m, x in X.items())}")
