"""The paper's tables (I–III, ablations, AΔ matrix) from per-projection and recognition results.

Computing functions take plain dicts / DataFrames and return DataFrames whose accuracies are
fractions in [0, 1]; each carries ``df.attrs["table"]`` (its kind) so that the renderers
:func:`to_markdown`, :func:`to_latex` and :func:`to_long` (tidy CSV, percent) know its layout.
File I/O is confined to the ``read_*`` / ``write_*`` helpers at the end.

Decisions:

* ``std`` over projections takes ``ddof`` as an argument (the workflow passes
  ``tables.std_ddof``: 0, np.std's default, under the released protocol; 1, the sample std,
  under equalized); with ``ddof`` or fewer projections it is NaN and renders as "–". Captions
  name the ddof.
* KEMA's sign-aligned variant (condition ``kema_aligned``) is a method of its own in the
  summary and the ablations; Table II keeps the paper's two methods.
* A projection's AΔ vs baseline ``b`` for method ``m`` is the mean over its repeats of
  ``acc[b] − acc[m]`` on the fused modality (= difference of the means when no repeat is
  missing a condition).
* "Transfer beats baseline 1" counts projections whose mean transfer accuracy is strictly
  above their mean baseline-1 accuracy.
* CSV files start with one ``# provenance: …`` comment line; read them with
  :func:`read_csv` (``pandas.read_csv(path, comment="#")``). Values in CSVs are percent.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from itertools import zip_longest
from pathlib import Path

import numpy as np
import pandas as pd

from . import fuse
from .classify import KINDS as CLASSIFIERS
from .classify import LABELS as CLASSIFIER_LABELS
from .io.atomic import atomic_path, write_text
from .layout import (
    BEHAVIORS,
    GROUP_SEP,
    TOOLS,
    behavior_label,
    projection_task,
    split_context,
    tool_label,
)

CONDITIONS = ("baseline1", "baseline2", "tl", "kema")
BASELINES = ("baseline1", "baseline2")
METHODS = ("kema", "tl")
#: every method a summary may hold, in display order (kema_aligned: KEMA with sign alignment)
ALL_METHODS = ("kema", "kema_aligned", "tl")
TASKS = ("cross_tool", "cross_behavior")
SETTINGS = ("aug", "noaug")
#: per-(method, task) quantities of Table II, in display order
QUANTITIES = ("baseline1", "baseline2", "transfer", "delta_b1", "delta_b2")
RECORD_COLUMNS = (
    "source", "target", "setting", "task", "repeat", "classifier", "condition", "modality",
    "accuracy",
)  # fmt: skip
ALL_BEHAVIORS_ROW = "All behaviors"

METHOD_LABELS = {"kema": "KEMA", "kema_aligned": "KEMA, signs aligned", "tl": "TL"}
TASK_LABELS = {"cross_tool": "Cross-Tool", "cross_behavior": "Cross-Behavior"}
FUSION_LABELS = {
    "train_accuracy": "training accuracy",
    "uniform": "uniform",
    "test_accuracy": "test accuracy †",
}  # † optimistic (fuse.OPTIMISTIC)
SETTING_LABELS = {"aug": "aug", "noaug": "no aug"}

__all__ = [
    "load_transfer_records", "projection_summary", "fusion_summary", "fusion_table",
    "curve_summary", "multi_source_table", "table1",
    "table2", "ablations", "table3", "delta_matrix", "to_markdown", "to_latex", "to_long", "default_caption", "Display",
    "context_short_label", "read_json", "read_recognition", "write_markdown", "write_latex",
    "write_csv", "read_csv", "write_table",
]  # fmt: skip


# ----------------------------------------------------------------------------- loading
def _read_json(path):
    path = Path(path)
    try:
        with path.open() as fh:
            return json.load(fh)
    except OSError as err:
        raise ValueError(f"{path}: cannot read ({err.strerror or err})") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON ({err.msg} at line {err.lineno})") from None


def read_json(path) -> dict:
    """One result JSON file as a dict (error names the file)."""
    data = _read_json(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def read_recognition(paths) -> list[dict]:
    """The per-context (or all-behaviors) recognition JSON files, in order."""
    return [read_json(p) for p in paths]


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


def load_transfer_records(paths, modalities=None, fields=()) -> pd.DataFrame:
    """Tidy frame of all records of the per-projection transfer JSON files.

    Columns: source, target, setting, task, repeat, classifier, condition, modality, accuracy
    (string columns categorical), then one column per top-level key of ``fields`` (e.g.
    ``"n_shared"`` of the curve's files), each file's value on its records. Files are read one
    at a time; only these columns are kept. ``modalities`` (e.g. ``["fused"]``) keeps only
    those records.
    """
    keep = None if modalities is None else {str(m) for m in modalities}
    str_cols = ("source", "target", "setting", "task", "classifier", "condition", "modality")
    codes = {c: _Codes() for c in str_cols}
    chunks: dict[str, list[np.ndarray]] = {c: [] for c in RECORD_COLUMNS}
    extra: dict[str, list[np.ndarray]] = {}
    for path in paths:
        data = read_json(path)
        missing = [k for k in ("source", "target", "setting", "records") if k not in data]
        if missing:
            raise ValueError(f"{path}: missing key(s) {', '.join(missing)}")
        records = data["records"]
        if not isinstance(records, list):
            raise ValueError(f"{path}: 'records' is not a list")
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
                raise ValueError(f"{path}: record {i} lacks repeat/classifier/condition/modality/accuracy") from None
            value = math.nan if value is None else value
            bad = isinstance(value, bool) or not isinstance(value, (int, float))
            if bad or not (0.0 <= value <= 1.0 or value != value):
                raise ValueError(f"{path}: record {i} accuracy {value!r} is not in [0, 1]")
            rep.append(int(r))
            acc.append(float(value))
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
                raise ValueError(f"{path}: missing key {f}")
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


# ----------------------------------------------------------------------------- aggregation
SUMMARY_KEYS = ["setting", "classifier", "source", "target", "task"]


def _delta_col(baseline: str, method: str) -> str:
    return f"delta_{'b1' if baseline == 'baseline1' else 'b2'}_{method}"


def projection_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per (setting, classifier, source, target, task): repeat-means of fused accuracy.

    Columns: the keys, ``n_repeats``, ``baseline1``, ``baseline2``, ``tl``, ``kema`` (and any
    other condition present, e.g. ``kema_aligned``) and ``delta_b1_<m>`` = mean over repeats
    of (baseline1 − m), ``delta_b2_<m>`` likewise, for m in {tl, kema} and every other
    non-baseline condition present. Conditions absent from the records give NaN columns.
    """
    missing = [c for c in RECORD_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"records: missing column(s) {', '.join(missing)}")
    fused = df.loc[df["modality"].astype(str) == "fused", RECORD_COLUMNS]
    fused = fused.astype({c: str for c in SUMMARY_KEYS + ["condition"]})
    index = SUMMARY_KEYS + ["repeat", "condition"]
    dup = fused.duplicated(index)
    if dup.any():
        first = fused.loc[dup, index].iloc[0].to_dict()
        raise ValueError(f"records: more than one fused accuracy for {first}")
    wide = fused.set_index(index)["accuracy"].unstack("condition")
    extra = sorted(set(wide.columns) - set(CONDITIONS))
    wide = wide.reindex(columns=list(CONDITIONS) + extra)
    methods = list(METHODS) + [c for c in extra if c not in BASELINES]
    for b in BASELINES:
        for m in methods:
            wide[_delta_col(b, m)] = wide[b] - wide[m]
    grouped = wide.groupby(level=SUMMARY_KEYS, sort=True)
    summary = grouped.mean()
    summary.insert(0, "n_repeats", grouped.size())
    summary = summary.reset_index()
    summary.columns.name = None
    summary.attrs["table"] = "summary"
    return summary


def _select(summary: pd.DataFrame, setting: str, classifier: str) -> pd.DataFrame:
    sub = summary[(summary["setting"] == setting) & (summary["classifier"] == classifier)]
    if sub.empty:
        have = sorted(set(zip(summary["classifier"], summary["setting"])))
        raise ValueError(f"summary: no projections for classifier={classifier!r}, setting={setting!r} (have {have})")
    return sub


def table2(
    summary: pd.DataFrame,
    setting: str = "aug",
    classifier: str = "mlp",
    methods=METHODS,
    tasks=TASKS,
    ddof: int = 1,
) -> pd.DataFrame:
    """Table II: one row per (method, task) present.

    Columns: method, task, n_projections, n_beats_b1 (transfer > baseline 1, strictly) and
    ``<q>_mean`` / ``<q>_std`` over projections (fractions) for q in baseline1, baseline2,
    transfer, delta_b1 (baseline 1 − transfer), delta_b2.
    """
    sub = _select(summary, setting, classifier)
    rows = []
    for m in methods:
        if m not in sub.columns or sub[m].isna().all():
            continue
        for t in tasks:
            proj = sub[sub["task"] == t]
            if proj.empty:
                continue
            values = {
                "baseline1": proj["baseline1"],
                "baseline2": proj["baseline2"],
                "transfer": proj[m],
                "delta_b1": proj[_delta_col("baseline1", m)],
                "delta_b2": proj[_delta_col("baseline2", m)],
            }
            row = {
                "method": m,
                "task": t,
                "n_projections": int(len(proj)),
                "n_beats_b1": int((proj[m] > proj["baseline1"]).sum()),
            }
            for q in QUANTITIES:
                v = values[q].dropna()
                row[f"{q}_mean"] = float(v.mean()) if len(v) else math.nan
                row[f"{q}_std"] = float(v.std(ddof=ddof)) if len(v) > ddof else math.nan
            rows.append(row)
    columns = ["method", "task", "n_projections", "n_beats_b1"] + [
        f"{q}_{s}" for q in QUANTITIES for s in ("mean", "std")
    ]
    out = pd.DataFrame(rows, columns=columns)
    out.attrs.update(table="table2", setting=setting, classifier=classifier, ddof=ddof)
    return out


def ablations(summary: pd.DataFrame, ddof: int = 1, methods=ALL_METHODS) -> pd.DataFrame:
    """Table II for every (classifier, setting) present, stacked (classifiers in registry order),
    for every method of ``methods`` present (KEMA's sign-aligned variant included)."""
    present = set(zip(summary["classifier"], summary["setting"]))
    parts = []
    for c in _ordered(summary["classifier"], CLASSIFIERS):
        for s in SETTINGS:
            if (c, s) in present:
                t = table2(summary, setting=s, classifier=c, methods=methods, ddof=ddof)
                t.insert(0, "setting", s)
                t.insert(0, "classifier", c)
                parts.append(t)
    if not parts:
        raise ValueError(f"summary: none of {CLASSIFIERS} × {SETTINGS} present")
    out = pd.concat(parts, ignore_index=True)
    out.attrs = {"table": "ablations", "ddof": ddof}
    return out


def fusion_summary(df: pd.DataFrame, rules=fuse.RULES) -> pd.DataFrame:
    """:func:`projection_summary` of each fusion rule's fused records, stacked, with ``fusion``.

    A rule's fused accuracies are the records of modality :func:`fuse.fused_modality` (rule);
    rules without records are left out.
    """
    modality = df["modality"].astype(str)
    parts = []
    for rule in rules:
        sub = df[modality == fuse.fused_modality(rule)]
        if sub.empty:
            continue
        s = projection_summary(sub.assign(modality=fuse.FUSED))
        s.insert(0, "fusion", rule)
        parts.append(s)
    if not parts:
        raise ValueError(f"records: no fused records of any of the rules {list(rules)}")
    out = pd.concat(parts, ignore_index=True)
    out.attrs["table"] = "summary"
    return out


def fusion_table(fsummary: pd.DataFrame, setting: str = "aug", tasks=TASKS, ddof: int = 1) -> pd.DataFrame:
    """Each classifier's fused accuracy under each fusion rule, per task (one setting).

    One row per (classifier, fusion, task) present: ``optimistic`` (the rule looks at the test
    labels), ``n_projections`` and ``<condition>_mean`` / ``_std`` over projections for
    baseline 1, baseline 2 and each method.
    """
    sub = fsummary[fsummary["setting"] == setting]
    if sub.empty:
        raise ValueError(f"summary: no projections for setting={setting!r}")
    conds = list(dict.fromkeys(c for c in (*CONDITIONS, *ALL_METHODS) if c in sub.columns or c in CONDITIONS))
    rows = []
    for c in _ordered(sub["classifier"], CLASSIFIERS):
        for rule in _ordered(sub["fusion"], fuse.RULES):
            for t in tasks:
                proj = sub[(sub["classifier"] == c) & (sub["fusion"] == rule) & (sub["task"] == t)]
                if proj.empty:
                    continue
                row = {
                    "classifier": c,
                    "fusion": rule,
                    "optimistic": rule in fuse.OPTIMISTIC,
                    "task": t,
                    "n_projections": int(len(proj)),
                }
                for cond in conds:
                    v = proj[cond].dropna() if cond in proj.columns else pd.Series(dtype=float)
                    row[f"{cond}_mean"] = float(v.mean()) if len(v) else math.nan
                    row[f"{cond}_std"] = float(v.std(ddof=ddof)) if len(v) > ddof else math.nan
                rows.append(row)
    columns = ["classifier", "fusion", "optimistic", "task", "n_projections"] + [
        f"{c}_{s}" for c in conds for s in ("mean", "std")
    ]
    out = pd.DataFrame(rows, columns=columns)
    out.attrs.update(table="fusion", setting=setting, ddof=ddof)
    return out


def curve_summary(df: pd.DataFrame, ddof: int = 0) -> pd.DataFrame:
    """The shared-object curve: fused accuracy per (task, n_shared, condition).

    ``df``: fused records of one classifier and setting with an ``n_shared`` column. Columns:
    task, n_shared, condition, n_projections, n_values (repeats × projections), mean and std
    (``ddof``) over those values, fractions.
    """
    need = ["task", "n_shared", "condition", "accuracy", "source", "target"]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise ValueError(f"records: missing column(s) {', '.join(missing)}")
    d = df.astype({"task": str, "condition": str, "source": str, "target": str})
    rows = []
    for (task, n, cond), part in d.groupby(["task", "n_shared", "condition"], sort=False):
        v = part["accuracy"].dropna()
        rows.append({"task": task, "n_shared": int(n), "condition": cond,
                     "n_projections": int(part[["source", "target"]].drop_duplicates().shape[0]),
                     "n_values": int(len(v)), "mean": float(v.mean()) if len(v) else math.nan,
                     "std": float(v.std(ddof=ddof)) if len(v) > ddof else math.nan})  # fmt: skip
    out = pd.DataFrame(rows, columns=["task", "n_shared", "condition", "n_projections", "n_values", "mean", "std"])
    order = {c: i for i, c in enumerate(list(CONDITIONS) + sorted(set(out["condition"]) - set(CONDITIONS)))}
    tasks = {t: i for i, t in enumerate(_ordered(out["task"], TASKS))}
    keys = out.assign(_task=out["task"].map(tasks), _cond=out["condition"].map(order))
    out = out.loc[keys.sort_values(["_task", "n_shared", "_cond"]).index].reset_index(drop=True)
    out.attrs.update(table="curve", ddof=ddof)
    return out


MULTI_SOURCE_VALUES = (
    "multi",
    "best_single",
    "mean_single",
    "multi_minus_best",
    "multi_minus_mean",
    "baseline1",
    "baseline2",
)


def multi_source_table(multi: pd.DataFrame, single: pd.DataFrame, classifier: str = "mlp", method: str = "tl"):
    """Multi-source transfer against its sources one at a time, per group, setting and target.

    ``multi``: records of the multi-source result files with a ``group`` column (their source is
    the group's id, the sources joined by ``+``); ``single``: records of the single-source
    projections of those sources into those targets. Every value is a fused accuracy (default
    rule) of ``classifier``, mean over repeats: ``multi`` (``method``), ``best_single`` /
    ``mean_single`` (the best and the mean over the sources of their projection's ``method``
    accuracy; ``best_source``), their differences ``multi_minus_*`` and the group's own
    baselines. ValueError naming the projection whose single-source records are missing.
    """
    cols = ["group", "setting", "target", "task", "sources", "n_sources", "n_repeats", "best_source"]
    fused = fuse.FUSED

    def means(df, keys):
        d = df[(df["modality"].astype(str) == fused) & (df["classifier"].astype(str) == classifier)]
        d = d.astype({k: str for k in (*keys, "condition")})
        return d.groupby([*keys, "condition"])["accuracy"].agg(["mean", "size"])

    ms = means(multi, ["group", "setting", "source", "target", "task"])
    one = means(single, ["setting", "source", "target"])["mean"].to_dict()
    rows = []
    for (group, setting, gid, target, task), part in ms.groupby(level=[0, 1, 2, 3, 4], sort=False):
        by = part.droplevel([0, 1, 2, 3, 4])
        if method not in by.index:
            raise ValueError(f"multi-source records of {gid} -> {target} [{setting}]: no {method} for {classifier}")
        sources = gid.split(GROUP_SEP)
        singles = {}
        for src in sources:
            if (setting, src, target, method) not in one:
                raise ValueError(f"single-source records: no {method} ({classifier}) of {src} -> {target} [{setting}]")
            singles[src] = one[setting, src, target, method]
        best = max(singles, key=singles.get)
        value = float(by.loc[method, "mean"])
        mean_single = float(np.mean(list(singles.values())))
        rows.append(
            {"group": group, "setting": setting, "target": target, "task": task, "sources": gid,
             "n_sources": len(sources), "n_repeats": int(by.loc[method, "size"]), "best_source": best,
             "multi": value, "best_single": singles[best], "mean_single": mean_single,
             "multi_minus_best": value - singles[best], "multi_minus_mean": value - mean_single,
             "baseline1": float(by["mean"].get("baseline1", math.nan)),
             "baseline2": float(by["mean"].get("baseline2", math.nan))}
        )  # fmt: skip
    out = pd.DataFrame(rows, columns=cols + list(MULTI_SOURCE_VALUES))
    out.attrs.update(table="multi_source", classifier=classifier, method=method)
    return out


def _ordered(values, order) -> list:
    values = set(values)
    return [v for v in order if v in values] + sorted(values - set(order))


def table3(
    summary: pd.DataFrame,
    setting: str = "aug",
    classifier: str = "mlp",
    method: str = "tl",
    baseline: str = "baseline1",
    ddof: int = 1,
) -> pd.DataFrame:
    """Table III: mean ± std AΔ (baseline − method) per behavior over the cross-tool
    projections and per tool over the cross-behavior projections.

    Columns: task, group (behavior or tool folder name), label, n_projections, mean, std.
    """
    sub = _select(summary, setting, classifier)
    col = _delta_col(baseline, method)
    rows = []
    for task, part, order, labeler in (
        ("cross_tool", 1, BEHAVIORS, behavior_label),
        ("cross_behavior", 0, TOOLS, tool_label),
    ):
        proj = sub[sub["task"] == task]
        if proj.empty:
            continue
        group = proj["source"].map(lambda c: split_context(c)[part])
        for g in _ordered(group, order):
            v = proj.loc[group == g, col].dropna()
            rows.append(
                {
                    "task": task,
                    "group": g,
                    "label": labeler(g),
                    "n_projections": int((group == g).sum()),
                    "mean": float(v.mean()) if len(v) else math.nan,
                    "std": float(v.std(ddof=ddof)) if len(v) > ddof else math.nan,
                }
            )
    out = pd.DataFrame(rows, columns=["task", "group", "label", "n_projections", "mean", "std"])
    out.attrs.update(
        table="table3", setting=setting, classifier=classifier, method=method, baseline=baseline,
        ddof=ddof,
    )  # fmt: skip
    return out


def _recognition_accuracy(rec: dict, what: str) -> float:
    acc = rec.get("accuracy")
    if acc is None:
        fused = [r["accuracy"] for r in rec.get("records", []) if r.get("modality", "fused") == "fused"]
        if not fused:
            raise ValueError(f"recognition result {what}: no 'accuracy' and no fused records")
        acc = float(np.mean(fused))
    acc = float(acc)
    if not 0.0 <= acc <= 1.0:
        raise ValueError(f"recognition result {what}: accuracy {acc} is not in [0, 1]")
    return acc


def table1(recognition, all_behaviors=()) -> pd.DataFrame:
    """Table I: object recognition accuracy, behaviors (rows) × tools (columns).

    ``recognition``: per-context result dicts (``tool``, ``behavior``, ``accuracy``);
    ``all_behaviors``: per-tool dicts (``tool``, ``accuracy``) giving the last row,
    ``"All behaviors"``. Missing cells are NaN.
    """
    cells: dict[tuple[str, str], float] = {}
    for i, rec in enumerate(recognition):
        try:
            key = (str(rec["behavior"]), str(rec["tool"]))
        except (KeyError, TypeError):
            raise ValueError(f"recognition[{i}]: missing 'tool' or 'behavior'") from None
        if key in cells:
            raise ValueError(f"recognition[{i}]: duplicate context {key[1]}_{key[0]}")
        cells[key] = _recognition_accuracy(rec, f"{key[1]}_{key[0]}")
    for i, rec in enumerate(all_behaviors):
        try:
            key = (ALL_BEHAVIORS_ROW, str(rec["tool"]))
        except (KeyError, TypeError):
            raise ValueError(f"all_behaviors[{i}]: missing 'tool'") from None
        if key in cells:
            raise ValueError(f"all_behaviors[{i}]: duplicate tool {key[1]}")
        cells[key] = _recognition_accuracy(rec, f"all_behaviors/{key[1]}")
    behaviors = _ordered({b for b, _ in cells if b != ALL_BEHAVIORS_ROW}, BEHAVIORS)
    if any(b == ALL_BEHAVIORS_ROW for b, _ in cells):
        behaviors.append(ALL_BEHAVIORS_ROW)
    tools = _ordered({t for _, t in cells}, TOOLS)
    out = pd.DataFrame(math.nan, index=pd.Index(behaviors, name="behavior"), columns=tools)
    for (b, t), acc in cells.items():
        out.loc[b, t] = acc
    out.columns.name = "tool"
    out.attrs["table"] = "table1"
    return out


def delta_matrix(
    summary: pd.DataFrame,
    contexts,
    setting: str = "aug",
    classifier: str = "mlp",
    method: str = "tl",
    baseline: str = "baseline1",
) -> pd.DataFrame:
    """Square AΔ (baseline − method) matrix, row = source context, column = target context.

    Diagonal 0 (a context transfers perfectly to itself); NaN where a projection is missing.
    """
    contexts = list(contexts)
    if len(set(contexts)) != len(contexts):
        raise ValueError("contexts: duplicate context ids")
    sub = _select(summary, setting, classifier)
    col = _delta_col(baseline, method)
    out = pd.DataFrame(math.nan, index=pd.Index(contexts, name="source"), columns=contexts)
    out.columns.name = "target"
    known = set(contexts)
    for s, t, v in zip(sub["source"], sub["target"], sub[col]):
        if s in known and t in known and s != t:
            out.loc[s, t] = v
    for c in contexts:
        out.loc[c, c] = 0.0
    out.attrs.update(
        table="delta_matrix", setting=setting, classifier=classifier, method=method,
        baseline=baseline,
    )  # fmt: skip
    return out


# ----------------------------------------------------------------------------- labels
def _initials(name: str) -> str:
    name = name.split("-", 1)[1] if name[:1].isdigit() and "-" in name else name
    return "".join(part[:1].upper() for part in name.split("-") if part)


def context_short_label(context: str) -> str:
    """Short label of a context: ``"metal-scissor_2-stirring-slow"`` -> ``"MS-SS"``."""
    tool, behavior = split_context(context)
    return f"{_initials(tool)}-{_initials(behavior)}"


# ----------------------------------------------------------------------------- display
@dataclass
class Display:
    """A table laid out for rendering: header rows of (text, span) cells, body rows of text.

    Texts are already in the target markup (Markdown or LaTeX). ``rules_after`` lists the body
    row indices followed by a rule; the first ``n_label_cols`` columns are left-aligned.
    """

    header: list[list[tuple[str, int]]]
    rows: list[list[str]]
    rules_after: tuple[int, ...] = ()
    n_label_cols: int = 1
    bold: set = field(default_factory=set)  # (row, col) of cells to set in bold
    align: str | None = None  # one of "l"/"c"/"r" per column; default: labels l, others c

    @property
    def n_cols(self) -> int:
        return sum(span for _, span in self.header[-1])

    @property
    def column_align(self) -> str:
        if self.align is not None:
            return self.align
        return "l" * self.n_label_cols + "c" * (self.n_cols - self.n_label_cols)


_TEX_ESCAPES = {
    "\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
    "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
    "Δ": r"$\Delta$", "±": r"$\pm$", "·": r"$\cdot$", "…": r"\ldots{}", "↑": r"$\uparrow$",
    "↓": r"$\downarrow$", "→": r"$\rightarrow$", "×": r"$\times$", "–": "--", "—": "---",
    "≥": r"$\geq$", "≤": r"$\leq$", "−": "$-$",
}  # fmt: skip


def _tex(text: str) -> str:
    """Plain text -> LaTeX (special characters escaped, a few symbols set in math)."""
    parts = str(text).split("AΔ")
    return r"$A\Delta$".join("".join(_TEX_ESCAPES.get(ch, ch) for ch in p) for p in parts)


def _pct(x: float, decimals: int) -> str:
    """A fraction as percent with ``decimals`` decimals (no "-0.0")."""
    s = f"{100.0 * x:.{decimals}f}"
    return s[1:] if s.startswith("-") and float(s) == 0 else s


def _pm(mean: float, std: float, target: str, decimals: int = 1) -> str:
    """``"50.6 ± 12.5%"`` (Markdown) or ``"50.6$\\pm$12.5\\%"`` (LaTeX); NaN -> "–"."""
    if mean is None or not np.isfinite(mean):
        return "–" if target == "md" else "--"
    m = _pct(mean, decimals)
    s = _pct(std, decimals) if std is not None and np.isfinite(std) else None
    if target == "md":
        return f"{m} ± {s}%" if s is not None else f"{m} ± –%"
    return f"{m}$\\pm${s}\\%" if s is not None else f"{m}$\\pm$--\\%"


def _label(text: str, target: str) -> str:
    return text if target == "md" else _tex(text)


_T2_ROWS = (
    ("baseline1", "Baseline 1 Mean Accuracy"),
    ("baseline2", "Baseline 2 Mean Accuracy"),
    ("transfer", "Transfer Mean Accuracy"),
    ("delta_b1", "Baseline 1 Mean AΔ"),
    ("delta_b2", "Baseline 2 Mean AΔ"),
    ("beats", "Transfer beats baseline 1 (projections)"),
)


def _t2_block(t2: pd.DataFrame, cols, target: str):
    """Body rows (labels + cells) of one Table II block over the (method, task) columns."""
    by = {(r.method, r.task): r for r in t2.itertuples(index=False)}
    na = "–" if target == "md" else "--"
    rows, bold = [], set()
    for i, (q, label) in enumerate(_T2_ROWS):
        cells = []
        for key in cols:
            r = by.get(key)
            if r is None:
                cells.append(na)
            elif q == "beats":
                cells.append(f"{r.n_beats_b1} / {r.n_projections}")
            else:
                cells.append(_pm(getattr(r, f"{q}_mean"), getattr(r, f"{q}_std"), target))
        if q.startswith("delta"):  # bold the method with the lowest mean AΔ for each task
            for task in {t for _, t in cols}:
                cand = [
                    (getattr(by[k], f"{q}_mean"), j)
                    for j, k in enumerate(cols)
                    if k[1] == task and k in by and np.isfinite(getattr(by[k], f"{q}_mean"))
                ]
                if len(cand) > 1:
                    bold.add((i, min(cand)[1]))
        rows.append((_label(label, target), cells))
    return rows, bold


def _t2_columns(t2: pd.DataFrame) -> list[tuple[str, str]]:
    present = set(zip(t2["method"], t2["task"]))
    methods = _ordered({m for m, _ in present}, ALL_METHODS)
    tasks = _ordered({t for _, t in present}, TASKS)
    return [(m, t) for m in methods for t in tasks]


def _t2_header(cols, label_header: list[str], target: str):
    top = [("", 1)] * len(label_header)
    for m in dict.fromkeys(m for m, _ in cols):
        top.append((METHOD_LABELS.get(m, m), sum(1 for mm, _ in cols if mm == m)))
    bottom = [(h, 1) for h in label_header] + [(TASK_LABELS.get(t, t), 1) for _, t in cols]
    return [[(_label(t, target), s) for t, s in row] for row in (top, bottom)]


def _display_table2(t2: pd.DataFrame, target: str) -> Display:
    cols = _t2_columns(t2)
    block, bold = _t2_block(t2, cols, target)
    rows = [[label] + cells for label, cells in block]
    bold = {(i, j + 1) for i, j in bold}
    return Display(_t2_header(cols, [""], target), rows, (2, 4), 1, bold)


def _display_ablations(ab: pd.DataFrame, target: str) -> Display:
    cols = _t2_columns(ab)
    rows, rules, bold = [], [], set()
    for (c, s), part in ab.groupby(["classifier", "setting"], sort=False):
        block, b = _t2_block(part, cols, target)
        name = f"{CLASSIFIER_LABELS.get(c, c)}, {SETTING_LABELS.get(s, s)}"
        bold |= {(len(rows) + i, j + 2) for i, j in b}
        for i, (label, cells) in enumerate(block):
            rows.append([_label(name, target) if i == 0 else "", label] + cells)
        rules.append(len(rows) - 1)
    return Display(_t2_header(cols, ["Classifier", ""], target), rows, tuple(rules[:-1]), 2, bold)


def _display_table3(t3: pd.DataFrame, target: str) -> Display:
    na = "–" if target == "md" else "---"
    head_top, head_bottom, columns = [], [], []
    for task, group_name in (("cross_tool", "Behaviors"), ("cross_behavior", "Tools")):
        part = t3[t3["task"] == task]
        if part.empty:
            continue
        head_top.append((_label(TASK_LABELS[task], target), 2))
        head_bottom += [(_label(group_name, target), 1), (_label("Mean AΔ", target), 1)]
        columns.append([(_label(r.label, target), _pm(r.mean, r.std, target)) for r in part.itertuples()])
    rows = []
    for parts in zip_longest(*columns, fillvalue=(na, na)):
        rows.append([x for pair in parts for x in pair])
    return Display([head_top, head_bottom], rows, (), 0, align="lc" * len(columns))


def _display_table1(t1: pd.DataFrame, target: str) -> Display:
    na = "–" if target == "md" else "--"
    tools = list(t1.columns)
    header = [
        [("", 1), (_label("Tools", target), len(tools))],
        [(_label("Behaviors", target), 1)] + [(_label(tool_label(t), target), 1) for t in tools],
    ]
    rows, rules = [], ()
    for b, values in t1.iterrows():
        if b == ALL_BEHAVIORS_ROW:
            rules = (len(rows) - 1,)
            name = ALL_BEHAVIORS_ROW
        else:
            name = behavior_label(b)
        cells = [_pct(v, 2) if np.isfinite(v) else na for v in values]
        rows.append([_label(name, target)] + cells)
    return Display(header, rows, rules, 1)


def _display_delta_matrix(dm: pd.DataFrame, target: str) -> Display:
    na = "–" if target == "md" else "--"
    header = [
        [(_label("Source \\ Target" if target == "md" else "Source / Target", target), 1)]
        + [(_label(context_short_label(c), target), 1) for c in dm.columns]
    ]
    rows = [
        [_label(context_short_label(s), target)] + [_pct(v, 1) if np.isfinite(v) else na for v in values]
        for s, values in dm.iterrows()
    ]
    return Display(header, rows, (), 1)


_CONDITION_LABELS = {"baseline1": "Baseline 1", "baseline2": "Baseline 2", **METHOD_LABELS}


def _fusion_conditions(ft: pd.DataFrame) -> list[str]:
    return [c.removesuffix("_mean") for c in ft.columns if c.endswith("_mean")]


def _display_fusion(ft: pd.DataFrame, target: str) -> Display:
    na = "–" if target == "md" else "--"
    tasks = _ordered(ft["task"], TASKS)
    conds = [c for c in _fusion_conditions(ft) if ft[f"{c}_mean"].notna().any()]
    top = [("", 1), ("", 1)] + [(_label(TASK_LABELS.get(t, t), target), len(conds)) for t in tasks]
    bottom = [(_label("Classifier", target), 1), (_label("Fusion", target), 1)]
    bottom += [(_label(_CONDITION_LABELS.get(c, c), target), 1) for _ in tasks for c in conds]
    by = {(r.classifier, r.fusion, r.task): r for r in ft.itertuples(index=False)}
    rows, rules = [], []
    for c in dict.fromkeys(ft["classifier"]):
        rule_names = list(dict.fromkeys(ft.loc[ft["classifier"] == c, "fusion"]))
        for i, rule in enumerate(rule_names):
            cells = []
            for t in tasks:
                r = by.get((c, rule, t))
                for cond in conds:
                    cells.append(
                        na if r is None else _pm(getattr(r, f"{cond}_mean"), getattr(r, f"{cond}_std"), target)
                    )
            name = CLASSIFIER_LABELS.get(c, c) if i == 0 else ""
            rows.append([_label(name, target), _label(FUSION_LABELS.get(rule, rule), target)] + cells)
        rules.append(len(rows) - 1)
    return Display([top, bottom], rows, tuple(rules[:-1]), 2)


def _display_multi_source(ms: pd.DataFrame, target: str) -> Display:
    heads = ["Group", "Setting", "Target", "Sources", "Multi-source", "Best single (source)", "Mean single",
             "Multi − best", "Multi − mean", "Baseline 1", "Baseline 2"]  # fmt: skip
    rows = []
    for r in ms.itertuples(index=False):
        names = ", ".join(context_short_label(c) for c in r.sources.split(GROUP_SEP))
        best = f"{_pct(r.best_single, 1)} ({context_short_label(r.best_source)})"
        rows.append(
            [_label(x, target) for x in (r.group, SETTING_LABELS.get(r.setting, r.setting),
                                         context_short_label(r.target), names)]
            + [_pct(r.multi, 1), _label(best, target), _pct(r.mean_single, 1), _pct(r.multi_minus_best, 1),
               _pct(r.multi_minus_mean, 1), _pct(r.baseline1, 1), _pct(r.baseline2, 1)]
        )  # fmt: skip
    if len(ms) > 1:
        m = ms[list(MULTI_SOURCE_VALUES)].mean()
        rows.append(
            [_label(f"mean of {len(ms)}", target), "", "", ""]
            + [_pct(m["multi"], 1), _pct(m["best_single"], 1)]
            + [_pct(m[c], 1) for c in MULTI_SOURCE_VALUES[2:]]
        )
    rules = (len(rows) - 2,) if len(ms) > 1 else ()
    return Display([[(_label(h, target), 1) for h in heads]], rows, rules, 4)


def _display_generic(df: pd.DataFrame, target: str) -> Display:
    header = [[(_label(str(df.index.name or ""), target), 1)]]
    header[0] += [(_label(str(c), target), 1) for c in df.columns]
    rows = [[_label(str(i), target)] + [_label(str(v), target) for v in r] for i, r in df.iterrows()]
    return Display(header, rows, (), 1)


_DISPLAYS = {
    "table1": _display_table1,
    "table2": _display_table2,
    "ablations": _display_ablations,
    "table3": _display_table3,
    "delta_matrix": _display_delta_matrix,
    "fusion": _display_fusion,
    "multi_source": _display_multi_source,
}


def _display(table, target: str, kind: str | None) -> Display:
    if isinstance(table, Display):
        return table
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"table: expected a DataFrame or Display, got {type(table).__name__}")
    kind = kind or table.attrs.get("table")
    if kind is None:
        return _display_generic(table, target)
    if kind not in _DISPLAYS:
        raise ValueError(f"table: no layout for kind {kind!r}; expected one of {list(_DISPLAYS)}")
    return _DISPLAYS[kind](table, target)


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def to_markdown(table, caption: str = "", provenance: str | None = None, kind=None) -> str:
    """Markdown (pipe table) of a table; caption above it, provenance line below it."""
    d = _display(table, "md", kind)
    # one header row: the texts of all header levels over each column, joined
    names = [[] for _ in range(d.n_cols)]
    for row in d.header:
        j = 0
        for text, span in row:
            for k in range(j, j + span):
                if text:
                    names[k].append(text)
            j += span
    head = [" · ".join(n) for n in names]
    align = [":---" if a == "l" else "---:" for a in d.column_align]
    lines = []
    if caption:
        lines += [caption, ""]
    lines.append("| " + " | ".join(_md_cell(h) for h in head) + " |")
    lines.append("|" + "|".join(align) + "|")
    for i, row in enumerate(d.rows):
        cells = [f"**{c}**" if (i, j) in d.bold and c else c for j, c in enumerate(row)]
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    if provenance:
        lines += ["", f"*{provenance}*"]
    return "\n".join(lines) + "\n"


