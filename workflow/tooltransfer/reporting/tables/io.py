"""Reading result files and writing tables: the only file I/O of :mod:`tooltransfer.reporting.tables`.

Decisions:

* CSV files start with one ``# provenance: …`` comment line; read them with :func:`read_csv`
  (``pandas.read_csv(path, comment="#")``). Values in the tables' CSVs are percent; the
  transfer summary's are fractions, written at full precision and read back bit for bit.
* Every file is written atomically (a temporary file renamed into place).
"""

from __future__ import annotations

import pandas as pd

from ...io.atomic import atomic_path, write_text
from ...io.results import read_json as _read_json
from .render import default_caption, to_latex, to_long, to_markdown
from .summary import SUMMARY_COLUMNS, records_frame


def read_json(path) -> dict:
    """One result JSON file as a dict (error names the file)."""
    data = _read_json(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def read_recognition(paths) -> list[dict]:
    """The per-context (or all-behaviors) recognition JSON files, in order."""
    return [read_json(p) for p in paths]


def load_transfer_records(paths, modalities=None, fields=()) -> pd.DataFrame:
    """:func:`.summary.records_frame` of the per-projection transfer JSON files, read one at a time."""
    return records_frame(((p, read_json(p)) for p in paths), modalities=modalities, fields=fields)


def write_summary(path, summary: pd.DataFrame, provenance: str | None = None):
    """Atomically write the transfer summary as CSV (fractions, full precision), led by a provenance line."""
    missing = [c for c in SUMMARY_COLUMNS if c not in summary.columns]
    if missing:
        raise ValueError(f"summary: missing column(s) {', '.join(missing)}")
    write_csv(path, summary.loc[:, list(SUMMARY_COLUMNS)], provenance)


def read_provenance_line(path) -> str:
    """The provenance line that leads a CSV written by :func:`write_csv` (error names the file)."""
    try:
        with open(path, encoding="utf-8") as fh:
            first = fh.readline().rstrip("\n")
    except OSError as err:
        raise ValueError(f"{path}: cannot read ({err.strerror})") from None
    prefix = "# provenance: "
    if not first.startswith(prefix):
        raise ValueError(f"{path}: no '# provenance:' first line")
    return first[len(prefix) :]


def read_summary(path) -> pd.DataFrame:
    """The transfer summary written by :func:`write_summary` (accuracies as written, bit for bit)."""
    strings = [c for c in SUMMARY_COLUMNS if c not in ("repeat", "accuracy")]
    try:
        df = pd.read_csv(
            path,
            comment="#",
            dtype={c: str for c in strings} | {"repeat": "int64", "accuracy": "float64"},
            keep_default_na=False,
            na_values={"accuracy": [""]},
        )
    except (OSError, ValueError) as err:
        raise ValueError(f"{path}: not a transfer summary ({str(err).splitlines()[0]})") from None
    missing = [c for c in SUMMARY_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}")
    bad = ~df["accuracy"].between(0.0, 1.0) & df["accuracy"].notna()
    if bad.any():
        i = int(bad.to_numpy().argmax())
        raise ValueError(f"{path}: data row {i + 1} accuracy {float(df['accuracy'].iloc[i])!r} is not in [0, 1]")
    return df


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
    """Read a CSV written by :func:`write_csv` (its ``#`` comment line skipped; an empty
    ``flag`` is ``""``)."""
    df = pd.read_csv(path, comment="#")
    if "flag" in df.columns:
        df["flag"] = df["flag"].astype(object).where(df["flag"].notna(), "").astype(str)
    return df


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
