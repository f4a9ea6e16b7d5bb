"""Four emulated Feather M0 boards streaming the skin's UDP packets at 800 Hz each.

``raw = calibration^-1(force) + noise``, rounded and clipped to the 12-bit ADC, from a force profile, a
constant, or the simulator's 22 pad forces streamed in with :meth:`SkinEmulator.set_forces`. Each board
sends from its own socket (own source port), as the real boards do. Faults on request: packet loss,
reordering, duplicates, a dead board, a stuck channel, low battery, garbage datagrams.

    with SkinEmulator(("127.0.0.1", port)) as emu:
        emu.set_forces(pad_forces_22)          # e.g. every simulator step
        emu.faults.dead.add(2)                 # the forearm board stops
"""

from __future__ import annotations

import socket
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from tactic_data.skin import packet as pk
from tactic_data.skin.calibration import SkinCalibration
from tactic_data.skin.layout import BOARDS, N_PADS, Board


@dataclass
class EmulatorFaults:
    """Faults, changed from any thread (each takes effect on the next tick)."""

    loss: dict[int, float] = field(default_factory=dict)  # board -> probability a packet is not sent
    reorder: dict[int, float] = field(default_factory=dict)  # board -> probability a packet is held back one tick
    duplicate: dict[int, float] = field(default_factory=dict)  # board -> probability a packet is sent twice
    dead: set[int] = field(default_factory=set)  # boards that send nothing
    stuck: dict[tuple[int, int], int] = field(default_factory=dict)  # (board, channel) -> constant raw value
    battery_mv: dict[int, int] = field(default_factory=dict)  # board -> battery voltage override (mV)
    garbage: dict[int, float] = field(default_factory=dict)  # board -> probability per tick of a random datagram

    def clear(self) -> None:
        for d in (self.loss, self.reorder, self.duplicate, self.dead, self.stuck, self.battery_mv, self.garbage):
            d.clear()


def random_calibration(seed: int = 0, gain_range=(0.012, 0.025), offset_range=(300.0, 700.0)) -> SkinCalibration:
    """Per-channel truth of an emulated skin: gains (N/count) and no-load offsets (counts)."""
    rng = np.random.default_rng(seed)
    gain = rng.uniform(*gain_range, N_PADS)
    offset = rng.uniform(*offset_range, N_PADS)
    return SkinCalibration(gain, -gain * offset)


