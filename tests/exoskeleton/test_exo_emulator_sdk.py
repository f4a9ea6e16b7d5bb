"""The real dynamixel_sdk client against the emulator: the protocol-2.0 behaviour a U2D2 user relies on."""

import numpy as np
import pytest
from dynamixel_sdk import (COMM_RX_CORRUPT, COMM_RX_TIMEOUT, COMM_SUCCESS, GroupBulkRead, GroupSyncRead,
                           GroupSyncWrite, PacketHandler, PortHandler)

from exoskeleton import control_table as ct
from exoskeleton import protocol as p
from exoskeleton.emulator import ScriptedTrajectory, ServoChain, Servo


@pytest.fixture
def sdk(emulator):
    port = PortHandler(emulator.port)
    assert port.openPort() and port.setBaudRate(4_000_000)
    yield port, PacketHandler(2.0)
    port.closePort()


def test_ping_reports_the_model_of_every_servo(sdk):
    port, ph = sdk
    models = [ph.ping(port, i) for i in range(1, 9)]
    assert [m for m, r, e in models] == [ct.MODEL_XC330_M288] * 7 + [ct.MODEL_XL330_M077]
    assert all(r == COMM_SUCCESS and e == 0 for _, r, e in models)
    found, result = ph.broadcastPing(port)
    assert result == COMM_SUCCESS and sorted(found) == list(range(1, 9))
    assert ph.ping(port, 9)[1] == COMM_RX_TIMEOUT  # nobody with id 9


def test_group_sync_read_returns_the_operator_pose(sdk, emulator):
    port, ph = sdk
    angles = np.array([-1.0, -0.5, 0.0, 0.25, 0.5, 1.0, 2.0, 0.3])
    emulator.set_angles(angles)
    g = GroupSyncRead(port, ph, ct.ITEMS["present_position"].address, 4)
    for i in range(1, 9):
        assert g.addParam(i)
    assert g.txRxPacket() == COMM_SUCCESS
    ticks = np.array([ct.to_signed(g.getData(i, 132, 4), 4) for i in range(1, 9)])
    np.testing.assert_allclose((ticks - 2048) * ct.RAD_PER_TICK, angles, atol=ct.RAD_PER_TICK)


def test_bulk_read_mixes_addresses(sdk):
    port, ph = sdk
    g = GroupBulkRead(port, ph)
    assert g.addParam(1, 0, 2) and g.addParam(8, 132, 4)
    assert g.txRxPacket() == COMM_SUCCESS
    assert g.getData(1, 0, 2) == ct.MODEL_XC330_M288
    assert g.getData(8, 132, 4) == ct.rad_to_ticks(0.7)


def test_writes_of_torque_and_goal_registers_follow_the_servo_rules(sdk):
    port, ph = sdk
    assert ph.write1ByteTxRx(port, 8, 11, 5) == (COMM_SUCCESS, 0)  # operating mode (EEPROM), torque off
    assert ph.write2ByteTxRx(port, 8, 102, 300) == (COMM_SUCCESS, 0)  # goal current
    assert ph.write4ByteTxRx(port, 8, 116, 2100) == (COMM_SUCCESS, 0)  # goal position
    assert ph.write1ByteTxRx(port, 8, 64, 1) == (COMM_SUCCESS, 0)  # torque on
    assert ph.read1ByteTxRx(port, 8, 64)[0] == 1 and ph.read4ByteTxRx(port, 8, 116)[0] == 2100
    assert ph.write1ByteTxRx(port, 8, 11, 3) == (COMM_SUCCESS, p.ERR_ACCESS)  # EEPROM locked while torque on
    assert ph.write1ByteTxRx(port, 8, 64, 2) == (COMM_SUCCESS, p.ERR_DATA_RANGE)
    assert ph.write4ByteTxRx(port, 8, 132, 0) == (COMM_SUCCESS, p.ERR_ACCESS)  # present position is read-only
    assert ph.write2ByteTxRx(port, 8, 116, 5) == (COMM_SUCCESS, p.ERR_DATA_LENGTH)  # half an item
    sw = GroupSyncWrite(port, ph, 116, 4)
    for i in range(1, 4):
        assert sw.addParam(i, list((1000 + i).to_bytes(4, "little")))
    assert sw.txPacket() == COMM_SUCCESS
    assert [ph.read4ByteTxRx(port, i, 116)[0] for i in range(1, 4)] == [1001, 1002, 1003]