def to_latex(
    table,
    caption: str = "",
    label: str = "",
    provenance: str | None = None,
    kind=None,
    width: str = r"0.95\columnwidth",
) -> str:
    """A booktabs ``table`` environment in the paper's style; provenance ends the caption.

    ``caption`` is plain text (special characters are escaped). Needs ``booktabs`` and
    ``graphicx`` (for ``\\resizebox``).
    """
    d = _display(table, "tex", kind)
    text = _tex(caption)
    if provenance:
        text = f"{text} ({_tex(provenance)})" if text else _tex(provenance)
    spec = d.column_align
    lines = [r"\begin{table}", rf"\caption{{\small {text}}}"]
    if label:
        lines.append(rf"\label{{{label}}}")
    lines += [r"\scriptsize", r"\centering", rf"\resizebox{{{width}}}{{!}}{{%"]
    lines += [rf"\begin{{tabular}}{{{spec}}}", r"\toprule"]
    for h, row in enumerate(d.header):
        last = h == len(d.header) - 1
        cells, rules, j = [], [], 0
        for text_, span in row:
            content = rf"\textit{{\textbf{{{text_}}}}}" if text_ else ""
            if span > 1:
                cells.append(rf"\multicolumn{{{span}}}{{c}}{{{content}}}")
            else:
                cells.append(content)
            if not last and text_:
                rules.append(rf"\cmidrule(lr){{{j + 1}-{j + span}}}")
            j += span
        lines.append(" & ".join(cells) + r" \\")
        if rules:
            lines.append(" ".join(rules))
    lines.append(r"\midrule")
    for i, row in enumerate(d.rows):
        cells = [rf"\textbf{{{c}}}" if (i, j) in d.bold and c else c for j, c in enumerate(row)]
        lines.append(" & ".join(cells) + r" \\")
        if i in d.rules_after:
            lines.append(r"\midrule")
    lines += [r"\bottomrule", r"\end{tabular}%", "}", r"\end{table}"]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- tidy CSV
