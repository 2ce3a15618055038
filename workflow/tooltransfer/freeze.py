"""When TL trainings stop changing, and what the exact early exit saves (measurement, benchmark).

``freeze_profile`` trains a job's encoders in full and records, per epoch and encoder, the
fraction of triplets with a non-negative hinge, the fixed-point bound of Adam's remaining moves
in float32 spacings and how many parameters changed; ``early_exit_benchmark`` times the same
training with ``tl.early_exit`` never and exact, checks that weights and latent features are
bitwise equal, and records the load average beside each timing.
"""

from __future__ import annotations

import os
import time
from itertools import product

import numpy as np

from .protocol import ProtocolParams, alignment_sets, projection_split_plan
from .splits import stable_seed
from .threads import limited_threads
from .triplet import fit_triplet_encoders

#: the paper's TL training: 870 projections x 2 settings x 10 repeats x 3 modalities encoders,
#: 500 epochs of 7 (aug: 150 real source rows + 10 drawn for each of the 5 novel objects = 200
#: anchors) or 5 (noaug: 150) batches of 32
PAPER_ENCODER_STEPS = 870 * 30 * 500 * (7 + 5)


def projection_tl_job(
    source_data, target_data, *, source: str, target: str, modalities, params: ProtocolParams, setting: str = "aug"
) -> dict:
    """The TL training of one projection job, as the protocol sets it up (same rows, same
    augmentation and encoder seeds): ``fit_triplet_encoders``' first five arguments by name."""
    objects, trials, splits, _ = projection_split_plan(
        source_data, target_data, source=source, target=target, params=params, modalities=modalities
    )
    job = {"X_source": [], "y_source": [], "X_target": [], "y_target": [], "seeds": []}
    for r, m in product(range(len(splits)), modalities):
        sets = alignment_sets(
            source_data,
            target_data,
            splits[r],
            m,
            objects=objects,
            trials=trials,
            setting=setting,
            source=source,
            target=target,
            params=params,
            repeat=r,
        )
        for side in ("source", "target"):
            job[f"X_{side}"].append(sets[f"align_{side}"].X)
            job[f"y_{side}"].append(sets[f"align_{side}"].y)
        job["seeds"].append(stable_seed("tl", params.seed, source, target, r, m))
    return job


def freeze_epochs(active_fraction, drift_ulps) -> np.ndarray:
    """Per encoder, the epoch after which the exact early exit freezes it (0: never), from
    :func:`freeze_profile`'s per-epoch ``(epochs, encoders)`` arrays: the first epoch whose
    hinges were all negative following one whose were too and whose drift bound was < 0.5."""
    quiet = np.asarray(active_fraction) == 0
    fixed = quiet & (np.asarray(drift_ulps) < 0.5)
    hit = quiet[1:] & fixed[:-1]
    return np.where(hit.any(axis=0), hit.argmax(axis=0) + 2, 0)


def freeze_profile(job: dict, **tl) -> dict:
    """Train ``job`` in full (early exit never) and record every epoch's per-encoder statistics
    (``fit_triplet_encoders``' ``epoch_end``) as ``(epochs, encoders)`` lists, the epoch after which
    the exit would freeze each encoder and the last epoch in which any parameter changed."""
    rec = {"active_fraction": [], "drift_ulps": [], "changed": [], "max_change_ulps": []}

    def epoch_end(epoch, stats):
        for k in rec:
            rec[k].append(np.asarray(stats[k], dtype=np.float64))

    tl = {**tl, "early_exit": "never"}
    fit_triplet_encoders(**job, epoch_end=epoch_end, **tl)
    arr = {k: np.stack(v) for k, v in rec.items()}
    changed = arr["changed"] > 0
    last_change = np.where(changed.any(axis=0), changed.shape[0] - changed[::-1].argmax(axis=0), 0)
    quiet = arr["active_fraction"] == 0
    return {
        "epochs": len(arr["changed"]),
        "encoders": len(job["seeds"]),
        "frozen_after": freeze_epochs(arr["active_fraction"], arr["drift_ulps"]).tolist(),
        "first_quiet_epoch": np.where(quiet.any(axis=0), quiet.argmax(axis=0) + 1, 0).tolist(),
        "last_epoch_with_a_change": last_change.tolist(),
        **{k: v.tolist() for k, v in arr.items()},
    }


