"""The code digest results record, and the archive's refusal of results made by other code."""

import pytest

from tooltransfer import code


def _tree(base):
    (base / "workflow" / "tooltransfer" / "methods").mkdir(parents=True)
    (base / "docs").mkdir()
    (base / "Snakefile").write_text("rule all:\n")
    (base / "workflow" / "tooltransfer" / "methods" / "kema.py").write_text("X = 1\n")
    (base / "docs" / "kema.md").write_text("# KEMA\n")
    return base


def test_the_digest_follows_the_code_and_not_the_docs(tmp_path):
    base = _tree(tmp_path)
    first = code.code_digest(base)
    assert code.code_files(base) == ["Snakefile", "workflow/tooltransfer/methods/kema.py"]
    (base / "docs" / "kema.md").write_text("# KEMA, edited\n")
    (base / "workflow" / "tooltransfer" / "__pycache__").mkdir()
    (base / "workflow" / "tooltransfer" / "__pycache__" / "kema.cpython-311.pyc").write_bytes(b"\0")
    assert code.code_digest(base) == first
    (base / "workflow" / "tooltransfer" / "methods" / "kema.py").write_text("X = 2\n")
    assert code.code_digest(base) != first
    (base / "workflow" / "tooltransfer" / "methods" / "kema.py").write_text("X = 1\n")
    assert code.code_digest(base) == first
    (base / "workflow" / "tooltransfer" / "methods" / "kema.py").rename(
        base / "workflow" / "tooltransfer" / "methods" / "kema2.py"
    )
    assert code.code_digest(base) != first  # a file's name is part of the code


def test_results_of_other_code_are_refused_by_name():
    now, old = "a" * 64, "b" * 64
    code.check_code(
        [("x.json", {"sha256": now}), ("y.json", {"align": {"sha256": now}, "classify": {"sha256": now}})], now
    )
    with pytest.raises(
        ValueError, match=r"^y.json: made by other code \(sha256 bbbbbbbbbbbb…\) than the workflow's now"
    ):
        code.check_code(
            [("x.json", {"sha256": now}), ("y.json", {"align": {"sha256": old}, "classify": {"sha256": now}})], now
        )
    with pytest.raises(ValueError, match=r"^z.json: records no code digest"):
        code.check_code([("z.json", None)], now)


def test_a_job_records_the_workflow_it_runs_in(tmp_path, monkeypatch):
    base = _tree(tmp_path)
    code.recorded.cache_clear()
    monkeypatch.setenv(code.BASEDIR_VARIABLE, str(base))
    try:
        assert code.recorded() == {"sha256": code.code_digest(base)}
    finally:
        code.recorded.cache_clear()


def test_planning_names_results_made_by_other_code(tmp_path):
    import json
    import os

    base = _tree(tmp_path / "wf")
    work = tmp_path / "work"
    (work / "results" / "transfer" / "aug").mkdir(parents=True)
    result = work / "results" / "transfer" / "aug" / "a__b.json"
    result.write_text(json.dumps({"code": {"align": {"sha256": code.code_digest(base)}}}))
    os.utime(result, (1, 1))  # older than the code, made by it: no note
    assert code.code_note(work, base) is None
    (base / "workflow" / "tooltransfer" / "methods" / "kema.py").write_text("X = 3\n")  # an edit
    note = code.code_note(work, base)
    assert note.startswith("note: 1 result files are older than the workflow's code, and 1 of the 1 oldest")
    assert str(result) in note
    os.utime(result)  # newer than the code: not read at all
    assert code.code_note(work, base) is None
