"""The reproducibility archive: what it holds, and a rerun from the unpacked archive alone."""

import json
import os
import shutil
import sys
import tarfile

import pytest
import yaml
from conftest import ROOT, load_config, run_process, run_snakemake

from tooltransfer import archive, rerun
from tooltransfer.provenance import layered_configfiles


def _members(path):
    with tarfile.open(path) as tar:
        return {m.name: m for m in tar.getmembers()}, tar


def test_archive_holds_source_configs_overrides_and_rerun_instructions(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "t.md").write_text("table\n")
    conf = tmp_path / "conf"
    conf.mkdir()
    (conf / "config.yaml").write_text("a: 1\n")
    (conf / "mine.yaml").write_text("b: 2\n")
    out = tmp_path / "a.tar.gz"
    manifest = archive.write_archive(
        out,
        ["results/t.md"],
        [],
        {"a": 1, "b": 2},
        {"config_name": "mine"},
        ROOT,
        "arch",
        configfiles=[conf / "config.yaml", conf / "mine.yaml"],
        overrides={"protocol": {"repeats": "3"}},
        arithmetic={"transfer": {"mode": "reproducible"}},
    )
    with tarfile.open(out) as tar:
        names = set(tar.getnames())
        rerun_md = tar.extractfile("arch/RERUN.md").read().decode()
        stored = json.loads(tar.extractfile("arch/MANIFEST.json").read())
    assert {"arch/results/t.md", "arch/run/config/config.yaml", "arch/run/config/mine.yaml"} <= names
    assert {
        "arch/source/Snakefile",
        "arch/source/workflow/tooltransfer/arithmetic.py",
        "arch/source/pyproject.toml",
    } <= names
    assert not any("__pycache__" in n or ".egg-info" in n for n in names)
    assert stored["configfiles"] == ["run/config/config.yaml", "run/config/mine.yaml"] == manifest["configfiles"]
    assert stored["overrides"] == {"protocol": {"repeats": "3"}}
    assert stored["arithmetic"] == {"transfer": {"mode": "reproducible"}}
    assert "python -m tooltransfer.rerun arch rerun-arch" in rerun_md
    assert '--configfile run/config/config.yaml run/config/mine.yaml --config \'protocol={"repeats": "3"}\'' in rerun_md


def test_two_config_files_of_one_name_are_numbered_by_position():
    assert archive.run_config_names(["a/config.yaml", "t.yaml", "b/config.yaml"]) == [
        "run/config/config.yaml",
        "run/config/t.yaml",
        "run/config/3-config.yaml",
    ]


def test_config_files_are_recorded_in_the_order_they_were_layered(tmp_path):
    """Snakemake lists the Snakefile's ``configfile:`` after the command line's, but layers it
    first; a file given twice counts where it was given last."""
    default, tiny = str(tmp_path / "config.yaml"), str(tmp_path / "tiny.yaml")
    assert layered_configfiles([tiny, default], [tiny]) == [default, tiny]
    assert layered_configfiles([default, tiny, default], [default, tiny]) == [default, tiny]
    assert layered_configfiles([tiny, default, default], [tiny, default]) == [tiny, default]
    assert layered_configfiles([default], []) == [default]


def test_a_rerun_whose_config_is_not_the_archived_runs_is_refused(tmp_path):
    from tooltransfer.plan import resolve_config
    from tooltransfer.provenance import config_sha256

    (tmp_path / "run" / "config").mkdir(parents=True)
    for name in ("config.yaml", "tiny.yaml"):
        shutil.copy(ROOT / "config" / name, tmp_path / "run" / "config" / name)
    config = load_config(yaml.safe_load((ROOT / "config" / "tiny.yaml").read_text()))
    manifest = {
        "configfiles": ["run/config/config.yaml", "run/config/tiny.yaml"],
        "provenance": {"config_sha256": config_sha256(resolve_config(config))},
    }
    (tmp_path / "MANIFEST.json").write_text(json.dumps(manifest))
    (tmp_path / "run" / "overrides.json").write_text("{}")
    assert rerun.check_config(tmp_path) == manifest["provenance"]["config_sha256"]
    # the default layered over tiny (the order Snakemake lists them in) is another run
    (tmp_path / "MANIFEST.json").write_text(json.dumps({**manifest, "configfiles": manifest["configfiles"][::-1]}))
    with pytest.raises(ValueError, match=r"its config files and --config values give config [0-9a-f]{12}, not the"):
        rerun.check_config(tmp_path)
    (tmp_path / "MANIFEST.json").write_text(json.dumps(manifest))
    (tmp_path / "run" / "overrides.json").write_text(json.dumps({"protocol": {"repeats": "3"}}))
    with pytest.raises(ValueError, match=r"not the archived run's [0-9a-f]{12} \(MANIFEST.json\)"):
        rerun.check_config(tmp_path)


def test_rerun_command_layers_the_archived_configs_and_overrides(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "MANIFEST.json").write_text(json.dumps({"configfiles": ["run/config/config.yaml"]}))
    (tmp_path / "run" / "overrides.json").write_text(json.dumps({"seed": "3"}))
    cmd = rerun.command(tmp_path, tmp_path / "w", cores=1)
    assert cmd[cmd.index("--configfile") + 1] == str(tmp_path / "run" / "config" / "config.yaml")
    assert cmd[-2:] == ["--config", 'seed="3"']
    assert cmd[cmd.index("--snakefile") + 1] == str(tmp_path / "source" / "Snakefile")
    with pytest.raises(ValueError, match=r"MANIFEST.json: cannot read"):
        rerun.command(tmp_path / "nothing", tmp_path / "w")


@pytest.mark.slow
def test_an_archive_reruns_itself_from_the_unpacked_archive_alone(shared_run, tmp_path):
    work = tmp_path / "run"
    shutil.copytree(shared_run, work, symlinks=True)
    run_snakemake(work, "--cores", "2", "archive")
    (path,) = (work / "results").glob("archive-*.tar.gz")
    with tarfile.open(path) as tar:
        tar.extractall(tmp_path / "unpacked", filter="data")
    (unpacked,) = (tmp_path / "unpacked").iterdir()
    # Outside the repository, with only the archive's source on the path (not the checkout's).
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONHASHSEED"] = "0"
    res = run_process(
        [sys.executable, "-m", "tooltransfer.rerun", str(unpacked), str(tmp_path / "again")],
        cwd=tmp_path,
        env={**env, "PYTHONPATH": str(unpacked / "source" / "workflow")},
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "IDENTICAL: all " in res.stdout
    # Every table's provenance line is the original's (the config's name included).
    table = "results/tables/table2_transfer.md"
    assert (tmp_path / "again" / table).read_text() == (unpacked / table).read_text()
    # A changed table is found, with its first difference.
    (unpacked / table).write_text((unpacked / table).read_text().replace("|", "!", 1))
    diffs = rerun.compare(unpacked, tmp_path / "again")
    assert len(diffs) == 1 and diffs[0].startswith(f"{tmp_path / 'again' / table}: line ")
