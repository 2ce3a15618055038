"""When TL trainings stop changing, and what the exact early exit saves (measurement, benchmark).

``freeze_profile`` trains a job's encoders in full and records, per epoch and encoder, the
fraction of triplets with a non-negative hinge, the fixed-point bound of Adam's remaining moves
in float32 spacings and how many parameters changed; ``early_exit_benchmark`` times the same
training with ``tl.early_exit`` never and exact in each precision and at each thread count,
checks that weights, latent features and logged losses are bitwise equal, and records the load
average beside each timing.
"""

from __future__ import annotations

import os
import time
from itertools import product

import numpy as np

from ..device import cpu_has_bf16, device_bf16_supported, select_device
from ..evaluation.alignment import projection_split_plan
from ..evaluation.params import ProtocolParams
from ..evaluation.rows import alignment_sets
from ..evaluation.splits import stable_seed
from ..methods.triplet import epoch_batches, fit_triplet_encoders
from ..threads import limited_threads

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
    """``job`` trained under ``tl`` on ``threads`` threads: the encoders and the timing, with the
    wall and CPU seconds at every logged epoch (``(epoch, wall_s, cpu_s)`` since the start)."""
    marks = []
    with limited_threads(threads):
        load = os.getloadavg()
        t0, c0 = time.perf_counter(), time.process_time()
        enc = fit_triplet_encoders(
            **job,
            **tl,
            progress=lambda epoch, losses: marks.append((epoch, time.perf_counter() - t0, time.process_time() - c0)),
        )
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return enc, {
            "threads": threads,
            "wall_s": wall,
            "cpu_s": cpu,
            "logged_epochs_wall_cpu_s": marks,
            "load_average_before_after": [load[0], os.getloadavg()[0]],
        }


def bitwise_equal(a, b, job) -> dict:
    """Whether two trainings of ``job`` exported bitwise the same weights, latent features of every
    alignment row, final loss and logged losses (epochs and values)."""
    return {
        "weights": all(
            np.array_equal(x, y)
            for e in range(len(a))
            for c in ("source", "target")
            for la, lb in zip(a.layers[e][c], b.layers[e][c])
            for x, y in zip(la, lb)
        ),
        "latent_features": all(np.array_equal(x, y) for x, y in zip(_latents(a, job), _latents(b, job))),
        "final_loss": bool(np.array_equal(a.final_loss, b.final_loss)),
        "logged_losses": [e for e, _ in a.history] == [e for e, _ in b.history]
        and all(np.array_equal(x, y) for (_, x), (_, y) in zip(a.history, b.history)),
    }


def early_exit_benchmark(job: dict, threads=(1, 2), precisions=("fp32", "bf16"), log=None, **tl) -> dict:
    """``job`` trained with ``early_exit`` never and exact in each precision of ``precisions``
    (``tl.precision`` values; bf16 is left out, and said so, where the device lacks fast bf16)
    at each thread count in ``threads``: wall and CPU time (all threads of the process), epochs
    trained, whether the two trainings are bitwise equal (:func:`bitwise_equal`), the load
    average before and after each timing, and the paper's TL training
    (:data:`PAPER_ENCODER_STEPS`) in CPU-hours at the measured CPU time per encoder-step, in full
    and as if every job stopped after the same share of its epochs. ``log(message)`` gets a line
    after each training.
    """
    log = log or (lambda message: None)
    epochs = tl["epochs"]
    dev = select_device(tl.get("device", "auto"))
    steps = epochs * len(epoch_batches(len(job["y_source"][0]), tl["batch_size"])) * len(job["seeds"])
    runs, left_out = [], {}
    for precision in precisions:
        if precision == "bf16" and not device_bf16_supported(dev):
            left_out[precision] = f"no fast bf16 on {dev}"
            log(f"precision {precision} left out: {left_out[precision]}")
            continue
        for n in threads:
            timed = {}
            for mode in ("never", "exact"):
                enc, t = _timed(job, n, {**tl, "precision": precision, "early_exit": mode})
                timed[mode] = (enc, t)
                log(
                    f"{precision}, {n} threads, early exit {mode}: {t['wall_s']:.1f} s wall, "
                    f"{t['cpu_s']:.1f} s CPU, load {t['load_average_before_after'][0]:.2f} -> "
                    f"{t['load_average_before_after'][1]:.2f}; " + enc.early_exit_summary()
                )
            (full, t_full), (fast, t_fast) = timed["never"], timed["exact"]
            cpu_h = PAPER_ENCODER_STEPS * t_full["cpu_s"] / steps / 3600
            runs.append(
                {
                    "precision": precision,
                    "dtype": fast.dtype,
                    "update": fast.update,
                    "threads": n,
                    "full": t_full,
                    "exact": t_fast,
                    "epochs": epochs,
                    "epochs_trained": fast.epochs_run,
                    "encoder_epochs_trained": fast.encoder_epochs_run,
                    "compaction": fast.compaction,
                    "early_exit": fast.early_exit,
                    "frozen_after": fast.frozen_after.tolist(),
                    "active_fraction_last_epoch": fast.active_fraction.tolist(),
                    "bitwise_equal": bitwise_equal(full, fast, job),
                    "exact_over_full_wall": t_fast["wall_s"] / t_full["wall_s"],
                    "exact_over_full_cpu": t_fast["cpu_s"] / t_full["cpu_s"],
                    "ms_per_encoder_step_full": {
                        "wall": 1e3 * t_full["wall_s"] / steps,
                        "cpu": 1e3 * t_full["cpu_s"] / steps,
                    },
                    "paper_cpu_hours_full": cpu_h,
                    "paper_cpu_hours_exact_if_every_job_stops_alike": cpu_h * t_fast["cpu_s"] / t_full["cpu_s"],
                }
            )
            r = runs[-1]
            log(
                f"{precision}, {n} threads: exact/never CPU {r['exact_over_full_cpu']:.3f}, wall "
                f"{r['exact_over_full_wall']:.3f}; {r['epochs_trained']} of {epochs} epochs trained "
                f"({r['encoder_epochs_trained']} of {epochs * len(job['seeds'])} encoder-epochs); "
                f"bitwise equal {r['bitwise_equal']}; paper TL {cpu_h:.0f} CPU-h in full"
            )
    return {
        "device": str(dev),
        "cpu_bf16_flags": cpu_has_bf16(),
        "encoders": len(job["seeds"]),
        "source_rows": len(job["y_source"][0]),
        "target_rows": len(job["y_target"][0]),
        "dims": sorted({x.shape[1] for x in job["X_source"]}),
        "precisions_left_out": left_out,
        "runs": runs,
    }
