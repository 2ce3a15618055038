"""Measurements behind the protocol's decisions (docs/protocol.md, docs/kema.md), on a run's features.

Both commands read the feature files of a finished run (``results/features``) and the config
(``config/config.yaml`` plus any ``--configfile``, validated and resolved like the workflow's),
and print JSON::

    python -m tooltransfer.lab.diagnose compare mlp.standardize=false [KEY=VALUE[,KEY=VALUE...] ...]
    python -m tooltransfer.lab.diagnose kema-correlations

``compare`` reruns the cross-tool and cross-behavior projections of one setting with the config
as it is and once per arm (each argument: comma-separated overrides), and reports per arm,
classifier and condition the mean fused accuracy of the base and of the arm and their paired
difference (mean and standard error over projections).
``kema-correlations`` runs KEMA as the transfer jobs do and reports, per latent dimension, the
correlation between the two domains' class means (:func:`tooltransfer.methods.kema.class_mean_correlations`):
over the shared objects (the classes the alignment saw) and over the novel ones (the source's
rows that train the transfer classifier against the target's test rows).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

from .. import arithmetic, vocabulary

ROOT = Path(__file__).resolve().parents[3]
BANDS = ((1, 5), (6, 20), (21, 60), (61, 100))


# ----------------------------------------------------------------------------- library
def fused_means(result: dict) -> dict:
    """``{(classifier, condition): mean fused accuracy over repeats}`` of one projection's result."""
    acc = {}
    for r in result["records"]:
        if r["modality"] == "fused":
            acc.setdefault((r["classifier"], r["condition"]), []).append(r["accuracy"])
    return {k: float(np.mean(v)) for k, v in acc.items()}


def paired_summary(base: list[dict], other: list[dict]) -> list[dict]:
    """Per (classifier, condition): both arms' means over projections and their paired difference
    (other − base), mean and standard error (sample std / sqrt(n))."""
    out = []
    for key in base[0]:
        a = np.array([b[key] for b in base])
        o = np.array([x[key] for x in other])
        d = o - a
        se = float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else float("nan")
        out.append(
            {
                "classifier": key[0],
                "condition": key[1],
                "n_projections": len(d),
                "base": float(a.mean()),
                "other": float(o.mean()),
                "difference": float(d.mean()),
                "difference_se": se,
            }
        )
    return out


def method_differences(base: list[dict], against) -> list[dict]:
    """Paired differences between the methods of one run, per classifier: every other method's
    fused accuracy minus each of ``against`` (e.g. ``tl``, ``kema``), over the projections
    (:func:`paired_summary`'s fields; ``condition`` reads ``<method> - <against>``)."""
    out = []
    classifiers = list(dict.fromkeys(c for c, _ in base[0]))
    conditions = [c for _, c in base[0] if not c.startswith("baseline")]
    for ref in against:
        for cond in dict.fromkeys(conditions):
            if cond == ref:
                continue
            for clf in classifiers:
                if (clf, ref) not in base[0] or (clf, cond) not in base[0]:
                    continue
                a = [{(clf, f"{cond} - {ref}"): b[clf, ref]} for b in base]
                o = [{(clf, f"{cond} - {ref}"): b[clf, cond]} for b in base]
                out += paired_summary(a, o)
    return out


def kema_problems(source_data, target_data, *, source, target, setting, modalities, params):
    """Every KEMA call of one projection in one setting, as the alignment job makes it.

    Yields ``(split, modality, (Z1, Z2, Zt, info), sets)`` per repeat and modality; ``sets``
    holds the alignment rows (``align_source``, ``align_target``, ``target_novel``).
    """
    from ..evaluation.alignment import projection_split_plan
    from ..evaluation.rows import alignment_sets
    from ..evaluation.splits import stable_seed
    from ..methods import kema

    objects, trials, splits, _ = projection_split_plan(
        source_data, target_data, source=source, target=target, params=params, modalities=modalities
    )
    for r, sp in enumerate(splits):
        for m in modalities:
            st = alignment_sets(
                source_data,
                target_data,
                sp,
                m,
                objects=objects,
                trials=trials,
                setting=setting,
                source=source,
                target=target,
                params=params,
                repeat=r,
            )
            a, b, nt = st["align_source"], st["align_target"], st["target_novel"]
            out = kema.kema(
                a.X,
                a.y,
                b.X,
                b.y,
                nt.X,
                rng=stable_seed("kema", params.seed, source, target, r, m),
                sigma_mean=params.kema_sigma_mean,
                return_info=True,
                **params.kema,
            )
            yield sp, m, out, st


