"""The 4 emulated skin boards in their own process, measuring pad forces that the recorder publishes.

``python -m tactic_data.record.skin_boards --forces FILE --port PORT ...``: the forces are 22 float64 in
``FILE`` (a memory-mapped file the recorder rewrites as the simulation advances); the boards stream UDP
to the driver at ``--host:--port`` until stdin closes. Real boards are off the recorder's CPU and GIL; so
are these.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def main(argv: list[str] | None = None) -> int:
    from tactic_data.skin import N_PADS, SkinEmulator, random_calibration

    ap = argparse.ArgumentParser(prog="python -m tactic_data.record.skin_boards")
    ap.add_argument("--forces", required=True, help="memory-mapped file of the 22 pad forces (float64, N)")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--calibration-seed", type=int, default=0, help="seed of the boards' gains/offsets (the truth)")
    ap.add_argument("--rate", type=float, default=800.0)
    ap.add_argument("--noise", type=float, default=2.0)
    ap.add_argument("--battery", type=int, default=4000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    forces = np.memmap(a.forces, dtype=np.float64, mode="r", shape=(N_PADS,))
    emu = SkinEmulator((a.host, a.port), random_calibration(a.calibration_seed), a.rate, a.noise, a.battery, a.seed,
                       profile=lambda _t: np.array(forces))
    with emu:
        print("ready", flush=True)
        for _ in sys.stdin:  # runs until the recorder closes stdin (or dies)
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
