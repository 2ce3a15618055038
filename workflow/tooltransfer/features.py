"""The paper's discretized features of audio, effort and force recordings (docs/data.md).

Every modality is cut into ``n_time_bins`` equal time bins (``frames // n_time_bins`` rows
each, remainder dropped) and averaged; audio is first turned into a log-mel spectrogram and
also averaged over ``n_freq_bins`` blocks of consecutive mel bands. Features are flattened
time-major: index ``t * D + d``.
"""

from __future__ import annotations

import numpy as np

#: keys of the ``params`` of :func:`featurize_trials` (the workflow's ``features`` config)
PARAM_DEFAULTS = {
    "audio_sample_rate": 44100,
    "n_fft": 1024,
    "hop_length": 512,
    "n_mels": 60,
    "time_bins": 10,
    "freq_bins": 10,
    "wav_sample_rate": 16000,
}


def discretize(frames, n_bins: int = 10) -> np.ndarray:
    """Mean of ``n_bins`` equal consecutive blocks of rows: (n, d) -> (n_bins, d).

    Block ``i`` is rows ``size*i : size*(i+1)`` with ``size = n // n_bins``; the remaining
    ``n % n_bins`` last rows are dropped. With fewer than ``n_bins`` rows the frames are first
    resized to ``n_bins`` rows by nearest-neighbour resampling (row
    ``round(linspace(0, n-1, n_bins)[i])``), so each bin is one original row.
    """
    frames = np.asarray(frames, dtype=np.float64)
    if frames.ndim != 2:
        raise ValueError(f"frames must be 2-D (n, d), got shape {frames.shape}")
    if n_bins < 1:
        raise ValueError(f"n_bins must be >= 1, got {n_bins}")
    n = frames.shape[0]
    if n == 0:
        raise ValueError("frames has no rows")
    if n < n_bins:
        frames = frames[np.rint(np.linspace(0, n - 1, n_bins)).astype(np.intp)]
        n = n_bins
    size = n // n_bins
    return frames[: size * n_bins].reshape(n_bins, size, frames.shape[1]).mean(axis=1)


def audio_frames(
    samples,
    sr: int,
    target_sr: int | None = 44100,
    n_fft: int = 1024,
    hop_length: int = 512,
    n_mels: int = 60,
    res_type: str = "soxr_hq",
) -> np.ndarray:
    """Log-mel frames (n_frames, n_mels) of mono ``samples`` at rate ``sr``.

    As ``librosa.load(path, sr=target_sr)`` then ``melspectrogram`` (power 2) and
    ``amplitude_to_db(S, ref=1, amin=1e-5, top_db=80)`` on that power spectrogram.
    ``target_sr=None`` keeps ``sr``.
    """
    import librosa

    y = np.asarray(samples, dtype=np.float32)
    if y.ndim != 1 or y.size == 0:
        raise ValueError(f"samples must be a non-empty 1-D array, got shape {y.shape}")
    if target_sr is not None and target_sr != sr:
        y = librosa.resample(y, orig_sr=sr, target_sr=target_sr, res_type=res_type)
        sr = target_sr
    S = librosa.feature.melspectrogram(y=y, sr=sr, n_fft=n_fft, hop_length=hop_length, n_mels=n_mels)
    return librosa.amplitude_to_db(S, ref=1.0, amin=1e-5, top_db=80.0).T


def audio_histogram(frames, n_time_bins: int = 10, n_freq_bins: int = 10) -> np.ndarray:
    """(n_time_bins, n_freq_bins) means of log-mel ``frames`` (n, n_mels); freq bin 0 lowest."""
    t = discretize(frames, n_time_bins)
    return discretize(t.T, n_freq_bins).T


def audio_features(samples, sr: int, n_time_bins: int = 10, n_freq_bins: int = 10, **mel) -> np.ndarray:
    """Audio feature vector (n_time_bins * n_freq_bins,), index ``t * n_freq_bins + f``.

    ``mel`` are the keyword arguments of :func:`audio_frames`.
    """
    return audio_histogram(audio_frames(samples, sr, **mel), n_time_bins, n_freq_bins).ravel()


def _signal_features(name: str, x, width: int, n_time_bins: int) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != width:
        raise ValueError(f"{name} must have shape (n, {width}), got {x.shape}")
    return discretize(x, n_time_bins).ravel()


