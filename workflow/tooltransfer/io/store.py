"""Per-context feature stores (``results/features/<tool>/<behavior>.npz``) and the released
discretized-features pickle (``dataset[behavior][tool][modality][object] = {'X', 'Y'}``).
"""

from __future__ import annotations

import json
import pickle
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tooltransfer import vocabulary
from tooltransfer.io.atomic import atomic_path
from tooltransfer.io.safe_pickle import safe_load

_OBJECT_INDEX = {o: i for i, o in enumerate(vocabulary.OBJECTS)}


@dataclass
class ContextData:
    """Features of one context: ``X[modality]`` (n_rows, D), and each row's object and trial;
    ``meta``: what the file records of how it was made (the arithmetic; empty if nothing)."""

    X: dict[str, np.ndarray]
    object: np.ndarray
    trial: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.object = np.asarray(self.object, dtype=str)
        self.trial = np.asarray(self.trial, dtype=np.int64)
        self.X = {m: np.asarray(x, dtype=np.float64) for m, x in self.X.items()}
        _check_rows("ContextData", self.X, self.object, self.trial)

    @property
    def modalities(self) -> tuple[str, ...]:
        """The modalities held, in order."""
        return tuple(self.X)

    @property
    def y(self) -> np.ndarray:
        """Label of each row: the index of its object in ``vocabulary.OBJECTS``."""
        return np.array([_OBJECT_INDEX[o] for o in self.object], dtype=np.int64)


def _check_rows(where: str, X: dict, objects: np.ndarray, trials: np.ndarray) -> None:
    if objects.ndim != 1 or trials.shape != objects.shape:
        raise ValueError(f"{where}: object and trial must be 1-D of one length, got {objects.shape} and {trials.shape}")
    if not X:
        raise ValueError(f"{where}: no modality")
    for m, x in X.items():
        if m not in vocabulary.MODALITIES:
            raise ValueError(f"{where}: unknown modality {m!r}; expected some of {vocabulary.MODALITIES}")
        if x.ndim != 2 or x.shape[0] != objects.shape[0]:
            raise ValueError(f"{where}: X[{m!r}] must be 2-D with {objects.shape[0]} rows, got shape {x.shape}")
    unknown = sorted(set(objects.tolist()) - set(vocabulary.OBJECTS))
    if unknown:
        raise ValueError(f"{where}: unknown object {unknown[0]!r}")


def _sort_order(objects: np.ndarray, trials: np.ndarray, where: str) -> np.ndarray:
    keys = np.array([_OBJECT_INDEX[o] for o in objects], dtype=np.int64)
    order = np.lexsort((trials, keys))
    k, t = keys[order], trials[order]
    dup = np.flatnonzero((k[1:] == k[:-1]) & (t[1:] == t[:-1]))
    if dup.size:
        i = order[dup[0]]
        raise ValueError(f"{where}: object {str(objects[i])!r} trial {int(trials[i])} appears twice")
    return order


def _named(path, build) -> ContextData:
    """``build()``, its ValueError re-raised naming ``path`` instead of ContextData."""
    try:
        return build()
    except ValueError as err:
        raise ValueError(f"{path}: {str(err).removeprefix('ContextData: ')}") from None


def save_context(path, X: dict, objects, trials, meta: dict | None = None) -> None:
    """Atomically write one context's features; rows are stored sorted by (object index, trial).
    ``meta`` (JSON-serialisable) is stored beside them as the ``meta`` entry."""
    data = _named(path, lambda: ContextData(X, objects, trials))
    order = _sort_order(data.object, data.trial, str(path))
    arrays = {f"X_{m}": x[order] for m, x in data.X.items()}
    arrays["object"] = data.object[order]
    arrays["trial"] = data.trial[order]
    if meta:
        arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    with atomic_path(path, suffix=".npz") as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **arrays)


