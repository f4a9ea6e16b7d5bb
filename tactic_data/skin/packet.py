"""The skin boards' UDP packet, version 1 (one datagram per board per sample, little-endian).

    offset  size  field
    0       2     magic "TS" (0x54 0x53)
    2       1     version (1)
    3       1     board id (0..3: wrist_1, wrist_2, forearm, upper_arm)
    4       4     sequence number, u32, +1 per packet, wraps at 2^32
    8       4     board time, u32 microseconds since the board booted (wraps every ~71.6 min)
    12      2     battery voltage, u16 millivolts
    14      1     channel count n (1..MAX_CHANNELS)
    15      1     flags (reserved, 0)
    16      2n    raw readings, u16 each, 12-bit ADC counts (0..4095), pad order of the mount
    16+2n   4     CRC-32 (IEEE 802.3, zlib.crc32) of bytes 0 .. 16+2n-1, u32

A datagram that breaks any rule is rejected with the reason (:class:`PacketError.reason`), never guessed at.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

MAGIC = b"TS"
VERSION = 1
HEADER = struct.Struct("<2sBBIIHBB")  # magic, version, board, seq, board_us, battery_mv, n, flags
HEADER_SIZE = HEADER.size  # 16
CRC_SIZE = 4
MAX_CHANNELS = 32
ADC_MAX = 4095
MIN_SIZE = HEADER_SIZE + 2 + CRC_SIZE  # one channel
MAX_SIZE = HEADER_SIZE + 2 * MAX_CHANNELS + CRC_SIZE

#: Every reason a datagram can be dropped for (counters are keyed by these).
REASONS = ("short", "oversized", "magic", "version", "length", "crc", "unknown_board", "channel_count",
           "out_of_range")


class PacketError(ValueError):
    def __init__(self, reason: str, detail: str = ""):
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason


@dataclass(frozen=True)
class Packet:
    board: int
    seq: int
    board_us: int
    battery_mv: int
    raw: tuple[int, ...]  # n readings (ADC counts)
    flags: int = 0


def encode(p: Packet) -> bytes:
    n = len(p.raw)
    if not 1 <= n <= MAX_CHANNELS:
        raise ValueError(f"channel count must be 1..{MAX_CHANNELS}, got {n}")
    body = HEADER.pack(MAGIC, VERSION, p.board, p.seq & 0xFFFFFFFF, p.board_us & 0xFFFFFFFF, p.battery_mv,
                       n, p.flags) + struct.pack(f"<{n}H", *p.raw)
    return body + zlib.crc32(body).to_bytes(4, "little")


def parse_header(data: bytes) -> tuple[int, int, int, int, int]:
    """Validate framing and CRC; (board, seq, board_us, battery_mv, n). Channel values not decoded."""
    size = len(data)
    if size < MIN_SIZE:
        raise PacketError("short", f"{size} bytes")
    if size > MAX_SIZE:
        raise PacketError("oversized", f"{size} bytes")
    magic, version, board, seq, board_us, battery, n, _flags = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise PacketError("magic", repr(magic))
    if version != VERSION:
        raise PacketError("version", f"version {version}, this driver reads {VERSION}")
    if n == 0 or size != HEADER_SIZE + 2 * n + CRC_SIZE:
        raise PacketError("length", f"{size} bytes for {n} channels")
    if zlib.crc32(memoryview(data)[:-CRC_SIZE]) != int.from_bytes(data[-CRC_SIZE:], "little"):
        raise PacketError("crc")
    return board, seq, board_us, battery, n


def in_adc_range(data: bytes) -> bool:
    """Every reading <= 4095 (12-bit): the high byte of each u16 is at most 0x0F."""
    return max(data[HEADER_SIZE + 1:len(data) - CRC_SIZE:2]) <= ADC_MAX >> 8


def parse(data: bytes, channels: dict[int, int] | None = None) -> Packet:
    """Full validation (``channels``: board id -> expected channel count) and decoding."""
    board, seq, board_us, battery, n = parse_header(data)
    if channels is not None:
        if board not in channels:
            raise PacketError("unknown_board", f"board {board}")
        if channels[board] != n:
            raise PacketError("channel_count", f"board {board} sent {n} channels, expected {channels[board]}")
    if not in_adc_range(data):
        raise PacketError("out_of_range", f"a reading above {ADC_MAX}")
    raw = struct.unpack_from(f"<{n}H", data, HEADER_SIZE)
    return Packet(board, seq, board_us, battery, raw, data[15])
