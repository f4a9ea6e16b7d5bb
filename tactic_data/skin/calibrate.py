"""Fit the skin's per-channel linear calibration (raw -> N) from reference pairs and save it as JSON.

With ``pairs=<csv>`` it fits rows ``channel,raw,force_n`` recorded against a reference sensor (the seed
uses an ATI Nano25). Without, it runs the procedure on the emulated boards: loads applied to every pad,
the driver's filtered raw reading at each plateau paired with a simulated reference reading, and it
reports how well the fit recovers the emulator's true gains.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np

from tactic_data.skin.calibration import SkinCalibration, read_pairs, write_pairs
from tactic_data.skin.config import SkinConfig
from tactic_data.skin.layout import N_PADS
from tactic_data.stage import hydra_stage

log = logging.getLogger(__name__)


@dataclass
class SkinCalibrateConfig:
    skin: SkinConfig = field(default_factory=SkinConfig)  # driver (and emulator) settings (conf/skin/*.yaml)
    pairs: str = ""  # CSV channel,raw,force_n of reference readings; "" = collect them from the emulated boards
    loads_n: list[float] = field(default_factory=lambda: [0.0, 2.0, 5.0, 8.0, 12.0, 16.0, 20.0, 25.0])  # loads applied
    repeats: int = 2  # times each load is applied to each pad
    settle_s: float = 0.12  # wait after changing the load before reading
    hold_s: float = 0.1  # readings averaged at each plateau
    reference_noise_n: float = 0.02  # noise of the simulated reference sensor (N, std)
    min_r2: float = 0.98  # refuse channels whose fit explains less than this
    out: str = "skin_calibration.json"  # calibration written here
    pairs_out: str = "skin_calibration_pairs.csv"  # collected pairs written here ("" = not saved)
    seed: int = 0  # order of the loads and the reference noise


def collect_pairs(cfg: SkinCalibrateConfig):
    """Run the loading procedure on the emulated skin; (channel, raw, force) rows and the emulator's truth."""
    from tqdm import tqdm

    from tactic_data.skin.driver import SkinDriver
    from tactic_data.skin.emulator import SkinEmulator, random_calibration

    truth = random_calibration(cfg.skin.emulator.seed)
    placeholder = SkinCalibration(np.ones(N_PADS), np.zeros(N_PADS))  # raw readings do not depend on it
    drv_cfg = replace(cfg.skin.driver, bind_port=0, auto_tare=False)
    rng = np.random.default_rng(cfg.seed)
    schedule = [rng.permutation(np.resize(cfg.loads_n, N_PADS)) for _ in range(cfg.repeats)]
    # every pad sees every load `repeats` times: rotate the load assignment across steps
    steps = [np.roll(base, s) for base in schedule for s in range(len(cfg.loads_n))]
    rows = []
    e = cfg.skin.emulator
    with SkinDriver(drv_cfg, placeholder) as drv, SkinEmulator(drv.address, truth, e.rate_hz, e.noise_lsb,
                                                               e.battery_mv, e.seed) as emu:
        for loads in tqdm(steps, desc="loading pads", unit="step"):
            emu.set_forces(loads)
            time.sleep(cfg.settle_s)
            drv.drain()
            time.sleep(cfg.hold_s)
            frames = drv.drain()
            raw = np.nanmean(np.stack([f.raw for f in frames]), axis=0)
            if not np.all(np.isfinite(raw)):
                raise RuntimeError(f"no readings from pads {np.flatnonzero(~np.isfinite(raw)).tolist()}")
            ref = loads + cfg.reference_noise_n * rng.standard_normal(N_PADS)
            rows += [(c, raw[c], ref[c]) for c in range(N_PADS)]
    a = np.array(rows)
    return a[:, 0].astype(int), a[:, 1], a[:, 2], truth


@hydra_stage("skin-calibrate", SkinCalibrateConfig, config_name="skin_calibrate")
def run(cfg: SkinCalibrateConfig) -> int:
    if cfg.repeats < 1 or len(cfg.loads_n) < 2:
        raise ValueError("skin-calibrate needs repeats >= 1 and at least 2 loads")
    truth = None
    if cfg.pairs:
        channel, raw, force = read_pairs(cfg.pairs)
    else:
        if not cfg.skin.emulated:
            raise ValueError("skin.emulated=false needs pairs=<csv> recorded against the reference sensor")
        channel, raw, force, truth = collect_pairs(cfg)
        if cfg.pairs_out:
            print(f"reference pairs written to {write_pairs(cfg.pairs_out, channel, raw, force)}")
    cal = SkinCalibration.fit(channel, raw, force, min_r2=cfg.min_r2)
    path = cal.save(cfg.out)
    SkinCalibration.load(path)
    print(f"skin calibration written to {path}")
    print(f"  gain {cal.gain.min():.5f}..{cal.gain.max():.5f} N/count, residual RMS max {cal.rms_n.max():.3f} N, "
          f"R^2 min {cal.r2.min():.5f}")
    if truth is not None:
        err = 100 * np.abs(cal.gain / truth.gain - 1)
        print(f"  vs. the emulator's true gains: max error {err.max():.3f} % (channel {int(err.argmax())}), "
              f"mean {err.mean():.3f} %")
    return 0


main = run
