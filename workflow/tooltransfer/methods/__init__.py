"""Transfer methods behind one interface (:mod:`.base`): the paper's TL and KEMA, the classic
alignment baselines shipped beside them (CORAL, Procrustes), and a user's own, loaded from a
file or module the config names (``plugins``). The paper's algorithms live here too:
:mod:`.triplet` (TL's triplet-loss encoders) on :mod:`.stacked` (the stacked MLP), and the
KEMA port in :mod:`.kema`."""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path

import numpy as np

from .base import REQUIRED, Aligned, Method, Problem, RowMethod, RowSet
from .coral import CORAL
from .kema import KEMA
from .procrustes import Procrustes
from .tl import TL

__all__ = [
    "Aligned",
    "Method",
    "Problem",
    "RowMethod",
    "RowSet",
    "BUILTIN",
    "check_names",
    "load",
    "resolve",
    "source_digest",
    "check",
    "own_config",
    "beyond_paper",
    "uses_torch",
    "LABELS",
    "PAPER",
    "PAPER_CONDITIONS",
]

#: the methods the package ships, by name (TL and KEMA are the paper's)
BUILTIN = {m.name: m for m in (TL(), KEMA(), CORAL(), Procrustes())}
#: how the tables print each shipped condition
LABELS = {**{n: m.label for n, m in BUILTIN.items()}, "kema_aligned": "KEMA, signs aligned"}
#: the paper's methods, in its tables' order, and their conditions (KEMA's two variants)
PAPER = ("kema", "tl")
PAPER_CONDITIONS = ("kema", "kema_aligned", "tl")
#: names no method may take (the baselines' conditions)
RESERVED = ("baseline1", "baseline2")


def _spec_parts(spec: str) -> tuple[str, str]:
    where, sep, attr = str(spec).rpartition(":")
    if not sep or not where or not attr:
        raise ValueError(f"{spec!r} is not FILE.py:OBJECT or MODULE:OBJECT")
    return where, attr


def _module(where: str):
    if where.endswith(".py"):
        path = Path(where)
        if not path.is_file():
            raise ValueError(f"{where}: no such file")
        name = f"tooltransfer_plugin_{hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:12]}"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        return module
    return importlib.import_module(where)


def source_digest(spec: str) -> str:
    """sha256 of a plug-in's source file (its job params hold it: editing it reruns its alignments)."""
    where, _ = _spec_parts(spec)
    path = Path(where) if where.endswith(".py") else Path(importlib.util.find_spec(where).origin)
    return hashlib.sha256(path.read_bytes()).hexdigest()


def load(name: str, spec: str, params):
    """The method ``plugins.<name>`` names (a class is instantiated), checked (:func:`check`)."""
    try:
        where, attr = _spec_parts(spec)
        obj = getattr(_module(where), attr, None)
        if obj is None:
            raise ValueError(f"{where} has no {attr!r}")
    except (ImportError, SyntaxError, ValueError) as err:
        raise ValueError(f"config plugins.{name}: {' '.join(str(err).split())}") from None
    method = obj() if isinstance(obj, type) else obj
    check(method, name, where=f"config plugins.{name} ({spec})", params=params)
    return method


def _smoke_problem(seed: int = 0) -> Problem:
    """A tiny problem (3 shared and 2 novel objects, 4 rows each, D = 3) to check a method's answer."""
    rng = np.random.default_rng(seed)
    y = np.repeat(np.arange(5), 4)
    Xs = rng.normal(size=(20, 3)) + y[:, None]
    Xt = rng.normal(size=(20, 3)) - y[:, None]
    trial = np.tile(np.arange(4), 5)
    shared = y < 3
    novel_t = ~shared
    test_mask = trial[novel_t] >= 2
    return Problem(
        key=(0, "audio"),
        align_source=RowSet(Xs, y, trial),
        align_target=RowSet(Xt[shared], y[shared], trial[shared]),
        source_novel=~shared,
        target_test=RowSet(Xt[novel_t][test_mask], y[novel_t][test_mask], trial[novel_t][test_mask]),
        target_novel=RowSet(Xt[novel_t], y[novel_t], trial[novel_t]),
        test_mask=test_mask,
        seed=seed,
    )


