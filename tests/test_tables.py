"""Tables, provenance and report captions on small hand-made results with known answers.

Accuracies are multiples of 1/8 so that every mean is exact in binary floating point.
"""

import json
import math
import re
import statistics
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tooltransfer import provenance
from tooltransfer.reporting import tables

ROOT = Path(__file__).resolve().parents[1]
MS_SS, MW_SS = "metal-scissor_2-stirring-slow", "metal-whisk_2-stirring-slow"
MS_P, MW_P = "metal-scissor_6-poke", "metal-whisk_6-poke"

# per projection: condition -> fused accuracy in repeat 0 and repeat 1 (MLP, aug)
PROJECTIONS = {
    (MS_SS, MW_SS): {"baseline1": (.5, .75), "baseline2": (.25, .25), "tl": (.25, 1.), "kema": (.125, .375)},
    (MW_SS, MS_SS): {"baseline1": (.5, .5), "baseline2": (.25, .5), "tl": (.75, .75), "kema": (.25, .25)},
    (MS_P, MW_P): {"baseline1": (1., .75), "baseline2": (.25, .25), "tl": (.5, .5), "kema": (0., .25)},
    (MS_SS, MS_P): {"baseline1": (.5, .75), "baseline2": (.25, .25), "tl": (.25, .5), "kema": (.25, .25)},
    (MS_P, MS_SS): {"baseline1": (.5, .5), "baseline2": (.25, .25), "tl": (.75, .75), "kema": (.25, .25)},
    (MS_SS, MW_P): {"baseline1": (.5, .5), "baseline2": (.25, .25), "tl": (.25, .25), "kema": (.25, .25)},
}  # fmt: skip


def result(source, target, setting, accs, classifiers=("mlp",), task=True):
    """A per-projection result dict in the contract's shape; per-modality records carry
    accuracies that must never reach the fused summary."""
    records = []
    for classifier in classifiers:
        for cond, values in accs.items():
            for repeat, acc in enumerate(values):
                for modality in ("audio", "effort", "force"):
                    records.append(
                        {"repeat": repeat, "classifier": classifier, "condition": cond,
                         "modality": modality, "accuracy": 0.0, "train_accuracy": 1.0}
                    )  # fmt: skip
                records.append(
                    {"repeat": repeat, "classifier": classifier, "condition": cond,
                     "modality": "fused", "accuracy": acc, "train_accuracy": None}
                )  # fmt: skip
    out = {"source": source, "target": target, "setting": setting, "records": records,
           "modalities": ["audio", "effort", "force"], "provenance": {"dataset_source": "simulated"}}  # fmt: skip
    if task:
        from tooltransfer.vocabulary import projection_task

        out["task"] = projection_task(source, target)
    return out


def write_results(root: Path, items) -> list[Path]:
    paths = []
    for setting, (s, t), data in items:
        p = root / setting / f"{s}__{t}.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(data))
        paths.append(p)
    return paths


@pytest.fixture
def result_paths(tmp_path):
    items = [
        ("aug", key, result(*key, "aug", accs, task=(i != 0)))  # first file lacks "task"
        for i, (key, accs) in enumerate(PROJECTIONS.items())
    ]
    # SVM (aug): every transfer equals baseline 1; MLP without augmentation: one projection
    svm = {c: PROJECTIONS[(MS_SS, MW_SS)]["baseline1"] for c in tables.CONDITIONS}
    items.append(("aug", (MW_P, MS_P), result(MW_P, MS_P, "aug", svm, classifiers=("svm",))))
    items.append(("noaug", (MS_SS, MW_SS), result(MS_SS, MW_SS, "noaug", PROJECTIONS[(MS_SS, MW_SS)])))
    return write_results(tmp_path, items)


@pytest.fixture
def summary(result_paths):
    return tables.projection_summary(tables.load_transfer_records(result_paths))


def row(summary, source, target, setting="aug", classifier="mlp"):
    s = summary
    hit = s[(s.source == source) & (s.target == target) & (s.setting == setting) & (s.classifier == classifier)]
    assert len(hit) == 1
    return hit.iloc[0]


# ----------------------------------------------------------------------------- loading
def test_load_records_tidy_columns_and_rows(result_paths):
    df = tables.load_transfer_records(result_paths)
    assert list(df.columns) == list(tables.RECORD_COLUMNS)
    # 6 MLP projections + 1 SVM + 1 noaug, each 4 conditions × 2 repeats × 4 modalities
    assert len(df) == 8 * 4 * 2 * 4
    assert set(df["modality"].astype(str)) == {"audio", "effort", "force", "fused"}
    # the file without "task" gets it from the context ids
    assert set(df.loc[df.source == MS_SS].loc[lambda d: d.target == MW_SS, "task"].astype(str)) == {"cross_tool"}
    assert set(df["task"].astype(str)) == {"cross_tool", "cross_behavior", "other"}
    fused = tables.load_transfer_records(result_paths, modalities=["fused"])
    assert len(fused) == 8 * 4 * 2 and set(fused["modality"].astype(str)) == {"fused"}


def test_load_records_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json"):
        tables.load_transfer_records([bad])
    nokey = tmp_path / "nokey.json"
    nokey.write_text(json.dumps({"source": MS_SS, "target": MW_SS, "setting": "aug"}))
    with pytest.raises(ValueError, match=r"nokey.json: missing key\(s\) records"):
        tables.load_transfer_records([nokey])
    out = tmp_path / "range.json"
    data = result(MS_SS, MW_SS, "aug", {"tl": (1.5,)})
    out.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"range.json: record \d+ accuracy 1.5"):
        tables.load_transfer_records([out])


def test_load_records_empty():
    df = tables.load_transfer_records([])
    assert df.empty and list(df.columns) == list(tables.RECORD_COLUMNS)


# ----------------------------------------------------------------------------- transfer summary
def test_transfer_summary_one_row_per_record_in_fractions():
    data = {
        "source": MS_SS, "target": MW_SS, "setting": "aug",
        "records": [
            {"repeat": 0, "classifier": "mlp", "condition": "tl", "modality": "audio", "accuracy": 0.25},
            {"repeat": 0, "classifier": "mlp", "condition": "tl", "modality": "fused", "accuracy": 0.75},
            {"repeat": 1, "classifier": "svm", "condition": "baseline1", "modality": "fused:uniform", "accuracy": 1},
            {"repeat": 1, "classifier": "svm", "condition": "kema", "modality": "fused:test_accuracy", "accuracy": None},
        ],
    }  # fmt: skip
    frame = tables.transfer_summary(tables.records_frame([("p.json", data)]))
    assert tuple(frame.columns) == tables.SUMMARY_COLUMNS
    got = frame.astype({c: str for c in tables.SUMMARY_COLUMNS if c not in ("repeat", "accuracy")})
    assert got.drop(columns="accuracy").values.tolist() == [
        [MS_SS, MW_SS, "aug", "cross_tool", 0, "mlp", "tl", "audio", ""],
        [MS_SS, MW_SS, "aug", "cross_tool", 0, "mlp", "tl", "fused", "train_accuracy"],
        [MS_SS, MW_SS, "aug", "cross_tool", 1, "svm", "baseline1", "fused:uniform", "uniform"],
        [MS_SS, MW_SS, "aug", "cross_tool", 1, "svm", "kema", "fused:test_accuracy", "test_accuracy"],
    ]
    assert frame["accuracy"].tolist()[:3] == [0.25, 0.75, 1.0] and math.isnan(frame["accuracy"].iloc[3])
    with pytest.raises(ValueError, match=r"^p.json: record 0 accuracy 75 is not in \[0, 1\]$"):
        tables.records_frame([("p.json", {**data, "records": [{**data["records"][0], "accuracy": 75}]})])


