"""Steps of workflow/rules/bench.smk: the benchmarks of TL, KEMA and the early exit."""

from __future__ import annotations

from .. import arithmetic
from ..io.results import write_json
from .common import load_features


def benchmark_early_exit(*, source, target, result, bench, config, modalities, log):
    """One paper-size projection job (features of the ``source`` and ``target`` contexts) trained
    with tl.early_exit never and exact, as the JSON ``result``."""
    from ..evaluation.params import ProtocolParams
    from ..lab.freeze import early_exit_benchmark, projection_tl_job

    params = ProtocolParams.from_config({**config, "protocol": {**config["protocol"], "repeats": bench["repeats"]}})
    tl = {**params.tl, "epochs": bench["epochs"]}
    src, tgt = load_features(source), load_features(target)
    mods = [m for m in modalities if m in src.X and m in tgt.X]
    job = projection_tl_job(
        src, tgt, source=bench["source"], target=bench["target"], modalities=mods, params=params, setting="aug"
    )
    log.info(
        "%s -> %s [aug]: %d encoders, %d epochs, trained with the early exit never and exact in %s at %s threads",
        bench["source"],
        bench["target"],
        len(job["seeds"]),
        tl["epochs"],
        "/".join(bench["precisions"]),
        "/".join(map(str, bench["threads"])),
    )
    precisions, held = list(bench["precisions"]), {}
    if arithmetic.mode() == "reproducible":  # its pins cap bf16 to AVX2: not the fast arithmetic's speed
        held = {p: "arithmetic reproducible computes in fp32 (arithmetic: fast benchmarks bf16)" for p in precisions}
        held.pop("fp32", None)
        precisions = [p for p in precisions if p not in held]
        for p, why in held.items():
            log.info("precision %s left out: %s", p, why)
    res = early_exit_benchmark(job, threads=bench["threads"], precisions=precisions, log=log.info, **tl)
    res["precisions_left_out"] = {**held, **res["precisions_left_out"]}
    write_json(
        result,
        {
            "source": bench["source"],
            "target": bench["target"],
            "setting": "aug",
            "tl": {k: (list(v) if isinstance(v, tuple) else v) for k, v in tl.items()},
            **res,
            **arithmetic.record(device=tl.get("device", "cpu"), threads=max(bench["threads"])),
        },
    )


def benchmark(*, result, n_encoders, threads, device, precision, log):
    """TL throughput (naive loop vs stacked model) and KEMA time at paper size, as one JSON
    (``device``/``precision``: the run's ``tl`` values, as the arithmetic resolved them)."""
    from ..lab.bench import tl_throughput
    from ..methods.kema import kema_timing

    log.info("training %d paper-size encoders the naive way and stacked (%d threads)", n_encoders, threads)
    tl = tl_throughput(n_encoders=n_encoders, threads=threads, device=device, precision=precision)
    log.info(
        "TL: naive %.1f s/encoder, stacked %.1f s/encoder (%s): %.2fx",
        tl["naive"]["s_per_encoder"],
        tl["stacked"]["s_per_encoder"],
        tl["dtype"],
        tl["ratio"],
    )
    km = kema_timing(blas_threads=1)
    log.info("KEMA at paper size: %.3f s per call (median of %d)", km["median_s"], km["repeats"])
    write_json(result, {"tl_throughput": tl, "kema": km, **arithmetic.record(device=device, threads=threads)})