def to_long(table: pd.DataFrame, kind: str | None = None) -> pd.DataFrame:
    """Tidy long frame of a table, one row per cell, numeric values in percent.

    * table1: tool, behavior (``"all"`` for the all-behaviors row), accuracy_percent
    * table2 / ablations: [classifier, setting,] method, task, quantity, statistic
      (mean | std | count), value, unit (percent | projections)
    * table3: task, group, label, n_projections, mean_percent, std_percent
    * delta_matrix: source, target, delta_percent (diagonal included, missing omitted)
    * fusion: classifier, fusion, optimistic, task, condition, n_projections, mean_percent,
      std_percent
    * multi_source: one row per group and target, its values as ``<value>_percent``
    """
    kind = kind or table.attrs.get("table")
    if kind == "table1":
        long = table.rename(index={ALL_BEHAVIORS_ROW: "all"}).stack(future_stack=True)
        long = long.rename("accuracy_percent").reset_index()
        long["accuracy_percent"] *= 100.0
        return long[["tool", "behavior", "accuracy_percent"]]
    if kind in ("table2", "ablations"):
        lead = [c for c in ("classifier", "setting") if c in table.columns]
        rows = []
        for r in table.to_dict("records"):
            base = {c: r[c] for c in lead + ["method", "task"]}
            for q in QUANTITIES:
                for stat in ("mean", "std"):
                    rows.append(
                        base | {"quantity": q, "statistic": stat,
                                "value": 100.0 * r[f"{q}_{stat}"], "unit": "percent"}
                    )  # fmt: skip
            for q, col in (("beats_b1", "n_beats_b1"), ("projections", "n_projections")):
                rows.append(
                    base | {"quantity": q, "statistic": "count", "value": float(r[col]),
                            "unit": "projections"}
                )  # fmt: skip
        cols = lead + ["method", "task", "quantity", "statistic", "value", "unit"]
        return pd.DataFrame(rows, columns=cols)
    if kind == "table3":
        long = table[["task", "group", "label", "n_projections"]].copy()
        long["mean_percent"] = 100.0 * table["mean"]
        long["std_percent"] = 100.0 * table["std"]
        return long.reset_index(drop=True)
    if kind == "delta_matrix":
        long = table.stack(future_stack=True).rename("delta_percent").reset_index()
        long["delta_percent"] *= 100.0
        return long.dropna(subset=["delta_percent"]).reset_index(drop=True)
    if kind == "fusion":
        rows = [
            {c: r[c] for c in ("classifier", "fusion", "optimistic", "task", "n_projections")}
            | {"condition": cond, "mean_percent": 100.0 * r[f"{cond}_mean"],
               "std_percent": 100.0 * r[f"{cond}_std"]}
            for r in table.to_dict("records")
            for cond in _fusion_conditions(table)
        ]  # fmt: skip
        cols = ["classifier", "fusion", "optimistic", "task", "condition", "n_projections",
                "mean_percent", "std_percent"]  # fmt: skip
        return pd.DataFrame(rows, columns=cols).dropna(subset=["mean_percent"]).reset_index(drop=True)
    if kind == "curve":
        long = table[["task", "n_shared", "condition", "n_projections", "n_values"]].copy()
        long["mean_percent"] = 100.0 * table["mean"]
        long["std_percent"] = 100.0 * table["std"]
        return long.reset_index(drop=True)
    if kind == "multi_source":
        long = table.drop(columns=list(MULTI_SOURCE_VALUES)).copy()
        for c in MULTI_SOURCE_VALUES:
            long[f"{c}_percent"] = 100.0 * table[c]
        return long.reset_index(drop=True)
    raise ValueError(f"table: no tidy form for kind {kind!r}")


