"""Tables laid out as Markdown, LaTeX and tidy (long) frames for CSV.

Each frame of :mod:`.aggregate` carries ``df.attrs["table"]`` (its kind), which picks its
layout here; a frame without one is rendered cell by cell. Fractions are shown in percent.
Nothing here touches a file (:mod:`.io` writes what these return).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import zip_longest

import numpy as np
import pandas as pd

from ...evaluation.classify import LABELS as CLASSIFIER_LABELS
from ...methods import LABELS
from ...vocabulary import GROUP_SEP, TRANSFER_TASKS, behavior_label, split_context, tool_label
from .aggregate import ALL_BEHAVIORS_ROW, MULTI_SOURCE_VALUES, QUANTITIES, _ordered
from .summary import ALL_METHODS

METHOD_LABELS = LABELS
TASK_LABELS = {"cross_tool": "Cross-Tool", "cross_behavior": "Cross-Behavior"}
FUSION_LABELS = {
    "train_accuracy": "training accuracy",
    "uniform": "uniform",
    "test_accuracy": "test accuracy †",
}  # † optimistic (fuse.OPTIMISTIC)
SETTING_LABELS = {"aug": "aug", "noaug": "no aug"}
#: marks of a chance-level accuracy and of an AΔ against a chance-level baseline
CHANCE_MARK, NOT_MEANINGFUL_MARK = "§", "‡"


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
    notes: tuple[str, ...] = ()  # footnotes (plain text): below the table, or ending the caption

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
    "≥": r"$\geq$", "≤": r"$\leq$", "−": "$-$", "§": r"\S{}", "‡": r"\ddag{}",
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
        return _na(target)
    m = _pct(mean, decimals)
    s = _pct(std, decimals) if std is not None and np.isfinite(std) else None
    if target == "md":
        return f"{m} ± {s}%" if s is not None else f"{m} ± –%"
    return f"{m}$\\pm${s}\\%" if s is not None else f"{m}$\\pm$--\\%"


def _na(target: str, tex: str = "--") -> str:
    """The text of a missing value: an en dash ("–" in Markdown, ``tex`` in LaTeX)."""
    return "–" if target == "md" else tex


def _label(text: str, target: str) -> str:
    return text if target == "md" else _tex(text)


def _marked(text: str, mark: str, on, target: str) -> str:
    """``text`` followed by ``mark`` when ``on``."""
    return f"{text} {_label(mark, target)}" if on else text


def _chance_notes(table: pd.DataFrame, chance_marked: bool, delta_marked: bool) -> tuple[str, ...]:
    """The footnotes of the marks a table uses."""
    a, notes = table.attrs, []
    if chance_marked:
        notes.append(
            f"{CHANCE_MARK} Not distinguishable from chance ({_pct(a['chance'], 1)} % = 1 / the novel objects): "
            f"the mean over projections is not above it by a one-sided t-test at α = {a['chance_alpha']:g}."
        )
    if delta_marked:
        notes.append(f"{NOT_MEANINGFUL_MARK} Against a chance-level baseline: not meaningful.")
    return tuple(notes)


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
    na = _na(target)
    rows, bold, marks = [], set(), set()
    for i, (q, label) in enumerate(_T2_ROWS):
        cells = []
        for key in cols:
            r = by.get(key)
            if r is None:
                cells.append(na)
                continue
            # a chance-level accuracy is marked; an AΔ (or the count) against such a baseline too
            against = _AGAINST.get("beats_b1" if q == "beats" else q)
            if against:
                mark, on = NOT_MEANINGFUL_MARK, getattr(r, f"{against}_chance", False)
            else:
                mark, on = CHANCE_MARK, getattr(r, f"{q}_chance", False)
            if on:
                marks.add(mark)
            if q == "beats":
                text = f"{r.n_beats_b1} / {r.n_projections}"
            else:
                text = _pm(getattr(r, f"{q}_mean"), getattr(r, f"{q}_std"), target)
            cells.append(_marked(text, mark, on, target))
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
    return rows, bold, marks


def _labels(table: pd.DataFrame) -> dict:
    """How to print each condition: the package's labels, with a run's plug-ins' (``attrs``)."""
    return {**METHOD_LABELS, **table.attrs.get("labels", {})}