def test_summary_csv_keeps_every_bit_and_refuses_bad_files(result_paths, tmp_path):
    frame = tables.transfer_summary(tables.load_transfer_records(result_paths))
    frame.loc[0, "accuracy"] = 1 / 3  # not a short decimal: read back exactly all the same
    frame.loc[1, "accuracy"] = math.nan
    path = tmp_path / "transfer_summary.csv"
    tables.write_summary(path, frame, PROV)
    lines = path.read_text().splitlines()
    assert lines[0] == f"# provenance: {PROV}"
    assert lines[1] == "source,target,setting,task,repeat,classifier,condition,modality,fusion,accuracy"
    assert lines[2].endswith(",audio,,0.3333333333333333") and lines[3].endswith(",effort,,")
    back = tables.read_summary(path)
    assert len(back) == len(frame) == 8 * 4 * 2 * 4
    assert back["accuracy"].equals(frame["accuracy"])
    for c in tables.SUMMARY_COLUMNS:
        assert back[c].astype(str).tolist() == frame[c].astype(str).tolist(), c
    # the tables of the summary read back are those of the records
    for name, table in tables.transfer_tables(back).items():
        assert tables.to_markdown(table) == tables.to_markdown(tables.transfer_tables(frame)[name]), name
    bad = tmp_path / "bad.csv"
    bad.write_text(path.read_text().replace(",0.3333333333333333", ",33.3", 1))
    with pytest.raises(ValueError, match=r"^[^\n]*bad.csv: data row 1 accuracy 33.3 is not in \[0, 1\]$"):
        tables.read_summary(bad)
    bad.write_text("source,target\nx,y\n")
    with pytest.raises(ValueError, match=r"bad.csv: missing column\(s\) setting, task"):
        tables.read_summary(bad)


# A hand-made summary: two cross-tool projections, two repeats, fused accuracies (MLP, aug);
# per projection and condition the accuracies of repeats 0 and 1.
HAND = {
    (MS_SS, MW_SS): {"baseline1": (.5, 1.), "baseline2": (.25, .25), "tl": (.5, .5), "kema": (.25, .75)},
    (MW_SS, MS_SS): {"baseline1": (.25, .25), "baseline2": (0., .5), "tl": (.5, 1.), "kema": (.25, .25)},
}  # fmt: skip


def hand_summary() -> pd.DataFrame:
    rows = [
        (s, t, "aug", "cross_tool", r, "mlp", cond, modality, fusion, acc if modality == "fused" else 0.0)
        for (s, t), accs in HAND.items()
        for cond, values in accs.items()
        for r, acc in enumerate(values)
        for modality, fusion in (("fused", "train_accuracy"), ("fused:uniform", "uniform"), ("audio", ""))
    ]
    return pd.DataFrame(rows, columns=list(tables.SUMMARY_COLUMNS))


def test_table2_cells_of_a_hand_made_summary():
    projections = tables.projection_summary(hand_summary())
    for ddof, std in ((0, statistics.pstdev), (1, statistics.stdev)):
        t2 = tables.table2(projections, ddof=ddof).set_index("method")
        # projection means: baseline 1 0.75, 0.25; TL 0.5, 0.75; AΔ(b1, TL) 0.25, -0.5
        assert (t2.loc["tl", "baseline1_mean"], t2.loc["tl", "transfer_mean"]) == (0.5, 0.625)
        assert t2.loc["tl", "delta_b1_mean"] == -0.125 and t2.loc["kema", "delta_b1_mean"] == 0.125
        assert t2.loc["tl", "baseline1_std"] == pytest.approx(std([0.75, 0.25]))
        assert t2.loc["tl", "transfer_std"] == pytest.approx(std([0.5, 0.75]))
        assert t2.loc["tl", "delta_b1_std"] == pytest.approx(std([0.25, -0.5]))
        assert t2.loc["kema", "delta_b2_std"] == pytest.approx(std([-0.25, 0.0]))
        assert (t2.loc["tl", "n_beats_b1"], t2.loc["kema", "n_beats_b1"]) == (1, 0)
        assert (t2["n_projections"] == 2).all() and set(t2["task"]) == {"cross_tool"}
    assert tables.mean_std(pd.Series([0.5, math.nan]), ddof=1)[0] == 0.5
    assert math.isnan(tables.mean_std(pd.Series([0.5, math.nan]), ddof=1)[1])


def test_transfer_tables_of_a_summary_are_the_tables_of_its_projections():
    summary = hand_summary()
    built = tables.transfer_tables(summary, ddof=0)
    assert list(built) == list(tables.TRANSFER_TABLES)
    projections = tables.projection_summary(summary)
    pd.testing.assert_frame_equal(built["table2_transfer"], tables.table2(projections, ddof=0))
    pd.testing.assert_frame_equal(built["table3_delta"], tables.table3(projections, ddof=0))
    fusion = built["fusion"].set_index("fusion")
    assert list(fusion.index) == ["train_accuracy", "uniform"]
    assert fusion.loc["train_accuracy", "tl_mean"] == 0.625 and fusion.loc["uniform", "tl_mean"] == 0.0
    assert tables.main_setting(summary) == "aug"
    assert tables.main_setting(summary.assign(setting="noaug")) == "noaug"


HAND_T2_MD = """\
|  | KEMA · Cross-Tool | TL · Cross-Tool |
|:---|---:|---:|
| Baseline 1 Mean Accuracy | 50.0 ± 25.0% | 50.0 ± 25.0% |
| Baseline 2 Mean Accuracy | 25.0 ± 0.0% | 25.0 ± 0.0% |
| Transfer Mean Accuracy | 37.5 ± 12.5% | 62.5 ± 12.5% |
| Baseline 1 Mean AΔ | 12.5 ± 12.5% | **-12.5 ± 37.5%** |
| Baseline 2 Mean AΔ | -12.5 ± 12.5% | **-37.5 ± 12.5%** |
| Transfer beats baseline 1 (projections) | 0 / 2 | 1 / 2 |

*the provenance*
"""

