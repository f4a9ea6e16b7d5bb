"""The emulator and the driver over loopback UDP: counts, fault flags, simulator feed, calibration, CLIs."""

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from tactic_data.skin import PadStatus, SkinCalibration, SkinDriver, SkinDriverConfig, SkinEmulator
from tactic_data.skin.calibrate import SkinCalibrateConfig, collect_pairs
from tactic_data.skin.calibration import write_pairs
from tactic_data.skin.checks import FAULTS, fault_detection, soak
from tactic_data.skin.emulator import random_calibration

TACTIC = os.path.join(os.path.dirname(sys.executable), "tactic")


def test_short_soak_loses_no_packet_and_timestamps_are_monotonic():
    out = soak(3.0)
    assert out["counts_match"], (out["sent"], out["received"])
    assert out["lost"] == [0, 0, 0, 0] and out["timestamps_monotonic"] and out["frames"] > 100


@pytest.mark.slow
def test_longer_soak_at_full_rate_loses_nothing():
    """20 s at 4 x 800 Hz (the 60 s figures come from `tactic bench skin`)."""
    out = soak(20.0)
    assert out["counts_match"] and out["lost"] == [0, 0, 0, 0] and out["timestamps_monotonic"]
    assert min(out["sent"]) > 20 * 700 and out["frames"] > 20 * 90  # it really streamed at full rate


def test_each_injected_fault_raises_its_flag():
    out = fault_detection(timeout_s=1.0)
    assert set(out) == set(FAULTS)
    for name, res in out.items():
        assert res["clean_before"] and res["detected"], (name, res)


def test_simulator_pad_forces_come_back_as_published_forces():
    cal = random_calibration(4)
    with SkinDriver(SkinDriverConfig(bind_port=0), cal) as drv, SkinEmulator(drv.address, cal, seed=4) as emu:
        deadline = time.monotonic() + 5
        while not all(c.tared for c in drv.state().boards.values()) and time.monotonic() < deadline:
            time.sleep(0.02)
        forces = np.linspace(0.0, 21.0, 22)  # as a simulator step would report them
        emu.set_forces(forces)
        time.sleep(0.3)
        frame = drv.latest()
        with pytest.raises(ValueError, match="22 finite"):
            emu.set_forces(np.zeros(5))
    np.testing.assert_allclose(frame.forces, forces, atol=0.2)
    assert not np.any(frame.status) and frame.t_ns > 0


def test_calibration_fit_recovers_the_emulator_gains_within_2_percent():
    cfg = SkinCalibrateConfig(loads_n=[0.0, 4.0, 10.0, 18.0, 25.0], repeats=1, settle_s=0.08, hold_s=0.06)
    channel, raw, force, truth = collect_pairs(cfg)
    cal = SkinCalibration.fit(channel, raw, force)
    assert np.max(np.abs(cal.gain / truth.gain - 1)) < 0.02


def test_skin_calibrate_cli_from_a_pairs_file(tmp_path):
    truth = random_calibration(7)
    rng = np.random.default_rng(0)
    channel = np.repeat(np.arange(22), 6)
    force = np.tile([0.0, 3.0, 6.0, 10.0, 15.0, 20.0], 22)
    raw = (force - truth.intercept[channel]) / truth.gain[channel] + rng.normal(0, 0.5, channel.size)
    pairs = write_pairs(tmp_path / "pairs.csv", channel, raw, force)
    out = tmp_path / "cal.json"
    res = subprocess.run([TACTIC, "skin-calibrate", f"pairs={pairs}", f"out={out}", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    cal = SkinCalibration.load(out)
    np.testing.assert_allclose(cal.gain, truth.gain, rtol=0.01)
    bad = subprocess.run([TACTIC, "skin-calibrate", "repeats=two", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and "repeats" in bad.stderr
    (tmp_path / "broken.csv").write_text("chan,value\n1,2\n")
    bad = subprocess.run([TACTIC, "skin-calibrate", f"pairs={tmp_path / 'broken.csv'}", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and "channel,raw,force_n" in bad.stderr


def test_emulator_cli_streams_and_reports_its_counts():
    cal = random_calibration(0)
    with SkinDriver(SkinDriverConfig(bind_port=0), cal) as drv:
        res = subprocess.run([sys.executable, "-m", "tactic_data.skin", "--port", str(drv.address[1]),
                              "--duration", "0.5"], capture_output=True, text=True, timeout=60)
        time.sleep(0.1)
        received = [c.received for c in drv.state().boards.values()]
    assert res.returncode == 0, res.stderr
    sent = json.loads(res.stdout.splitlines()[-1])["sent"]
    assert sent == received and min(sent) > 100
