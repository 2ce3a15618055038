"""The latent rows of one projection in one setting: what the alignment hands the classifiers.

An alignment job writes them once per method (TL's encoders, KEMA, …); the classification
jobs read every method's (:meth:`Latents.merge`), however often the classifiers or the fusion
change. Arrays only (no pickles): the metadata travel as one JSON string.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

SEP = "__"
FORMAT = 2
#: what each method's latent file records of its own alignment (the rest of its record is the
#: projection's: its splits, objects and rows, the same in every method's file)
OWN = ("methods", "config", "arithmetic", "machine", "code", "run_recorded")


@dataclass
class Latents:
    """``train[(method, repeat, modality)] = (X, y, trial)``: the projected source rows that may
    train the transfer classifier (object indices into ``meta["objects"]``, trial -1 for a drawn
    row); ``test[(condition, repeat, modality)] = X``: the projected target test rows, in the
    order of the target's test rows."""

    meta: dict
    train: dict = field(default_factory=dict)
    test: dict = field(default_factory=dict)

    def to_arrays(self) -> dict:
        """Flat ``name -> array`` for an .npz."""
        out = {"meta": np.array(json.dumps(dict(self.meta, format=FORMAT), sort_keys=True))}
        for (method, r, m), (X, y, trial) in self.train.items():
            key = SEP.join(("train", method, str(r), m))
            out[f"{key}{SEP}X"] = np.asarray(X)
            out[f"{key}{SEP}y"] = np.asarray(y)
            out[f"{key}{SEP}trial"] = np.asarray(trial)
        for (cond, r, m), X in self.test.items():
            out[SEP.join(("test", cond, str(r), m, "X"))] = np.asarray(X)
        return out

    @classmethod
    def from_arrays(cls, arrays: dict, where: str = "latent") -> Latents:
        """The inverse of :meth:`to_arrays`; ValueError naming ``where`` on a malformed file."""
        if "meta" not in arrays:
            raise ValueError(f"{where}: no 'meta' entry; not a latent file")
        try:
            meta = json.loads(str(arrays["meta"]))
        except json.JSONDecodeError as err:
            raise ValueError(f"{where}: 'meta' is not valid JSON ({err.msg})") from None
        if meta.get("format") != FORMAT:
            raise ValueError(f"{where}: latent format {meta.get('format')!r}, expected {FORMAT}")
        train, test = {}, {}
        for name, value in arrays.items():
            if value.dtype.kind == "f" and not np.isfinite(value).all():
                raise ValueError(f"{where}: {name}: {int((~np.isfinite(value)).sum())} NaN/inf values")
            parts = name.split(SEP)
            if parts[0] == "train" and len(parts) == 5 and parts[4] == "X":
                key = (parts[1], int(parts[2]), parts[3])
                y, trial = (arrays.get(SEP.join([*parts[:4], k])) for k in ("y", "trial"))
                if y is None or trial is None or not (len(value) == len(y) == len(trial)):
                    raise ValueError(f"{where}: {name} lacks labels or trials of its {len(value)} rows")
                train[key] = (value, y, trial)
            elif parts[0] == "test" and len(parts) == 5:
                test[(parts[1], int(parts[2]), parts[3])] = value
            elif parts[0] not in ("meta", "train"):
                raise ValueError(f"{where}: unexpected entry {name!r}")
        return cls(meta, train, test)


def merge(parts: list, where: list) -> Latents:
    """One projection's latents in one setting from each method's (``parts``, read from the
    files ``where``): their rows together, ``methods`` in order, ``config`` sections joined,
    ``arithmetic``/``machine``/``code`` per method under ``by_method``. Latents of other splits,
    objects or rows than the first's are refused in one line naming both files."""
    first = parts[0]
    shared = {k: v for k, v in first.meta.items() if k not in OWN}
    for part, path in zip(parts[1:], where[1:]):
        other = {k: v for k, v in part.meta.items() if k not in OWN}
        if other != shared:
            keys = sorted(k for k in set(other) | set(shared) if other.get(k) != shared.get(k))
            raise ValueError(
                f"{path}: aligned on other {', '.join(keys)} than {where[0]} (made by another config? "
                f"rerun the projection's alignments)"
            )
        clash = set(part.train) & set(first.train) or set(part.test) & set(first.test)
        if clash:
            raise ValueError(f"{path}: holds rows of {sorted(clash)[0][0]!r}, as {where[0]} does")
    meta = dict(shared, methods=[m for p in parts for m in p.meta.get("methods", [])])
    config: dict = {}
    for p in parts:
        for key, part in (p.meta.get("config") or {}).items():
            config[key] = {**config[key], **part} if isinstance(part, dict) and key in config else part
    meta["config"] = config
    meta["by_method"] = {
        m: {k: p.meta.get(k) for k in ("arithmetic", "machine", "code", "run_recorded")}
        for p in parts
        for m in p.meta.get("methods", [])
    }
    train = {k: v for p in parts for k, v in p.train.items()}
    test = {k: v for p in parts for k, v in p.test.items()}
    return Latents(meta, train, test)
