"""The latent rows of one projection in one setting: what the alignment hands the classifiers.

An alignment job (TL encoders, KEMA) writes them once; the classification jobs read them,
however often the classifiers or the fusion change. Arrays only (no pickles): the metadata
travel as one JSON string.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

SEP = "__"
FORMAT = 1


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
