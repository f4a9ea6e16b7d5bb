"""The emulator in its own process (``python -m exoskeleton.emulator``), driven over its stdin.

A separate process keeps the emulator off the client's GIL, like real servos on a real bus::

    with EmulatorProcess(angles=[0.0] * 8) as emu:
        bus = ExoBus(ExoBusConfig(port=emu.port))
        emu.command({"angles": [...]})
        emu.command({"fault": "timeout", "ids": [3], "count": 2})
"""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Sequence


class EmulatorProcess:
    def __init__(self, ids: Sequence[int] | None = None, angles: Sequence[float] | None = None,
                 return_delay_time: int | None = None, extra_args: Sequence[str] = ()):
        self.args = [sys.executable, "-m", "exoskeleton.emulator"]
        if ids is not None:
            self.args += ["--ids", *map(str, ids)]
        if angles is not None:
            self.args += ["--angles", *map(str, angles)]
        if return_delay_time is not None:
            self.args += ["--return-delay", str(return_delay_time)]
        self.args += list(extra_args)
        self.proc: subprocess.Popen | None = None
        self.port = ""

    def start(self) -> "EmulatorProcess":
        self.proc = subprocess.Popen(self.args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        assert self.proc.stdout is not None
        self.port = self.proc.stdout.readline().strip()
        if not self.port.startswith("/dev/"):
            self.stop()
            raise RuntimeError(f"emulator did not print a device path (got {self.port!r})")
        return self

    def command(self, cmd: dict) -> dict:
        """Send one command and wait for its acknowledgement."""
        assert self.proc is not None and self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(json.dumps(cmd) + "\n")
        self.proc.stdin.flush()
        reply = json.loads(self.proc.stdout.readline())
        if not reply.get("ok"):
            raise ValueError(f"emulator refused {cmd}: {reply.get('error')}")
        return reply

    def stop(self) -> None:
        if self.proc is None:
            return
        if self.proc.stdin:
            self.proc.stdin.close()  # end of stdin ends the emulator
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.terminate()
            self.proc.wait(timeout=5)
        if self.proc.stdout:
            self.proc.stdout.close()
        self.proc = None

    def __enter__(self) -> "EmulatorProcess":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