HAND_T2_TEX = r"""\begin{table}
\caption{\small Mean accuracy, 50\% (the provenance)}
\label{tab:t2}
\scriptsize
\centering
\resizebox{0.95\columnwidth}{!}{%
\begin{tabular}{lcc}
\toprule
 & \textit{\textbf{KEMA}} & \textit{\textbf{TL}} \\
\cmidrule(lr){2-2} \cmidrule(lr){3-3}
 & \textit{\textbf{Cross-Tool}} & \textit{\textbf{Cross-Tool}} \\
\midrule
Baseline 1 Mean Accuracy & 50.0$\pm$25.0\% & 50.0$\pm$25.0\% \\
Baseline 2 Mean Accuracy & 25.0$\pm$0.0\% & 25.0$\pm$0.0\% \\
Transfer Mean Accuracy & 37.5$\pm$12.5\% & 62.5$\pm$12.5\% \\
\midrule
Baseline 1 Mean $A\Delta$ & 12.5$\pm$12.5\% & \textbf{-12.5$\pm$37.5\%} \\
Baseline 2 Mean $A\Delta$ & -12.5$\pm$12.5\% & \textbf{-37.5$\pm$12.5\%} \\
\midrule
Transfer beats baseline 1 (projections) & 0 / 2 & 1 / 2 \\
\bottomrule
\end{tabular}%
}
\end{table}
"""


def test_render_a_hand_made_table2_exactly():
    t2 = tables.table2(tables.projection_summary(hand_summary()), ddof=0)
    assert tables.to_markdown(t2, provenance="the provenance") == HAND_T2_MD
    assert tables.to_latex(t2, "Mean accuracy, 50%", "tab:t2", "the provenance") == HAND_T2_TEX


# ----------------------------------------------------------------------------- chance level
def test_at_chance_is_a_one_sided_t_test_over_projections():
    values = pd.Series([0.25, 0.35, 0.3])  # mean 0.3, s 0.05: lower bound 0.3 - 2.919986 * 0.05 / sqrt(3)
    assert not tables.at_chance(values, 0.215) and tables.at_chance(values, 0.216)
    assert tables.at_chance(values, 0.216, alpha=0.05) and not tables.at_chance(values, 0.216, alpha=0.2)
    assert tables.at_chance(pd.Series([0.2, 0.2]), 0.2) and not tables.at_chance(pd.Series([0.3, 0.3]), 0.2)
    assert tables.at_chance(pd.Series([0.1, 0.1, 0.15]), 0.2)  # below chance is no result either
    assert tables.at_chance(pd.Series([0.25]), 0.25) and not tables.at_chance(pd.Series([0.375]), 0.25)
    assert not tables.at_chance(values, None) and not tables.at_chance(pd.Series([], dtype=float), 0.2)


# per cross-tool projection (4 novel objects: chance 0.25): baseline 1 and KEMA at chance
CHANCE = {
    (MS_SS, MW_SS): {"baseline1": (.25, .25), "baseline2": (.5, .5), "tl": (.5, .5), "kema": (.25, .25)},
    (MW_SS, MS_SS): {"baseline1": (.125, .375), "baseline2": (.625, .625), "tl": (.5, .5), "kema": (.25, .25)},
    (MS_P, MW_P): {"baseline1": (.25, .375), "baseline2": (.75, .75), "tl": (.625, .625), "kema": (.25, .25)},
}  # fmt: skip


def chance_summary() -> pd.DataFrame:
    rows = [
        (s, t, "aug", "cross_tool", r, "mlp", cond, modality, fusion, acc)
        for (s, t), accs in CHANCE.items()
        for cond, values in accs.items()
        for r, acc in enumerate(values)
        for modality, fusion in (("fused", "train_accuracy"), ("fused:uniform", "uniform"))
    ]
    return pd.DataFrame(rows, columns=list(tables.SUMMARY_COLUMNS))


def test_chance_level_conditions_are_marked_in_every_transfer_table(tmp_path):
    built = tables.transfer_tables(chance_summary(), ddof=0, chance=0.25, alpha=0.05)
    t2 = built["table2_transfer"].set_index("method")
    assert t2.loc["tl", ["baseline1_chance", "baseline2_chance", "transfer_chance"]].tolist() == [True, False, False]
    assert t2.loc["kema", "transfer_chance"]
    md = tables.to_markdown(built["table2_transfer"], "caption", "the provenance")
    lines = {line.split(" | ")[0].lstrip("| "): line for line in md.splitlines() if line.startswith("| ")}
    assert lines["Baseline 1 Mean Accuracy"].count("% §") == 2  # both methods' columns
    assert "§" not in lines["Baseline 2 Mean Accuracy"]
    assert lines["Transfer Mean Accuracy"].split(" | ")[1].endswith("% §")  # KEMA
    assert lines["Transfer Mean Accuracy"].split(" | ")[2] == "54.2 ± 5.9% |"  # TL
    assert lines["Baseline 1 Mean AΔ"].count("‡") == 2 and "‡" not in lines["Baseline 2 Mean AΔ"]
    assert lines["Transfer beats baseline 1 (projections)"].count("/ 3 ‡") == 2
    assert "§ Not distinguishable from chance (25.0 % = 1 / the novel objects)" in md
    assert "‡ Against a chance-level baseline: not meaningful." in md
    assert md.index("‡ Against") < md.index("*the provenance*")
    tex = tables.to_latex(built["table2_transfer"], "caption", "tab:t2", "the provenance")
    assert r"\pm$" in tex and r"\% \S{}" in tex and r"\ddag{} Against" in tex
    # the ablations: the same marks; Table III: the stirring-slow group's baseline 1 is at chance
    ab = tables.to_markdown(built["ablations"])
    assert ab.count("% §") == 3 and ab.count(" ‡") == 2 + 2  # AΔ vs baseline 1 and the counts
    t3 = built["table3_delta"].set_index("group")
    assert t3["baseline_chance"].to_dict() == {"2-stirring-slow": True, "6-poke": False}  # one projection: 31.25 %
    md3 = tables.to_markdown(built["table3_delta"])
    assert md3.count("% ‡") == 1 and "its AΔ is not meaningful" in md3
    # the fusion table: every rule's rows
    ft = built["fusion"].set_index("fusion")
    assert ft["baseline1_chance"].all() and ft["kema_chance"].all() and not ft["tl_chance"].any()
    assert tables.to_markdown(built["fusion"]).count("% §") == 4
    # the CSVs: a flag per cell
    for name, table in built.items():
        path = tmp_path / f"{name}.csv"
        tables.write_csv(path, table, "p")
        back = tables.read_csv(path)
        assert set(back["flag"]) <= {"", "chance", "not_meaningful"}, name
    long = tables.to_long(built["table2_transfer"]).set_index(["method", "quantity", "statistic"])["flag"]
    assert long["tl", "baseline1", "mean"] == "chance" and long["tl", "transfer", "mean"] == ""
    assert long["tl", "delta_b1", "std"] == "not_meaningful" and long["tl", "beats_b1", "count"] == "not_meaningful"
    assert long["tl", "delta_b2", "mean"] == "" and long["kema", "transfer", "mean"] == "chance"
    # the warnings: classifier, setting, task, condition, projection count; a baseline once
    assert tables.chance_conditions(built["ablations"], built["fusion"]) == [
        "mlp, aug, cross_tool: baseline1 27.1 % is not distinguishable from chance (25.0 %) over 3 projections",
        "mlp, aug, cross_tool: kema 25.0 % is not distinguishable from chance (25.0 %) over 3 projections",
        "mlp, aug, cross_tool, fusion uniform: baseline1 27.1 % is not distinguishable from chance (25.0 %) "
        "over 3 projections",
        "mlp, aug, cross_tool, fusion uniform: kema 25.0 % is not distinguishable from chance (25.0 %) over 3 projections",
    ]


