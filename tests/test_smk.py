"""run_step: a workflow script's one way to call its step, with the rule's names as keywords."""

import json
import sys
import textwrap

import pytest
from conftest import run_process

SNAKEFILE = """
rule all:
    input:
        "out/x.json",


rule named:
    input:
        one="a.txt",
        many=["b.txt", "c.txt"],
    output:
        result="out/{name}.json",
    log:
        "logs/{name}.log",
    threads: 1
    params:
        k=3,
        table={"m": [1, 2]},
    script:
        "step.py"


rule unnamed:
    input:
        "a.txt",
    output:
        result="out/{name}.unnamed",
    log:
        "logs/{name}.unnamed.log",
    script:
        "step.py"
"""

SCRIPT = """
import json
from pathlib import Path

from tooltransfer.smk import run_step


def step(*, one, many, result, k, table, name, threads, log):
    log.info("step ran")
    Path(result).write_text(json.dumps(dict(one=one, many=many, result=result, k=k, table=table,
                                            name=name, threads=threads)))


run_step(snakemake, step)  # noqa: F821
"""


def snakemake(tmp_path, *targets):
    return run_process(
        [sys.executable, "-m", "snakemake", "--cores", "1", *targets], cwd=tmp_path, capture_output=True, text=True
    )


@pytest.fixture
def workdir(tmp_path):
    (tmp_path / "Snakefile").write_text(textwrap.dedent(SNAKEFILE))
    (tmp_path / "step.py").write_text(SCRIPT)
    for f in ("a.txt", "b.txt", "c.txt"):
        (tmp_path / f).write_text(f)
    return tmp_path


def test_the_rule_names_arrive_as_keywords(workdir):
    res = snakemake(workdir)
    assert res.returncode == 0, res.stderr
    got = json.loads((workdir / "out/x.json").read_text())
    assert got == {
        "one": "a.txt",
        "many": ["b.txt", "c.txt"],
        "result": "out/x.json",
        "k": 3,
        "table": {"m": [1, 2]},
        "name": "x",
        "threads": 1,
    }
    assert "INFO step ran" in (workdir / "logs/x.log").read_text()


def test_an_unnamed_input_is_refused_with_one_line(workdir):
    res = snakemake(workdir, "out/y.unnamed")
    assert res.returncode != 0
    assert "ERROR: rule unnamed: 1 unnamed input entries; name every input file" in res.stderr
    assert not (workdir / "out/y.unnamed").exists()


def test_a_name_the_step_lacks_is_a_type_error_naming_it(workdir):
    (workdir / "step.py").write_text(SCRIPT.replace("one, many,", "many,"))
    res = snakemake(workdir)
    assert res.returncode != 0
    assert "ERROR: step() got an unexpected keyword argument 'one'" in res.stderr
