"""``python -m exoskeleton.emulator``: the 8 leader-arm servos on a pseudo-terminal.

The first line of stdout is the device path (open it with dynamixel_sdk at any baud rate). After that,
each line written to stdin is one JSON command, answered by one JSON line on stdout::

    {"angles": [a1, ..., a8]}                      shaft angles in rad, id order (the simulated operator)
    {"trajectory": "sine", "amplitude": 0.3, "period_s": 4.0}
    {"fault": "timeout", "ids": [3], "count": 5}   next 5 replies of id 3 are not sent (count -1: forever)
    {"fault": "crc", "ids": [3], "count": 1}       next reply of id 3 has a wrong CRC
    {"fault": "missing", "id": 3}                  id 3 is unplugged ({"restore": 3} plugs it back)
    {"fault": "hardware_error", "id": 3, "bits": 32}
    {"clear": true}                                clear injected timeouts, CRC errors and missing servos
    {"stats": true}                                counters of the emulated bus

End of stdin (or SIGTERM) stops the emulator, so a parent that dies takes it along.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from dataclasses import asdict

import numpy as np

from exoskeleton import control_table as ct
from exoskeleton.emulator.operator import StreamedPose, sine_trajectory
from exoskeleton.emulator.pty import DEFAULT_IDS, DynamixelEmulator


def _parse_args(argv):
    ap = argparse.ArgumentParser(prog="python -m exoskeleton.emulator", description=__doc__.splitlines()[0])
    ap.add_argument("--ids", type=int, nargs="+", default=list(DEFAULT_IDS), help="servo ids; the last is the trigger")
    ap.add_argument("--angles", type=float, nargs="+", default=None, help="initial shaft angles, rad (one per id)")
    ap.add_argument("--trajectory", choices=["static", "sine"], default="static", help="scripted operator motion")
    ap.add_argument("--amplitude", type=float, default=0.3, help="sine amplitude, rad")
    ap.add_argument("--period", type=float, default=4.0, help="sine period, s")
    ap.add_argument("--return-delay", type=int, default=None,
                    help="Return Delay Time register (x2 us); default: the servo's factory value 250")
    ap.add_argument("--no-wire-timing", action="store_true",
                    help="answer at once instead of taking each packet's wire time at the servos' baud rate")
    return ap.parse_args(argv)


def handle(emu: DynamixelEmulator, cmd: dict) -> dict:
    if "angles" in cmd:
        if not isinstance(emu.operator, StreamedPose):
            emu.set_operator(StreamedPose(len(emu.ids)))
        emu.set_angles(cmd["angles"])
    elif "trajectory" in cmd:
        center = np.asarray(cmd.get("center", [0.0] * len(emu.ids)), dtype=float)
        if cmd["trajectory"] != "sine":
            raise ValueError(f"unknown trajectory {cmd['trajectory']!r} (known: sine)")
        emu.set_operator(sine_trajectory(center, cmd.get("amplitude", 0.3), cmd.get("period_s", 4.0)))
    elif "fault" in cmd:
        kind = cmd["fault"]
        if kind == "timeout":
            emu.inject_timeout(cmd.get("ids"), int(cmd.get("count", 1)))
        elif kind == "crc":
            emu.inject_crc_error(cmd.get("ids"), int(cmd.get("count", 1)))
        elif kind == "missing":
            emu.remove_servo(int(cmd["id"]))
        elif kind == "hardware_error":
            emu.set_hardware_error(int(cmd["id"]), int(cmd.get("bits", 0x20)))
        else:
            raise ValueError(f"unknown fault {kind!r} (known: timeout, crc, missing, hardware_error)")
    elif "restore" in cmd:
        emu.restore_servo(int(cmd["restore"]))
    elif cmd.get("clear"):
        emu.clear_faults()
    elif cmd.get("stats"):
        return {"ok": True, "stats": asdict(emu.chain.stats)}
    else:
        raise ValueError(f"unknown command {cmd!r}")
    return {"ok": True}


def main(argv=None) -> int:
    args = _parse_args(argv)
    models = [ct.MODEL_XC330_M288] * (len(args.ids) - 1) + [ct.MODEL_XL330_M077]
    emu = DynamixelEmulator(args.ids, models, return_delay_time=args.return_delay,
                            wire_timing=not args.no_wire_timing)
    if args.trajectory == "sine":
        center = args.angles if args.angles else [0.0] * len(args.ids)
        emu.set_operator(sine_trajectory(center, args.amplitude, args.period))
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    with emu:
        if args.angles and args.trajectory == "static":
            emu.set_angles(args.angles)
        print(emu.port, flush=True)
        for line in sys.stdin:
            if not line.strip():
                continue
            try:
                reply = handle(emu, json.loads(line))
            except (ValueError, KeyError, TypeError) as exc:
                reply = {"ok": False, "error": str(exc)}
            print(json.dumps(reply), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