def test_no_chance_given_marks_nothing():
    built = tables.transfer_tables(chance_summary(), ddof=0)
    assert not any("§" in tables.to_markdown(t) or "‡" in tables.to_markdown(t) for t in built.values())
    assert tables.chance_conditions(built["ablations"], built["fusion"]) == []


# ----------------------------------------------------------------------------- aggregation
def test_projection_summary_means_and_deltas(summary):
    assert len(summary) == 8
    r = row(summary, MS_SS, MW_SS)
    assert r.task == "cross_tool" and r.n_repeats == 2
    assert (r.baseline1, r.baseline2, r.tl, r.kema) == (0.625, 0.25, 0.625, 0.25)
    assert r.delta_b1_tl == 0.0 and r.delta_b2_tl == -0.375
    assert r.delta_b1_kema == 0.375 and r.delta_b2_kema == 0.0
    r = row(summary, MS_P, MW_P)
    assert (r.baseline1, r.tl, r.delta_b1_tl, r.delta_b1_kema) == (0.875, 0.5, 0.375, 0.75)
    r = row(summary, MS_SS, MW_SS, setting="noaug")
    assert r.delta_b1_tl == 0.0


def test_projection_summary_rejects_duplicates(result_paths, tmp_path):
    dup = write_results(
        tmp_path / "dup", [("aug", (MS_SS, MW_SS), result(MS_SS, MW_SS, "aug", PROJECTIONS[(MS_SS, MW_SS)]))]
    )
    df = tables.load_transfer_records(result_paths + dup)
    with pytest.raises(ValueError, match="more than one fused accuracy"):
        tables.projection_summary(df)


def test_table2_hand_computed(summary):
    t2 = tables.table2(summary)
    assert list(zip(t2.method, t2.task)) == [
        ("kema", "cross_tool"), ("kema", "cross_behavior"), ("tl", "cross_tool"), ("tl", "cross_behavior"),
    ]  # fmt: skip
    tl_ct = t2[(t2.method == "tl") & (t2.task == "cross_tool")].iloc[0]
    assert tl_ct.n_projections == 3
    assert tl_ct.baseline1_mean == pytest.approx((0.625 + 0.5 + 0.875) / 3)
    assert tl_ct.baseline1_std == pytest.approx(statistics.stdev([0.625, 0.5, 0.875]))
    assert tl_ct.baseline2_mean == pytest.approx((0.25 + 0.375 + 0.25) / 3)
    assert tl_ct.transfer_mean == pytest.approx(0.625)
    assert tl_ct.transfer_std == pytest.approx(statistics.stdev([0.625, 0.75, 0.5]))
    assert tl_ct.delta_b1_mean == pytest.approx((0 - 0.25 + 0.375) / 3)
    assert tl_ct.delta_b1_std == pytest.approx(statistics.stdev([0, -0.25, 0.375]))
    assert tl_ct.delta_b2_mean == pytest.approx((-0.375 - 0.375 - 0.25) / 3)
    # strictly beats: MW_SS->MS_SS only (MS_SS->MW_SS ties at 0.625)
    assert tl_ct.n_beats_b1 == 1
    tl_cb = t2[(t2.method == "tl") & (t2.task == "cross_behavior")].iloc[0]
    assert tl_cb.n_projections == 2 and tl_cb.n_beats_b1 == 1
    assert tl_cb.transfer_mean == 0.5625 and tl_cb.delta_b1_mean == 0.0
    assert tl_cb.delta_b1_std == pytest.approx(statistics.stdev([0.25, -0.25]))
    kema_ct = t2[(t2.method == "kema") & (t2.task == "cross_tool")].iloc[0]
    assert kema_ct.n_beats_b1 == 0
    assert kema_ct.delta_b1_mean == pytest.approx((0.375 + 0.25 + 0.75) / 3)
    # ddof is an argument
    t2_pop = tables.table2(summary, ddof=0)
    assert t2_pop.loc[2, "delta_b1_std"] == pytest.approx(statistics.pstdev([0, -0.25, 0.375]))


def test_table2_single_projection_std_is_nan_and_unknown_selection_raises(summary):
    t2 = tables.table2(summary, setting="noaug")
    assert list(t2.task) == ["cross_tool", "cross_tool"] and (t2.n_projections == 1).all()
    assert t2.delta_b1_std.isna().all() and (t2.delta_b1_mean == [0.375, 0.0]).all()
    assert "± –%" in tables.to_markdown(t2)
    with pytest.raises(ValueError, match="classifier='svm', setting='noaug'"):
        tables.table2(summary, setting="noaug", classifier="svm")


def test_ablations_stacks_present_combinations(summary):
    ab = tables.ablations(summary)
    combos = list(dict.fromkeys(zip(ab.classifier, ab.setting)))
    assert combos == [("mlp", "aug"), ("mlp", "noaug"), ("svm", "aug")]
    svm = ab[ab.classifier == "svm"]
    assert list(svm.task) == ["cross_tool", "cross_tool"] and (svm.delta_b1_mean == 0).all()
    mlp_aug = ab[(ab.classifier == "mlp") & (ab.setting == "aug")].drop(columns=["classifier", "setting"])
    pd.testing.assert_frame_equal(mlp_aug.reset_index(drop=True), tables.table2(summary), check_like=True)


def test_ablations_has_a_block_per_classifier_in_registry_order(tmp_path):
    accs = PROJECTIONS[(MS_SS, MW_SS)]
    items = [("aug", (MS_SS, MW_SS), result(MS_SS, MW_SS, "aug", accs, classifiers=("gn", "knn", "mlp")))]
    ab = tables.ablations(tables.projection_summary(tables.load_transfer_records(write_results(tmp_path, items))))
    assert list(dict.fromkeys(ab.classifier)) == ["mlp", "knn", "gn"]
    md = tables.to_markdown(ab)
    assert "| KNN, aug |" in md and "| GN, aug |" in md


def fusion_result(source, target, rules_accs):
    """Fused records only: rule -> condition -> accuracy per repeat (MLP, aug)."""
    from tooltransfer.evaluation.fuse import fused_modality

    records = [{"repeat": r, "classifier": "mlp", "condition": cond, "modality": fused_modality(rule),
                "fusion": rule, "accuracy": acc, "train_accuracy": None}
               for rule, accs in rules_accs.items() for cond, values in accs.items()
               for r, acc in enumerate(values)]  # fmt: skip
    return {"source": source, "target": target, "setting": "aug", "records": records}