def test_status_return_level_and_reboot(sdk, emulator):
    port, ph = sdk
    ph.write1ByteTxRx(port, 2, 68, 0)  # level 0: only PING answered (from this write's own reply on)
    assert emulator.servo(2).get("status_return_level") == 0
    assert ph.ping(port, 2)[1] == COMM_SUCCESS
    assert ph.read1ByteTxRx(port, 2, 64)[1] == COMM_RX_TIMEOUT
    emulator.servo(2).set("status_return_level", 2)
    emulator.set_hardware_error(2, p.HW_OVERLOAD | p.HW_OVERHEATING)
    value, result, error = ph.read1ByteTxRx(port, 2, 70)
    assert (value, result) == (p.HW_OVERLOAD | p.HW_OVERHEATING, COMM_SUCCESS) and error & p.ERR_ALERT
    assert ph.write1ByteTxRx(port, 2, 64, 1) == (COMM_SUCCESS, p.ERR_ALERT | p.ERR_RESULT_FAIL)
    assert ph.reboot(port, 2) == (COMM_SUCCESS, p.ERR_ALERT)  # the reply still carries the alert
    assert ph.read1ByteTxRx(port, 2, 70) == (0, COMM_SUCCESS, 0)


def test_each_injected_fault_gives_the_sdk_error(sdk, emulator):
    port, ph = sdk
    g = GroupSyncRead(port, ph, 128, 8)
    for i in range(1, 9):
        g.addParam(i)
    emulator.inject_timeout(ids=[4], count=1)
    assert g.txRxPacket() == COMM_RX_TIMEOUT
    assert g.txRxPacket() == COMM_SUCCESS
    emulator.inject_crc_error(ids=[4], count=1)
    assert g.txRxPacket() == COMM_RX_CORRUPT
    emulator.remove_servo(4)
    assert ph.ping(port, 4)[1] == COMM_RX_TIMEOUT and g.txRxPacket() == COMM_RX_TIMEOUT
    emulator.restore_servo(4)
    assert g.txRxPacket() == COMM_SUCCESS


def test_instruction_with_a_bad_crc_gets_a_crc_error_status(sdk):
    port, ph = sdk
    packet = bytearray(p.build_packet(3, p.INST_READ, bytes([64, 0, 1, 0])))
    packet[-1] ^= 0xFF
    port.clearPort()
    port.writePort(bytes(packet))
    port.setPacketTimeout(12)
    rx, result = ph.rxPacket(port, False)
    assert result == COMM_SUCCESS and rx[4] == 3 and rx[8] == p.ERR_CRC


def test_byte_stuffing_both_ways(sdk, emulator):
    port, ph = sdk
    # A reply whose data holds FF FF FD: present current high byte FF, then velocity low bytes FF FD.
    v = -513 * ct.RAD_S_PER_VELOCITY_UNIT
    emulator.set_operator(ScriptedTrajectory(lambda t: np.full(8, 0.2 + v * t)))
    emulator.servo(1).set("present_current", -256)
    data, result, error = ph.readTxRx(port, 1, 127, 3)
    assert result == COMM_SUCCESS and data == [0xFF, 0xFF, 0xFD]
    # An instruction whose parameters hold FF FF FD (address 0xFFFF, length 0x00FD): an access error.
    # (SDK 4.1 sends it unstuffed; the emulator reads stuffed and unstuffed bodies like removeStuffing.)
    assert ph.readTxRx(port, 1, 0xFFFF, 0xFD)[1:] == (COMM_SUCCESS, p.ERR_ACCESS)


def test_stuffing_round_trips_random_bodies():
    rng = np.random.default_rng(0)
    for _ in range(2000):
        body = bytes(rng.choice([0xFF, 0xFD, 0x00, 0x55], size=rng.integers(1, 40)).tolist())
        wire = p.stuff(body)
        assert p.unstuff(wire) == body
        headers = [i for i in range(len(wire) - 2) if wire[i:i + 3] == b"\xff\xff\xfd"]
        assert all(wire[i + 3:i + 4] == b"\xfd" for i in headers)  # no header pattern survives unstuffed


def test_chain_resynchronises_after_garbage():
    chain = ServoChain([Servo(1, ct.MODEL_XC330_M288)])
    ping = p.build_packet(1, p.INST_PING)
    replies = chain.feed(b"\x00\xff\xff\xfd\x00\x01\xff\xff" + ping[:5])
    replies += chain.feed(ping[5:])
    assert len(replies) == 1 and replies[0].packet == p.build_status(1, 0, bytes([0xD8, 0x04, 52]))


def test_replies_take_their_wire_time_at_the_servos_baud_rate(sdk, emulator):
    import time

    from exoskeleton.bench import sync_read_wire_ms

    port, ph = sdk
    g = GroupSyncRead(port, ph, 128, 8)
    for i in range(1, 9):
        g.addParam(i)
        emulator.servo(i).set("return_delay_time", 0)
        emulator.servo(i).set("baud_rate", 3)  # 1 Mbps: 8 replies + the instruction take 1.74 ms
    t0 = time.perf_counter()
    assert g.txRxPacket() == COMM_SUCCESS
    assert (time.perf_counter() - t0) * 1e3 >= sync_read_wire_ms(8, 1_000_000)
