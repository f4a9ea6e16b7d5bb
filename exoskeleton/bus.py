"""The leader arm's Dynamixel bus: 7 joint servos + the trigger servo, protocol 2.0, one GroupSyncRead per cycle.

``ExoBus.read()`` returns an :class:`ExoSample` (positions and velocities of all 8 servos, one timestamp)
or raises :class:`ExoReadError` after the configured retries. Every failure is counted by kind; a failed
read never yields zeros or the previous values. A servo whose status packets carry the alert bit has its
Hardware Error Status read and reported in the sample (the caller holds the robot).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from dynamixel_sdk import COMM_RX_CORRUPT, COMM_RX_TIMEOUT, COMM_SUCCESS, GroupSyncRead, PacketHandler, PortHandler

from exoskeleton import control_table as ct
from exoskeleton import protocol as p
from exoskeleton.config import ExoBusConfig

log = logging.getLogger(__name__)

_READ_ADDR = ct.ITEMS["present_velocity"].address  # 128: Present Velocity (4) then Present Position (4)
_READ_LEN = 8


class ExoBusError(RuntimeError):
    """The bus could not be opened or the servos are not the ones configured."""


class ExoReadError(RuntimeError):
    """A read failed after every retry. ``kind``: timeout, corrupt, status_error or other; ``result``: the
    dynamixel_sdk communication result of the last attempt (e.g. COMM_RX_TIMEOUT = -3001)."""

    def __init__(self, kind: str, detail: str, result: int | None = None):
        super().__init__(f"exoskeleton read failed ({kind}): {detail}")
        self.kind = kind
        self.detail = detail
        self.result = result


@dataclass
class ExoSample:
    """One synchronous reading of every servo. Angles are raw shaft angles (rad, 0 at the centre tick)."""

    t_ns: int  # timestamp: midpoint of request and last reply, on the bus's clock
    seq: int  # index of the successful read
    joints: np.ndarray  # (7,) joint servo angles, rad
    joint_velocities: np.ndarray  # (7,) rad/s
    trigger: float  # trigger servo angle, rad
    hardware_errors: dict[int, int] = field(default_factory=dict)  # servo id -> Hardware Error Status bits


@dataclass
class BusCounters:
    reads: int = 0  # read() calls
    ok: int = 0  # successful reads
    attempts: int = 0  # sync-read transactions sent (reads + retries)
    retries: int = 0  # attempts after a failed one
    timeouts: int = 0  # attempts that got no (complete) status packet
    corrupt: int = 0  # attempts with a bad CRC / malformed status packet
    status_errors: int = 0  # attempts whose status packet carried an error number
    other_errors: int = 0  # port busy, tx failure, ...
    failures: int = 0  # read() calls that raised after every retry
    hardware_error_samples: int = 0  # samples reporting a servo hardware error


class _StatusSyncRead(GroupSyncRead):
    """GroupSyncRead that also keeps each servo's status-packet error byte (the SDK's discards it)."""

    def __init__(self, port, ph, start_address, data_length):
        super().__init__(port, ph, start_address, data_length)
        self.errors: dict[int, int] = {}

    def rxPacket(self):  # noqa: N802 (SDK naming)
        self.last_result = False
        self.errors.clear()
        result = COMM_SUCCESS
        for dxl_id in self.data_dict:
            self.data_dict[dxl_id], result, error = self.ph.readRx(self.port, dxl_id, self.data_length)
            if result != COMM_SUCCESS:
                return result
            self.errors[dxl_id] = error
        self.last_result = True
        return result


class ExoBus:
    """Open with ``connect()`` (or ``with``); ``read()`` at any rate the bus allows (≥ 200 Hz at 4 Mbps)."""

    def __init__(self, cfg: ExoBusConfig, clock: Callable[[], int] = time.monotonic_ns):
        if len(cfg.joint_ids) != 7:
            raise ValueError(f"exoskeleton needs 7 joint ids, got {cfg.joint_ids}")
        ids = [*cfg.joint_ids, cfg.trigger_id]
        if len(set(ids)) != len(ids) or not all(0 <= i <= p.MAX_ID for i in ids):
            raise ValueError(f"servo ids must be distinct and in 0..{p.MAX_ID}, got {ids}")
        self.cfg = cfg
        self.ids = ids
        self.clock = clock
        self.counters = BusCounters()
        self.port: PortHandler | None = None
        self.ph = PacketHandler(2.0)
        self._sync: _StatusSyncRead | None = None
        self._seq = 0

    # -- lifecycle ------------------------------------------------------------------------------------------
    def connect(self) -> "ExoBus":
        port = PortHandler(self.cfg.port)
        try:
            opened = port.openPort() and port.setBaudRate(self.cfg.baud_rate)
        except Exception as exc:  # pyserial raises SerialException / OSError for a missing device
            raise ExoBusError(f"cannot open {self.cfg.port}: {exc}") from exc
        if not opened:
            raise ExoBusError(f"cannot open {self.cfg.port} at {self.cfg.baud_rate} bps")
        self.port = port
        if self.cfg.read_block_s > 0:
            # dynamixel_sdk opens the port with a zero read timeout and polls until the status packet is
            # in, holding the GIL and a core for the whole reply time; a short blocking read waits in
            # select() instead, and the SDK's own packet timeout still decides when a reply is missing
            port.ser.timeout = self.cfg.read_block_s
        try:
            self._check_models()
            self._configure()
        except Exception:
            self.disconnect()
            raise
        self._sync = _StatusSyncRead(port, self.ph, _READ_ADDR, _READ_LEN)
        for dxl_id in self.ids:
            self._sync.addParam(dxl_id)
        log.info("exoskeleton bus on %s: servos %s", self.cfg.port, self.ids)
        return self

    def disconnect(self) -> None:
        if self.port is not None and self.port.is_open:
            self.port.closePort()
        self.port = None
        self._sync = None

    def __enter__(self) -> "ExoBus":
        return self.connect()

    def __exit__(self, *exc) -> None:
        self.disconnect()

    # -- setup ------------------------------------------------------------------------------------------
    def ping(self, dxl_id: int) -> tuple[int, int, int]:
        """(model number, SDK result, status error) with the configured retries."""
        for _ in range(self.cfg.retries + 1):
            model, result, error = self.ph.ping(self.port, dxl_id)
            if result == COMM_SUCCESS:
                break
        return model, result, error

    def _check_models(self) -> None:
        expected = {i: self.cfg.joint_model for i in self.cfg.joint_ids} | {self.cfg.trigger_id: self.cfg.trigger_model}
        problems = []
        for dxl_id, want in expected.items():
            model, result, _ = self.ping(dxl_id)
            if result != COMM_SUCCESS:
                problems.append(f"id {dxl_id}: no answer ({self.ph.getTxRxResult(result)})")
            elif model != want:
                problems.append(f"id {dxl_id}: model {model} ({ct.MODEL_NAMES.get(model, '?')}), "
                                f"expected {want} ({ct.MODEL_NAMES.get(want, '?')})")
        if problems:
            raise ExoBusError("exoskeleton servos not as configured: " + "; ".join(problems))

    def write(self, dxl_id: int, name: str, value: int) -> None:
        """Write one control-table item (with retries); raises ExoBusError naming the servo and item."""
        item = ct.ITEMS[name]
        fn = {1: self.ph.write1ByteTxRx, 2: self.ph.write2ByteTxRx, 4: self.ph.write4ByteTxRx}[item.size]
        raw = int(value) & ((1 << (8 * item.size)) - 1)
        for _ in range(self.cfg.retries + 1):
            result, error = fn(self.port, dxl_id, item.address, raw)
            if result == COMM_SUCCESS and (error & ~p.ERR_ALERT) == 0:
                return
        raise ExoBusError(f"write {name}={value} to id {dxl_id} failed: "
                          f"{self.ph.getTxRxResult(result)} {self.ph.getRxPacketError(error)}".strip())

    def read_item(self, dxl_id: int, name: str) -> int:
        item = ct.ITEMS[name]
        fn = {1: self.ph.read1ByteTxRx, 2: self.ph.read2ByteTxRx, 4: self.ph.read4ByteTxRx}[item.size]
        for _ in range(self.cfg.retries + 1):
            value, result, error = fn(self.port, dxl_id, item.address)
            if result == COMM_SUCCESS and (error & ~p.ERR_ALERT) == 0:
                return ct.to_signed(value, item.size) if name in ct.SIGNED else value
        raise ExoBusError(f"read {name} of id {dxl_id} failed: "
                          f"{self.ph.getTxRxResult(result)} {self.ph.getRxPacketError(error)}".strip())

    def _configure(self) -> None:
        """Joints passive (torque off, the operator moves them); trigger passive or a current-limited spring."""
        for dxl_id in self.ids:
            self.write(dxl_id, "torque_enable", 0)
            if self.read_item(dxl_id, "return_delay_time") != self.cfg.return_delay_time:
                self.write(dxl_id, "return_delay_time", self.cfg.return_delay_time)  # EEPROM: only when different
        if self.cfg.trigger_spring_current > 0:
            t = self.cfg.trigger_id
            if self.read_item(t, "operating_mode") != 5:
                self.write(t, "operating_mode", 5)  # current-based position control
            self.write(t, "goal_current", self.cfg.trigger_spring_current)
            self.write(t, "goal_position", self.cfg.trigger_spring_position)
            self.write(t, "torque_enable", 1)

    def reboot(self, dxl_id: int) -> None:
        """Clear a latched hardware error (torque comes back off)."""
        result, error = self.ph.reboot(self.port, dxl_id)
        if result != COMM_SUCCESS:
            raise ExoBusError(f"reboot of id {dxl_id} failed: {self.ph.getTxRxResult(result)}")

    def diagnose(self) -> dict[int, str]:
        """Ping every servo once: id -> 'ok' or what went wrong (used after a failed read)."""
        out = {}
        for dxl_id in self.ids:
            model, result, error = self.ph.ping(self.port, dxl_id)
            out[dxl_id] = "ok" if result == COMM_SUCCESS else self.ph.getTxRxResult(result)
        return out

    # -- the cyclic read ------------------------------------------------------------------------------------
    def read(self) -> ExoSample:
        if self._sync is None:
            raise ExoBusError("bus not connected")
        c = self.counters
        c.reads += 1
        kind, detail = "other", ""
        for attempt in range(self.cfg.retries + 1):
            c.attempts += 1
            if attempt:
                c.retries += 1
            t0 = self.clock()
            result = self._sync.txRxPacket()
            t1 = self.clock()
            if result == COMM_SUCCESS:
                status = {i: e & ~p.ERR_ALERT for i, e in self._sync.errors.items() if e & ~p.ERR_ALERT}
                if not status:
                    return self._sample((t0 + t1) // 2)
                c.status_errors += 1
                kind, detail = "status_error", "; ".join(
                    f"id {i}: {self.ph.getRxPacketError(e)}" for i, e in status.items())
            elif result == COMM_RX_TIMEOUT:
                c.timeouts += 1
                kind, detail = "timeout", self.ph.getTxRxResult(result)
            elif result == COMM_RX_CORRUPT:
                c.corrupt += 1
                kind, detail = "corrupt", self.ph.getTxRxResult(result)
            else:
                c.other_errors += 1
                kind, detail = "other", self.ph.getTxRxResult(result)
        c.failures += 1
        raise ExoReadError(kind, f"{detail} after {self.cfg.retries + 1} attempts", result)

    def _sample(self, t_ns: int) -> ExoSample:
        g = self._sync
        pos = np.array([ct.to_signed(g.getData(i, _READ_ADDR + 4, 4), 4) for i in self.ids], dtype=float)
        vel = np.array([ct.to_signed(g.getData(i, _READ_ADDR, 4), 4) for i in self.ids], dtype=float)
        angles = (pos - ct.CENTER_TICK) * ct.RAD_PER_TICK
        velocities = vel * ct.RAD_S_PER_VELOCITY_UNIT
        hw = {}
        for dxl_id, error in g.errors.items():
            if error & p.ERR_ALERT:
                try:
                    hw[dxl_id] = self.read_item(dxl_id, "hardware_error_status")
                except ExoBusError:
                    hw[dxl_id] = -1  # alert seen, status unreadable: still a hardware error
        if hw:
            self.counters.hardware_error_samples += 1
        self.counters.ok += 1
        self._seq += 1
        return ExoSample(t_ns, self._seq, angles[:7], velocities[:7], float(angles[7]), hw)