def default_caption(table: pd.DataFrame, kind: str | None = None) -> str:
    """A short plain-text caption naming what the table shows and its setting."""
    kind = kind or table.attrs.get("table")
    a = table.attrs
    cls = CLASSIFIER_LABELS.get(a.get("classifier"), a.get("classifier"))
    setting = SETTING_LABELS.get(a.get("setting"), a.get("setting"))
    if kind == "table1":
        return (
            "Recognition accuracy (%) of the run's objects for each tool and behavior "
            "(k-fold cross-validation over trials, modalities fused); last row: fusion over "
            "all behaviors (↑)."
        )
    std = f"std (ddof {a['ddof']})" if a.get("ddof") is not None else "std"
    if kind == "table2":
        return (
            f"Mean accuracy (↑) and AΔ (↓) of transfer and both baselines over cross-tool and "
            f"cross-behavior projections ({cls}, {setting}); mean ± {std} over projections."
        )
    if kind == "ablations":
        return (
            "Table II for each classifier and augmentation setting, with KEMA's sign-aligned "
            f"variant where it was run: mean accuracy (↑) and AΔ (↓), mean ± {std} over projections."
        )
    if kind == "table3":
        m = METHOD_LABELS.get(a.get("method"), a.get("method"))
        return (
            f"Mean AΔ (baseline 1 − {m}) per behavior over cross-tool projections and per tool "
            f"over cross-behavior projections ({cls}, {setting}); mean ± {std} (↓)."
        )
    if kind == "fusion":
        return (
            f"Fused accuracy (↑) of each classifier under each rule that fuses the modalities "
            f"({setting}); mean ± {std} over projections. † Weights by test accuracy look at the "
            f"test labels: an optimistic upper bound, not a result."
        )
    if kind == "multi_source":
        m = METHOD_LABELS.get(a.get("method"), a.get("method"))
        return (
            f"Multi-source transfer ({m}, {cls}, fused): accuracy (↑) of a target learning from all "
            f"sources of its group at once, against the best and the mean of the single-source "
            f"projections of the same sources into it; the group's own baselines; means over repeats."
        )
    if kind == "delta_matrix":
        m = METHOD_LABELS.get(a.get("method"), a.get("method"))
        return (
            f"AΔ (baseline 1 − {m}, %) of every projection, row = source context, column = "
            f"target context ({cls}, {setting}); diagonal 0. Labels: tool and behavior initials."
        )
    return ""


