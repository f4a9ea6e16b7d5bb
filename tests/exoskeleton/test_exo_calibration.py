"""Calibration: the mapping, the JSON file and its validation, and `tactic exo-calibrate` on the emulator."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from exoskeleton import CalibrationError, ExoCalibration
from exoskeleton.emulator import EmulatorProcess

TACTIC = os.path.join(os.path.dirname(sys.executable), "tactic")


def test_from_posture_maps_the_measured_pose_onto_the_posture_and_round_trips(tmp_path):
    theta = np.array([3.1, -3.1, 0.2, 1.0, -0.5, 0.0, 2.0])  # joints 1-2 near the servo's 0/4095 wrap
    posture = np.array([0.0, 0.3, -0.2, 1.2, 0.0, -0.4, 0.1])
    cal = ExoCalibration.from_posture(theta, 0.05, posture, [1, -1, 1, 1, -1, 1, 1], [1, 1, 2, 1, 1, 0.5, 1])
    np.testing.assert_allclose(cal.to_robot(theta), posture, atol=1e-12)
    np.testing.assert_allclose(cal.to_robot(cal.to_exo(posture + 0.1)), posture + 0.1, atol=1e-12)
    # crossing the servo wrap (3.1 -> -3.1 is +0.083 rad) is a small move, not 2*pi
    moved = theta.copy()
    moved[0] = -3.1
    assert cal.to_robot(moved)[0] == pytest.approx(2 * np.pi - 6.2, abs=1e-9)
    loaded = ExoCalibration.load(cal.save(tmp_path / "c.json"))
    np.testing.assert_allclose(loaded.to_robot(theta), posture, atol=1e-12)


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(version=7), "version"),
    (lambda d: d["joints"].pop(), "7 entries"),
    (lambda d: d["joints"][2].update(direction=0), r"joints\[2\].direction"),
    (lambda d: d["joints"][4].update(scale=-1.0), r"joints\[4\].scale"),
    (lambda d: d["joints"][1].update(offset_rad="x"), r"joints\[1\].offset_rad"),
    (lambda d: d["joints"][0].update(extra=1), r"joints\[0\] must have exactly"),
])
def test_load_rejects_bad_files_naming_the_field(tmp_path, edit, message):
    raw = json.loads(json.dumps(
        ExoCalibration.from_posture([0.0] * 7, 0.0, [0.0] * 7, [1] * 7, [1.0] * 7).__dict__, default=vars))
    edit(raw)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(raw))
    with pytest.raises(CalibrationError, match=message):
        ExoCalibration.load(path)
    with pytest.raises(CalibrationError, match="no calibration file"):
        ExoCalibration.load(tmp_path / "missing.json")


def test_exo_calibrate_cli_on_the_emulator(tmp_path):
    angles = [0.3, -0.2, 0.1, 0.5, -0.4, 0.2, 0.0, 0.12]
    out = tmp_path / "exo_cal.json"
    with EmulatorProcess(angles=angles) as emu:
        res = subprocess.run([TACTIC, "exo-calibrate", f"exo.bus.port={emu.port}", "samples=20",
                              "posture=[0.0,0.5,0.0,1.0,0.0,0.3,0.0]", "exo.joint_directions=[1,-1,1,1,1,1,1]",
                              f"out={out}", f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, timeout=120)
        assert res.returncode == 0, res.stderr
        cal = ExoCalibration.load(out)
        np.testing.assert_allclose(cal.to_robot(angles[:7]), [0.0, 0.5, 0.0, 1.0, 0.0, 0.3, 0.0], atol=2e-3)
        assert cal.trigger_zero_rad == pytest.approx(0.12, abs=2e-3) and cal.joints[1].direction == -1
        # a moving exoskeleton is refused
        emu.command({"trajectory": "sine", "amplitude": 0.3, "period_s": 1.0})
        res = subprocess.run([TACTIC, "exo-calibrate", f"exo.bus.port={emu.port}", "samples=50",
                              f"out={tmp_path / 'x.json'}", f"hydra.run.dir={tmp_path}"],
                             capture_output=True, text=True, timeout=120)
        assert res.returncode != 0 and "moved during calibration" in res.stderr


def test_exo_calibrate_cli_rejects_a_wrong_type(tmp_path):
    res = subprocess.run([TACTIC, "exo-calibrate", "samples=many", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode != 0 and "samples" in res.stderr


def test_emulator_cli_prints_its_device_first_and_answers_the_sdk():
    from dynamixel_sdk import PacketHandler, PortHandler

    proc = subprocess.Popen([sys.executable, "-m", "exoskeleton.emulator"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/")
        port = PortHandler(path)
        assert port.openPort()
        assert PacketHandler(2.0).ping(port, 8)[:2] == (1190, 0)
        port.closePort()
    finally:
        proc.stdin.close()
        assert proc.wait(timeout=10) == 0
