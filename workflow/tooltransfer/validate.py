"""Checks of the data a run will use, made before any job trains (docs/troubleshooting.md).

Planning knows, per context, each object's trials and each modality's feature dimension
(from a features pickle, a raw folder's listing, or the simulator's config and the features
recipe); :func:`check_grid` refuses what the protocol cannot run on. :func:`check_features`
refuses features with nothing to learn from (constant, or one recording twice); it runs on a
features pickle while planning and on every featurize job's output. Each raises with one line
naming the file or config key.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import vocabulary
from .errors import ConfigError

#: fewest novel objects a projection can have: its transfer classifiers need two classes
MIN_NOVEL_OBJECTS = 2
#: features beyond this magnitude are no sensor's (the released ones: log-mel dB within
#: ±100, currents in A, forces of tens of N); squared in a distance they would overflow
MAX_FEATURE_MAGNITUDE = 1e6


@dataclass(frozen=True)
class ContextShape:
    """What planning knows of one context: each object's trials, each modality's dimension D."""

    trials: dict  # object -> frozenset of trial numbers
    dims: dict  # modality -> D


def _first_other(shapes: dict, context: str, has) -> str:
    return next((c for c in shapes if c != context and has(shapes[c])), "another context")


def check_grid(shapes: dict, *, objects, projections, folds: int, where: str) -> None:
    """Refuse a grid the protocol cannot run on; ``where`` names the data (a file or a key).

    ``shapes`` maps each context used to its :class:`ContextShape`; ``objects`` are the
    objects used, ``projections`` the (source, target) pairs to run and ``folds`` the trial
    folds (``protocol.folds``).
    """
    for context, shape in shapes.items():
        for obj in objects:
            if obj not in shape.trials:
                other = _first_other(shapes, context, lambda s, o=obj: o in s.trials)
                raise ConfigError(
                    f"{where}: {context} has no object {obj!r}, which {other} has; every context "
                    "needs the same objects (choose them with contexts.objects)"
                )
        counts = {o: shape.trials[o] for o in objects}
        ref = objects[0]
        for obj, trials in counts.items():
            if trials != counts[ref]:
                from .io.raw import format_trials

                mine, theirs = (
                    (f"{len(trials)} trials", len(counts[ref]))
                    if len(trials) != len(counts[ref])
                    else (f"trials {format_trials(trials)}", format_trials(counts[ref]))
                )
                raise ConfigError(
                    f"{where}: {context}: {obj!r} has {mine} but {ref!r} has {theirs}; every "
                    "object of a context needs the same trials"
                )
    check_modalities(shapes, projections, where)
    _check_folds(shapes, objects, projections, folds, where)


def check_modalities(shapes: dict, projections, where: str) -> None:
    """Every context holds the same modalities; the two contexts of a projection, one D each."""
    first: dict = {}  # modality -> the first context holding it
    for context, shape in shapes.items():
        for m in shape.dims:
            first.setdefault(m, context)
    for context, shape in shapes.items():
        for m, holder in first.items():
            if m not in shape.dims:
                raise ConfigError(
                    f"{where}: {context} has no {m} features, which {holder} has; Table I and "
                    "the transfers would mix contexts with different modalities (choose them with "
                    "contexts.modalities)"
                )
    for source, target in projections:
        for m, d in shapes[source].dims.items():
            if shapes[target].dims[m] != d:
                raise ConfigError(
                    f"{where}: {m} features have D = {d} in {source} but D = "
                    f"{shapes[target].dims[m]} in {target}, and the projection {source} -> {target} "
                    "aligns them: it needs one D"
                )


def _check_folds(shapes: dict, objects, projections, folds: int, where: str) -> None:
    def trials(context):
        return frozenset.intersection(*(shapes[context].trials[o] for o in objects))

    for context in shapes:
        if folds > len(trials(context)):
            raise ConfigError(
                f"protocol.folds = {folds} exceeds the {len(trials(context))} trials of {context} ({where})"
            )
    for source, target in projections:
        common = trials(source) & trials(target)
        if folds > len(common):
            raise ConfigError(
                f"protocol.folds = {folds} exceeds the {len(common)} trials that {source} and {target} share ({where})"
            )


def check_novel_objects(n_objects: int, n_shared: int, where: str) -> None:
    """``protocol.shared_objects`` must leave at least :data:`MIN_NOVEL_OBJECTS` novel objects."""
    if n_objects - n_shared < MIN_NOVEL_OBJECTS:
        raise ConfigError(
            f"protocol.shared_objects = {n_shared} must leave at least {MIN_NOVEL_OBJECTS} of the {n_objects} "
            f"objects used ({where}) novel: the transfer classifiers need {MIN_NOVEL_OBJECTS} classes"
        )


def check_features(X: dict, objects, trials, where: str) -> None:
    """Refuse features with nothing to learn: a modality whose rows are all identical, or two
    rows (object, trial) identical in every modality (one recording counted twice); and values
    beyond :data:`MAX_FEATURE_MAGNITUDE` (no sensor's)."""
    n = len(objects)
    for m, x in X.items():
        big = np.flatnonzero((np.abs(x) > MAX_FEATURE_MAGNITUDE).any(axis=1)) if x.size else []
        if len(big):
            i = int(big[0])
            raise ConfigError(
                f"{where}: {m} features of {objects[i]} trial {int(trials[i])} reach {np.abs(x[i]).max():.3g}, "
                f"beyond any sensor's range (at most {MAX_FEATURE_MAGNITUDE:g} in magnitude accepted)"
            )
        if n > 1 and (x == x[:1]).all():
            raise ConfigError(
                f"{where}: {m} features of all {n} recordings are identical (constant: nothing to align or classify)"
            )
    if n < 2 or not X:
        return
    rows = np.ascontiguousarray(np.hstack([np.asarray(x, dtype=np.float64) for x in X.values()]))
    _, first, counts = np.unique(rows, axis=0, return_index=True, return_counts=True)
    if (counts > 1).any():
        a = int(first[counts > 1].min())  # the first row that has a twin
        b = next(i for i in range(a + 1, n) if np.array_equal(rows[i], rows[a]))
        raise ConfigError(
            f"{where}: {objects[a]} trial {int(trials[a])} and {objects[b]} trial {int(trials[b])} "
            "have identical features in every modality (one recording counted twice?)"
        )


def check_recipe(config: dict, contexts) -> None:
    """Refuse a recipe that repeats its inputs: more audio frequency bins than mel bands."""
    from .features import context_recipe

    for c in contexts:
        recipe = context_recipe(config["features"], c)
        if recipe["freq_bins"] > recipe["n_mels"]:
            key = "features" if c not in config["features"].get("overrides", {}) else f"features.overrides.{c}"
            raise ConfigError(
                f"{key}: freq_bins = {recipe['freq_bins']} exceeds n_mels = {recipe['n_mels']}: a frequency bin "
                "averages consecutive mel bands, so bins beyond the bands would repeat them"
            )


# ---------------------------------------------------------------- what planning knows of each source
def recipe_dims(config: dict, contexts) -> dict:
    """Each context's feature dimensions under the features recipe (its overrides applied)."""
    from .features import context_recipe, feature_dims

    return {c: feature_dims(context_recipe(config["features"], c)) for c in contexts}


def raw_shapes(root, contexts, modalities, config: dict) -> dict:
    """:class:`ContextShape` of each context of a raw dataset at ``root`` (folder names only)."""
    from .io.raw import RawFormatError, tool_trials

    dims = recipe_dims(config, contexts)
    try:
        trials = {t: tool_trials(root, t) for t in dict.fromkeys(vocabulary.split_context(c)[0] for c in contexts)}
    except RawFormatError as err:
        raise ConfigError(f"dataset.path: {err}") from None
    return {
        c: ContextShape(
            {o: frozenset(ts) for o, ts in trials[vocabulary.split_context(c)[0]].items()},
            {m: dims[c][m] for m in modalities},
        )
        for c in contexts
    }


def data_shapes(data: dict, contexts, modalities, where: str) -> dict:
    """:class:`ContextShape` of each context of features data ``{(tool, behavior): ContextData}``."""
    out = {}
    for c in contexts:
        if vocabulary.split_context(c) not in data:
            raise ConfigError(
                f"{where}: holds no {c} (dataset[{vocabulary.split_context(c)[1]!r}]"
                f"[{vocabulary.split_context(c)[0]!r}])"
            )
        cd = data[vocabulary.split_context(c)]
        trials = {o: frozenset(cd.trial[cd.object == o].tolist()) for o in dict.fromkeys(cd.object.tolist())}
        out[c] = ContextShape(trials, {m: x.shape[1] for m, x in cd.X.items() if m in modalities})
    return out


def check_data(data: dict, contexts, objects, modalities, projections, folds: int, where: str) -> None:
    """:func:`check_grid` and :func:`check_features` of features data (a pickle), named by ``where``."""
    check_grid(
        data_shapes(data, contexts, modalities, where),
        objects=objects,
        projections=projections,
        folds=folds,
        where=where,
    )
    rows: dict = {}  # a row's bytes over every modality -> (its context's key, object, trial)
    for c in contexts:
        tool, behavior = vocabulary.split_context(c)
        cd = data[(tool, behavior)]
        keep = np.isin(cd.object, list(objects))
        X = {m: x[keep] for m, x in cd.X.items() if m in modalities}
        key = f"dataset[{behavior!r}][{tool!r}]"
        check_features(X, cd.object[keep], cd.trial[keep], f"{where}: {key}")
        _check_rows_distinct(X, cd.object[keep], cd.trial[keep], key, rows, where)


def _check_rows_distinct(X: dict, objects, trials, key: str, rows: dict, where: str) -> None:
    """Refuse a row identical in every modality to a row of another context already in ``rows``."""
    if not X:
        return
    stacked = np.ascontiguousarray(np.hstack([np.asarray(x, dtype=np.float64) for x in X.values()]))
    shape = tuple(x.shape[1] for x in X.values())
    for i in range(stacked.shape[0]):
        first = rows.setdefault((shape, stacked[i].tobytes()), (key, objects[i], int(trials[i])))
        if first[0] != key:
            raise ConfigError(
                f"{where}: {key} {objects[i]} trial {int(trials[i])} and {first[0]} {first[1]} trial {first[2]} "
                "have identical features in every modality (one context's recordings copied into another?)"
            )


def behavior_seconds(behavior: str, config: dict) -> float:
    """How long a recording of ``behavior`` lasts: as the real recordings do, scaled by
    ``simulation.length_scale`` for simulated data."""
    from .simulate.behaviors import duration_s

    scale = config["simulation"]["length_scale"] if config["dataset"]["source"] == "simulated" else 1.0
    return duration_s(behavior, scale)


def min_recording_seconds(behavior: str, config: dict) -> float:
    """Shortest recording of ``behavior`` accepted: ``dataset.min_length_fraction`` of its
    :func:`behavior_seconds`."""
    return config["dataset"]["min_length_fraction"] * behavior_seconds(behavior, config)


def max_recording_seconds(behavior: str, config: dict) -> float:
    """Longest recording of ``behavior`` accepted: ``dataset.max_length_factor`` times its
    :func:`behavior_seconds`."""
    return config["dataset"]["max_length_factor"] * behavior_seconds(behavior, config)


def left_out_warning(plan, config: dict) -> str:
    """One line telling that configured contexts or modalities are not in the data (left out)."""
    where = config["dataset"]["path"] or config["dataset"]["url"] or config["dataset"]["source"]
    return (
        f"tooltransfer: warning: {where} holds no {', '.join(plan.left_out)}: left out of this run "
        "(configured in contexts.tools/behaviors/modalities; named in the tables' provenance)"
    )