def load_context(path) -> ContextData:
    """Read a store written by :func:`save_context` (errors name the file)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise ValueError(f"{path}: feature store not found") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
        raise ValueError(f"{path}: not a feature store ({' '.join(str(err).split())})") from None
    for key in ("object", "trial"):
        if key not in arrays:
            raise ValueError(f"{path}: missing array {key!r} (has {sorted(arrays)})")
    X = {k[2:]: v for k, v in arrays.items() if k.startswith("X_")}
    extra = sorted(set(arrays) - {"object", "trial", "meta"} - {f"X_{m}" for m in X})
    if extra:
        raise ValueError(f"{path}: unexpected array {extra[0]!r}")
    meta = {}
    if "meta" in arrays:
        try:
            meta = json.loads(str(arrays["meta"]))
        except ValueError:
            raise ValueError(f"{path}: its 'meta' entry is not JSON") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{path}: its 'meta' entry is not a JSON object")
    data = _named(path, lambda: ContextData(X, arrays["object"], arrays["trial"], meta))
    order = _sort_order(data.object, data.trial, str(path))
    if not np.array_equal(order, np.arange(order.size)):
        raise ValueError(f"{path}: rows not sorted by (object, trial)")
    return data


# ------------------------------------------------------------------ released discretized pickle
def read_discretized(path) -> dict:
    """The released ``dataset_discretized.bin`` (or any pickle of its shape), unpickled safely."""
    data = safe_load(path)
    if not isinstance(data, dict):
        raise ValueError(
            f"{path}: expected a dict dataset[behavior][tool][modality][object], got {type(data).__name__}"
        )
    return data


def load_discretized(path) -> dict[tuple[str, str], ContextData]:
    """:func:`read_discretized` then :func:`discretized_to_contexts`; every error names the file.

    Raises ``ValueError`` (``pickle.UnpicklingError`` for an unreadable or unsafe pickle) with
    one line ``"<path>: <what is wrong>"``, e.g. ``"<path>: dataset['3-stirring-fast']
    ['metal-scissor']['audio']['salt']['X']: 99 columns, but 'chickpea' has 100"``.
    """
    data = read_discretized(path)
    try:
        return discretized_to_contexts(data)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def _key(path: tuple) -> str:
    return "dataset" + "".join(f"[{k!r}]" for k in path)


def _as_dict(value, path: tuple, what: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"{_key(path)}: expected a dict of {what}, got {type(value).__name__}")
    if not value:
        raise ValueError(f"{_key(path)}: empty (no {what})")
    return value


def _known(name, allowed, path: tuple, what: str) -> None:
    if name not in allowed:
        raise ValueError(f"{_key(path)}: unknown {what} {name!r}; expected one of {', '.join(allowed)}")


def discretized_to_contexts(dataset: dict) -> dict[tuple[str, str], ContextData]:
    """Convert the released nested dict to one :class:`ContextData` per (tool, behavior).

    Rows of an object are its trials 0, 1, ... in order. Validates names, shapes and labels;
    errors name the key path, e.g. ``dataset['2-stirring-slow']['metal-scissor']['audio']['salt']['X']``.
    """
    out: dict[tuple[str, str], ContextData] = {}
    for behavior, tools in _as_dict(dataset, (), "behaviors").items():
        _known(behavior, vocabulary.BEHAVIORS, (behavior,), "behavior")
        for tool, mods in _as_dict(tools, (behavior,), "tools").items():
            _known(tool, vocabulary.TOOLS, (behavior, tool), "tool")
            per_mod: dict[str, dict[str, np.ndarray]] = {}
            for modality, objs in _as_dict(mods, (behavior, tool), "modalities").items():
                _known(modality, vocabulary.MODALITIES, (behavior, tool, modality), "modality")
                per_mod[modality] = _read_modality(objs, (behavior, tool, modality))
            out[(tool, behavior)] = _assemble(per_mod, (behavior, tool))
    return dict(
        sorted(out.items(), key=lambda kv: (vocabulary.TOOLS.index(kv[0][0]), vocabulary.BEHAVIORS.index(kv[0][1])))
    )


def _read_modality(objs, path: tuple) -> dict[str, np.ndarray]:
    rows: dict[str, np.ndarray] = {}
    dim = None
    for obj, entry in _as_dict(objs, path, "objects").items():
        p = path + (obj,)
        _known(obj, vocabulary.OBJECTS, p, "object")
        if not isinstance(entry, dict) or "X" not in entry or "Y" not in entry:
            raise ValueError(f"{_key(p)}: expected a dict with 'X' and 'Y'")
        X, Y = np.asarray(entry["X"]), np.asarray(entry["Y"])
        if X.ndim != 2:
            raise ValueError(f"{_key(p + ('X',))}: expected 2-D array, got shape {X.shape}")
        if not np.issubdtype(X.dtype, np.number) or np.issubdtype(X.dtype, np.complexfloating):
            raise ValueError(f"{_key(p + ('X',))}: expected real numbers, got dtype {X.dtype}")
        if not np.isfinite(X).all():
            raise ValueError(f"{_key(p + ('X',))}: expected finite numbers, got {int((~np.isfinite(X)).sum())} NaN/inf")
        if dim is None:
            dim = (X.shape[1], obj)
        elif X.shape[1] != dim[0]:
            raise ValueError(f"{_key(p + ('X',))}: {X.shape[1]} columns, but {dim[1]!r} has {dim[0]}")
        if Y.shape not in ((X.shape[0],), (X.shape[0], 1)):
            raise ValueError(f"{_key(p + ('Y',))}: expected shape ({X.shape[0]}, 1) or ({X.shape[0]},), got {Y.shape}")
        label = _OBJECT_INDEX[obj]
        if not np.issubdtype(Y.dtype, np.number) or not (label == Y).all():
            raise ValueError(
                f"{_key(p + ('Y',))}: expected every label {label} (index of {obj!r}), got {np.unique(Y).tolist()}"
            )
        if X.shape[0] == 0:
            raise ValueError(f"{_key(p + ('X',))}: no trial rows")
        rows[obj] = X.astype(np.float64)
    return rows


def _assemble(per_mod: dict[str, dict[str, np.ndarray]], path: tuple) -> ContextData:
    mods = list(per_mod)
    ref = mods[0]
    for m in mods[1:]:
        if set(per_mod[m]) != set(per_mod[ref]):
            diff = sorted(set(per_mod[m]) ^ set(per_mod[ref]))
            raise ValueError(f"{_key(path)}: modalities {ref!r} and {m!r} hold different objects (e.g. {diff[0]!r})")
        for obj, x in per_mod[m].items():
            if x.shape[0] != per_mod[ref][obj].shape[0]:
                raise ValueError(
                    f"{_key(path + (m, obj, 'X'))}: {x.shape[0]} trials, but {ref!r} has {per_mod[ref][obj].shape[0]}"
                )
    objects = sorted(per_mod[ref], key=_OBJECT_INDEX.__getitem__)
    counts = [per_mod[ref][o].shape[0] for o in objects]
    return ContextData(
        {m: np.vstack([per_mod[m][o] for o in objects]) for m in mods},
        np.repeat(np.array(objects, dtype=str), counts),
        np.concatenate([np.arange(c) for c in counts]),
    )


def write_discretized(path, contexts: dict) -> None:
    """Atomically pickle ``{(tool, behavior): ContextData}`` in the released shape.

    ``dataset[behavior][tool][modality][object] = {'X': (n_trials, D) float64, 'Y': (n_trials, 1)
    int64}``, rows in trial order.
    """
    dataset: dict = {}
    for (tool, behavior), data in contexts.items():
        _known(tool, vocabulary.TOOLS, (behavior, tool), "tool")
        _known(behavior, vocabulary.BEHAVIORS, (behavior,), "behavior")
        mods = dataset.setdefault(behavior, {}).setdefault(tool, {})
        for m, x in data.X.items():
            objs = mods.setdefault(m, {})
            for obj in sorted(set(data.object.tolist()), key=_OBJECT_INDEX.__getitem__):
                sel = np.flatnonzero(data.object == obj)
                sel = sel[np.argsort(data.trial[sel], kind="stable")]
                objs[obj] = {
                    "X": np.ascontiguousarray(x[sel], dtype=np.float64),
                    "Y": np.full((sel.size, 1), _OBJECT_INDEX[obj], dtype=np.int64),
                }
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        pickle.dump(dataset, fh, protocol=4)