def kema_correlations(source_data, target_data, **problem) -> dict:
    """Class-mean correlations of faithful KEMA's latent dimensions, per repeat and modality.

    ``problem``: :func:`kema_problems`' keywords. Returns ``{"shared": C, "novel": C,
    "novel_aligned": C}``, each ``(repeats * modalities, n_components)`` with NaN beyond the
    dimensions KEMA kept; ``novel_aligned`` after the sign alignment (learnt on the shared
    classes) of the aligned variant.
    """
    from ..methods import kema

    width = problem["params"].kema.get("n_components", 100)
    out = {"shared": [], "novel": [], "novel_aligned": []}
    for sp, m, (Z1, Z2, Zt, _), st in kema_problems(source_data, target_data, **problem):
        a, b, nt = st["align_source"], st["align_target"], st["target_novel"]
        test = np.isin(nt.trial, sp.for_modality(m).test_trials)
        signs = kema.sign_alignment(Z1, a.y, Z2, b.y)
        for name, c in (
            ("shared", kema.class_mean_correlations(Z1, a.y, Z2, b.y)),
            ("novel", kema.class_mean_correlations(Z1, a.y, Zt[test], nt.y[test])),
            ("novel_aligned", kema.class_mean_correlations(Z1, a.y, Zt[test] * signs, nt.y[test])),
        ):
            row = np.full(width, np.nan)
            row[: len(c)] = c
            out[name].append(row)
    return {k: np.array(v) for k, v in out.items()}


def rank_routes(M) -> dict:
    """MATLAB's rank rule on M two ways: on the SVD (KEMA's, MATLAB's) and on the magnitudes
    of ``eigh``'s eigenvalues (equal for an exactly symmetric M up to rounding), and how
    many decades from the tolerance the value nearest it sits."""
    import scipy.linalg

    from ..methods import kema

    s = scipy.linalg.svdvals(M)
    w = np.abs(scipy.linalg.eigh(M, eigvals_only=True, driver="evd", check_finite=False))
    tol = kema.matlab_tolerance(s, M.shape)
    pos = s[s > 0]
    return {
        "svd": int(np.count_nonzero(s > tol)),
        "eigh": int(np.count_nonzero(w > kema.matlab_tolerance(w, M.shape))),
        "decades": float(np.min(np.abs(np.log10(pos / tol)))) if pos.size else float("inf"),
    }


def kema_ranks(source_data, target_data, **problem) -> list[dict]:
    """:func:`rank_routes` of KAK and B for every KEMA call of one projection and setting."""
    return [
        {"modality": m, "KAK": rank_routes(info["pencil"]["KAK"]), "B": rank_routes(info["pencil"]["B"])}
        for _, m, (*_, info), _ in kema_problems(source_data, target_data, **problem)
    ]


def rank_summary(records: list[dict]) -> dict:
    """Counts over :func:`kema_ranks` records: problems, values within 0.1 decade of the
    tolerance, and where the two routes count differently, per matrix."""
    out = {"problems": len(records)}
    for name in ("KAK", "B"):
        out[name] = {
            "within_0.1_decade": sum(r[name]["decades"] < 0.1 for r in records),
            "eigh_differs_from_svd": sum(r[name]["eigh"] != r[name]["svd"] for r in records),
        }
    return out


def band_summary(C: np.ndarray, bands=BANDS) -> list[dict]:
    """Mean correlation and share of negative ones per band of (1-based) latent dimensions."""
    out = []
    for lo, hi in bands:
        part = C[:, lo - 1 : hi]
        vals = part[np.isfinite(part)]
        if vals.size == 0:
            continue
        out.append(
            {
                "dimensions": f"{lo}-{hi}",
                "n": int(vals.size),
                "mean": float(vals.mean()),
                "negative_share": float(np.mean(vals < 0)),
            }
        )
    return out


# ----------------------------------------------------------------------------- command line
def load_config(configfiles=()) -> dict:
    """config/config.yaml with ``configfiles`` merged in (as Snakemake merges them), validated
    and resolved (the protocol variant's decisions, ``tl`` for the arithmetic), as the workflow's."""
    from ..plan import layered_config, resolve_config

    return resolve_config(layered_config([ROOT / "config" / "config.yaml", *configfiles]))


def _set(config: dict, assignment: str) -> dict:
    """Apply one SECTION.KEY=VALUE; ``protocol.variant`` also resets every decision to its own."""
    from ..evaluation.variants import decisions

    key, _, text = assignment.partition("=")
    section, _, name = key.partition(".")
    if not name or section not in config or name not in config[section]:
        raise SystemExit(f"{assignment}: expected SECTION.KEY=VALUE with a key of the config")
    config[section][name] = yaml.safe_load(text)
    if key == "protocol.variant":
        for k, v in decisions(config[section][name]).items():
            s, n = k.split(".")
            config[s][n] = v
    return config


def arm_configs(config: dict, arms) -> list[dict]:
    """The config of each arm (``SECTION.KEY=VALUE[,...]``), validated and resolved as the
    workflow's: a bad key or value is refused in one line before anything trains."""
    from ..plan import resolve_config

    out = []
    for arm in arms:
        other = json.loads(json.dumps(config))
        for a in arm.split(","):
            _set(other, a)
        try:
            out.append(resolve_config(other))
        except ValueError as err:
            raise SystemExit(f"arm {arm}: {err}") from None
    return out


def _projections(config, tasks):
    from ..plan import make_plan

    return make_plan(config).projections(tasks)


