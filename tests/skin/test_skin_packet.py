"""The UDP packet format: round trip, every rejection reason, and 100,000 random/mutated datagrams."""

import numpy as np
import pytest

from tactic_data.skin import packet as pk
from tactic_data.skin.checks import fuzz
from tactic_data.skin.fuzz import KINDS, mutate

GOOD = pk.Packet(board=2, seq=0xFFFFFFFF, board_us=123456789, battery_mv=3987, raw=(0, 1, 2048, 4095, 7, 300))


def test_round_trip_and_byte_layout():
    data = pk.encode(GOOD)
    assert len(data) == 16 + 2 * 6 + 4
    assert data[:4] == b"TS\x01\x02" and data[4:8] == b"\xff\xff\xff\xff" and data[14] == 6
    assert data[16:18] == b"\x00\x00" and data[22:24] == b"\xff\x0f"  # raw[3] = 4095, little-endian
    assert pk.parse(data, {2: 6}) == GOOD


@pytest.mark.parametrize("data, reason", [
    (b"", "short"),
    (pk.encode(GOOD)[:19], "short"),
    (pk.encode(GOOD) + bytes(60), "oversized"),
    (b"XX" + pk.encode(GOOD)[2:], "magic"),
    (pk.encode(GOOD)[:-1] + bytes([pk.encode(GOOD)[-1] ^ 1]), "crc"),
    (pk.encode(GOOD) + b"\x00\x00", "length"),
])
def test_framing_errors_name_their_reason(data, reason):
    with pytest.raises(pk.PacketError) as err:
        pk.parse(data, {2: 6})
    assert err.value.reason == reason


@pytest.mark.parametrize("kind, reason", [("version", "version"), ("board", "unknown_board"),
                                          ("count", "channel_count"), ("adc", "out_of_range"), ("magic", "magic")])
def test_semantic_errors_with_a_valid_crc_are_rejected(kind, reason):
    rng = np.random.default_rng(1)
    for _ in range(50):
        with pytest.raises(pk.PacketError) as err:
            pk.parse(mutate(pk.encode(GOOD), kind, rng), {0: 5, 1: 5, 2: 6, 3: 6})
        assert err.value.reason == reason


def test_mutations_never_parse_as_a_different_packet():
    rng = np.random.default_rng(2)
    valid = pk.encode(GOOD)
    for kind in KINDS:
        if kind == "foreign":  # valid bytes: caught by the driver's source check, not the parser
            continue
        for _ in range(300):
            with pytest.raises(pk.PacketError):
                pk.parse(mutate(valid, kind, rng), {0: 5, 1: 5, 2: 6, 3: 6})


def test_100k_random_and_mutated_datagrams_cause_no_crash_and_no_wrong_reading():
    out = fuzz(count=100_000, seed=3)
    assert out["accepted_invalid"] == 0 and out["dropped"] == 100_000
    assert out["wrong_frames"] == 0 and out["frames_compared"] > 200
    assert out["valid_received"] == out["valid_sent"]
    assert set(out["dropped_by_reason"]) >= {"crc", "short", "source_mismatch", "unknown_board", "out_of_range"}
