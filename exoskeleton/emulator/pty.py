"""The emulated servo chain on a pseudo-terminal, served from a background thread.

Usage (in the same process as the client)::

    with DynamixelEmulator() as emu:           # 7 x XC330-M288-T (IDs 1-7) + XL330-M077-T (ID 8)
        bus = ExoBus(ExoBusConfig(port=emu.port))
        emu.set_angles([...8 rad...])           # the simulated operator moves the leader arm
        emu.inject_timeout(ids=[3], count=2)    # faults on request
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty
from typing import Callable, Sequence

import numpy as np

from exoskeleton import control_table as ct
from exoskeleton.emulator.chain import ServoChain
from exoskeleton.emulator.operator import OperatorSource, StreamedPose
from exoskeleton.emulator.servo import Servo
from exoskeleton import protocol as p

DEFAULT_IDS = (1, 2, 3, 4, 5, 6, 7, 8)
DEFAULT_MODELS = (ct.MODEL_XC330_M288,) * 7 + (ct.MODEL_XL330_M077,)


class DynamixelEmulator:
    """Servos answering protocol 2.0 on a pty (``.port``); start/stop explicitly or use ``with``."""

    def __init__(self, ids: Sequence[int] = DEFAULT_IDS, models: Sequence[int] = DEFAULT_MODELS,
                 baud_rate_index: int = 6, return_delay_time: int | None = None,
                 operator: OperatorSource | None = None, clock: Callable[[], float] = time.monotonic,
                 wire_timing: bool = True):
        if len(ids) != len(models):
            raise ValueError(f"{len(ids)} ids but {len(models)} models")
        if len(set(ids)) != len(ids):
            raise ValueError(f"duplicate servo ids {list(ids)}")
        self.ids = tuple(int(i) for i in ids)
        servos = []
        for dxl_id, model in zip(self.ids, models):
            s = Servo(dxl_id, model, return_delay_time)
            s.set("baud_rate", baud_rate_index)
            servos.append(s)
        self.chain = ServoChain(servos)
        self.clock = clock
        self.wire_timing = wire_timing  # replies take their wire time at the servos' Baud Rate (as on a U2D2)
        self._bps = ct.BAUD_RATES.get(baud_rate_index, 57600)
        self._t0 = clock()
        self.operator: OperatorSource = operator or StreamedPose(len(self.ids))
        self._master: int | None = None
        self._slave: int | None = None
        self.port = ""
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    # -- lifecycle ------------------------------------------------------------------------------------------
    def start(self) -> "DynamixelEmulator":
        if self._thread is not None:
            raise RuntimeError("emulator already started")
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line editing: the bytes are binary packets
        self.port = os.ttyname(self._slave)
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="dynamixel-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        for fd in (self._master, self._slave):
            if fd is not None:
                os.close(fd)
        self._master = self._slave = None

    def __enter__(self) -> "DynamixelEmulator":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- the simulated operator -----------------------------------------------------------------------------
    def time_s(self) -> float:
        return self.clock() - self._t0

    def set_angles(self, angles: Sequence[float]) -> None:
        """Shaft angles (rad, 0 = centre tick) of every servo in id order; needs the default streamed operator."""
        if not isinstance(self.operator, StreamedPose):
            raise TypeError("set_angles needs the streamed operator; this emulator follows a scripted trajectory")
        self.operator.set(angles, self.time_s())

    def set_operator(self, operator: OperatorSource) -> None:
        self.operator = operator

    def servo(self, dxl_id: int) -> Servo:
        return self.chain.servos[dxl_id]

    # -- faults ---------------------------------------------------------------------------------------------
    def inject_timeout(self, ids: Sequence[int] | None = None, count: int = 1) -> None:
        """The servos (all if ``ids`` is None) leave their next ``count`` replies unsent (-1: until cleared)."""
        with self.chain.lock:
            for key in (ids if ids is not None else [None]):
                self.chain.faults.silent[key] = count

    def inject_crc_error(self, ids: Sequence[int] | None = None, count: int = 1) -> None:
        """The next ``count`` status packets of these servos go out with a wrong CRC (-1: until cleared)."""
        with self.chain.lock:
            for key in (ids if ids is not None else [None]):
                self.chain.faults.corrupt[key] = count

    def remove_servo(self, dxl_id: int) -> None:
        """Unplug a servo: it answers nothing, not even PING."""
        with self.chain.lock:
            self.chain.faults.missing.add(dxl_id)

    def restore_servo(self, dxl_id: int) -> None:
        with self.chain.lock:
            self.chain.faults.missing.discard(dxl_id)

    def set_hardware_error(self, dxl_id: int, bits: int = p.HW_OVERLOAD) -> None:
        """Latch Hardware Error Status bits (the servo shuts its torque off); REBOOT clears them."""
        with self.chain.lock:
            s = self.chain.servos[dxl_id]
            s.set("hardware_error_status", bits)
            s.set("torque_enable", 0)

    def clear_faults(self) -> None:
        with self.chain.lock:
            self.chain.faults.silent.clear()
            self.chain.faults.corrupt.clear()
            self.chain.faults.missing.clear()

    # -- the serving thread ---------------------------------------------------------------------------------
    def _update_motion(self) -> None:
        t = self.time_s()
        q, dq = self.operator.sample(t)
        tick = int(t * 1000)
        with self.chain.lock:
            for k, dxl_id in enumerate(self.ids):
                self.chain.servos[dxl_id].set_motion(float(q[k]), float(dq[k]), tick)

    def _serve(self) -> None:
        assert self._master is not None
        master = self._master
        while not self._stop.is_set():
            ready, _, _ = select.select([master], [], [], 0.05)
            if not ready:
                continue
            try:
                data = os.read(master, 4096)
            except OSError:
                return
            # the instruction's bytes took their wire time to arrive; each reply then waits its Return Delay
            # Time and takes its own wire time (replies of a sync read follow one another on the bus)
            t = time.perf_counter() + (10 * len(data) / self._bps if self.wire_timing else 0.0)
            self._update_motion()
            for reply in self.chain.feed(data):
                t += reply.delay_s + (reply.wire_s if self.wire_timing else 0.0)
                wait = t - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
                os.write(master, reply.packet)
