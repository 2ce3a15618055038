"""The paper's tables as data frames, from the transfer summary and the recognition results.

Every function takes frames or dicts and returns a DataFrame of fractions in [0, 1]; each
carries ``df.attrs["table"]`` (its kind), which :mod:`.render` lays out.

Decisions:

* ``std`` over projections takes ``ddof`` as an argument (the workflow passes
  ``tables.std_ddof``: 0, np.std's default, under the released protocol; 1, the sample std,
  under equalized); with ``ddof`` or fewer projections it is NaN and renders as "–". Captions
  name the ddof.
* Tables II, III, the ablations and the AΔ matrix read the paper's fusion rule (modality
  ``"fused"``); the fusion table reads every rule's fused modality.
* KEMA's sign-aligned variant (condition ``kema_aligned``) is a method of its own in the
  summary and the ablations; Table II keeps the paper's two methods.
* A projection's AΔ vs baseline ``b`` for method ``m`` is the mean over its repeats of
  ``acc[b] − acc[m]`` on the fused modality (= difference of the means when no repeat is
  missing a condition).
* "Transfer beats baseline 1" counts projections whose mean transfer accuracy is strictly
  above their mean baseline-1 accuracy.
* The fusion table shows the run's main setting: aug where the run has it.
* Chance level (``chance`` = 1 / the number of novel objects, ``alpha`` = ``tables.chance_alpha``):
  a condition's accuracy is "at chance" (``<q>_chance``) when its mean over projections is not
  above chance by a one-sided t-test over the projections' repeat-means (:func:`at_chance`);
  an AΔ against a baseline at chance is not meaningful. ``chance=None`` flags nothing.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...evaluation import fuse
from ...evaluation.classify import KINDS as CLASSIFIERS
from ...vocabulary import BEHAVIORS, GROUP_SEP, TOOLS, TRANSFER_TASKS, behavior_label, split_context, tool_label
from .summary import ALL_METHODS, BASELINES, CONDITIONS, METHODS, RECORD_COLUMNS, SETTINGS

SUMMARY_KEYS = ["setting", "classifier", "source", "target", "task"]
#: per-(method, task) quantities of Table II, in display order
QUANTITIES = ("baseline1", "baseline2", "transfer", "delta_b1", "delta_b2")
#: the accuracies among them, each tested against chance (``<q>_chance``)
ACCURACIES = QUANTITIES[:3]
ALL_BEHAVIORS_ROW = "All behaviors"
#: the transfer tables of :func:`transfer_tables`, by output name
TRANSFER_TABLES = ("table2_transfer", "table3_delta", "ablations", "fusion")


def mean_std(values: pd.Series, ddof: int) -> tuple[float, float]:
    """Mean and std (``ddof``) of the non-missing ``values``; NaN where too few."""
    v = values.dropna()
    return (
        float(v.mean()) if len(v) else math.nan,
        float(v.std(ddof=ddof)) if len(v) > ddof else math.nan,
    )


def at_chance(values: pd.Series, chance: float | None, alpha: float = 0.05) -> bool:
    """Whether the mean of ``values`` (one accuracy per projection) is not above ``chance`` by a
    one-sided t-test at level ``alpha``: mean − t(1 − alpha, n − 1) · s / √n ≤ chance, s the
    sample std (ddof 1). One value: at chance unless above it (nothing to test against);
    none, or ``chance`` None: False."""
    v = values.dropna()
    if chance is None or v.empty:
        return False
    mean = float(v.mean())
    if len(v) < 2:
        return mean <= chance
    from scipy.stats import t

    lower = mean - float(t.ppf(1.0 - alpha, len(v) - 1)) * float(v.std(ddof=1)) / math.sqrt(len(v))
    return bool(lower <= chance)


def _chance_attrs(chance, alpha) -> dict:
    return {"chance": chance, "chance_alpha": alpha}


def _delta_col(baseline: str, method: str) -> str:
    return f"delta_{'b1' if baseline == 'baseline1' else 'b2'}_{method}"


def projection_summary(df: pd.DataFrame, order=()) -> pd.DataFrame:
    """Per (setting, classifier, source, target, task): repeat-means of fused accuracy.

    Columns: the keys, ``n_repeats``, ``baseline1``, ``baseline2``, ``tl``, ``kema`` (and any
    other condition present, e.g. ``kema_aligned``) and ``delta_b1_<m>`` = mean over repeats
    of (baseline1 − m), ``delta_b2_<m>`` likewise, for m in {tl, kema} and every other
    non-baseline condition present. Conditions absent from the records give NaN columns; the
    other conditions follow the paper's in ``order`` (the configured methods), then by name.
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
    extra = _ordered(set(wide.columns) - set(CONDITIONS), [c for c in order if c not in CONDITIONS])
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
    # the conditions of methods beyond the paper's (plug-ins), each a block of its own in the tables
    summary.attrs["other_methods"] = [c for c in extra if c not in BASELINES and c not in ALL_METHODS]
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
    tasks=TRANSFER_TASKS,
    ddof: int = 1,
    chance: float | None = None,
    alpha: float = 0.05,
) -> pd.DataFrame:
    """Table II: one row per (method, task) present.

    Columns: method, task, n_projections, n_beats_b1 (transfer > baseline 1, strictly),
    ``<q>_mean`` / ``<q>_std`` over projections (fractions) for q in baseline1, baseline2,
    transfer, delta_b1 (baseline 1 − transfer), delta_b2, and ``<q>_chance`` for q in
    baseline1, baseline2, transfer (:func:`at_chance`).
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
                row[f"{q}_mean"], row[f"{q}_std"] = mean_std(values[q], ddof)
            for q in ACCURACIES:
                row[f"{q}_chance"] = at_chance(values[q], chance, alpha)
            rows.append(row)
    columns = ["method", "task", "n_projections", "n_beats_b1"] + [
        f"{q}_{s}" for q in QUANTITIES for s in ("mean", "std")
    ]
    columns += [f"{q}_chance" for q in ACCURACIES]
    out = pd.DataFrame(rows, columns=columns)
    out.attrs.update(table="table2", setting=setting, classifier=classifier, ddof=ddof, **_chance_attrs(chance, alpha))
    return out


def ablations(
    summary: pd.DataFrame, ddof: int = 1, methods=ALL_METHODS, chance: float | None = None, alpha: float = 0.05
) -> pd.DataFrame:
    """Table II for every (classifier, setting) present, stacked (classifiers in registry order),
    for every method of ``methods`` present (KEMA's sign-aligned variant included)."""
    present = set(zip(summary["classifier"], summary["setting"]))
    parts = []
    for c in _ordered(summary["classifier"], CLASSIFIERS):
        for s in SETTINGS:
            if (c, s) in present:
                t = table2(summary, setting=s, classifier=c, methods=methods, ddof=ddof, chance=chance, alpha=alpha)
                t.insert(0, "setting", s)
                t.insert(0, "classifier", c)
                parts.append(t)
    if not parts:
        raise ValueError(f"summary: none of {CLASSIFIERS} × {SETTINGS} present")
    out = pd.concat(parts, ignore_index=True)
    out.attrs = {"table": "ablations", "ddof": ddof, **_chance_attrs(chance, alpha)}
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


def fusion_table(
    fsummary: pd.DataFrame,
    setting: str = "aug",
    tasks=TRANSFER_TASKS,
    ddof: int = 1,
    chance: float | None = None,
    alpha: float = 0.05,
    others=(),
) -> pd.DataFrame:
    """Each classifier's fused accuracy under each fusion rule, per task (one setting);
    ``others``: the conditions beyond the paper's, after its (where present).

    One row per (classifier, fusion, task) present: ``optimistic`` (the rule looks at the test
    labels), ``n_projections``, ``<condition>_mean`` / ``_std`` over projections for
    baseline 1, baseline 2 and each method, and ``<condition>_chance`` (:func:`at_chance`).
    """
    sub = fsummary[fsummary["setting"] == setting]
    if sub.empty:
        raise ValueError(f"summary: no projections for setting={setting!r}")
    conds = list(dict.fromkeys(c for c in (*CONDITIONS, *ALL_METHODS, *others) if c in sub.columns or c in CONDITIONS))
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
                    v = proj[cond] if cond in proj.columns else pd.Series(dtype=float)
                    row[f"{cond}_mean"], row[f"{cond}_std"] = mean_std(v, ddof)
                    row[f"{cond}_chance"] = at_chance(v, chance, alpha)
                rows.append(row)
    columns = ["classifier", "fusion", "optimistic", "task", "n_projections"] + [
        f"{c}_{s}" for c in conds for s in ("mean", "std", "chance")
    ]
    out = pd.DataFrame(rows, columns=columns)
    out.attrs.update(table="fusion", setting=setting, ddof=ddof, **_chance_attrs(chance, alpha))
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
        mean, std = mean_std(part["accuracy"], ddof)
        rows.append({"task": task, "n_shared": int(n), "condition": cond,
                     "n_projections": int(part[["source", "target"]].drop_duplicates().shape[0]),
                     "n_values": int(part["accuracy"].notna().sum()), "mean": mean, "std": std})  # fmt: skip
    out = pd.DataFrame(rows, columns=["task", "n_shared", "condition", "n_projections", "n_values", "mean", "std"])
    order = {c: i for i, c in enumerate(list(CONDITIONS) + sorted(set(out["condition"]) - set(CONDITIONS)))}
    tasks = {t: i for i, t in enumerate(_ordered(out["task"], TRANSFER_TASKS))}
    keys = out.assign(_task=out["task"].map(tasks), _cond=out["condition"].map(order))
    out = out.loc[keys.sort_values(["_task", "n_shared", "_cond"]).index].reset_index(drop=True)
    out.attrs.update(table="curve", ddof=ddof)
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
    chance: float | None = None,
    alpha: float = 0.05,
    others=(),
) -> pd.DataFrame:
    """Table III: mean ± std AΔ (baseline − method) per behavior over the cross-tool
    projections and per tool over the cross-behavior projections.

    Columns: task, group (behavior or tool folder name), label, n_projections, mean, std and
    ``baseline_chance``: the baseline at chance over the group's projections (:func:`at_chance`;
    its AΔ is then not meaningful). ``others``: methods beyond the paper's, each a block of its
    own after ``method``'s (rows with a leading ``method`` column; none: the paper's table).
    """
    blocks = [m for m in (method, *others) if m in summary.columns and summary[m].notna().any()]
    if others and len(blocks) > 1:
        parts = []
        for m in blocks:
            part = table3(summary, setting, classifier, m, baseline, ddof, chance, alpha)
            part.insert(0, "method", m)
            parts.append(part)
        out = pd.concat(parts, ignore_index=True)
        out.attrs = dict(parts[0].attrs, method=None, methods=blocks)
        return out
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
        group = proj["source"].map(lambda c, part=part: split_context(c)[part])
        for g in _ordered(group, order):
            mean, std = mean_std(proj.loc[group == g, col], ddof)
            rows.append(
                {
                    "task": task,
                    "group": g,
                    "label": labeler(g),
                    "n_projections": int((group == g).sum()),
                    "mean": mean,
                    "std": std,
                    "baseline_chance": at_chance(proj.loc[group == g, baseline], chance, alpha),
                }
            )
    out = pd.DataFrame(rows, columns=["task", "group", "label", "n_projections", "mean", "std", "baseline_chance"])
    out.attrs.update(
        table="table3", setting=setting, classifier=classifier, method=method, baseline=baseline,
        ddof=ddof, **_chance_attrs(chance, alpha),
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


def main_setting(summary: pd.DataFrame) -> str:
    """The setting the single-setting tables show: aug where the summary has it."""
    settings = set(summary["setting"].astype(str))
    if not settings:
        raise ValueError("summary: no projections")
    return "aug" if "aug" in settings else sorted(settings)[0]


def transfer_tables(
    summary: pd.DataFrame,
    ddof: int = 1,
    chance: float | None = None,
    alpha: float = 0.05,
    methods=(),
    labels=None,
) -> dict[str, pd.DataFrame]:
    """Table II, Table III, the ablations and the fusion table of a transfer summary,
    by :data:`TRANSFER_TABLES` name; ``chance`` and ``alpha`` flag chance-level conditions.

    ``methods``: the configured methods, in order (the paper's keep the paper's layout; the
    others follow in this order, each with blocks of its own); ``labels``: how to print a
    condition that the package does not know (a plug-in's), recorded in each table's attrs."""
    projections = projection_summary(summary, order=methods)
    flags = {"ddof": ddof, "chance": chance, "alpha": alpha}
    other = projections.attrs["other_methods"]
    fused = fusion_summary(summary)
    built = {
        "table2_transfer": table2(projections, methods=[*METHODS, *other], **flags),
        "table3_delta": table3(projections, others=other, **flags),
        "ablations": ablations(projections, methods=[*ALL_METHODS, *other], **flags),
        "fusion": fusion_table(fused, setting=main_setting(summary), others=other, **flags),
    }
    for table in built.values():
        if labels:
            table.attrs["labels"] = dict(labels)
    return built


def chance_conditions(ablations_table: pd.DataFrame, fusion: pd.DataFrame | None = None) -> list[str]:
    """One line per condition at chance in the ablations (every classifier, setting, task and
    condition; a baseline once) and in the fusion table's other rules: classifier, setting,
    task, condition, its mean and the projection count."""
    chance = ablations_table.attrs.get("chance")
    lines: dict[tuple, str] = {}

    def add(key, where, cond, mean, n):
        lines.setdefault(
            key,
            f"{where}: {cond} {100 * mean:.1f} % is not distinguishable from chance "
            f"({100 * chance:.1f} %) over {n} projection{'s' if n != 1 else ''}",
        )

    for r in ablations_table.to_dict("records"):
        where = f"{r['classifier']}, {r['setting']}, {r['task']}"
        for q in ACCURACIES:
            if r[f"{q}_chance"]:
                cond = r["method"] if q == "transfer" else q
                add(
                    (r["classifier"], r["setting"], r["task"], cond, ""),
                    where,
                    cond,
                    r[f"{q}_mean"],
                    r["n_projections"],
                )
    if fusion is not None:
        conds = [c.removesuffix("_chance") for c in fusion.columns if c.endswith("_chance")]
        for r in fusion.to_dict("records"):
            if r["fusion"] == fuse.DEFAULT_RULE:
                continue  # the ablations' rows
            where = f"{r['classifier']}, {fusion.attrs.get('setting')}, {r['task']}, fusion {r['fusion']}"
            for cond in conds:
                if r[f"{cond}_chance"]:
                    key = (r["classifier"], fusion.attrs.get("setting"), r["task"], cond, r["fusion"])
                    add(key, where, cond, r[f"{cond}_mean"], r["n_projections"])
    return list(lines.values())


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
