"""40 Hz sync rules and reports on hand-made streams."""

from __future__ import annotations

import numpy as np
import pytest

from tactic_data.sync import StreamSyncConfig, SyncConfig, SyncRefused, synchronise, tick_grid

MS = 1_000_000


def _cfg(**streams) -> SyncConfig:
    return SyncConfig(fps=40, streams=streams)


def test_grid_starts_when_all_streams_have_data_and_steps_25_ms():
    ticks = tick_grid([0, 7 * MS, 3 * MS], [1000 * MS, 990 * MS, 1000 * MS], 40)
    assert ticks[0] == 7 * MS and np.all(np.diff(ticks) == 25 * MS) and ticks[-1] <= 990 * MS
    assert len(ticks) == (990 - 7) // 25 + 1


def test_images_take_latest_at_or_before_each_tick():
    cam = np.array([0, 16, 33, 50, 66, 83, 100]) * MS  # 60 Hz
    res = synchronise({"rgb": cam, "joints": np.arange(0, 101, 10) * MS},
                      {"joints": np.arange(11, dtype=float)[:, None]},
                      _cfg(rgb=StreamSyncConfig("latest", 60, 50), joints=StreamSyncConfig("interpolate", 100, 50)))
    # ticks 0, 25, 50, 75, 100 ms -> frames at 0, 16, 50, 66, 100 ms
    assert res.picks["rgb"].tolist() == [0, 1, 3, 4, 6]
    assert np.all(cam[res.picks["rgb"]] <= res.ticks_ns)
    assert res.reports["rgb"].max_age_ms == pytest.approx(9.0)


def test_joints_interpolate_between_neighbours_or_hold_latest():
    st = np.array([0, 20, 40, 60]) * MS
    vals = np.array([[0.0], [2.0], [4.0], [6.0]])
    res = synchronise({"joints": st, "action": st}, {"joints": vals, "action": vals},
                      _cfg(joints=StreamSyncConfig("interpolate", 50, 50), action=StreamSyncConfig("latest", 50, 50)))
    np.testing.assert_allclose(res.values["joints"][:, 0], [0.0, 2.5, 5.0])  # ticks 0, 25, 50 ms
    np.testing.assert_allclose(res.values["action"][:, 0], [0.0, 2.0, 4.0])


def test_report_counts_drops_gap_and_jitter():
    st = np.concatenate([np.arange(0, 500, 10), np.arange(520, 1001, 10)]) * MS  # 500 and 510 missing
    res = synchronise({"joints": st}, {"joints": np.zeros((len(st), 1))},
                      _cfg(joints=StreamSyncConfig("interpolate", 100, 100)))
    r = res.reports["joints"]
    assert r.drops == 2 and r.largest_gap_ms == pytest.approx(30.0) and r.ok
    assert r.rate_hz == pytest.approx((len(st) - 1) / 1.0)
    assert r.jitter_ms > 0


def test_gap_beyond_bound_refuses_the_episode_naming_the_stream():
    st = np.concatenate([np.arange(0, 500, 10), np.arange(700, 1001, 10)]) * MS
    with pytest.raises(SyncRefused, match=r"stream 'joints': gap of 210.0 ms exceeds the bound of 100.0 ms") as e:
        synchronise({"joints": st}, {"joints": np.zeros((len(st), 1))},
                    _cfg(joints=StreamSyncConfig("interpolate", 100, 100)), source="ep.mcap")
    assert "ep.mcap" in str(e.value) and not e.value.reports["joints"].ok


def test_missing_required_stream_refuses_and_missing_optional_is_zero_filled():
    st = np.arange(0, 101, 10) * MS
    with pytest.raises(SyncRefused, match="missing stream 'depth'"):
        synchronise({"joints": st}, {"joints": np.zeros((11, 7))},
                    _cfg(joints=StreamSyncConfig("interpolate", 100, 50), depth=StreamSyncConfig("latest", 60, 50)))
    res = synchronise({"joints": st}, {"joints": np.zeros((11, 7))},
                      _cfg(joints=StreamSyncConfig("interpolate", 100, 50),
                           tactile=StreamSyncConfig("interpolate", 100, 50, required=False)), dims={"tactile": 22})
    assert res.values["tactile"].shape == (5, 22) and res.reports["tactile"].rule == "missing"


def test_default_skin_bound_accepts_a_hole_the_recorder_caught_up_and_refuses_a_longer_one():
    """The skin arrives on the wall clock, so a host stall is a hole in it. One the recorder catches up (up to
    its catch_up_ms) keeps the episode; one beyond that (the recorder dropped ticks there) refuses it."""
    from tactic_data.record.config import RecordConfig

    catch_up = RecordConfig.catch_up_ms
    joints = np.arange(0, 2001, 10) * MS

    def skin_with_hole(hole_ms: float) -> np.ndarray:
        before = np.arange(0, 801, 10) * MS
        return np.concatenate([before, before[-1] + int(hole_ms * MS) + np.arange(0, 1001, 10) * MS])

    streams = {"joints": StreamSyncConfig("interpolate", 100, 100), "tactile": SyncConfig().streams["tactile"]}
    ok = skin_with_hole(catch_up - 10)
    res = synchronise({"joints": joints, "tactile": ok}, {"joints": np.zeros((len(joints), 7)),
                                                         "tactile": np.zeros((len(ok), 22))}, _cfg(**streams))
    assert res.reports["tactile"].ok and res.reports["tactile"].largest_gap_ms == pytest.approx(catch_up - 10)
    long = skin_with_hole(catch_up + 40)
    with pytest.raises(SyncRefused, match="stream 'tactile': gap of"):
        synchronise({"joints": joints, "tactile": long}, {"joints": np.zeros((len(joints), 7)),
                                                          "tactile": np.zeros((len(long), 22))}, _cfg(**streams))
