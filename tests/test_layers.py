"""The package in layers: each module imports only from its own layer and the layers below it
(the README's Layout), imports inside functions included."""

import ast
from pathlib import Path

from conftest import ROOT

PACKAGE = ROOT / "workflow" / "tooltransfer"
#: layer of each top-level module or subpackage, bottom first
LAYERS = {
    **dict.fromkeys(
        ("__init__", "vocabulary", "errors", "arithmetic", "code", "device", "threads", "standardize")
        + ("io", "simulate", "features", "download", "data"),
        0,
    ),
    "methods": 1,
    "evaluation": 2,
    "reporting": 3,
    **dict.fromkeys(
        ("plan", "validate", "overrides", "steps", "provenance", "archive", "rerun", "smk", "runlog", "digests"), 4
    ),
    "lab": 5,
}
#: the one step module that reaches a higher layer: the benchmark rules run the measurement tools
ALLOWED = {("tooltransfer.steps.bench", "tooltransfer.lab")}


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS[parts[1] if len(parts) > 1 else "__init__"]


def _imports(path: Path, module: str, package: str):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                if node.module:
                    yield ".".join([*base, node.module]), node.lineno
                else:
                    for alias in node.names:
                        yield ".".join([*base, alias.name]), node.lineno
            elif node.module and node.module.split(".")[0] == "tooltransfer":
                yield node.module, node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "tooltransfer":
                    yield alias.name, node.lineno


def test_every_module_imports_only_its_own_layer_and_those_below():
    upward = []
    modules = sorted(PACKAGE.rglob("*.py"))
    assert len(modules) > 50
    for path in modules:
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        module = ".".join(parts[:-1] if is_package else parts)
        package = module if is_package else module.rsplit(".", 1)[0]
        for target, line in _imports(path, module, package):
            if target == "tooltransfer" or _layer(target) <= _layer(module):
                continue
            if any(module == m and target.startswith(t) for m, t in ALLOWED):
                continue
            upward.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
    assert not upward, upward
    # every top-level module and subpackage has its layer
    tops = {
        p.stem if p.is_file() else p.name
        for p in PACKAGE.iterdir()
        if p.suffix == ".py" or (p / "__init__.py").is_file()
    }
    assert tops <= set(LAYERS), sorted(tops - set(LAYERS))
