"""Dynamixel protocol 2.0 framing shared by the bus and the emulator: constants, CRC-16, byte stuffing.

A packet is ``FF FF FD 00 | ID | LEN_L LEN_H | INST | [ERR] PARAMS... | CRC_L CRC_H`` where LEN counts
everything after the length field (instruction, parameters, CRC). Inside the instruction+parameter
field, any ``FF FF FD`` is followed by an extra ``FD`` on the wire (byte stuffing) so the header pattern
never appears inside a packet; LEN counts the stuffed bytes. The CRC is CRC-16/BUYPASS (poly 0x8005),
the one ``dynamixel_sdk`` computes, over the whole stuffed packet before the CRC.
"""

from __future__ import annotations

from dynamixel_sdk import Protocol2PacketHandler

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
MAX_ID = 0xFC

# Instructions
INST_PING = 0x01
INST_READ = 0x02
INST_WRITE = 0x03
INST_REG_WRITE = 0x04
INST_ACTION = 0x05
INST_FACTORY_RESET = 0x06
INST_REBOOT = 0x08
INST_CLEAR = 0x10
INST_STATUS = 0x55
INST_SYNC_READ = 0x82
INST_SYNC_WRITE = 0x83
INST_BULK_READ = 0x92
INST_BULK_WRITE = 0x93

# Status-packet error field: bits 0..6 an error number, bit 7 "alert" (Hardware Error Status != 0).
ERR_RESULT_FAIL = 0x01
ERR_INSTRUCTION = 0x02
ERR_CRC = 0x03
ERR_DATA_RANGE = 0x04
ERR_DATA_LENGTH = 0x05
ERR_DATA_LIMIT = 0x06
ERR_ACCESS = 0x07
ERR_ALERT = 0x80

# Hardware Error Status (address 70) bits.
HW_INPUT_VOLTAGE = 0x01
HW_OVERHEATING = 0x04
HW_MOTOR_ENCODER = 0x08
HW_ELECTRICAL_SHOCK = 0x10
HW_OVERLOAD = 0x20
HARDWARE_ERROR_NAMES = {
    HW_INPUT_VOLTAGE: "input voltage",
    HW_OVERHEATING: "overheating",
    HW_MOTOR_ENCODER: "motor encoder",
    HW_ELECTRICAL_SHOCK: "electrical shock",
    HW_OVERLOAD: "overload",
}

_CRC = Protocol2PacketHandler()  # the SDK's own CRC table: the emulator and the client agree by construction


def crc16(data: bytes | bytearray) -> int:
    return _CRC.updateCRC(0, data, len(data))


def describe_hardware_error(bits: int) -> str:
    names = [name for bit, name in HARDWARE_ERROR_NAMES.items() if bits & bit]
    return ", ".join(names) if names else f"0x{bits:02x}"


def stuff(body: bytes) -> bytes:
    """Insert an extra 0xFD after every FF FF FD inside the instruction/parameter field."""
    out = bytearray()
    for b in body:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-2] == 0xFF and out[-3] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """Inverse of :func:`stuff`: drop the stuffing 0xFD of FF FF FD FD.

    Lenient like the SDK's own removeStuffing: an FF FF FD not followed by FD is kept as is (the Python
    SDK 4.1 transmits instruction packets unstuffed: txPacket discards what addStuffing returns).
    """
    out = bytearray()
    i = 0
    n = len(body)
    while i < n:
        out.append(body[i])
        if (body[i] == 0xFD and i + 1 < n and body[i + 1] == 0xFD and len(out) >= 3
                and out[-2] == 0xFF and out[-3] == 0xFF):
            i += 1  # skip the stuffing byte
        i += 1
    return bytes(out)


def build_packet(dxl_id: int, instruction: int, params: bytes = b"") -> bytes:
    """A complete packet (header, stuffed body, CRC) for ``instruction`` with ``params``."""
    body = stuff(bytes([instruction]) + params)
    length = len(body) + 2
    head = HEADER + bytes([dxl_id, length & 0xFF, length >> 8])
    crc = crc16(head + body)
    return head + body + bytes([crc & 0xFF, crc >> 8])


def build_status(dxl_id: int, error: int, params: bytes = b"") -> bytes:
    return build_packet(dxl_id, INST_STATUS, bytes([error]) + params)
