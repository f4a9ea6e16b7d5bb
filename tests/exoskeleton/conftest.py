import pytest

from exoskeleton.emulator import DynamixelEmulator


@pytest.fixture
def emulator():
    """The 8 servos on a pty, served in-process (factory Return Delay Time 250 x 2 us)."""
    with DynamixelEmulator() as emu:
        emu.set_angles([0.1 * k for k in range(8)])
        yield emu
