"""The bus side of protocol 2.0: bytes from the host in, status packets from the servos out.

:class:`ServoChain` is transport-free (tests feed it bytes directly); :mod:`exoskeleton.emulator.pty`
puts it on a pseudo-terminal. Faults (:class:`Faults`) act where a real bus fails: a servo that does not
answer (timeout), a reply with a broken CRC, a servo missing from the chain, a hardware-error status.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

from exoskeleton import control_table as ct
from exoskeleton import protocol as p
from exoskeleton.emulator.servo import Servo

MAX_PACKET = 1024  # longest length field accepted (the SDK's RXPACKET_MAX_LEN)


@dataclass
class Faults:
    """Faults to inject, changed from any thread. ``None`` ids mean every servo."""

    silent: dict[int | None, int] = field(default_factory=dict)  # id -> instructions left unanswered (-1: until cleared)
    corrupt: dict[int | None, int] = field(default_factory=dict)  # id -> status packets left with a bad CRC
    missing: set[int] = field(default_factory=set)  # ids unplugged from the chain

    def take(self, table: dict[int | None, int], dxl_id: int) -> bool:
        """Consume one occurrence of a counted fault for ``dxl_id`` (or for every servo)."""
        for key in (dxl_id, None):
            left = table.get(key, 0)
            if left:
                if left > 0:
                    table[key] = left - 1
                    if table[key] == 0:
                        del table[key]
                return True
        return False


@dataclass
class Reply:
    delay_s: float  # the servo's Return Delay Time before this packet
    packet: bytes
    wire_s: float = 0.0  # time the packet takes on the wire at the servo's Baud Rate (10 bits a byte)


@dataclass
class ChainStats:
    instructions: int = 0  # well-formed instruction packets received
    crc_errors: int = 0  # instruction packets with a bad CRC
    replies: int = 0  # status packets sent
    suppressed: int = 0  # replies withheld by an injected timeout
    corrupted: int = 0  # replies sent with a broken CRC


class ServoChain:
    """Servos on one half-duplex bus, answering in protocol 2.0."""

    def __init__(self, servos: list[Servo]):
        self.servos: dict[int, Servo] = {s.id: s for s in servos}
        self.faults = Faults()
        self.stats = ChainStats()
        self.lock = threading.RLock()  # guards servos + faults (the operator thread writes positions)
        self._buf = bytearray()

    # -- framing ------------------------------------------------------------------------------------------
    def feed(self, data: bytes) -> list[Reply]:
        """Consume host bytes; return the status packets the chain sends, in bus order."""
        self._buf += data
        out: list[Reply] = []
        while True:
            start = self._buf.find(p.HEADER)
            if start < 0:
                del self._buf[:max(0, len(self._buf) - 3)]  # keep a possible partial header
                return out
            del self._buf[:start]
            if len(self._buf) < 7:
                return out
            length = self._buf[5] | (self._buf[6] << 8)
            if length < 3 or length > MAX_PACKET:
                del self._buf[:1]
                continue
            if len(self._buf) < 7 + length:
                return out
            packet = bytes(self._buf[:7 + length])
            del self._buf[:7 + length]
            with self.lock:
                out += self._handle(packet)

    def _handle(self, packet: bytes) -> list[Reply]:
        dxl_id = packet[4]
        crc = packet[-2] | (packet[-1] << 8)
        if p.crc16(packet[:-2]) != crc:
            self.stats.crc_errors += 1
            servo = self.servos.get(dxl_id)
            return self._status(servo, p.ERR_CRC) if servo else []
        self.stats.instructions += 1
        body = p.unstuff(packet[7:-2])
        inst, params = body[0], body[1:]
        if dxl_id == p.BROADCAST_ID:
            return self._broadcast(inst, params)
        servo = self.servos.get(dxl_id)
        if servo is None or dxl_id in self.faults.missing:
            return []
        return self._unicast(servo, inst, params)

    # -- instructions ---------------------------------------------------------------------------------------
    def _unicast(self, s: Servo, inst: int, params: bytes) -> list[Reply]:
        if inst == p.INST_PING:
            return self._status(s, 0, self._ping_params(s), level=0)
        if inst == p.INST_READ:
            if len(params) != 4:
                return self._status(s, p.ERR_DATA_LENGTH, level=1)
            addr, n = _u16(params, 0), _u16(params, 2)
            error, data = s.read(addr, n)
            return self._status(s, error, data, level=1)
        if inst == p.INST_WRITE:
            if len(params) < 3:
                return self._status(s, p.ERR_DATA_LENGTH)
            return self._status(s, s.write(_u16(params, 0), params[2:]))
        if inst == p.INST_REG_WRITE:
            if len(params) < 3:
                return self._status(s, p.ERR_DATA_LENGTH)
            error = s.check_write(_u16(params, 0), params[2:])
            if error == 0:
                s.registered = (_u16(params, 0), bytes(params[2:]))
                s.set("registered_instruction", 1)
            return self._status(s, error)
        if inst == p.INST_ACTION:
            return self._status(s, self._action(s))
        if inst == p.INST_REBOOT:
            replies = self._status(s, 0)
            s.reboot()
            return replies
        if inst == p.INST_FACTORY_RESET:
            option = params[0] if params else 0xFF
            replies = self._status(s, 0)
            s.reset(keep_id=option in (0x01, 0x02), keep_baud=option == 0x02)
            return replies
        if inst == p.INST_CLEAR:
            return self._status(s, 0 if params[:1] == b"\x01" else p.ERR_DATA_RANGE)
        return self._status(s, p.ERR_INSTRUCTION)

    def _broadcast(self, inst: int, params: bytes) -> list[Reply]:
        present = [s for i, s in sorted(self.servos.items()) if i not in self.faults.missing]
        if inst == p.INST_PING:
            return [r for s in present for r in self._status(s, 0, self._ping_params(s), level=0)]
        if inst == p.INST_SYNC_READ and len(params) >= 4:
            addr, n = _u16(params, 0), _u16(params, 2)
            out = []
            for dxl_id in params[4:]:
                s = self.servos.get(dxl_id)
                if s is not None and dxl_id not in self.faults.missing:
                    error, data = s.read(addr, n)
                    out += self._status(s, error, data, level=0)
            return out
        if inst == p.INST_BULK_READ and len(params) % 5 == 0:
            out = []
            for k in range(0, len(params), 5):
                s = self.servos.get(params[k])
                if s is not None and params[k] not in self.faults.missing:
                    error, data = s.read(_u16(params, k + 1), _u16(params, k + 3))
                    out += self._status(s, error, data, level=0)
            return out
        if inst == p.INST_SYNC_WRITE and len(params) >= 4:
            addr, n = _u16(params, 0), _u16(params, 2)
            for k in range(4, len(params) - n, n + 1):  # groups of (id, data[n])
                s = self.servos.get(params[k])
                if s is not None and params[k] not in self.faults.missing:
                    s.write(addr, params[k + 1:k + 1 + n])
            return []
        if inst == p.INST_BULK_WRITE:
            k = 0
            while k + 5 <= len(params):
                dxl_id, addr, n = params[k], _u16(params, k + 1), _u16(params, k + 3)
                s = self.servos.get(dxl_id)
                if s is not None and dxl_id not in self.faults.missing:
                    s.write(addr, params[k + 5:k + 5 + n])
                k += 5 + n
            return []
        if inst == p.INST_ACTION:
            for s in present:
                self._action(s)
            return []
        if inst == p.INST_WRITE and len(params) >= 3:
            for s in present:
                s.write(_u16(params, 0), params[2:])
            return []
        if inst == p.INST_REBOOT:
            for s in present:
                s.reboot()
            return []
        return []  # broadcast instructions never get a status packet otherwise

    def _action(self, s: Servo) -> int:
        if s.registered is None:
            return p.ERR_RESULT_FAIL
        addr, data = s.registered
        s.registered = None
        s.set("registered_instruction", 0)
        return s.write(addr, data)

    # -- status packets -------------------------------------------------------------------------------------
    @staticmethod
    def _ping_params(s: Servo) -> bytes:
        return s.get("model_number").to_bytes(2, "little") + bytes([s.get("firmware_version")])

    def _status(self, s: Servo, error: int, params: bytes = b"", level: int = 2) -> list[Reply]:
        """The status packet of ``s`` unless its Status Return Level (or an injected timeout) withholds it.

        ``level`` is the lowest Status Return Level at which this instruction is answered
        (0: PING and sync/bulk reads, 1: READ, 2: everything else).
        """
        if s.get("status_return_level") < level:
            return []
        if self.faults.take(self.faults.silent, s.id):
            self.stats.suppressed += 1
            return []
        packet = p.build_status(s.id, error | s.alert(), params)
        if self.faults.take(self.faults.corrupt, s.id):
            packet = packet[:-1] + bytes([packet[-1] ^ 0x5A])
            self.stats.corrupted += 1
        self.stats.replies += 1
        wire = 10 * len(packet) / ct.BAUD_RATES.get(s.get("baud_rate"), 57600)
        return [Reply(2e-6 * s.get("return_delay_time"), packet, wire)]


def _u16(b: bytes, i: int) -> int:
    return b[i] | (b[i + 1] << 8)