def _latents(enc, job) -> list[np.ndarray]:
    return [
        z
        for e in range(len(enc))
        for z in (enc.transform(e, job["X_source"][e], "source"), enc.transform(e, job["X_target"][e], "target"))
    ]


def _timed(job, threads, tl):
    with limited_threads(threads):
        load = os.getloadavg()
        t0, c0 = time.perf_counter(), time.process_time()
        enc = fit_triplet_encoders(**job, **tl)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return enc, {
            "threads": threads,
            "wall_s": wall,
            "cpu_s": cpu,
            "load_average_before_after": [load[0], os.getloadavg()[0]],
        }


def early_exit_benchmark(job: dict, threads=(1, 2), log=None, **tl) -> dict:
    """``job`` trained with ``early_exit`` never and exact at each thread count in ``threads``:
    wall and CPU time (all threads of the process), epochs trained, whether the exported weights
    and the latent features of every alignment row are bitwise equal, the load average before
    and after each timing, and the paper's TL training (:data:`PAPER_ENCODER_STEPS`) in
    CPU-hours at the measured CPU time per encoder-step, in full and as if every job stopped
    after the same share of its epochs. ``log(message)`` gets a line after each training.
    """
    log = log or (lambda message: None)
    epochs = tl["epochs"]
    steps = epochs * -(-len(job["y_source"][0]) // tl["batch_size"]) * len(job["seeds"])
    runs = []
    for n in threads:
        full, t_full = _timed(job, n, {**tl, "early_exit": "never"})
        log(
            f"{n} threads, early exit never: {t_full['wall_s']:.1f} s wall, {t_full['cpu_s']:.1f} s CPU, "
            f"load {t_full['load_average_before_after'][0]:.2f} -> {t_full['load_average_before_after'][1]:.2f}"
        )
        fast, t_fast = _timed(job, n, {**tl, "early_exit": "exact"})
        log(
            f"{n} threads, early exit exact: {t_fast['wall_s']:.1f} s wall, {t_fast['cpu_s']:.1f} s CPU, "
            f"load {t_fast['load_average_before_after'][0]:.2f} -> {t_fast['load_average_before_after'][1]:.2f}; "
            + fast.early_exit_summary()
        )
        weights_equal = all(
            np.array_equal(a, b)
            for e in range(len(full))
            for c in ("source", "target")
            for la, lb in zip(full.layers[e][c], fast.layers[e][c])
            for a, b in zip(la, lb)
        )
        latents_equal = all(np.array_equal(a, b) for a, b in zip(_latents(full, job), _latents(fast, job)))
        cpu_h = PAPER_ENCODER_STEPS * t_full["cpu_s"] / steps / 3600
        runs.append(
            {
                "threads": n,
                "full": t_full,
                "exact": t_fast,
                "epochs": epochs,
                "epochs_trained": fast.epochs_run,
                "early_exit": fast.early_exit,
                "frozen_after": fast.frozen_after.tolist(),
                "active_fraction_last_epoch": fast.active_fraction.tolist(),
                "bitwise_equal": {
                    "weights": weights_equal,
                    "latent_features": latents_equal,
                    "final_loss": bool(np.array_equal(full.final_loss, fast.final_loss)),
                },
                "speedup_wall": t_full["wall_s"] / t_fast["wall_s"],
                "speedup_cpu": t_full["cpu_s"] / t_fast["cpu_s"],
                "ms_per_encoder_step_full": {
                    "wall": 1e3 * t_full["wall_s"] / steps,
                    "cpu": 1e3 * t_full["cpu_s"] / steps,
                },
                "paper_cpu_hours_full": cpu_h,
                "paper_cpu_hours_exact_if_every_job_stops_alike": cpu_h * t_fast["cpu_s"] / t_full["cpu_s"],
            }
        )
    return {
        "encoders": len(job["seeds"]),
        "source_rows": len(job["y_source"][0]),
        "target_rows": len(job["y_target"][0]),
        "dims": sorted({x.shape[1] for x in job["X_source"]}),
        "runs": runs,
    }