# ----------------------------------------------------------------------------- writers
def write_markdown(path, table, caption: str = "", provenance: str | None = None, kind=None):
    """Atomically write :func:`to_markdown` to ``path``."""
    write_text(path, to_markdown(table, caption, provenance, kind=kind))


def write_latex(path, table, caption: str = "", label: str = "", provenance: str | None = None, kind=None):
    """Atomically write :func:`to_latex` to ``path``."""
    write_text(path, to_latex(table, caption, label, provenance, kind=kind))


def write_csv(path, table, provenance: str | None = None, kind=None):
    """Atomically write the tidy :func:`to_long` CSV, led by a ``# provenance: …`` line.

    ``table`` may also be an already tidy DataFrame without a kind (written as is).
    """
    kind = kind or (table.attrs.get("table") if isinstance(table, pd.DataFrame) else None)
    long = to_long(table, kind) if kind else table
    with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        if provenance:
            fh.write(f"# provenance: {provenance.replace(chr(10), ' ')}\n")
        long.to_csv(fh, index=False, lineterminator="\n")


def read_csv(path) -> pd.DataFrame:
    """Read a CSV written by :func:`write_csv` (its ``#`` comment line skipped)."""
    return pd.read_csv(path, comment="#")


def write_table(
    table,
    csv=None,
    markdown=None,
    latex=None,
    caption: str | None = None,
    label: str = "",
    provenance: str | None = None,
):
    """Write any of the CSV / Markdown / LaTeX forms of a table (``None`` skips one).

    ``caption`` defaults to :func:`default_caption`.
    """
    caption = default_caption(table) if caption is None else caption
    if csv is not None:
        write_csv(csv, table, provenance)
    if markdown is not None:
        write_markdown(markdown, table, caption, provenance)
    if latex is not None:
        write_latex(latex, table, caption, label, provenance)