def test_fusion_table_reports_every_rule_and_marks_the_optimistic_one(tmp_path):
    b = {"baseline1": (0.5, 0.75), "baseline2": (0.25, 0.25), "tl": (0.25, 0.5), "kema": (0.0, 0.25)}
    u = {"baseline1": (0.5, 0.5), "baseline2": (0.5, 0.25), "tl": (0.5, 0.5), "kema": (0.25, 0.25)}
    t = {"baseline1": (1.0, 0.75), "baseline2": (0.5, 0.5), "tl": (0.75, 0.75), "kema": (0.25, 0.5)}
    items = [
        ("aug", (MS_SS, MW_SS), fusion_result(MS_SS, MW_SS, {"train_accuracy": b, "uniform": u, "test_accuracy": t})),
        ("aug", (MW_SS, MS_SS), fusion_result(MW_SS, MS_SS, {"train_accuracy": u, "uniform": u, "test_accuracy": t})),
    ]
    df = tables.load_transfer_records(write_results(tmp_path, items))
    # the main tables see the default rule only
    main = tables.projection_summary(df)
    assert row(main, MS_SS, MW_SS).tl == 0.375
    fs = tables.fusion_summary(df)
    assert list(dict.fromkeys(fs.fusion)) == ["train_accuracy", "uniform", "test_accuracy"]
    ft = tables.fusion_table(fs)
    assert list(ft.fusion) == ["train_accuracy", "uniform", "test_accuracy"]
    assert list(ft.optimistic) == [False, False, True] and (ft.n_projections == 2).all()
    # TL mean over the two projections: (0.375 + 0.5) / 2, 0.5, 0.75
    assert ft.tl_mean.tolist() == [0.4375, 0.5, 0.75]
    assert ft.baseline1_mean.tolist() == [0.5625, 0.5, 0.875]
    md = tables.to_markdown(ft, caption=tables.default_caption(ft))
    assert "| MLP | training accuracy | 56.2 ± 8.8% |" in md
    assert "|  | test accuracy † | 87.5 ± 0.0% |" in md and "optimistic upper bound" in md
    long = tables.to_long(ft)
    assert set(long.condition) == {"baseline1", "baseline2", "tl", "kema"} and len(long) == 12
    assert long.loc[long.optimistic, "fusion"].unique().tolist() == ["test_accuracy"]
    tex = tables.to_latex(ft, caption=tables.default_caption(ft))
    assert _balanced(tex)


def test_curve_summary_pools_repeats_and_projections_per_count(tmp_path):
    items = []
    for n, tl in ((1, (0.25, 0.5)), (2, (0.5, 0.75))):
        for key in ((MS_SS, MW_SS), (MW_SS, MS_SS)):
            data = fusion_result(*key, {"train_accuracy": {"baseline1": (0.75, 0.75), "tl": tl}})
            data["n_shared"] = n
            p = tmp_path / str(n) / f"{key[0]}__{key[1]}.json"
            p.parent.mkdir(exist_ok=True)
            p.write_text(json.dumps(data))
            items.append(p)
    # one cross-behavior projection, TL only at n = 2
    data = fusion_result(MS_SS, MS_P, {"train_accuracy": {"tl": (1.0, 0.0)}})
    data["n_shared"] = 2
    (tmp_path / "cb.json").write_text(json.dumps(data))
    df = tables.load_transfer_records([*items, tmp_path / "cb.json"], modalities=["fused"], fields=("n_shared",))
    assert set(df.n_shared) == {1, 2}
    cs = tables.curve_summary(df)
    assert list(zip(cs.task, cs.n_shared, cs.condition)) == [
        ("cross_tool", 1, "baseline1"), ("cross_tool", 1, "tl"), ("cross_tool", 2, "baseline1"),
        ("cross_tool", 2, "tl"), ("cross_behavior", 2, "tl")]  # fmt: skip
    tl1 = cs[(cs.task == "cross_tool") & (cs.n_shared == 1) & (cs.condition == "tl")].iloc[0]
    # two projections x two repeats: values .25, .5, .25, .5 -> mean .375, np.std .125
    assert (tl1.n_projections, tl1.n_values, tl1["mean"], tl1["std"]) == (2, 4, 0.375, 0.125)
    cb = cs[cs.task == "cross_behavior"].iloc[0]
    assert (cb["mean"], cb["std"]) == (0.5, 0.5)
    long = tables.to_long(cs)
    assert long.mean_percent.tolist()[:2] == [75.0, 37.5]
    with pytest.raises(ValueError, match="missing key n_shared"):
        tables.load_transfer_records(
            [
                tmp_path / "1" / f"{MS_SS}__{MW_SS}.json",
                *write_results(
                    tmp_path, [("aug", (MS_SS, MW_SS), fusion_result(MS_SS, MW_SS, {"train_accuracy": {"tl": (1.0,)}}))]
                ),
            ],
            fields=("n_shared",),
        )


def test_kema_aligned_is_a_method_of_the_ablations_not_of_table2(tmp_path):
    # the sign-aligned variant of KEMA as the workflow writes it: one more condition per projection
    items = [
        ("aug", key, result(*key, "aug", dict(PROJECTIONS[key], kema_aligned=aligned)))
        for key, aligned in (((MS_SS, MW_SS), (0.5, 0.25)), ((MW_SS, MS_SS), (0.75, 0.75)))
    ]
    summary = tables.projection_summary(tables.load_transfer_records(write_results(tmp_path, items)))
    r = row(summary, MS_SS, MW_SS)
    assert r.kema_aligned == 0.375 and r.delta_b1_kema_aligned == 0.25 and r.delta_b2_kema_aligned == -0.125
    assert set(tables.table2(summary).method) == {"kema", "tl"}
    ab = tables.ablations(summary, ddof=0)
    assert list(dict.fromkeys(ab.method)) == ["kema", "kema_aligned", "tl"]
    al = ab[ab.method == "kema_aligned"].iloc[0]
    assert al.transfer_mean == 0.5625 and al.transfer_std == pytest.approx(statistics.pstdev([0.375, 0.75]))
    assert al.n_beats_b1 == 1  # MW_SS -> MS_SS: 0.75 > 0.5
    md = tables.to_markdown(ab, tables.default_caption(ab))
    head = md.splitlines()[2]
    assert head.index("KEMA · Cross-Tool") < head.index("KEMA, signs aligned · Cross-Tool") < head.index("TL ·")
    assert "mean ± std (ddof 0) over projections" in md
    assert "std (ddof 1)" in tables.default_caption(tables.table2(summary))
    long = tables.to_long(ab)
    assert set(long.method) == {"kema", "kema_aligned", "tl"}


def test_table3_groups_by_behavior_and_tool(summary):
    t3 = tables.table3(summary)
    assert list(zip(t3.task, t3.group)) == [
        ("cross_tool", "2-stirring-slow"), ("cross_tool", "6-poke"), ("cross_behavior", "metal-scissor"),
    ]  # fmt: skip
    assert list(t3.label) == ["Stirring-Slow", "Poke", "Metal-Scissor"]
    assert list(t3.n_projections) == [2, 1, 2]
    assert t3["mean"].tolist() == [-0.125, 0.375, 0.0]
    assert t3["std"].iloc[0] == pytest.approx(statistics.stdev([0.0, -0.25]))
    assert math.isnan(t3["std"].iloc[1])
    assert t3["std"].iloc[2] == pytest.approx(statistics.stdev([0.25, -0.25]))