def check(method, name: str, *, where: str, params) -> None:
    """Refuse, in one line naming ``where``, a method that does not meet the interface: a missing
    attribute, a name other than ``name`` or one that collides, or an answer of the wrong shape
    on a tiny problem."""
    missing = [a for a in REQUIRED if not hasattr(method, a)]
    if missing:
        raise ValueError(f"{where}: not a transfer method (no {', '.join(missing)})")
    if method.name != name:
        raise ValueError(f"{where}: the method is named {method.name!r}, not {name!r}")
    if name in BUILTIN or name in RESERVED:
        raise ValueError(
            f"{where}: the name {name!r} is taken (by {'a baseline' if name in RESERVED else 'a shipped method'})"
        )
    conditions = tuple(method.conditions(params))
    if not conditions or not all(isinstance(c, str) and c for c in conditions):
        raise ValueError(f"{where}: conditions() must give one or more names, got {conditions!r}")
    taken = [c for c in conditions if c in RESERVED or any(c in m.conditions(params) for m in BUILTIN.values())]
    if taken:
        raise ValueError(f"{where}: condition {taken[0]!r} is taken")
    p = _smoke_problem()
    try:
        answer, _ = method.align(
            [p],
            params=params,
            options=dict(getattr(method, "defaults", {})),
            context={"name": "check", "source": "s", "target": "t"},
            log=lambda msg: None,
        )
        got = answer[p.key]
        train = np.asarray(got.train)
        tests = {c: np.asarray(got.test[c]) for c in conditions}
    except Exception as err:  # a plug-in's own failure, named in one line
        raise ValueError(
            f"{where}: failed on a tiny problem ({type(err).__name__}: {' '.join(str(err).split())})"
        ) from None
    n_train, n_test = int(p.source_novel.sum()), len(p.target_test.X)
    if train.ndim != 2 or train.shape[0] != n_train:
        raise ValueError(f"{where}: train rows of shape {train.shape}, expected ({n_train}, k)")
    for c, t in tests.items():
        if t.shape != (n_test, train.shape[1]):
            raise ValueError(f"{where}: test rows of {c!r} of shape {t.shape}, expected ({n_test}, {train.shape[1]})")


def check_names(names, plugins) -> None:
    """Refuse, in one line, a plug-in under a taken name and a configured name that is neither
    shipped nor a plug-in (cheap: nothing is loaded)."""
    for name in plugins or {}:
        if name in BUILTIN or name in RESERVED:
            what = "a baseline" if name in RESERVED else "a shipped method"
            raise ValueError(f"config plugins.{name}: the name {name!r} is taken (by {what})")
    for name in names:
        if name not in BUILTIN and name not in (plugins or {}):
            raise ValueError(
                f"config methods: {name!r} is neither a shipped method ({', '.join(BUILTIN)}) nor named in plugins"
            )


def own_config(config: dict, name: str) -> dict:
    """The config an alignment of method ``name`` reads besides the protocol: a shipped method's
    section (less the keys it skips), a plug-in's spec and source digest (editing the file reruns
    its alignments), and its ``method_params`` entry, each under its config key."""
    out = {}
    shipped = BUILTIN.get(name)
    if shipped is not None and shipped.section:
        out[shipped.section] = {k: v for k, v in config[shipped.section].items() if k not in shipped.section_skip}
    spec = (config.get("plugins") or {}).get(name)
    if spec is not None:
        out["plugins"] = {name: spec}
        out["plugin_sha256"] = {name: source_digest(spec)}
    if name in (config.get("method_params") or {}):
        out["method_params"] = {name: config["method_params"][name]}
    return out


def resolve(names, plugins, params) -> list:
    """The configured methods, in order: shipped ones by name, the others from ``plugins``
    (loaded and checked; ``params``: the run's :class:`tooltransfer.evaluation.params.ProtocolParams`)."""
    check_names(names, plugins)
    return [BUILTIN[n] if n in BUILTIN else load(n, plugins[n], params) for n in names]


def uses_torch(names) -> bool:
    """Whether any of the methods ``names`` computes with torch (a plug-in: assumed to)."""
    return any(BUILTIN[n].uses_torch if n in BUILTIN else True for n in names)


def beyond_paper(names) -> list:
    """The methods of ``names`` beyond the paper's, in order: each gets blocks of its own in the
    tables (Table III, the AΔ matrix, Fig. 3) besides the paper's layout."""
    return [n for n in names if n not in PAPER]