def _t2_columns(t2: pd.DataFrame) -> list[tuple[str, str]]:
    present = set(zip(t2["method"], t2["task"]))
    methods = _ordered({m for m, _ in present}, list(dict.fromkeys([*ALL_METHODS, *t2["method"]])))
    tasks = _ordered({t for _, t in present}, TRANSFER_TASKS)
    return [(m, t) for m in methods for t in tasks]


def _t2_header(cols, label_header: list[str], target: str, labels=METHOD_LABELS):
    top = [("", 1)] * len(label_header)
    for m in dict.fromkeys(m for m, _ in cols):
        top.append((labels.get(m, m), sum(1 for mm, _ in cols if mm == m)))
    bottom = [(h, 1) for h in label_header] + [(TASK_LABELS.get(t, t), 1) for _, t in cols]
    return [[(_label(t, target), s) for t, s in row] for row in (top, bottom)]


def _display_table2(t2: pd.DataFrame, target: str) -> Display:
    cols = _t2_columns(t2)
    block, bold, marks = _t2_block(t2, cols, target)
    rows = [[label] + cells for label, cells in block]
    bold = {(i, j + 1) for i, j in bold}
    notes = _chance_notes(t2, CHANCE_MARK in marks, NOT_MEANINGFUL_MARK in marks)
    return Display(_t2_header(cols, [""], target, _labels(t2)), rows, (2, 4), 1, bold, notes=notes)


def _display_ablations(ab: pd.DataFrame, target: str) -> Display:
    cols = _t2_columns(ab)
    rows, rules, bold, marks = [], [], set(), set()
    for (c, s), part in ab.groupby(["classifier", "setting"], sort=False):
        block, b, m = _t2_block(part, cols, target)
        marks |= m
        name = f"{CLASSIFIER_LABELS.get(c, c)}, {SETTING_LABELS.get(s, s)}"
        bold |= {(len(rows) + i, j + 2) for i, j in b}
        for i, (label, cells) in enumerate(block):
            rows.append([_label(name, target) if i == 0 else "", label] + cells)
        rules.append(len(rows) - 1)
    notes = _chance_notes(ab, CHANCE_MARK in marks, NOT_MEANINGFUL_MARK in marks)
    header = _t2_header(cols, ["Classifier", ""], target, _labels(ab))
    return Display(header, rows, tuple(rules[:-1]), 2, bold, notes=notes)


def _display_table3(t3: pd.DataFrame, target: str) -> Display:
    na = _na(target, tex="---")  # an empty cell beside a longer column
    labels = _labels(t3)
    # one AΔ column per method (the paper's table: one, "Mean AΔ")
    methods = list(dict.fromkeys(t3["method"])) if "method" in t3.columns else [None]
    heads = ["Mean AΔ"] if methods == [None] else [f"AΔ {labels.get(m, m)}" for m in methods]
    head_top, head_bottom, columns = [], [], []
    for task, group_name in (("cross_tool", "Behaviors"), ("cross_behavior", "Tools")):
        part = t3[t3["task"] == task]
        if part.empty:
            continue
        head_top.append((_label(TASK_LABELS[task], target), 1 + len(methods)))
        head_bottom += [(_label(group_name, target), 1)] + [(_label(h, target), 1) for h in heads]
        by = {(getattr(r, "method", None), r.group): r for r in part.itertuples()}
        groups = list(dict.fromkeys(part["group"]))
        column = []
        for g in groups:
            cells = []
            for m in methods:
                r = by.get((m, g))
                on = r is not None and getattr(r, "baseline_chance", False)
                cells.append(na if r is None else _marked(_pm(r.mean, r.std, target), NOT_MEANINGFUL_MARK, on, target))
            label = next(r.label for (m, gg), r in by.items() if gg == g)
            column.append((_label(label, target), *cells))
        columns.append(column)
    rows = []
    for parts in zip_longest(*columns, fillvalue=(na,) * (1 + len(methods))):
        rows.append([x for group in parts for x in group])
    marked = "baseline_chance" in t3.columns and bool(t3["baseline_chance"].any())
    notes = (
        (f"{NOT_MEANINGFUL_MARK} The baseline is not distinguishable from chance over the group's projections "
         f"({_pct(t3.attrs['chance'], 1)} %, one-sided t-test at α = {t3.attrs['chance_alpha']:g}): "
         "its AΔ is not meaningful.",)
        if marked else ()
    )  # fmt: skip
    return Display([head_top, head_bottom], rows, (), 0, align=("l" + "c" * len(methods)) * len(columns), notes=notes)