def test_delta_matrix_layout(summary):
    ctx = [MS_SS, MW_SS, MS_P, MW_P]
    m = tables.delta_matrix(summary, ctx)
    assert list(m.index) == ctx and list(m.columns) == ctx
    assert (np.diag(m.to_numpy()) == 0).all()
    assert m.loc[MW_SS, MS_SS] == -0.25  # row = source, column = target
    assert m.loc[MS_P, MW_P] == 0.375 and m.loc[MS_SS, MS_P] == 0.25 and m.loc[MS_P, MS_SS] == -0.25
    assert m.loc[MS_SS, MW_P] == 0.25 and m.loc[MS_SS, MW_SS] == 0.0
    assert np.isnan(m.loc[MW_SS, MS_P]) and np.isnan(m.loc[MW_P, MS_P])  # MW_P->MS_P is SVM only
    assert int(m.isna().sum().sum()) == 16 - 4 - 6
    kema = tables.delta_matrix(summary, ctx, method="kema")
    assert kema.loc[MS_P, MW_P] == 0.75


def test_table1_layout_order_and_values():
    rec = [
        {"tool": "plastic-spoon", "behavior": "6-poke", "accuracy": 0.25},
        {"tool": "metal-scissor", "behavior": "6-poke", "accuracy": 0.5},
        {"tool": "metal-scissor", "behavior": "2-stirring-slow",
         "records": [{"fold": 0, "modality": "fused", "accuracy": 0.5},
                     {"fold": 1, "modality": "fused", "accuracy": 1.0},
                     {"fold": 0, "modality": "audio", "accuracy": 0.0}]},
    ]  # fmt: skip
    allb = [{"tool": "metal-scissor", "accuracy": 0.875}, {"tool": "plastic-spoon", "accuracy": 0.625}]
    t1 = tables.table1(rec, allb)
    assert list(t1.index) == ["2-stirring-slow", "6-poke", "All behaviors"]
    assert list(t1.columns) == ["metal-scissor", "plastic-spoon"]
    assert t1.loc["2-stirring-slow", "metal-scissor"] == 0.75  # mean of fused folds
    assert np.isnan(t1.loc["2-stirring-slow", "plastic-spoon"])
    assert t1.loc["All behaviors", "plastic-spoon"] == 0.625
    md = tables.to_markdown(t1)
    assert "| Stirring-Slow | 75.00 | – |" in md and "| All behaviors | 87.50 | 62.50 |" in md
    assert "Metal-Scissor" in md
    with pytest.raises(ValueError, match="duplicate context"):
        tables.table1(rec + rec[:1])
    with pytest.raises(ValueError, match="not in"):
        tables.table1([{"tool": "metal-scissor", "behavior": "6-poke", "accuracy": 3}])


# ----------------------------------------------------------------------------- rendering
def _all_tables(summary):
    rec = [
        {"tool": t, "behavior": b, "accuracy": 0.5}
        for t in ("metal-scissor", "metal-whisk")
        for b in ("2-stirring-slow", "6-poke")
    ]
    return {
        "table1": tables.table1(rec, [{"tool": "metal-scissor", "accuracy": 0.75}]),
        "table2": tables.table2(summary),
        "ablations": tables.ablations(summary),
        "table3": tables.table3(summary),
        "delta_matrix": tables.delta_matrix(summary, [MS_SS, MW_SS, MS_P, MW_P]),
    }


def _unescaped(line: str, ch: str) -> int:
    return len(re.findall(rf"(?<!\\){re.escape(ch)}", line))


def _balanced(text: str) -> bool:
    depth = 0
    for m in re.finditer(r"(?<!\\)[{}]", text):
        depth += 1 if m.group() == "{" else -1
        if depth < 0:
            return False
    return depth == 0


PROV = "SIMULATED data · config default (3f2a1b…) · 2 repeats · seed 0"


def test_latex_booktabs_balanced_and_consistent(summary):
    for kind, t in _all_tables(summary).items():
        tex = tables.to_latex(t, tables.default_caption(t), f"tab:{kind}", PROV)
        assert _balanced(tex), kind
        for rule in (r"\toprule", r"\bottomrule"):
            assert tex.count(rule) == 1, kind
        assert r"\midrule" in tex and tex.index(r"\toprule") < tex.index(r"\midrule") < tex.index(r"\bottomrule")
        assert tex.count(r"\begin{") == tex.count(r"\end{")
        caption = re.search(r"\\caption\{\\small (.*)\}\n", tex).group(1)
        assert r"SIMULATED data $\cdot$ config default (3f2a1b\ldots{})" in caption, kind
        spec = re.search(r"\\begin\{tabular\}\{([lcr]+)\}", tex).group(1)
        body = tex.split(r"\midrule", 1)[1].split(r"\bottomrule")[0]
        rows = [ln for ln in body.splitlines() if ln.endswith(r"\\")]
        assert rows and all(_unescaped(ln, "&") == len(spec) - 1 for ln in rows), kind
        assert "%" not in tex.replace(r"\%", "").replace("{%", "").replace("%\n", "\n"), kind


def test_latex_table2_values_in_paper_format(summary):
    tex = tables.to_latex(tables.table2(summary), "Mean accuracy", "tab:acc", PROV)
    assert r"\multicolumn{2}{c}{\textit{\textbf{KEMA}}}" in tex and r"\cmidrule(lr){4-5}" in tex
    lines = {ln.split(" & ")[0]: ln for ln in tex.splitlines() if " & " in ln}
    # TL cross-tool transfer: 62.5 ± stdev([62.5, 75, 50]) = 12.5
    assert lines["Transfer Mean Accuracy"].split(" & ")[3] == r"62.5$\pm$12.5\%"
    assert lines["Transfer beats baseline 1 (projections)"].endswith(r"0 / 3 & 0 / 2 & 1 / 3 & 1 / 2 \\")
    # the lower mean AΔ of KEMA and TL is bold; AΔ is set as in the paper
    # KEMA: stdev([37.5, 25, 75]) = 26.0, stdev([37.5, 25]) = 8.8; TL: stdev([0, -25, 37.5]) = 31.5
    assert (
        r"Baseline 1 Mean $A\Delta$ & 45.8$\pm$26.0\% & 31.2$\pm$8.8\% & \textbf{4.2$\pm$31.5\%}"
        r" & \textbf{0.0$\pm$35.4\%} \\"
    ) in tex


def test_markdown_tables_have_consistent_columns(summary):
    for kind, t in _all_tables(summary).items():
        md = tables.to_markdown(t, "Caption here", PROV)
        rows = [ln for ln in md.splitlines() if ln.startswith("|")]
        counts = {_unescaped(ln, "|") for ln in rows}
        assert len(counts) == 1, (kind, counts)
        assert re.fullmatch(r"\|(:?---:?\|)+", rows[1]), kind
        lines = md.rstrip("\n").splitlines()
        assert lines[0] == "Caption here" and lines[-1] == f"*{PROV}*", kind


