"""The paper's tables (I–III, ablations, fusion, the shared-object curve, AΔ matrix).

Per-projection results become one tidy frame (:mod:`.summary`), which :mod:`.aggregate`
turns into the tables as data frames of fractions and :mod:`.render` lays out as Markdown,
LaTeX or tidy CSV; :mod:`.io` reads the result files and writes the tables.
"""

from .aggregate import (
    ALL_BEHAVIORS_ROW,
    QUANTITIES,
    TRANSFER_TABLES,
    ablations,
    at_chance,
    chance_conditions,
    curve_summary,
    delta_matrix,
    fusion_summary,
    fusion_table,
    main_setting,
    mean_std,
    multi_source_table,
    projection_summary,
    table1,
    table2,
    table3,
    transfer_tables,
)
from .io import (
    load_transfer_records,
    read_csv,
    read_json,
    read_provenance_line,
    read_recognition,
    read_summary,
    write_csv,
    write_latex,
    write_markdown,
    write_summary,
    write_table,
)
from .render import (
    FUSION_LABELS,
    METHOD_LABELS,
    SETTING_LABELS,
    TASK_LABELS,
    Display,
    context_short_label,
    default_caption,
    to_latex,
    to_long,
    to_markdown,
)
from .summary import (
    ALL_METHODS,
    BASELINES,
    CONDITIONS,
    METHODS,
    RECORD_COLUMNS,
    SETTINGS,
    SUMMARY_COLUMNS,
    records_frame,
    transfer_summary,
)

__all__ = [
    "ALL_BEHAVIORS_ROW", "ALL_METHODS", "BASELINES", "CONDITIONS", "METHODS", "QUANTITIES",
    "RECORD_COLUMNS", "SETTINGS", "SUMMARY_COLUMNS", "TRANSFER_TABLES", "FUSION_LABELS",
    "METHOD_LABELS", "SETTING_LABELS", "TASK_LABELS", "Display",
    "records_frame", "transfer_summary", "load_transfer_records", "read_json", "read_recognition",
    "read_summary", "read_provenance_line", "write_summary", "projection_summary", "fusion_summary", "fusion_table",
    "curve_summary", "at_chance", "chance_conditions", "table1", "table2", "table3", "ablations", "delta_matrix", "transfer_tables",
    "main_setting", "mean_std", "multi_source_table", "to_markdown", "to_latex", "to_long", "default_caption",
    "context_short_label", "write_markdown", "write_latex", "write_csv", "read_csv", "write_table",
]  # fmt: skip