def _display_table1(t1: pd.DataFrame, target: str) -> Display:
    na = _na(target)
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
    na = _na(target)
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
    na = _na(target)
    tasks = _ordered(ft["task"], TRANSFER_TASKS)
    conds = [c for c in _fusion_conditions(ft) if ft[f"{c}_mean"].notna().any()]
    top = [("", 1), ("", 1)] + [(_label(TASK_LABELS.get(t, t), target), len(conds)) for t in tasks]
    bottom = [(_label("Classifier", target), 1), (_label("Fusion", target), 1)]
    labels = {**_CONDITION_LABELS, **ft.attrs.get("labels", {})}
    bottom += [(_label(labels.get(c, c), target), 1) for _ in tasks for c in conds]
    by = {(r.classifier, r.fusion, r.task): r for r in ft.itertuples(index=False)}
    rows, rules, marked = [], [], False
    for c in dict.fromkeys(ft["classifier"]):
        rule_names = list(dict.fromkeys(ft.loc[ft["classifier"] == c, "fusion"]))
        for i, rule in enumerate(rule_names):
            cells = []
            for t in tasks:
                r = by.get((c, rule, t))
                for cond in conds:
                    if r is None:
                        cells.append(na)
                        continue
                    on = bool(getattr(r, f"{cond}_chance", False))
                    marked |= on
                    text = _pm(getattr(r, f"{cond}_mean"), getattr(r, f"{cond}_std"), target)
                    cells.append(_marked(text, CHANCE_MARK, on, target))
            name = CLASSIFIER_LABELS.get(c, c) if i == 0 else ""
            rows.append([_label(name, target), _label(FUSION_LABELS.get(rule, rule), target)] + cells)
        rules.append(len(rows) - 1)
    return Display([top, bottom], rows, tuple(rules[:-1]), 2, notes=_chance_notes(ft, marked, False))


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
    if d.notes:
        lines += [""] + [f"{n}  " if k < len(d.notes) - 1 else n for k, n in enumerate(d.notes)]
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
    text = _tex(" ".join([caption, *d.notes]).strip())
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


# ----------------------------------------------------------------------------- tidy frames
FLAG_CHANCE, FLAG_NOT_MEANINGFUL = "chance", "not_meaningful"
_AGAINST = {"delta_b1": "baseline1", "delta_b2": "baseline2", "beats_b1": "baseline1"}


def _t2_flag(row: dict, quantity: str) -> str:
    """The tidy CSV's flag of one Table II quantity."""
    if quantity in _AGAINST:
        return FLAG_NOT_MEANINGFUL if row.get(f"{_AGAINST[quantity]}_chance") else ""
    return FLAG_CHANCE if row.get(f"{quantity}_chance") else ""


