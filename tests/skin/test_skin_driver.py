"""The driver's logic on a synthetic clock (no sockets): tare, filtering, calibration, sequence watchdogs."""

import numpy as np
import pytest

from tactic_data.skin import BOARDS, PadStatus, SkinCalibration, SkinDriver, SkinDriverConfig
from tactic_data.skin import packet as pk
from tactic_data.skin.emulator import random_calibration
from tactic_data.skin.filters import MedianLowPass

CAL = random_calibration(0)
OFFSET = -CAL.intercept / CAL.gain  # raw counts at no load
ADDR = [("10.0.0.%d" % b.board_id, 4000) for b in BOARDS]
MS = 1_000_000


class Feed:
    """Boards at 800 Hz into a driver, with a synthetic clock; publish every 10 ms."""

    def __init__(self, **cfg):
        self.drv = SkinDriver(SkinDriverConfig(**cfg), CAL)
        self.t = 0
        self.seq = [0] * 4
        self.rng = np.random.default_rng(0)

    def packet(self, board, forces=None, noise=2.0, seq=None, battery=4000, raw=None, stuck=None):
        b = BOARDS[board]
        if raw is None:
            f = np.zeros(22) if forces is None else np.asarray(forces, float)
            raw = np.clip(np.rint(CAL.raw(f)[list(b.pads)] + noise * self.rng.standard_normal(b.channels)), 0, 4095)
        for ch, value in (stuck or {}).items():
            raw[ch] = value
        s = self.seq[board] if seq is None else seq
        if seq is None:
            self.seq[board] += 1
        return pk.encode(pk.Packet(board, s, self.t // 1000, battery, tuple(int(v) for v in raw)))

    def run(self, ms, boards=(0, 1, 2, 3), skip=None, **kw):
        frames = []
        for _ in range(int(ms / 1.25)):
            self.t += 1_250_000
            for b in boards:
                data = self.packet(b, **kw)
                if skip is None or not skip(b, self.seq[b] - 1):
                    self.drv.ingest(data, ADDR[b], self.t)
            if self.t % (10 * MS) == 0:
                frames.append(self.drv.publish(self.t))
        return frames


def test_auto_tare_then_forces_in_newtons():
    feed = Feed()
    frames = feed.run(400)
    assert frames[0].status[0] & PadStatus.UNTARED and not np.any(frames[-1].status)
    assert all(feed.drv.state().boards[b].tared for b in range(4))
    f = np.zeros(22)
    f[[3, 12, 20]] = [5.0, 12.0, 20.0]
    frame = feed.run(200, forces=f)[-1]
    np.testing.assert_allclose(frame.forces, f, atol=0.15)


def test_tare_refused_while_a_pad_is_moving_and_names_it():
    feed = Feed(auto_tare=False)
    wobble = np.zeros(22)
    for _ in range(40):  # pad 7 oscillates by +-3 N during the window
        wobble[7] = 3.0 * (1 + np.sin(feed.t / 5e6))
        feed.run(10, forces=wobble)
    res = feed.drv.tare(now_ns=feed.t)
    assert not res.accepted and "pads [7]" in res.reason and res.std[7] > 6.0
    feed.run(400)
    res = feed.drv.tare(now_ns=feed.t)
    assert res.accepted and np.all(res.std < 6.0)
    np.testing.assert_allclose(res.offsets, OFFSET, atol=1.0)


def test_untared_uses_the_calibration_intercept():
    feed = Feed(auto_tare=False)
    frame = feed.run(300)[-1]
    assert np.all(frame.status & PadStatus.UNTARED)
    np.testing.assert_allclose(frame.forces, 0.0, atol=0.1)


def test_median_removes_a_spike_and_low_pass_settles():
    flt = MedianLowPass(1, 5, 30.0, 800.0)
    x = np.full((40, 1), 100.0)
    x[20] = 4000.0  # one-sample spike
    y = flt(x)
    assert np.max(np.abs(y - 100.0)) < 1e-9
    step = flt(np.full((80, 1), 200.0))
    assert 150 < step[8, 0] < 200 and abs(step[-1, 0] - 200.0) < 0.1  # ~6 ms time constant at 30 Hz


def test_gap_is_counted_lost_and_flagged_reorder_is_not():
    feed = Feed()
    feed.run(300)
    frames = feed.run(100, skip=lambda b, s: b == 1 and s % 10 == 0)
    frames += feed.run(30)  # past the reorder window of the last gap
    st = feed.drv.state().boards[1]
    assert st.lost == 8 and st.received == feed.seq[1] - 8
    assert frames[-1].status[5] & PadStatus.PACKET_LOSS and not frames[-1].status[0] & PadStatus.PACKET_LOSS
    # reordering: packet k+1 before k
    held = feed.packet(2)
    feed.t += 1_250_000
    feed.drv.ingest(feed.packet(2), ADDR[2], feed.t)
    feed.drv.ingest(held, ADDR[2], feed.t)
    frame = feed.run(10)[-1]
    c = feed.drv.state().boards[2]
    assert (c.reordered, c.lost) == (1, 0) and frame.status[10] & PadStatus.REORDERED


def test_duplicates_late_packets_and_sequence_wrap():
    feed = Feed()
    feed.run(300)
    dup = feed.packet(0)
    feed.drv.ingest(dup, ADDR[0], feed.t)
    feed.drv.ingest(dup, ADDR[0], feed.t)
    frame = feed.run(10)[-1]
    assert feed.drv.state().boards[0].duplicates == 1 and frame.status[0] & PadStatus.DUPLICATE
    late = feed.packet(3)  # lost for longer than the reorder window, then arrives
    feed.run(40)
    feed.drv.ingest(late, ADDR[3], feed.t)
    c = feed.drv.state().boards[3]
    assert (c.lost, c.late) == (0, 1)
    feed.seq[1] = 2 ** 32 - 20  # the u32 sequence wraps
    feed.run(50)
    assert feed.drv.state().boards[1].lost == 0 and feed.seq[1] > 2 ** 32


def test_dead_board_publishes_nan_and_disconnected_never_zero():
    feed = Feed()
    feed.run(300)
    frames = feed.run(100, boards=(0, 1, 3))
    bad = frames[-1]
    pads2 = list(BOARDS[2].pads)
    assert np.all(bad.status[pads2] & PadStatus.DISCONNECTED) and np.all(np.isnan(bad.forces[pads2]))
    assert not np.any(np.isnan(np.delete(bad.forces, pads2)))
    assert bad.board_age_ms[2] > 50
    first = Feed().drv.publish(0)  # nothing ever heard
    assert np.all(first.status & PadStatus.DISCONNECTED) and np.all(np.isnan(first.forces))


def test_stuck_and_railed_channels_are_inactive():
    feed = Feed()
    feed.run(300)
    raw = np.rint(OFFSET[list(BOARDS[2].pads)])
    raw[1] = 1234
    for _ in range(8):  # stuck channel 1 on board 2; the others keep their noise
        feed.t += 1_250_000
        r = raw + np.r_[feed.rng.integers(-3, 4, 1), 0, feed.rng.integers(-3, 4, 4)]
        feed.drv.ingest(feed.packet(2, raw=r), ADDR[2], feed.t)
    for _ in range(60):
        feed.t += 1_250_000
        r = raw + np.r_[feed.rng.integers(-3, 4, 1), 0, feed.rng.integers(-3, 4, 4)]
        feed.drv.ingest(feed.packet(2, raw=r), ADDR[2], feed.t)
    frame = feed.drv.publish(feed.t)
    assert frame.status[11] & PadStatus.INACTIVE and np.isnan(frame.forces[11])
    assert not frame.status[10] & PadStatus.INACTIVE
    frame = feed.run(60, forces=np.full(22, 1000.0))[-1]  # every channel clipped at 4095
    assert np.all(frame.status & PadStatus.INACTIVE)


def test_low_battery_and_foreign_source():
    feed = Feed()
    frame = feed.run(300, battery=3300)[-1]
    assert np.all(frame.status & PadStatus.LOW_BATTERY)
    assert not feed.drv.ingest(feed.packet(0), ("10.9.9.9", 1), feed.t)  # board 0 is bound elsewhere
    assert feed.drv.dropped["source_mismatch"] == 1
    feed.t += 200 * MS  # after the board has been silent, a new address is accepted (e.g. DHCP renewal)
    assert feed.drv.ingest(feed.packet(0), ("10.9.9.9", 1), feed.t)


def test_missing_calibration_is_a_clear_error():
    with pytest.raises(ValueError, match="needs a calibration"):
        SkinDriver(SkinDriverConfig())
    with pytest.raises(ValueError, match="gain must be finite"):
        SkinCalibration(np.zeros(22), np.zeros(22))


FAULT_FLAGS = {  # fault -> (flag, pads that must show it)
    "packet_loss": (PadStatus.PACKET_LOSS, BOARDS[1].pads),
    "reordering": (PadStatus.REORDERED, BOARDS[2].pads),
    "duplicates": (PadStatus.DUPLICATE, BOARDS[0].pads),
    "dead_board": (PadStatus.DISCONNECTED, BOARDS[3].pads),
    "stuck_channel": (PadStatus.INACTIVE, (BOARDS[2].pads[1],)),
    "low_battery": (PadStatus.LOW_BATTERY, BOARDS[1].pads),
    "garbage": (PadStatus.CORRUPT, BOARDS[0].pads),
}


@pytest.mark.parametrize("fault", sorted(FAULT_FLAGS))
def test_each_fault_raises_its_flag_within_100ms_of_stream_time(fault):
    """On the driver's own (synthetic) clock, so machine load cannot blur it: the bench measures wall time."""
    flag, pads = FAULT_FLAGS[fault]
    feed = Feed()
    clean = feed.run(400)[-1]
    assert not np.any(clean.status), clean.status
    t0, held, hit = feed.t, None, None
    junk = np.random.default_rng(9)
    for tick in range(int(150 / 1.25)):
        feed.t += 1_250_000
        every4 = tick % 4 == 0
        for b in range(4):
            if fault == "dead_board" and b == 3:
                continue
            data = feed.packet(b, battery=3300 if fault == "low_battery" and b == 1 else 4000,
                               stuck={1: 1234} if fault == "stuck_channel" and b == 2 else None)
            if fault == "packet_loss" and b == 1 and every4:
                continue  # its sequence number is never sent
            if fault == "reordering" and b == 2 and every4:
                held = data  # goes out after the next packet
                continue
            feed.drv.ingest(data, ADDR[b], feed.t)
            if fault == "reordering" and b == 2 and held is not None and not every4:
                feed.drv.ingest(held, ADDR[b], feed.t)
                held = None
            if fault == "duplicates" and b == 0 and every4:
                feed.drv.ingest(data, ADDR[b], feed.t)
            if fault == "garbage" and b == 0 and every4:
                feed.drv.ingest(junk.bytes(int(junk.integers(1, 90))), ADDR[b], feed.t)
        if feed.t % (10 * MS) == 0:
            frame = feed.drv.publish(feed.t)
            others = np.delete(frame.status, list(pads)) & int(flag)
            assert not np.any(others), (fault, frame.status)  # the flag names the faulty board/channel only
            if np.all(frame.status[list(pads)] & int(flag)):
                hit = frame
                break
    assert hit is not None, fault
    assert hit.t_ns - t0 <= 100 * MS, (fault, (hit.t_ns - t0) / MS)


def test_frames_do_not_depend_on_the_board_order_or_the_one_pass_path():
    """Boards listed in another order (channel order != pad order), filtered board by board, publish the
    same frames as the usual one-pass tick over all channels."""
    feed = Feed()
    other = SkinDriver(SkinDriverConfig(), CAL, boards=tuple(reversed(BOARDS)))
    f = np.zeros(22)
    for k in range(480):  # 600 ms, with a load on pads 3 and 17 after 300 ms and a dropped packet
        feed.t += 1_250_000
        f[[3, 17]] = [6.0, 9.0] if k > 240 else [0.0, 0.0]
        for b in range(4):
            data = feed.packet(b, forces=f)
            if b == 2 and k == 300:
                continue
            feed.drv.ingest(data, ADDR[b], feed.t)
            other.ingest(data, ADDR[b], feed.t)
        if feed.t % (10 * MS) == 0:
            other._all_started = False  # keep `other` on the per-board path every tick
            a, c = feed.drv.publish(feed.t), other.publish(feed.t)
            assert np.array_equal(a.status, c.status)
            np.testing.assert_allclose(a.forces, c.forces, rtol=0, atol=1e-9)
            np.testing.assert_allclose(a.raw, c.raw, rtol=0, atol=1e-9)
    assert a.forces[3] == pytest.approx(6.0, abs=0.15) and a.forces[17] == pytest.approx(9.0, abs=0.15)
    assert a.status[10] & PadStatus.PACKET_LOSS
