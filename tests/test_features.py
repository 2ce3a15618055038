import librosa
import numpy as np
import pytest

from tooltransfer import features
from tooltransfer.io import raw


def _tone(freq, seconds=1.0, sr=16000, amp=0.5):
    return (amp * np.sin(2 * np.pi * freq * np.arange(int(seconds * sr)) / sr)).astype(np.float32)


# ----------------------------------------------------------------------------------- binning
def test_discretize_drops_the_remainder():
    frames = np.column_stack([np.arange(25.0), 100.0 + np.arange(25.0)])  # value = row index
    got = features.discretize(frames, 10)
    # size = 25 // 10 = 2: bin i = mean of rows 2i, 2i+1; rows 20..24 dropped
    expected0 = np.array([0.5, 2.5, 4.5, 6.5, 8.5, 10.5, 12.5, 14.5, 16.5, 18.5])
    np.testing.assert_array_equal(got[:, 0], expected0)
    np.testing.assert_array_equal(got[:, 1], expected0 + 100)


def test_discretize_other_bin_count():
    got = features.discretize(np.arange(14.0)[:, None], 4)  # size 3, rows 12, 13 dropped
    np.testing.assert_array_equal(got[:, 0], [1.0, 4.0, 7.0, 10.0])


def test_discretize_fewer_rows_than_bins_resizes_by_nearest_neighbour():
    got = features.discretize(np.array([[0.0], [10.0], [20.0], [30.0]]), 10)
    # rows round(linspace(0, 3, 10)) = 0 0 1 1 1 2 2 2 3 3
    np.testing.assert_array_equal(got[:, 0], [0, 0, 10, 10, 10, 20, 20, 20, 30, 30])
    np.testing.assert_array_equal(features.discretize([[7.0, 8.0]], 10), np.tile([7.0, 8.0], (10, 1)))


def test_discretize_rejects_bad_input():
    with pytest.raises(ValueError, match="2-D"):
        features.discretize(np.zeros(5))
    with pytest.raises(ValueError, match="no rows"):
        features.discretize(np.zeros((0, 3)))


def test_constant_effort_gives_constant_bins():
    effort = np.tile([0.5, 1.0, 1.5, 2.0, 2.5, 3.0], (1234, 1))
    got = features.effort_features(effort)
    assert got.shape == (60,)
    np.testing.assert_allclose(got, np.tile(effort[0], 10))


def test_flattening_is_time_major():
    n = 50  # size 5
    effort = np.arange(n, dtype=float)[:, None] + 1000.0 * np.arange(6)  # row + 1000 * joint
    got = features.effort_features(effort)
    for t in range(10):
        for j in range(6):
            assert got[t * 6 + j] == pytest.approx(5 * t + 2 + 1000 * j)
    force = np.arange(20, dtype=float)[:, None] + 1000.0 * np.arange(3)
    f = features.force_features(force)
    assert f.shape == (30,)
    assert f[3 * 4 + 2] == pytest.approx(8.5 + 2000)  # t=4 (rows 8, 9), axis z
    with pytest.raises(ValueError, match=r"force must have shape \(n, 3\)"):
        features.force_features(np.zeros((20, 6)))


def test_audio_histogram_blocks_of_six_bands():
    frames = np.arange(30, dtype=float)[:, None] * 0 + np.arange(60.0)  # value = band index
    h = features.audio_histogram(frames, 10, 10)
    np.testing.assert_allclose(h, np.tile(np.arange(10) * 6 + 2.5, (10, 1)))