def to_long(table: pd.DataFrame, kind: str | None = None) -> pd.DataFrame:
    """Tidy long frame of a table, one row per cell, numeric values in percent.

    * table1: tool, behavior (``"all"`` for the all-behaviors row), accuracy_percent
    * table2 / ablations: [classifier, setting,] method, task, quantity, statistic
      (mean | std | count), value, unit (percent | projections), flag
    * table3: (method, where the table has a block per method) task, group, label, n_projections,
      mean_percent, std_percent, flag
    * delta_matrix: source, target, delta_percent (diagonal included, missing omitted)
    * fusion: classifier, fusion, optimistic, task, condition, n_projections, mean_percent,
      std_percent, flag

    ``flag``: ``chance`` (an accuracy not distinguishable from chance), ``not_meaningful`` (an
    AΔ, or the count of projections beating baseline 1, against such a baseline) or empty.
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
                flag = _t2_flag(r, q)
                for stat in ("mean", "std"):
                    rows.append(
                        base | {"quantity": q, "statistic": stat,
                                "value": 100.0 * r[f"{q}_{stat}"], "unit": "percent", "flag": flag}
                    )  # fmt: skip
            for q, col in (("beats_b1", "n_beats_b1"), ("projections", "n_projections")):
                rows.append(
                    base | {"quantity": q, "statistic": "count", "value": float(r[col]),
                            "unit": "projections", "flag": _t2_flag(r, q)}
                )  # fmt: skip
        cols = lead + ["method", "task", "quantity", "statistic", "value", "unit", "flag"]
        return pd.DataFrame(rows, columns=cols)
    if kind == "table3":
        lead = ["method"] if "method" in table.columns else []  # a block per method beyond the paper's
        long = table[[*lead, "task", "group", "label", "n_projections"]].copy()
        long["mean_percent"] = 100.0 * table["mean"]
        long["std_percent"] = 100.0 * table["std"]
        chance = table["baseline_chance"] if "baseline_chance" in table.columns else pd.Series(False, table.index)
        long["flag"] = np.where(chance.astype(bool), FLAG_NOT_MEANINGFUL, "")
        return long.reset_index(drop=True)
    if kind == "delta_matrix":
        long = table.stack(future_stack=True).rename("delta_percent").reset_index()
        long["delta_percent"] *= 100.0
        return long.dropna(subset=["delta_percent"]).reset_index(drop=True)
    if kind == "fusion":
        rows = [
            {c: r[c] for c in ("classifier", "fusion", "optimistic", "task", "n_projections")}
            | {"condition": cond, "mean_percent": 100.0 * r[f"{cond}_mean"],
               "std_percent": 100.0 * r[f"{cond}_std"],
               "flag": FLAG_CHANCE if r.get(f"{cond}_chance") else ""}
            for r in table.to_dict("records")
            for cond in _fusion_conditions(table)
        ]  # fmt: skip
        cols = ["classifier", "fusion", "optimistic", "task", "condition", "n_projections",
                "mean_percent", "std_percent", "flag"]  # fmt: skip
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


_CAPTIONS = {
    "table1": (
        "Recognition accuracy (%) of the run's objects for each tool and behavior "
        "(k-fold cross-validation over trials, modalities fused); last row: fusion over "
        "all behaviors (↑)."
    ),
    "table2": (
        "Mean accuracy (↑) and AΔ (↓) of transfer and both baselines over cross-tool and "
        "cross-behavior projections ({cls}, {setting}); mean ± {std} over projections."
    ),
    "ablations": (
        "Table II for each classifier and augmentation setting, with KEMA's sign-aligned "
        "variant where it was run: mean accuracy (↑) and AΔ (↓), mean ± {std} over projections."
    ),
    "table3": (
        "Mean AΔ (baseline 1 − {method}) per behavior over cross-tool projections and per tool "
        "over cross-behavior projections ({cls}, {setting}); mean ± {std} (↓)."
    ),
    "fusion": (
        "Fused accuracy (↑) of each classifier under each rule that fuses the modalities "
        "({setting}); mean ± {std} over projections. † Weights by test accuracy look at the "
        "test labels: an optimistic upper bound, not a result."
    ),
    "multi_source": (
        "Multi-source transfer ({method}, {cls}, fused): accuracy (↑) of a target learning from all "
        "sources of its group at once, against the best and the mean of the single-source "
        "projections of the same sources into it; the group's own baselines; means over repeats."
    ),
    "delta_matrix": (
        "AΔ (baseline 1 − {method}, %) of every projection, row = source context, column = "
        "target context ({cls}, {setting}); diagonal 0. Labels: tool and behavior initials."
    ),
}


def default_caption(table: pd.DataFrame, kind: str | None = None) -> str:
    """A short plain-text caption naming what the table shows and its setting ("" for other kinds)."""
    kind = kind or table.attrs.get("table")
    if kind not in _CAPTIONS:
        return ""
    a = table.attrs
    return _CAPTIONS[kind].format(
        cls=CLASSIFIER_LABELS.get(a.get("classifier"), a.get("classifier")),
        setting=SETTING_LABELS.get(a.get("setting"), a.get("setting")),
        method=" / ".join(str(_labels(table).get(m, m)) for m in (a.get("methods") or [a.get("method")])),
        std=f"std (ddof {a['ddof']})" if a.get("ddof") is not None else "std",
    )
