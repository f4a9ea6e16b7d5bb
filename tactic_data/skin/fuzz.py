"""Random and mutated datagrams for robustness checks of the skin driver (used by tests and `tactic bench skin`).

Every datagram produced here is invalid by construction (or comes from the wrong source address), so a
correct driver drops all of them and its readings equal those of the clean stream.
"""

from __future__ import annotations

import struct
import zlib
from typing import Iterator

import numpy as np

from tactic_data.skin import packet as pk

KINDS = ("random", "bitflip", "truncate", "extend", "version", "board", "count", "adc", "magic", "foreign")


def _recrc(body: bytes) -> bytes:
    return body + zlib.crc32(body).to_bytes(4, "little")


def mutate(valid: bytes, kind: str, rng: np.random.Generator, n_boards: int = 4) -> bytes:
    """One invalid datagram derived from the valid packet ``valid``."""
    body = bytearray(valid[:-pk.CRC_SIZE])
    if kind == "random":
        return rng.integers(0, 256, int(rng.integers(0, 200)), dtype=np.uint8).tobytes()
    if kind == "bitflip":
        out = bytearray(valid)
        for bit in rng.choice(8 * len(out), size=int(rng.integers(1, 9)), replace=False):
            out[bit // 8] ^= 1 << (bit % 8)
        return bytes(out)
    if kind == "truncate":
        return valid[:int(rng.integers(0, len(valid)))]
    if kind == "extend":
        return valid + rng.integers(0, 256, int(rng.integers(1, 80)), dtype=np.uint8).tobytes()
    if kind == "version":
        body[2] = int(rng.choice([v for v in range(256) if v != pk.VERSION]))
        return _recrc(bytes(body))
    if kind == "board":
        body[3] = int(rng.integers(n_boards, 256))
        return _recrc(bytes(body))
    if kind == "count":  # channel count and payload consistent with each other, wrong for the board
        n = body[14]
        m = int(rng.choice([k for k in range(1, pk.MAX_CHANNELS + 1) if k != n]))
        payload = struct.pack(f"<{m}H", *rng.integers(0, pk.ADC_MAX + 1, m).tolist())
        return _recrc(bytes(body[:14]) + bytes([m, body[15]]) + payload)
    if kind == "adc":  # a reading above the 12-bit range
        n = body[14]
        k = int(rng.integers(0, n))
        struct.pack_into("<H", body, pk.HEADER_SIZE + 2 * k, int(rng.integers(pk.ADC_MAX + 1, 65536)))
        return _recrc(bytes(body))
    if kind == "magic":
        body[0] ^= 0xFF
        return _recrc(bytes(body))
    if kind == "foreign":  # a valid packet; the caller sends it from an address not bound to the board
        return valid
    raise ValueError(f"unknown mutation {kind!r} (known: {KINDS})")


def fuzz_stream(valid: list[bytes], count: int, seed: int = 0) -> Iterator[tuple[str, bytes]]:
    """``count`` (kind, datagram) pairs, each derived from a random packet of ``valid``."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        kind = KINDS[int(rng.integers(0, len(KINDS)))]
        d = mutate(valid[int(rng.integers(0, len(valid)))], kind, rng)
        yield kind, d