def effort_features(effort, n_time_bins: int = 10) -> np.ndarray:
    """Effort feature vector (n_time_bins * 6,) of joint efforts (n, 6), index ``t * 6 + joint``."""
    return _signal_features("effort", effort, 6, n_time_bins)


def force_features(force, n_time_bins: int = 10) -> np.ndarray:
    """Force feature vector (n_time_bins * 3,) of forces (n, 3), index ``t * 3 + axis``."""
    return _signal_features("force", force, 3, n_time_bins)


def _resolve_params(params: dict | None) -> dict:
    params = dict(params or {})
    params.pop("overrides", None)  # per-context overrides are resolved by the caller
    unknown = sorted(set(params) - set(PARAM_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown feature parameter(s) {unknown}; expected some of {sorted(PARAM_DEFAULTS)}")
    return {**PARAM_DEFAULTS, **params}


def context_recipe(features_config: dict, context: str) -> dict:
    """The recipe of one context: the ``features`` config's defaults with that context's overrides."""
    params = {k: v for k, v in features_config.items() if k != "overrides"}
    params.update(features_config.get("overrides", {}).get(context, {}))
    return params


def feature_dims(params: dict | None = None) -> dict:
    """Dimension D of each modality's feature vector under ``params`` (keys of :data:`PARAM_DEFAULTS`)."""
    p = _resolve_params(params)
    return {"audio": p["time_bins"] * p["freq_bins"], "effort": p["time_bins"] * 6, "force": p["time_bins"] * 3}


def _check_length(path, n: int, rate: float, what: str, min_seconds: float) -> None:
    if n / rate < min_seconds:
        from tooltransfer.io.raw import RawFormatError

        what = what.removesuffix("s") if n == 1 else what
        raise RawFormatError(
            f"{path}: {n} {what} ({n / rate:.3g} s), far shorter than its behavior: at least "
            f"{min_seconds:.3g} s expected (dataset.min_length_fraction)"
        )


def featurize_trials(
    trials, modalities=("audio", "effort", "force"), params: dict | None = None, min_seconds: float = 0.0
) -> dict:
    """Features of raw recordings (:class:`tooltransfer.io.raw.TrialFiles`), one row per trial.

    ``params`` holds keys of :data:`PARAM_DEFAULTS` (the workflow's ``features`` config, its
    ``overrides`` already applied; an ``overrides`` key is ignored). A recording shorter than
    ``min_seconds`` (its samples at their rate; CSV rows at the nominal 125 Hz) raises
    :class:`tooltransfer.io.raw.RawFormatError` naming its file: the recipe would stretch it
    to full-looking features. Returns ``{"X": {modality: (n_trials, D) float64}, "object":
    str array, "trial": int array}`` in the order of ``trials``.
    """
    from tooltransfer.io import raw
    from tooltransfer.simulate.behaviors import FRAME_RATE

    p = _resolve_params(params)
    known = ("audio", "effort", "force")
    for m in modalities:
        if m not in known:
            raise ValueError(f"unknown modality {m!r}; expected some of {known}")
    trials = list(trials)
    rows: dict[str, list[np.ndarray]] = {m: [] for m in modalities}
    for tf in trials:
        if "audio" in rows:
            samples, sr = raw.read_wav(tf.audio, expected_sr=p["wav_sample_rate"])
            _check_length(tf.audio, samples.size, sr, "samples", min_seconds)
            rows["audio"].append(
                audio_features(
                    samples,
                    sr,
                    p["time_bins"],
                    p["freq_bins"],
                    target_sr=p["audio_sample_rate"],
                    n_fft=p["n_fft"],
                    hop_length=p["hop_length"],
                    n_mels=p["n_mels"],
                )
            )
        if "effort" in rows:
            effort = raw.read_effort(tf.effort)
            _check_length(tf.effort, len(effort), FRAME_RATE, "rows", min_seconds)
            rows["effort"].append(effort_features(effort, p["time_bins"]))
        if "force" in rows:
            force = raw.read_force(tf.force)
            _check_length(tf.force, len(force), FRAME_RATE, "rows", min_seconds)
            rows["force"].append(force_features(force, p["time_bins"]))
    dims = feature_dims(p)
    X = {m: (np.vstack(r) if r else np.zeros((0, dims[m]))) for m, r in rows.items()}
    return {
        "X": X,
        "object": np.array([tf.object for tf in trials], dtype=str),
        "trial": np.array([tf.trial for tf in trials], dtype=np.int64),
    }
