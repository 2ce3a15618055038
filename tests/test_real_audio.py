"""config/real_audio.yaml: the cross-tool protocol on the published per-trial audio embeddings.

The file itself cannot be fetched from the test machines: the tests serve a file of its shape
(a numpy-1.x pickle ``{'3-stirring-fast': {tool: {'audio': {object: {'X': (10, 744) float32,
'Y': (10, 1) labels}}}}}``, made here) from a local HTTP server.
"""

import hashlib
import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, load_config, planned_jobs, run_process, run_snakemake, serve_folder, write_numpy1_pickle

from tooltransfer import vocabulary
from tooltransfer.download import fetch
from tooltransfer.io.store import load_discretized
from tooltransfer.plan import make_plan, validate_config

PRESET = ROOT / "config" / "real_audio.yaml"
URL = (
    "https://github.com/ZhengyanHuan/Tool-Knowledge-Transfer/raw/acba392ced790f6eabd8257220119ed9f2ee4445/"
    "data/audio_16kHz_token_down16_beh3.bin"
)
SHA256 = "09bb4065a2035d19d9c3cbeddd8da9e98b756f779c766e0060aaccbf78d2b977"
NAME = "audio_16kHz_token_down16_beh3.bin"
BEHAVIOR, DIM = "3-stirring-fast", 744


