"""Per-projection result records -> one tidy frame (the transfer summary every table reads).

Decisions:

* One row per projection × setting × classifier × condition × repeat × modality, accuracy
  a fraction in [0, 1] (NaN where a record had none). The conditions are the two baselines
  and the methods (``tl``, ``kema``, ``kema_aligned``): a method's accuracy is its condition's.
* A fused modality keeps the record's name (``"fused"`` for the paper's rule,
  ``"fused:<rule>"`` for the others, :func:`tooltransfer.evaluation.fuse.fused_modality`) and names its
  rule in ``fusion``; a single modality's ``fusion`` is empty.
* ``task`` is the file's own or the one its context ids imply.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...evaluation import fuse
from ...methods import PAPER, PAPER_CONDITIONS
from ...vocabulary import projection_task

BASELINES = ("baseline1", "baseline2")
#: the paper's methods in its tables' order, and their conditions (kema_aligned: KEMA with sign
#: alignment); a run's other methods follow them in the config's order
METHODS = PAPER
ALL_METHODS = PAPER_CONDITIONS
#: the summary's leading columns: the baselines, then the paper's methods as the paper names them
CONDITIONS = (*BASELINES, *PAPER[::-1])
SETTINGS = ("aug", "noaug")
RECORD_COLUMNS = (
    "source", "target", "setting", "task", "repeat", "classifier", "condition", "modality",
    "accuracy",
)  # fmt: skip
#: the columns of the transfer summary: the records' and the fusion rule of a fused modality
SUMMARY_COLUMNS = RECORD_COLUMNS[:-1] + ("fusion", "accuracy")
#: fused modality name -> its fusion rule
FUSION_OF = {fuse.fused_modality(rule): rule for rule in fuse.RULES}
_STRING_COLUMNS = ("source", "target", "setting", "task", "classifier", "condition", "modality")


class _Codes:
    """Small-integer codes for a string column, so 10^6 rows cost 10^6 ints, not strings."""

    def __init__(self):
        self.index: dict[str, int] = {}

    def code(self, value) -> int:
        value = str(value)
        try:
            return self.index[value]
        except KeyError:
            self.index[value] = len(self.index)
            return self.index[value]

    def categorical(self, codes: np.ndarray) -> pd.Categorical:
        return pd.Categorical.from_codes(codes, categories=list(self.index))


def _accuracy(value, where: str, i: int) -> float:
    value = math.nan if value is None else value
    bad = isinstance(value, bool) or not isinstance(value, (int, float))
    if bad or not (0.0 <= value <= 1.0 or value != value):
        raise ValueError(f"{where}: record {i} accuracy {value!r} is not in [0, 1]")
    return float(value)


def records_frame(results, modalities=None, fields=()) -> pd.DataFrame:
    """Tidy frame of the records of per-projection results.

    ``results``: (name, result dict) pairs, the name (a file) heading any error; consumed one
    at a time. Columns: :data:`RECORD_COLUMNS` (string columns categorical), then one column
    per top-level key of ``fields`` (e.g. ``"n_shared"`` of the curve's results), each result's
    value on its records. ``modalities`` (e.g. ``["fused"]``) keeps only those records.
    """
    keep = None if modalities is None else {str(m) for m in modalities}
    codes = {c: _Codes() for c in _STRING_COLUMNS}
    chunks: dict[str, list[np.ndarray]] = {c: [] for c in RECORD_COLUMNS}
    extra: dict[str, list[np.ndarray]] = {}
    for where, data in results:
        missing = [k for k in ("source", "target", "setting", "records") if k not in data]
        if missing:
            raise ValueError(f"{where}: missing key(s) {', '.join(missing)}")
        records = data["records"]
        if not isinstance(records, list):
            raise ValueError(f"{where}: 'records' is not a list")
        task = data.get("task") or projection_task(data["source"], data["target"])
        rep, acc = [], []
        rec_codes = {c: [] for c in ("classifier", "condition", "modality")}
        for i, rec in enumerate(records):
            try:
                modality = rec["modality"]
                if keep is not None and modality not in keep:
                    continue
                value = rec["accuracy"]
                r, cls, cond = rec["repeat"], rec["classifier"], rec["condition"]
            except (KeyError, TypeError):
                raise ValueError(f"{where}: record {i} lacks repeat/classifier/condition/modality/accuracy") from None
            acc.append(_accuracy(value, where, i))
            rep.append(int(r))
            rec_codes["classifier"].append(codes["classifier"].code(cls))
            rec_codes["condition"].append(codes["condition"].code(cond))
            rec_codes["modality"].append(codes["modality"].code(modality))
        n = len(rep)
        for col, value in (
            ("source", data["source"]),
            ("target", data["target"]),
            ("setting", data["setting"]),
            ("task", task),
        ):
            chunks[col].append(np.full(n, codes[col].code(value), dtype=np.int32))
        for col, values in rec_codes.items():
            chunks[col].append(np.asarray(values, dtype=np.int32))
        chunks["repeat"].append(np.asarray(rep, dtype=np.int64))
        chunks["accuracy"].append(np.asarray(acc, dtype=np.float64))
        for f in fields:
            if f not in data:
                raise ValueError(f"{where}: missing key {f}")
            extra.setdefault(f, []).append(np.full(n, data[f]))
        del data, records
    out = {}
    for col in RECORD_COLUMNS:
        dtype = {"repeat": np.int64, "accuracy": np.float64}.get(col, np.int32)
        values = np.concatenate(chunks[col]) if chunks[col] else np.empty(0, dtype=dtype)
        out[col] = codes[col].categorical(values) if col in codes else values
    for f in fields:
        out[f] = np.concatenate(extra[f]) if extra.get(f) else np.empty(0)
    return pd.DataFrame(out, columns=list(RECORD_COLUMNS) + list(fields))


def transfer_summary(records: pd.DataFrame) -> pd.DataFrame:
    """The transfer summary of a :func:`records_frame`: its rows in order, with ``fusion``.

    Columns :data:`SUMMARY_COLUMNS`; ``fusion`` is the rule of a fused modality, ``""`` for a
    single modality.
    """
    missing = [c for c in RECORD_COLUMNS if c not in records.columns]
    if missing:
        raise ValueError(f"records: missing column(s) {', '.join(missing)}")
    out = records.loc[:, list(RECORD_COLUMNS)].reset_index(drop=True)
    fusion = out["modality"].astype(str).map(FUSION_OF).fillna("")
    out.insert(len(RECORD_COLUMNS) - 1, "fusion", fusion.astype("category"))
    return out