def test_markdown_table3_side_by_side(summary):
    md = tables.to_markdown(tables.table3(summary))
    rows = [ln for ln in md.splitlines() if ln.startswith("|")]
    assert (
        rows[0]
        == "| Cross-Tool · Behaviors | Cross-Tool · Mean AΔ | Cross-Behavior · Tools | Cross-Behavior · Mean AΔ |"
    )
    assert rows[2] == "| Stirring-Slow | -12.5 ± 17.7% | Metal-Scissor | 0.0 ± 35.4% |"
    assert rows[3] == "| Poke | 37.5 ± –% | – | – |"


def test_csv_long_format_roundtrip(summary, tmp_path):
    tmp_path = tmp_path / "csv"
    for kind, t in _all_tables(summary).items():
        path = tmp_path / f"{kind}.csv"
        tables.write_csv(path, t, PROV)
        assert path.read_text().splitlines()[0] == f"# provenance: {PROV}"
        back = tables.read_csv(path)
        expect = tables.to_long(t)
        pd.testing.assert_frame_equal(back, expect.reset_index(drop=True), check_dtype=False)
        assert pd.read_csv(path, comment="#").shape == expect.shape
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{k}.csv" for k in _all_tables(summary))
    long = tables.to_long(tables.table2(summary))
    hit = long[
        (long.method == "tl") & (long.task == "cross_tool") & (long.quantity == "transfer") & (long.statistic == "mean")
    ]
    assert hit.value.tolist() == [62.5] and hit.unit.tolist() == ["percent"]
    beats = long[(long.method == "tl") & (long.task == "cross_tool") & (long.quantity == "beats_b1")]
    assert beats.value.tolist() == [1.0]
    dm = tables.to_long(tables.delta_matrix(summary, [MS_SS, MW_SS, MS_P, MW_P]))
    assert len(dm) == 4 + 6  # diagonal + observed projections, missing ones omitted
    assert dm.set_index(["source", "target"]).loc[(MW_SS, MS_SS), "delta_percent"] == -25.0


def test_write_table_all_forms(summary, tmp_path):
    t3 = tables.table3(summary)
    tables.write_table(
        t3,
        csv=tmp_path / "t3.csv",
        markdown=tmp_path / "t3.md",
        latex=tmp_path / "t3.tex",
        label="tab:t3",
        provenance=PROV,
    )
    assert (tmp_path / "t3.md").read_text().startswith("Mean AΔ (baseline 1 − TL)")
    assert r"\label{tab:t3}" in (tmp_path / "t3.tex").read_text()
    assert len(tables.read_csv(tmp_path / "t3.csv")) == 3


def test_context_short_label():
    assert tables.context_short_label("wooden-chopstick_4-stirring-twist") == "WC-ST"
    assert tables.context_short_label("metal-whisk_5-whisk") == "MW-W"


# ----------------------------------------------------------------------------- provenance
def test_make_provenance_and_describe():
    config = {"dataset": {"source": "simulated"}, "protocol": {"repeats": 10, "seed": 0},
              "simulation": {"seed": 7}}  # fmt: skip
    prov = provenance.make_provenance(config, "default", "simulated")
    assert tuple(prov) == provenance.KEYS
    assert prov["repeats"] == 10 and prov["seed"] == 0 and prov["simulated"] is True
    assert prov["variant"] is None and prov["overrides"] == []  # a config without protocol.variant
    import hashlib

    expect = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:12]
    assert prov["config_sha256"] == expect
    reordered = {"simulation": {"seed": 7}, "protocol": {"seed": 0, "repeats": 10}, "dataset": {"source": "simulated"}}
    assert provenance.make_provenance(reordered, "x", "simulated")["config_sha256"] == expect
    assert provenance.describe(prov) == f"SIMULATED data · config default ({expect[:6]}…) · 10 repeats · seed 0"
    real = provenance.make_provenance({"repeats": 1, "seed": 3}, "paper", "raw")
    assert real["simulated"] is False
    assert provenance.describe(real).startswith("real data (raw) · config paper (")
    assert provenance.describe(real).endswith(" · 1 repeat · seed 3")
    feats = provenance.make_provenance(config, "paper", "features")
    assert provenance.describe(feats).startswith("real data (features)")
    with pytest.raises(ValueError, match="dataset_source"):
        provenance.make_provenance(config, "default", "imaginary")


def test_config_name_from_paths():
    f = provenance.config_name_from_paths
    assert f(["config/config.yaml"]) == "default"
    assert f([]) == "default"
    assert f(["config/config.yaml", "config/paper.yaml"]) == "paper"
    assert f(["/abs/repo/config/config.yaml", "/abs/repo/config/paper.yaml", "my/fast.yaml"]) == "paper"
    assert f(["config/config.yaml", "a/first.yaml", "b/quick-run.yml"]) == "quick-run"


def test_read_provenance(tmp_path):
    p = tmp_path / "r.json"
    p.write_text(json.dumps({"provenance": {"dataset_source": "raw"}}))
    assert provenance.read_provenance(p) == {"dataset_source": "raw"}
    p.write_text("{}")
    with pytest.raises(ValueError, match="r.json: no 'provenance'"):
        provenance.read_provenance(p)


# ----------------------------------------------------------------------------- captions
CAPTIONS = ("table1_recognition", "table2_transfer", "table3_delta", "ablations", "fusion", "delta_matrix",
            "transfer_summary", "fig2_illustrative", "fig3_context_map", "features", "curve")  # fmt: skip


class _Namespace(dict):
    """Attribute access on a dict, like Snakemake's Namedlist of a job's output / params."""

    __getattr__ = dict.__getitem__


def _render_caption(name, config, source, tmp_path):
    """The caption as Snakemake's report renders it: Jinja with the job's ``snakemake``
    (config, params, output), then docutils, in the run folder (``include`` reads files)."""
    import os

    jinja2 = pytest.importorskip("jinja2")
    from conftest import load_config
    from docutils.core import publish_parts

    cfg = load_config(config, {"dataset": {"source": source}})
    prov = provenance.make_provenance(cfg, "tiny", source)
    tables_dir = tmp_path / "results" / "tables"
    tables_dir.mkdir(parents=True, exist_ok=True)
    output = {}
    for t in ("table1_recognition", "table2_transfer", "table3_delta", "ablations", "fusion"):
        (tables_dir / f"{t}.md").write_text(f"Caption of {t}.\n\n| a | b |\n|:---|---:|\n| x | 1.0 |\n")
        output[f"{t}_md"] = f"results/tables/{t}.md"
    contexts = [f"{t}_{b}" for t in cfg["contexts"]["tools"] for b in cfg["contexts"]["behaviors"]]
    params = _Namespace(
        provenance=prov,
        contexts=contexts,
        n_objects=cfg["figures"]["illustrative_objects"],
        object=cfg["figures"]["features_object"],
    )
    snakemake = _Namespace(config=cfg, params=params, output=_Namespace(output))
    text = (ROOT / "workflow" / "report" / f"{name}.rst").read_text()
    rst = jinja2.Template(text, undefined=jinja2.StrictUndefined).render(snakemake=snakemake)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        html = publish_parts(rst, writer="html", settings_overrides={"halt_level": 2, "report_level": 5})["body"]
    finally:
        os.chdir(cwd)
    return html, prov