def embeddings(seed=0) -> dict:
    """A file of the published shape: per tool a different view of per-object centres, noisy trials."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(0, 1, (len(vocabulary.OBJECTS), DIM))
    out = {}
    for tool in vocabulary.TOOLS:
        mix = rng.normal(0, 1, (DIM, DIM)) / np.sqrt(DIM)
        out[tool] = {
            "audio": {
                obj: {
                    "X": (centres[i] @ mix + rng.normal(0, 0.3, (10, DIM))).astype(np.float32),
                    "Y": np.full((10, 1), i, dtype=np.int64),
                }
                for i, obj in enumerate(vocabulary.OBJECTS)
            }
        }
    return {BEHAVIOR: out}


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """The file of the published shape on a local HTTP server: (its URL, its sha256)."""
    folder = tmp_path_factory.mktemp("served")
    path = write_numpy1_pickle(embeddings(), folder / NAME)
    with serve_folder(folder) as (base, _):
        yield f"{base}/{NAME}", hashlib.sha256(path.read_bytes()).hexdigest()


def preset():
    return yaml.safe_load(PRESET.read_text())


def test_preset_fetches_the_published_file_and_plans_every_cross_tool_projection():
    config = load_config(preset())
    validate_config(config)
    ds = config["dataset"]
    assert (ds["source"], ds["format"], ds["url"], ds["sha256"]) == ("download", "features", URL, SHA256)
    plan = make_plan(config)
    assert plan.download == plan.pickle == f"resources/download/{NAME}"
    assert plan.contexts == [vocabulary.context_id(t, BEHAVIOR) for t in vocabulary.TOOLS]
    assert plan.modalities == ["audio"] and plan.objects == list(vocabulary.OBJECTS)
    assert len(plan.projections(config["tasks"])) == 6 * 5
    assert config["protocol"]["repeats"] == 10 and config["tl"]["epochs"] == 500  # the paper's


def test_preset_dry_run_downloads_imports_and_plans_30_projections(tmp_path):
    jobs = planned_jobs(run_snakemake(tmp_path, "-n", configfiles=(PRESET,)))
    assert jobs["download"] == 1 and jobs["import_features"] == 1, jobs
    # 30 projections x aug, noaug: one alignment per method (TL, KEMA), one classification
    assert jobs["align_projection"] == 60 and jobs["classify_projection"] == 30 and jobs["recognize_context"] == 6, jobs
    assert "features_figure" not in jobs and jobs["fig2_illustrative"] == 1, jobs


def test_a_file_of_the_published_shape_downloads_and_loads(served, tmp_path):
    url, sha = served
    dest = fetch(url, sha, tmp_path / "resources" / "download" / NAME, timeout=5)
    assert b"numpy.core.multiarray" in dest.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy 1.x names resolve without the deprecated alias
        contexts = load_discretized(dest)
    assert sorted(contexts) == sorted((t, BEHAVIOR) for t in vocabulary.TOOLS)
    data = contexts[("wooden-fork", BEHAVIOR)]
    assert data.modalities == ("audio",) and data.X["audio"].shape == (15 * 10, DIM)
    assert data.object.tolist() == [o for o in vocabulary.OBJECTS for _ in range(10)]
    assert data.trial.tolist() == list(range(10)) * 15
    expected = embeddings()[BEHAVIOR]["wooden-fork"]["audio"]["salt"]["X"]
    np.testing.assert_array_equal(data.X["audio"][data.object == "salt"], expected)


@pytest.mark.slow
def test_preset_runs_end_to_end_on_a_served_file(served, tmp_path):
    """The preset as shipped but for the URL and checksum, with tiny training (one setting)."""
    url, sha = served
    overlay = Path(tmp_path, "served.yaml")
    overlay.write_text(
        yaml.safe_dump(
            {
                "dataset": {"url": url, "sha256": sha},
                "protocol": {"repeats": 1},
                "settings": ["aug"],
                "tl": {"hidden": [32, 16], "latent_dim": 8, "epochs": 2},
                "mlp": {"epochs": 20},
            }
        )
    )
    run_snakemake(tmp_path, "--cores", "2", configfiles=(PRESET, overlay))
    results = sorted(tmp_path.glob("results/transfer/aug/*__*.json"))
    assert len(results) == 30
    data = json.loads(results[0].read_text())
    assert data["modalities"] == ["audio"] and data["dataset_source"] == "download"
    assert {r["modality"] for r in data["records"]} == {"audio", "fused", "fused:uniform", "fused:test_accuracy"}
    table2 = (tmp_path / "results/tables/table2_transfer.csv").read_text().splitlines()[0]
    assert "real data (download)" in table2 and "config served" in table2
    figures = {p.name for p in tmp_path.glob("results/figures/*.png")}
    assert figures == {"fig2_illustrative.png", "fig3_context_map.png"}


# The development split carried in the repository: config/real_audio_dev.yaml.
DEV_PRESET = ROOT / "config" / "real_audio_dev.yaml"
DEV_FILE = "resources/real/real_audio_dev.bin"
DEV_SHA256 = "2cd365e834fad16ed9c2e77c56ff6600fa99575044114b44d3e1976898a03f4d"
DEV_TOOLS = ("metal-whisk", "plastic-knife", "wooden-chopstick")


def test_dev_split_is_tracked_with_the_checksum_docs_data_gives():
    path = ROOT / DEV_FILE
    assert hashlib.sha256(path.read_bytes()).hexdigest() == DEV_SHA256
    assert DEV_SHA256 in (ROOT / "docs" / "data.md").read_text()
    tracked = run_process(["git", "ls-files", "--error-unmatch", DEV_FILE], cwd=ROOT, capture_output=True)
    ignored = run_process(["git", "check-ignore", "-q", DEV_FILE], cwd=ROOT)
    assert ignored.returncode == 1, f"{DEV_FILE} is hidden by .gitignore"
    assert tracked.returncode == 0, f"{DEV_FILE} is not tracked"
    contexts = load_discretized(path)
    assert sorted(contexts) == [(t, BEHAVIOR) for t in DEV_TOOLS]
    data = contexts[("plastic-knife", BEHAVIOR)]
    assert data.X["audio"].shape == (15 * 10, DIM) and data.object.tolist() == [
        o for o in vocabulary.OBJECTS for _ in range(10)
    ]


def test_dev_preset_reads_the_tracked_file_and_plans_the_six_cross_tool_projections():
    config = load_config(yaml.safe_load(DEV_PRESET.read_text()))
    validate_config(config)
    assert (config["dataset"]["source"], config["dataset"]["path"]) == ("features", DEV_FILE)
    plan = make_plan(config)
    assert plan.download is None and plan.pickle == DEV_FILE
    assert plan.contexts == [vocabulary.context_id(t, BEHAVIOR) for t in DEV_TOOLS]
    assert plan.modalities == ["audio"] and plan.objects == list(vocabulary.OBJECTS)
    assert len(plan.projections(config["tasks"])) == 3 * 2
    assert config["protocol"]["repeats"] == 10 and config["tl"]["epochs"] == 500  # the paper's


@pytest.mark.slow
def test_dev_preset_runs_end_to_end_on_the_tracked_file(tmp_path):
    """The preset as shipped on the real development split, reduced: one repeat, one setting,
    3 encoder epochs, 20 MLP epochs."""
    (tmp_path / DEV_FILE).parent.mkdir(parents=True)
    shutil.copyfile(ROOT / DEV_FILE, tmp_path / DEV_FILE)  # the preset's path is relative to the run
    overlay = Path(tmp_path, "reduced.yaml")
    overlay.write_text(
        yaml.safe_dump({"protocol": {"repeats": 1}, "settings": ["aug"], "tl": {"epochs": 3}, "mlp": {"epochs": 20}})
    )
    run_snakemake(tmp_path, "--cores", "2", configfiles=(DEV_PRESET, overlay))
    results = sorted(tmp_path.glob("results/transfer/aug/*__*.json"))
    assert [p.stem for p in results] == [
        f"{s}_{BEHAVIOR}__{t}_{BEHAVIOR}" for s in DEV_TOOLS for t in DEV_TOOLS if s != t
    ]
    data = json.loads(results[0].read_text())
    assert data["modalities"] == ["audio"] and data["dataset_source"] == "features"
    assert data["splits"][0]["object_fold"] == 0  # the released folds apply: all 15 objects
    fused = [r for r in data["records"] if r["modality"] == "fused" and r["classifier"] == "mlp"]
    assert {r["condition"] for r in fused} == {"baseline1", "baseline2", "tl", "kema", "kema_aligned"}
    assert all(0.0 <= r["accuracy"] <= 1.0 for r in fused)
    table2 = (tmp_path / "results/tables/table2_transfer.csv").read_text().splitlines()[0]
    assert "real data (features)" in table2 and "config reduced" in table2  # the last config file names it
    figures = {p.name for p in tmp_path.glob("results/figures/*.png")}
    assert figures == {"fig2_illustrative.png", "fig3_context_map.png"}