def _features(results, context):
    from ..io.store import load_context

    tool, behavior = vocabulary.split_context(context)
    return load_context(Path(results) / "features" / tool / f"{behavior}.npz")


def _run_one(job):
    from ..evaluation.classification import run_projection
    from ..evaluation.params import ProtocolParams
    from ..threads import limited_threads

    results, config, source, target, setting, classifiers, methods = job
    with limited_threads(1):
        src, tgt = _features(results, source), _features(results, target)
        mods = [m for m in vocabulary.MODALITIES if m in config["contexts"]["modalities"] and m in src.X]
        res = run_projection(
            src,
            tgt,
            source=source,
            target=target,
            setting=setting,
            modalities=mods,
            methods=methods or config["methods"],
            classifiers=classifiers,
            params=ProtocolParams.from_config(config),
        )
    return res["task"], fused_means(res)


def _kema_one(job):
    from ..evaluation.params import ProtocolParams
    from ..threads import limited_threads

    what, results, config, source, target, setting = job
    with limited_threads(1):
        src, tgt = _features(results, source), _features(results, target)
        mods = [m for m in vocabulary.MODALITIES if m in config["contexts"]["modalities"] and m in src.X]
        return {"kema-correlations": kema_correlations, "kema-ranks": kema_ranks}[what](
            src,
            tgt,
            source=source,
            target=target,
            setting=setting,
            modalities=mods,
            params=ProtocolParams.from_config(config),
        )


def _openblas_kernels() -> str:
    """The kernels OpenBLAS runs with in a worker: its core name, as threadpoolctl reports it."""
    from threadpoolctl import threadpool_info

    names = {i.get("architecture") for i in threadpool_info() if i.get("internal_api") == "openblas"}
    return ", ".join(sorted(n for n in names if n)) or "unknown"


def main(argv=None) -> int:  # pragma: no cover - exercised by hand
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("command", choices=["compare", "kema-correlations", "kema-ranks"])
    ap.add_argument("arms", nargs="*", help="SECTION.KEY=VALUE[,SECTION.KEY=VALUE...], one per arm (compare)")
    ap.add_argument("--configfile", nargs="*", default=[])
    ap.add_argument("--results", default="results")
    ap.add_argument("--setting", default="aug")
    ap.add_argument("--tasks", nargs="*", default=["cross_tool", "cross_behavior"])
    ap.add_argument("--classifiers", nargs="*", default=["mlp"])
    ap.add_argument("--methods", nargs="*", default=None, help="compare: these methods only (default: the config's)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--versus", nargs="*", default=[], help="compare: every method minus each of these, paired")
    args = ap.parse_args(argv)
    config = load_config(args.configfile)
    arms = arm_configs(config, args.arms)
    pairs = _projections(config, args.tasks)
    # The workers compute in the config's arithmetic, as the workflow's jobs do: its pins in the
    # environment of freshly started processes (the libraries read them when they load).
    os.environ.update(arithmetic.environment(config["arithmetic"]))
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=spawn) as ex:
        if args.command == "compare":

            def runs(cfg):
                return list(
                    ex.map(
                        _run_one,
                        [(args.results, cfg, s, t, args.setting, args.classifiers, args.methods) for s, t in pairs],
                    )
                )

            base = runs(config)
            tasks = [t for t, _ in base]
            groups = {"all": [True] * len(tasks), **{t: [x == t for x in tasks] for t in dict.fromkeys(tasks)}}

            def by_group(a, b):
                return {
                    g: paired_summary([x for x, k in zip(a, keep) if k], [x for x, k in zip(b, keep) if k])
                    for g, keep in groups.items()
                }

            base = [m for _, m in base]
            if args.versus:
                versus = {
                    g: method_differences([x for x, k in zip(base, keep) if k], args.versus)
                    for g, keep in groups.items()
                }
            out = {
                "setting": args.setting,
                "variant": config["protocol"]["variant"],
                "projections": len(pairs),
                "arms": [],
            }
            if args.versus:
                out["versus"] = versus
            for arm, other in zip(args.arms, arms):
                out["arms"].append(
                    {"overrides": arm.split(","), "summary": by_group(base, [m for _, m in runs(other)])}
                )
        else:
            jobs = [(args.command, args.results, config, s, t, args.setting) for s, t in pairs]
            parts = list(ex.map(_kema_one, jobs))
            out = {"setting": args.setting, "variant": config["protocol"]["variant"], "projections": len(pairs)}
        if args.command == "kema-ranks":
            out["arithmetic"] = config["arithmetic"]
            out["openblas"] = ex.submit(_openblas_kernels).result()  # in a worker, as computed
            out |= rank_summary([r for p in parts for r in p])
        elif args.command == "kema-correlations":
            for name in ("shared", "novel", "novel_aligned"):
                C = np.concatenate([p[name] for p in parts])
                out[name] = {
                    "bands": band_summary(C),
                    "per_dimension_mean": np.nanmean(C, axis=0)[:20].round(3).tolist(),
                }
    json.dump(out, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