TINY_CONFIG = {
    "contexts": {
        "tools": ["metal-scissor", "plastic-spoon"],
        "behaviors": ["2-stirring-slow"],
        "objects": ["chickpea", "empty", "metal-nut-bolt", "salt", "water"],
    },
    "protocol": {"repeats": 3, "folds": 2, "shared_objects": 3},
    "figures": {"illustrative_objects": 4},
}


@pytest.mark.parametrize("name", CAPTIONS)
def test_report_captions_render(name, tmp_path):
    for source in ("simulated", "raw"):
        html, prov = _render_caption(name, TINY_CONFIG, source, tmp_path)
        assert ("Simulated data" in html) == (source == "simulated")
        assert "{{" not in html and "{%" not in html
        # the full provenance: source, config name and hash, repeats, seed
        assert f"config tiny ({prov['config_sha256'][:6]}…), 3 repeats, seed 0, protocol released." in html
        if source != "simulated":
            assert "Data source: raw" in html
    if name in ("table1_recognition", "table2_transfer", "table3_delta", "ablations", "fusion"):
        assert f"Caption of {name}." in html and "| x | 1.0 |" in html  # the table itself, verbatim


def test_report_captions_say_the_configs_numbers(tmp_path):
    """Counts come from the run's config, never the paper's 15 objects / 5 folds / 30 contexts."""
    html = {n: " ".join(_render_caption(n, TINY_CONFIG, "simulated", tmp_path)[0].split()) for n in CAPTIONS}
    assert "recognising the 5 objects" in html["table1_recognition"]
    assert "2-fold cross-validation" in html["table1_recognition"]
    assert "the 2 novel objects" in html["table2_transfer"] and "its 3 repeats" in html["table2_transfer"]
    assert "averaged over 3 repeats" in html["table3_delta"]
    assert "2 × 2 AΔ matrix" in html["fig3_context_map"]
    assert "of the 2 contexts" in html["delta_matrix"]
    assert "repeat (of 3)" in html["transfer_summary"] and "fractions in [0, 1]" in html["transfer_summary"]
    assert "features of 4 objects" in html["fig2_illustrative"]
    assert "(metal-nut-bolt)" in html["features"]
    full = " ".join(_render_caption("table1_recognition", {}, "simulated", tmp_path)[0].split())  # null: all 15
    assert "recognising the 15 objects" in full and "5-fold" in full
    for text in html.values():
        assert "15 objects" not in text and "5-fold" not in text and "30 ×" not in text


def test_table1_default_caption_names_no_fixed_counts():
    t1 = tables.table1([{"tool": "metal-scissor", "behavior": "3-stirring-fast", "accuracy": 0.5}])
    caption = tables.default_caption(t1)
    assert caption.startswith("Recognition accuracy (%)")
    assert "15" not in caption and "5-fold" not in caption


def test_the_tables_step_marks_and_warns_of_chance_level_conditions(tmp_path, caplog):
    import logging

    from tooltransfer.steps import tables as table_steps

    summary = tmp_path / "transfer_summary.csv"
    tables.write_summary(summary, chance_summary(), "the provenance")
    names = {f"{t}_{ext}": tmp_path / f"{t}.{ext}" for t in tables.TRANSFER_TABLES for ext in ("csv", "md", "tex")}
    log = logging.getLogger("test_chance_step")
    prov = provenance.make_provenance({"protocol": {"repeats": 2, "seed": 0}}, "default", "features")
    with caplog.at_level(logging.WARNING, logger="test_chance_step"):
        table_steps.make_transfer_tables(
            summary=summary, **names, delta_matrix_csv=tmp_path / "dm.csv", contexts=[MS_SS, MW_SS, MS_P, MW_P],
            provenance=prov, std_ddof=0, n_novel=4, chance_alpha=0.05, log=log,
        )  # fmt: skip
    warned = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warned) == 4 and warned[0].startswith("mlp, aug, cross_tool: baseline1 27.1 %")
    assert "% §" in names["table2_transfer_md"].read_text() and r"\S{}" in names["ablations_tex"].read_text()
    assert "not_meaningful" in names["table3_delta_csv"].read_text()


def test_methods_beyond_the_papers_get_blocks_of_their_own_in_config_order(tmp_path):
    """Two methods beyond the paper's (a plug-in's label given): Table II, III, the ablations
    and the fusion table each get their blocks after the paper's, in the configured order (not
    by name), printed by their labels; the AΔ matrix of each; without them, the paper's layout."""
    items = [
        ("aug", key, result(*key, "aug", dict(PROJECTIONS[key], zeta=(0.5, 0.5), alpha=(0.25, 0.75))))
        for key in PROJECTIONS
    ]
    records = tables.load_transfer_records(write_results(tmp_path, items))
    labels = {"zeta": "Zeta shift", "alpha": "Alpha"}
    built = tables.transfer_tables(records, ddof=0, methods=["tl", "kema", "zeta", "alpha"], labels=labels)
    assert list(dict.fromkeys(built["table2_transfer"].method)) == ["kema", "tl", "zeta", "alpha"]
    t3 = built["table3_delta"]
    assert list(dict.fromkeys(t3.method)) == ["tl", "zeta", "alpha"]
    assert (
        t3[t3.method == "tl"]
        .drop(columns="method")
        .reset_index(drop=True)
        .equals(tables.table3(tables.projection_summary(records), ddof=0))
    )
    md = tables.to_markdown(t3, tables.default_caption(t3))
    head = [ln for ln in md.splitlines() if ln.startswith("|")][0]
    assert "Cross-Tool · AΔ TL | Cross-Tool · AΔ Zeta shift | Cross-Tool · AΔ Alpha |" in head
    assert "baseline 1 − TL / Zeta shift / Alpha" in md
    assert list(tables.to_long(t3).columns)[0] == "method"
    head2 = tables.to_markdown(built["table2_transfer"]).splitlines()[0]
    assert head2.index("TL ·") < head2.index("Zeta shift ·") < head2.index("Alpha ·")
    fusion = built["fusion"]
    assert {"zeta_mean", "alpha_mean"} <= set(fusion.columns)
    assert "Zeta shift" in tables.to_markdown(fusion)
    matrix = tables.delta_matrix(tables.projection_summary(records), [MS_SS, MW_SS], method="zeta")
    assert matrix.loc[MS_SS, MW_SS] == row(tables.projection_summary(records), MS_SS, MW_SS).delta_b1_zeta
    # the paper's layout without them
    paper = tables.transfer_tables(tables.load_transfer_records(write_results(tmp_path / "p", [
        ("aug", key, result(*key, "aug", accs)) for key, accs in PROJECTIONS.items()
    ])), ddof=0, methods=["tl", "kema"])  # fmt: skip
    assert "method" not in paper["table3_delta"].columns
    assert "Mean AΔ" in tables.to_markdown(paper["table3_delta"])
