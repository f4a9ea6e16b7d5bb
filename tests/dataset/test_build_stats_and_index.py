"""What the build changes in LeRobot's writer for speed gives LeRobot's results: image statistics from value
counts, sampled on the encoder threads only, and the episode index read on resume."""

from __future__ import annotations

import threading

import numpy as np
import pytest


def _frames(dtype, lo: int, hi: int, channels: int, n: int = 12, seed: int = 0) -> list[np.ndarray]:
    """Downsampled frames as the encoder threads pass them, with a range that grows (the tracker re-bins)."""
    rng = np.random.default_rng(seed)
    return [rng.integers(lo + 3 * (n - k), hi - 2 * (n - k), (120 * 160, channels)).astype(dtype) for k in range(n)]


def test_histogram_of_counts_is_numpys_histogram():
    from tactic_data.dataset.encoders import histogram_of_counts

    rng = np.random.default_rng(1)
    for x in (rng.integers(0, 256, 5000).astype(np.uint8), rng.integers(0, 4096, 5000).astype(np.uint16)):
        values, counts = np.unique(x, return_counts=True)
        top = float(x.max())
        for edges in (np.linspace(x.min() - 1e-10, top + 1e-10, 5001),  # LeRobot's edges
                      np.linspace(10.0, top, 700),  # values below the first edge, one value on the last edge
                      np.linspace(0.0, 5.5, 11)):  # most values beyond the last edge
            want = np.histogram(x.astype(np.float32), bins=edges)[0]
            assert np.array_equal(histogram_of_counts(values, counts.astype(float), edges), want)


@pytest.mark.parametrize("dtype,lo,hi,channels", [(np.uint8, 0, 256, 3), (np.uint16, 200, 4000, 1)])
def test_image_stats_are_lerobots_statistics(dtype, lo, hi, channels):
    from lerobot.datasets import compute_stats

    from tactic_data.dataset.encoders import image_stats

    frames = _frames(dtype, lo, hi, channels)
    ref = compute_stats.RunningQuantileStats()
    for f in frames:
        ref.update(f)
    with image_stats(5):  # outside an encoder thread: every frame counts
        ours = compute_stats.RunningQuantileStats()
        assert type(ours) is not type(ref)
        for f in frames:
            ours.update(f)
    assert compute_stats.RunningQuantileStats is type(ref)  # restored
    for a, b in zip(ref._histograms, ours._histograms, strict=True):
        assert np.array_equal(a, b)  # bin for bin, after re-binning as the range grew
    want, got = ref.get_statistics(), ours.get_statistics()
    assert want.keys() == got.keys()
    for key in want:
        assert got[key].dtype == want[key].dtype
        # LeRobot sums in float32, the counts are exact: the moments agree to float32 rounding
        np.testing.assert_allclose(got[key], want[key], rtol=1e-5, atol=0, err_msg=key)


def test_float_data_goes_through_lerobots_code_unchanged():
    from lerobot.datasets import compute_stats

    from tactic_data.dataset.encoders import image_stats

    x = np.random.default_rng(2).normal(size=(500, 7)).astype(np.float32)
    ref = compute_stats.RunningQuantileStats()
    ref.update(x)
    with image_stats(5):
        ours = compute_stats.RunningQuantileStats()
        ours.update(x)
    want, got = ref.get_statistics(), ours.get_statistics()
    assert all(np.array_equal(want[k], got[k]) for k in want)


def test_only_the_encoder_threads_sample_frames():
    from lerobot.datasets import compute_stats
    from lerobot.datasets.video_utils import _CameraEncoderThread

    from tactic_data.dataset.encoders import image_stats

    frames = _frames(np.uint8, 0, 256, 3, n=10)
    counted = {}

    class Encoder(_CameraEncoderThread):  # a thread of LeRobot's encoder class, running only the tracker
        def __init__(self):
            threading.Thread.__init__(self)

        def run(self):
            tracker = compute_stats.RunningQuantileStats()
            for f in frames:
                tracker.update(f)
            counted["encoder"] = int(tracker.get_statistics()["count"][0])

    with image_stats(5):
        t = Encoder()
        t.start()
        t.join()
        tracker = compute_stats.RunningQuantileStats()
        for f in frames:
            tracker.update(f)
        counted["other"] = int(tracker.get_statistics()["count"][0])
    pixels = len(frames[0])
    assert counted == {"encoder": 2 * pixels, "other": 10 * pixels}  # frames 0 and 5 of 10; all 10


def test_the_lean_episode_index_is_lerobots(built):
    from lerobot.datasets.io_utils import load_episodes

    from tactic_data.dataset.episode_index import lean_episode_index, load_episode_index

    _, root, summary = built
    assert len(summary.built) >= 2  # an index over several files (one per committed episode)
    want, got = load_episodes(root), load_episode_index(root)
    assert got.column_names == want.column_names and got.features == want.features
    assert got.to_list() == want.to_list()
    from lerobot.datasets import dataset_metadata

    with lean_episode_index():
        assert dataset_metadata.load_episodes is load_episode_index
        meta = dataset_metadata.LeRobotDatasetMetadata("test/synthetic", root=root)
        assert meta.episodes.to_list() == want.to_list()
    assert dataset_metadata.load_episodes is load_episodes


def test_the_build_leaves_the_collector_as_it_found_it(built):
    import gc

    # the build freezes the heap it starts with (full collections skip LeRobot's stack) and undoes it
    assert gc.get_freeze_count() == 0 and gc.isenabled()