class SkinEmulator:
    def __init__(self, target: tuple[str, int], calibration: SkinCalibration | None = None,
                 rate_hz: float = 800.0, noise_lsb: float = 2.0, battery_mv: int = 4000, seed: int = 0,
                 profile: Callable[[float], np.ndarray] | None = None, boards: tuple[Board, ...] = BOARDS,
                 clock_ns: Callable[[], int] = time.monotonic_ns):
        self.target = target
        self.calibration = calibration if calibration is not None else random_calibration(seed)
        self.rate_hz, self.noise_lsb, self.battery_mv = rate_hz, noise_lsb, battery_mv
        self.boards = boards
        self.clock_ns = clock_ns
        self.faults = EmulatorFaults()
        self.sent = [0] * len(boards)  # datagrams sent per board (valid packets only, duplicates included)
        self.unique_sent = [0] * len(boards)  # distinct sequence numbers sent per board
        self.garbage_sent = [0] * len(boards)
        self._profile = profile
        self._forces = np.zeros(N_PADS)
        self._lock = threading.Lock()
        self._rng = np.random.default_rng(seed + 1)
        self._seq = [0] * len(boards)
        self._held: dict[int, bytes] = {}  # reordering: a packet waiting to go after the next one
        self._socks: list[socket.socket] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.ticks = 0

    # -- inputs ------------------------------------------------------------------------------------------
    def set_forces(self, forces) -> None:
        """The 22 pad forces (N, taxel order) the boards measure from now on (e.g. from the simulator)."""
        f = np.asarray(forces, dtype=float)
        if f.shape != (N_PADS,) or not np.all(np.isfinite(f)):
            raise ValueError(f"set_forces needs {N_PADS} finite forces, got shape {f.shape}")
        with self._lock:
            self._forces = np.maximum(f, 0.0)
            self._profile = None

    def set_profile(self, profile: Callable[[float], np.ndarray]) -> None:
        """Forces as a function of emulator time (s)."""
        with self._lock:
            self._profile = profile

    # -- lifecycle ------------------------------------------------------------------------------------------
    def start(self) -> "SkinEmulator":
        self._socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in self.boards]
        for s in self._socks:
            s.bind((self.target[0], 0))
        self._stop.clear()
        self._t0 = time.perf_counter()
        self._thread = threading.Thread(target=self._loop, name="skin-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        for s in self._socks:
            s.close()
        self._socks = []

    def __enter__(self) -> "SkinEmulator":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- the boards ------------------------------------------------------------------------------------------
    def _loop(self) -> None:
        period = 1.0 / self.rate_hz
        next_t = time.perf_counter()
        while not self._stop.is_set():
            self._tick(time.perf_counter() - self._t0)
            self.ticks += 1
            next_t += period
            delay = next_t - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            elif delay < -1.0:
                next_t = time.perf_counter()  # stalled for > 1 s (e.g. a suspended process): resync
            # late by less: send the missed ticks at once, so the boards keep their 800 Hz on average

    def _tick(self, t: float) -> None:
        with self._lock:
            forces = np.maximum(np.asarray(self._profile(t), float), 0.0) if self._profile else self._forces
        raw = self.calibration.raw(forces) + self.noise_lsb * self._rng.standard_normal(N_PADS)
        raw = np.clip(np.rint(raw), 0, pk.ADC_MAX).astype(int)
        board_us = self.clock_ns() // 1000
        f, rng = self.faults, self._rng
        for k, board in enumerate(self.boards):
            if board.board_id in f.dead:
                continue
            values = [int(raw[p]) for p in board.pads]
            for (b, ch), v in list(f.stuck.items()):
                if b == board.board_id and 0 <= ch < len(values):
                    values[ch] = v
            seq = self._seq[k]
            self._seq[k] += 1
            data = pk.encode(pk.Packet(board.board_id, seq, board_us, f.battery_mv.get(board.board_id,
                                                                                         self.battery_mv),
                                       tuple(values)))
            self.unique_sent[k] += 1
            if rng.random() < f.loss.get(board.board_id, 0.0):
                continue
            out = []
            if rng.random() < f.reorder.get(board.board_id, 0.0) and k not in self._held:
                self._held[k] = data  # goes out after the next packet of this board
            else:
                out.append(data)
                if k in self._held:
                    out.append(self._held.pop(k))
            if out and rng.random() < f.duplicate.get(board.board_id, 0.0):
                out.append(out[0])
            if rng.random() < f.garbage.get(board.board_id, 0.0):
                junk = rng.integers(0, 256, int(rng.integers(1, 120)), dtype=np.uint8).tobytes()
                self._socks[k].sendto(junk, self.target)
                self.garbage_sent[k] += 1
            for d in out:
                self._socks[k].sendto(d, self.target)
                self.sent[k] += 1


def main(argv=None) -> int:
    """CLI: stream for --duration seconds (or until SIGTERM / end of stdin), then print the sent counts as JSON."""
    import argparse
    import json
    import math
    import signal
    import sys

    ap = argparse.ArgumentParser(prog="python -m tactic_data.skin", description="4-board skin emulator (UDP)")
    ap.add_argument("--host", default="127.0.0.1", help="driver address")
    ap.add_argument("--port", type=int, default=5005, help="driver UDP port")
    ap.add_argument("--rate", type=float, default=800.0, help="packets per board per second")
    ap.add_argument("--duration", type=float, default=math.inf, help="seconds to stream")
    ap.add_argument("--seed", type=int, default=0, help="seed of the per-channel gains/offsets and the noise")
    ap.add_argument("--noise", type=float, default=2.0, help="ADC noise std, counts")
    ap.add_argument("--profile", choices=["zero", "sine"], default="sine",
                    help="zero: no load; sine: 0-20 N half-waves, a different phase per pad")
    args = ap.parse_args(argv)

    def sine(t: float) -> np.ndarray:
        return 10.0 * (1.0 + np.sin(2 * math.pi * 0.5 * t + np.arange(N_PADS)))

    emu = SkinEmulator((args.host, args.port), rate_hz=args.rate, noise_lsb=args.noise, seed=args.seed,
                       profile=sine if args.profile == "sine" else None)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    with emu:
        print(json.dumps({"streaming": [args.host, args.port], "boards": len(emu.boards)}), flush=True)
        stop.wait(None if math.isinf(args.duration) else args.duration)
    print(json.dumps({"sent": emu.sent, "unique_sent": emu.unique_sent, "ticks": emu.ticks}), flush=True)
    return 0
