"""One emulated X330 servo: its control table in memory and the rules a real one applies to reads/writes."""

from __future__ import annotations

from exoskeleton import control_table as ct
from exoskeleton import protocol as p

# address -> (name, item) for every byte an item covers; None for reserved bytes.
_OWNER: list[tuple[str, ct.Item] | None] = [None] * ct.TABLE_SIZE
for _name, _item in ct.ITEMS.items():
    for _a in range(_item.address, _item.address + _item.size):
        _OWNER[_a] = (_name, _item)
_INDIRECT_DATA0 = ct.ITEMS["indirect_data_1"].address
_INDIRECT_ADDR0 = ct.ITEMS["indirect_address_1"].address


class Servo:
    """Control table + rules: EEPROM locked while torque is on, read-only items, value ranges, alert bit."""

    def __init__(self, dxl_id: int, model: int, return_delay_time: int | None = None):
        if model not in ct.DEFAULTS:
            raise ValueError(f"unknown model number {model}; known: {sorted(ct.DEFAULTS)}")
        self.model = model
        self.mem = bytearray(ct.TABLE_SIZE)
        self.registered: tuple[int, bytes] | None = None  # REG_WRITE waiting for ACTION
        self.reset(keep_id=False)
        self.set("id", dxl_id)
        if return_delay_time is not None:
            self.set("return_delay_time", return_delay_time)

    # -- raw access (no rules; used by the emulator itself) -------------------------------------------
    def get(self, name: str) -> int:
        item = ct.ITEMS[name]
        value = int.from_bytes(self.mem[item.address:item.address + item.size], "little")
        return ct.to_signed(value, item.size) if name in ct.SIGNED else value

    def set(self, name: str, value: int) -> None:
        item = ct.ITEMS[name]
        self.mem[item.address:item.address + item.size] = (int(value) & ((1 << (8 * item.size)) - 1)).to_bytes(
            item.size, "little")

    @property
    def id(self) -> int:
        return self.mem[ct.ITEMS["id"].address]

    def reset(self, keep_id: bool = True, keep_baud: bool = True) -> None:
        """Factory reset: defaults everywhere (optionally keeping ID and baud rate)."""
        dxl_id, baud = self.get("id"), self.get("baud_rate")
        self.mem[:] = bytes(ct.TABLE_SIZE)
        for name, value in ct.DEFAULTS[self.model].items():
            self.set(name, value)
        for k in range(28):  # indirect addresses default to the first indirect-data targets (224 + k)
            self.set(f"indirect_address_{k + 1}", _INDIRECT_DATA0 + k)
        if keep_id:
            self.set("id", dxl_id)
        if keep_baud:
            self.set("baud_rate", baud)

    def reboot(self) -> None:
        """What a REBOOT does to RAM: torque off, hardware error cleared (EEPROM kept)."""
        self.set("torque_enable", 0)
        self.set("hardware_error_status", 0)
        self.registered = None

    # -- protocol access --------------------------------------------------------------------------------
    def alert(self) -> int:
        return p.ERR_ALERT if self.get("hardware_error_status") else 0

    def _resolve(self, address: int) -> int:
        """Indirect Data k reads/writes the byte at Indirect Address k."""
        if _INDIRECT_DATA0 <= address < _INDIRECT_DATA0 + 28:
            k = address - _INDIRECT_DATA0
            target = int.from_bytes(self.mem[_INDIRECT_ADDR0 + 2 * k:_INDIRECT_ADDR0 + 2 * k + 2], "little")
            if target < ct.TABLE_SIZE and not (_INDIRECT_DATA0 <= target < _INDIRECT_DATA0 + 28):
                return target
        return address

    def read(self, address: int, length: int) -> tuple[int, bytes]:
        """(error number, data). Reads may span items and reserved bytes, but not past the table."""
        if length == 0:
            return p.ERR_DATA_LENGTH, b""
        if address + length > ct.TABLE_SIZE:
            return p.ERR_ACCESS, b""
        return 0, bytes(self.mem[self._resolve(a)] for a in range(address, address + length))

    def check_write(self, address: int, data: bytes) -> int:
        """Error number a WRITE of ``data`` at ``address`` would get (0: accepted)."""
        if not data:
            return p.ERR_DATA_LENGTH
        end = address + len(data)
        if end > ct.TABLE_SIZE:
            return p.ERR_ACCESS
        a = address
        torque_on = self.get("torque_enable") == 1
        while a < end:
            owner = _OWNER[a]
            if owner is None:
                return p.ERR_ACCESS  # reserved byte
            name, item = owner
            if a != item.address or item.address + item.size > end:
                return p.ERR_DATA_LENGTH  # a write must cover whole items
            if not item.writable or (item.address < ct.EEPROM_END and torque_on):
                return p.ERR_ACCESS
            raw = int.from_bytes(data[a - address:a - address + item.size], "little")
            value = ct.to_signed(raw, item.size) if name in ct.SIGNED else raw
            if item.lo is not None and not item.lo <= value <= item.hi:
                return p.ERR_DATA_RANGE
            if name == "torque_enable" and value == 1 and self.get("hardware_error_status"):
                return p.ERR_RESULT_FAIL  # a servo in shutdown keeps its torque off until rebooted
            if name == "goal_position" and self.get("operating_mode") in (3, 5) and not (
                    self.get("min_position_limit") <= value <= self.get("max_position_limit")):
                return p.ERR_DATA_LIMIT
            a += item.size
        return 0

    def write(self, address: int, data: bytes) -> int:
        error = self.check_write(address, data)
        if error == 0:
            for i, b in enumerate(data):
                self.mem[self._resolve(address + i)] = b
        return error

    # -- physics of the leader arm: the operator moves the shaft ----------------------------------------
    def set_motion(self, angle_rad: float, velocity_rad_s: float, tick_ms: int) -> None:
        pos = ct.rad_to_ticks(angle_rad)
        vel = int(round(velocity_rad_s / ct.RAD_S_PER_VELOCITY_UNIT))
        self.set("present_position", pos)
        self.set("position_trajectory", pos)
        self.set("present_velocity", vel)
        self.set("velocity_trajectory", vel)
        self.set("realtime_tick", tick_ms % 32768)
        self.set("moving", int(abs(vel) > self.get("moving_threshold")))