# --------------------------------------------------------------------------------- audio
def test_audio_frames_match_librosa_load(tmp_path):
    p = tmp_path / "audio.wav"
    rng = np.random.default_rng(1)
    raw.write_wav(p, 0.3 * rng.standard_normal(8000) + _tone(700, 0.5))
    y, sr = librosa.load(p, sr=44100)  # the authors' loading
    S = librosa.feature.melspectrogram(y=y, sr=sr, n_fft=1024, hop_length=512, n_mels=60)
    expected = librosa.amplitude_to_db(S, ref=1.0, amin=1e-5, top_db=80).T
    samples, sr16 = raw.read_wav(p)
    got = features.audio_frames(samples, sr16)
    assert got.shape == expected.shape == (1 + 22050 // 512, 60)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-4)


def test_pure_tone_lands_in_its_mel_block():
    n_mels, sr44 = 60, 44100
    centers = librosa.mel_frequencies(n_mels + 2, fmax=sr44 / 2)[1:-1]  # centre of band k
    band = 27
    frames = features.audio_frames(_tone(centers[band]), 16000)
    assert int(np.argmax(frames.mean(axis=0))) == band
    x = features.audio_features(_tone(centers[band]), 16000)
    assert x.shape == (100,)
    h = x.reshape(10, 10)  # time-major
    assert (np.argmax(h, axis=1) == band // 6).all()


def test_top_two_frequency_bins_sit_at_the_floor_for_16khz_audio():
    # nothing above 8 kHz: mel bands 48..59 (frequency bins 8, 9) all start above 8.5 kHz
    assert librosa.mel_frequencies(62, fmax=22050)[48] > 8500
    s = _tone(1000, 2.0) + _tone(3000, 2.0, amp=0.2)
    frames = features.audio_frames(s, 16000)
    h = features.audio_features(s, 16000).reshape(10, 10)
    np.testing.assert_allclose(h[:, 8:], frames.max() - 80.0, atol=1e-3)
    assert (h[:, :8].max(axis=1) > frames.max() - 80.0 + 30.0).all()  # the tones' blocks


def test_audio_features_without_resampling_and_other_bins():
    s = _tone(440)
    frames = features.audio_frames(s, 16000, target_sr=None, n_mels=40)
    assert frames.shape == (1 + 16000 // 512, 40)
    x = features.audio_features(s, 16000, n_time_bins=5, n_freq_bins=4, target_sr=None, n_mels=40)
    np.testing.assert_allclose(x, features.audio_histogram(frames, 5, 4).ravel())


# ------------------------------------------------------------------------------ featurize
def test_featurize_trials_reads_each_modality(tmp_path):
    trials = []
    for i, (obj, trial) in enumerate([("salt", 0), ("water", 3)]):
        d = tmp_path / f"r{i}"
        raw.write_wav(d / "a.wav", _tone(500 + 1000 * i, 0.5))
        eff = np.tile(np.arange(6.0) + i, (37, 1))
        raw.write_joint_states(d / "j.csv", np.arange(37) / 125, np.zeros((37, 6)), np.zeros((37, 6)), eff)
        force = np.arange(37.0)[:, None] * np.array([1.0, -1.0, 0.5])
        raw.write_wrench(d / "w.csv", np.arange(37) / 125, force, np.zeros((37, 3)))
        trials.append(raw.TrialFiles(obj, trial, d / "a.wav", d / "j.csv", d / "w.csv"))
    out = features.featurize_trials(trials, ["audio", "effort", "force"], {"time_bins": 10, "overrides": {}})
    assert list(out["object"]) == ["salt", "water"] and list(out["trial"]) == [0, 3]
    assert out["X"]["audio"].shape == (2, 100)
    np.testing.assert_allclose(out["X"]["effort"][1], np.tile(np.arange(6.0) + 1, 10))
    # 37 rows, size 3: bin t = mean of rows 3t..3t+2 = 3t + 1
    np.testing.assert_allclose(out["X"]["force"][0].reshape(10, 3)[:, 0], 3 * np.arange(10) + 1)
    samples, sr = raw.read_wav(trials[1].audio)
    np.testing.assert_allclose(out["X"]["audio"][1], features.audio_features(samples, sr))

    only = features.featurize_trials(trials[:1], ["force"], {"time_bins": 5})
    assert list(only["X"]) == ["force"] and only["X"]["force"].shape == (1, 15)
    with pytest.raises(ValueError, match=r"unknown feature parameter\(s\) \['bins'\]"):
        features.featurize_trials(trials, ["force"], {"bins": 3})
    with pytest.raises(ValueError, match="unknown modality 'torque'"):
        features.featurize_trials(trials, ["torque"], {})
