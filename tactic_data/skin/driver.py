"""The tactile-skin driver: UDP packets of 4 boards in, 22 calibrated forces with per-pad status out at 100 Hz.

Per board: sequence tracking (gaps, reordering, duplicates, restarts), a raw history for taring and the
inactive-channel check, and a median + low-pass filter. Every publish tick (:meth:`SkinDriver.publish`)
filters the new samples, applies the tare and the linear calibration, and sets the watchdog flags.
Bad datagrams are dropped and counted by reason, never decoded.

    with SkinDriver(cfg.driver, calibration) as drv:      # binds cfg.bind_host:cfg.bind_port
        frames = drv.drain()                            # SkinFrames since the last call (100 Hz)
        drv.state()                                     # counters, tare, watchdog, CPU use

A pad with no valid reading (board disconnected, channel inactive, nothing received yet) publishes NaN
with its status flag set — never zero or an old value presented as new.
"""

from __future__ import annotations

import logging
import math
import socket
import threading
import struct
import time
import zlib
from collections import deque
from dataclasses import dataclass, field
from enum import IntFlag
from typing import Callable

import numpy as np

from tactic_data.realtime import realtime_thread
from tactic_data.skin import packet as pk
from tactic_data.skin.calibration import SkinCalibration
from tactic_data.skin.config import SkinDriverConfig
from tactic_data.skin.filters import MedianLowPass
from tactic_data.skin.layout import BOARDS, N_PADS, Board

log = logging.getLogger(__name__)

_WRAP = 1 << 32
_PREFIX = pk.MAGIC + bytes([pk.VERSION])
_CRC32_RESIDUE = 0x2144DF1C  # zlib.crc32(m + zlib.crc32(m).to_bytes(4, "little")) for every m
_ADC_HIGH_MAX = pk.ADC_MAX >> 8  # high byte of a 12-bit reading
_FAST_HEADER = struct.Struct("<4sIIH")  # magic+version+board, seq, board_us, battery_mv
_RESTART_BEHIND = 100_000  # a sequence this far behind the newest means the board restarted


class PadStatus(IntFlag):
    """Per-pad status bits of a published frame (0 = OK)."""

    OK = 0
    UNTARED = 1  # no accepted tare yet: the calibration's intercept is used
    DISCONNECTED = 2  # no packet from the board within board_timeout_s (or never)
    PACKET_LOSS = 4  # sequence gaps not filled within the reorder window (recently)
    LOW_BATTERY = 8  # board battery below low_battery_mv
    INACTIVE = 16  # channel reading exactly the same value (stuck, or clipped at 0 / 4095) for inactive_window samples
    REORDERED = 32  # packets arrived out of order (recently)
    DUPLICATE = 64  # duplicate packets arrived (recently)
    CORRUPT = 128  # undecodable datagrams came from the board's address (recently)


INVALID = PadStatus.DISCONNECTED | PadStatus.INACTIVE  # pads with these publish NaN
_INVALID = int(INVALID)
_DISCONNECTED, _LOW_BATTERY, _UNTARED, _INACTIVE = (int(PadStatus.DISCONNECTED), int(PadStatus.LOW_BATTERY),
                                                   int(PadStatus.UNTARED), int(PadStatus.INACTIVE))


@dataclass
class SkinFrame:
    t_ns: int  # publish time on the driver's clock
    seq: int  # publish counter
    forces: np.ndarray  # (22,) N, taxel order; NaN where the pad has no valid reading
    status: np.ndarray  # (22,) uint16 PadStatus bits
    raw: np.ndarray  # (22,) filtered raw readings (ADC counts), NaN where none
    board_age_ms: np.ndarray  # (4,) time since each board's newest packet (inf: never heard)
    board_time_us: np.ndarray  # (4,) board clock of each board's newest filtered sample (-1: none)


@dataclass
class BoardCounters:
    received: int = 0  # valid packets accepted (including late ones)
    used: int = 0  # packets fed to the filters
    lost: int = 0  # sequence numbers never received within the reorder window (net of late arrivals)
    reordered: int = 0  # packets that filled a gap within the reorder window
    late: int = 0  # packets that arrived after their slot was counted lost or already filtered
    duplicates: int = 0  # packets with an already received sequence number
    restarts: int = 0  # sequence restarted (board reboot)
    dropped: dict = field(default_factory=dict)  # reason -> undecodable datagrams from this board's address
    battery_mv: int = 0  # newest battery reading
    tared: bool = False


@dataclass
class TareResult:
    accepted: bool
    offsets: np.ndarray  # (22,) raw counts used as the no-contact offset (NaN where refused)
    std: np.ndarray  # (22,) std of each channel over the window
    reason: str = ""


@dataclass
class DriverState:
    boards: dict[int, BoardCounters]
    dropped: dict[str, int]  # reason -> all dropped datagrams (attributable or not)
    published: int  # frames published
    overruns: int  # publish ticks that started more than one period late
    cpu_s: float  # CPU time used by the driver thread
    wall_s: float  # time the driver thread has run
    address: tuple[str, int]


class _Board:
    """One board's sequence tracking and history. Its filter / inactive-watch state are views (columns
    ``sl``) of the driver's channel-ordered arrays, so a tick can filter all boards in one pass."""

    def __init__(self, board: Board, cfg: SkinDriverConfig, sl: slice, tail: np.ndarray, y: np.ndarray,
                 unchanged: np.ndarray, prev: np.ndarray):
        self.board = board
        self.sl = sl  # this board's columns in the driver's channel order
        self.n = board.channels
        self.size = pk.HEADER_SIZE + 2 * board.channels + pk.CRC_SIZE  # bytes of its datagrams
        self.c = BoardCounters()
        self.pending: list[tuple[int, int, int, bytes]] = []  # (seq, board_us, recv_ns, payload)
        self.highest: int | None = None
        self.missing: dict[int, int] = {}  # seq -> when the gap was seen (ns)
        self.expired: deque[int] = deque(maxlen=4096)
        self.last_used: int | None = None
        self.last_recv_ns: int | None = None
        self.board_us = -1
        self.addr = None
        self.filter = MedianLowPass(board.channels, cfg.median_window, cfg.lowpass_hz, cfg.sample_hz,
                                    tail=tail[:, sl], y=y[sl])
        self.window_n = int(cfg.tare_window_s * cfg.sample_hz)
        self.history: deque[np.ndarray] = deque()  # recent raw batches, >= window_n samples in all
        self.history_n = 0
        self.count = 0  # raw samples ever filtered
        self.tare: np.ndarray | None = None
        self.flag_until: dict[int, int] = {}  # transient PadStatus bit -> raised until (ns)
        self.unchanged = unchanged[sl]  # samples each channel has stayed constant / at a rail (view)
        self.prev_row = prev[sl]  # newest raw reading (view; valid once count > 0)
        self.out_of_order = False  # a packet arrived behind the newest since the last publish

    def flag(self, f: PadStatus, until_ns: int) -> None:
        f = int(f)
        if until_ns > self.flag_until.get(f, 0):
            self.flag_until[f] = until_ns


class SkinDriver:
    def __init__(self, cfg: SkinDriverConfig, calibration: SkinCalibration | None = None,
                 clock: Callable[[], int] = time.monotonic_ns, boards: tuple[Board, ...] = BOARDS):
        if calibration is None:
            if not cfg.calibration:
                raise ValueError("SkinDriver needs a calibration: set skin.driver.calibration to the JSON of "
                                 "`tactic skin-calibrate`, or pass a SkinCalibration")
            calibration = SkinCalibration.load(cfg.calibration)
        if cfg.publish_hz <= 0 or cfg.median_window < 1:
            raise ValueError("publish_hz must be > 0 and median_window >= 1")
        self.cfg, self.calibration, self.clock = cfg, calibration, clock
        # Channel order: board after board, each in its channel order; ``_ch_pads[c]`` is channel c's pad.
        self._ch_pads = np.array([p for b in boards for p in b.pads])
        if sorted(self._ch_pads.tolist()) != list(range(N_PADS)):
            raise ValueError(f"the boards must carry pads 0..{N_PADS - 1} once each, got {self._ch_pads.tolist()}")
        self._pad_order = bool(np.all(self._ch_pads == np.arange(N_PADS)))  # channel order is pad order
        w = cfg.median_window
        self._tail, self._y = np.zeros((w - 1, N_PADS)), np.zeros(N_PADS)  # filter state, channel order
        self._unchanged, self._prev = np.zeros(N_PADS, np.int64), np.zeros(N_PADS)
        self._tare = np.full(N_PADS, np.nan)  # accepted tare offsets, channel order (NaN: untared)
        self._filter = MedianLowPass(N_PADS, w, cfg.lowpass_hz, cfg.sample_hz, tail=self._tail, y=self._y)
        self._all_started = False  # every board has filtered a sample: ticks may take the one-pass path
        self._cal_ch: tuple[SkinCalibration, np.ndarray, np.ndarray] | None = None
        offsets = np.cumsum([0] + [b.channels for b in boards])
        self.boards = {b.board_id: _Board(b, cfg, slice(int(lo), int(hi)), self._tail, self._y, self._unchanged,
                                          self._prev) for b, lo, hi in zip(boards, offsets[:-1], offsets[1:])}
        self._board_list = list(self.boards.values())
        self.channels = {b.board_id: b.channels for b in boards}
        self.dropped: dict[str, int] = {}
        self.published = 0
        self.overruns = 0
        self._addr_board: dict = {}
        self._frames: deque[SkinFrame] = deque(maxlen=cfg.history)
        self._latest: SkinFrame | None = None
        self._subscribers: list[Callable[[SkinFrame], None]] = []
        # per publish tick: (publish ns, [(recv ns, board us) of the packets it used]); ~200 s at 100 Hz
        self._latency: deque[tuple[int, list]] = deque(maxlen=20_000)
        self._lock = threading.Lock()  # guards frames/latest/counters snapshots
        self._tare_request: tuple[threading.Event, list] | None = None
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._cpu_ns = 0
        self._wall_ns = 0
        self.realtime = False  # the thread got SCHED_FIFO (cfg.realtime_priority > 0 and permitted)
        self.address: tuple[str, int] = (cfg.bind_host, cfg.bind_port)
        self._hold_ns = int(cfg.flag_hold_s * 1e9)
        self._timeout_ns = int(cfg.board_timeout_s * 1e9)

    # -- lifecycle ------------------------------------------------------------------------------------------
    def start(self) -> "SkinDriver":
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.cfg.socket_buffer_bytes)
        try:
            sock.bind((self.cfg.bind_host, self.cfg.bind_port))
        except OSError as exc:
            sock.close()
            raise OSError(f"skin driver cannot bind {self.cfg.bind_host}:{self.cfg.bind_port}: {exc}") from exc
        sock.setblocking(False)
        self._sock = sock
        self.address = sock.getsockname()
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="skin-driver", daemon=True)
        self._thread.start()
        log.info("skin driver listening on %s:%d", *self.address)
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        log.info("skin driver stopped: %s", self._summary())

    def __enter__(self) -> "SkinDriver":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- outputs ---------------------------------------------------------------------------------------------
    def subscribe(self, fn: Callable[[SkinFrame], None]) -> None:
        """Call ``fn(frame)`` on every publish (in the driver thread: keep it short)."""
        self._subscribers.append(fn)

    def latest(self) -> SkinFrame | None:
        with self._lock:
            return self._latest

    def drain(self) -> list[SkinFrame]:
        with self._lock:
            out = list(self._frames)
            self._frames.clear()
        return out

    def state(self) -> DriverState:
        with self._lock:
            boards = {k: BoardCounters(**{**vars(b.c), "dropped": dict(b.c.dropped)}) for k, b in self.boards.items()}
            return DriverState(boards, dict(self.dropped), self.published, self.overruns, self._cpu_ns / 1e9,
                               self._wall_ns / 1e9, self.address)

    def _latency_table(self) -> np.ndarray:
        with self._lock:
            ticks = list(self._latency)
        rows = [(now, recv, us) for now, lat in ticks for recv, us in lat]
        return np.array(rows, dtype=np.int64).reshape(-1, 3)

    def latency_ms(self) -> np.ndarray:
        """Receive-to-publish latency of the packets used in the last ~200 s of ticks, ms."""
        t = self._latency_table()
        return (t[:, 0] - t[:, 1]) / 1e6

    def board_clock_latency_ms(self) -> np.ndarray:
        """Board timestamp to publish, ms, of the same packets: end-to-end when the board clock is this
        host's monotonic clock (the emulator's is); offset by the clock difference on real boards."""
        t = self._latency_table()
        return ((t[:, 0] // 1000 - t[:, 2]) % _WRAP) / 1e3

    def tare(self, timeout_s: float = 1.0, now_ns: int | None = None) -> TareResult:
        """Tare every board now (all or nothing). With the thread running this is a request answered at
        the next publish tick; driven by hand (ingest/publish), ``now_ns`` is the current time."""
        if self._thread is None:
            return self._tare_all(self.clock() if now_ns is None else now_ns)
        done, box = threading.Event(), []
        self._tare_request = (done, box)
        if not done.wait(timeout_s):
            self._tare_request = None
            raise TimeoutError("skin driver did not answer the tare request")
        return box[0]

    # -- input ---------------------------------------------------------------------------------------------
    def ingest(self, data: bytes, addr, recv_ns: int) -> bool:
        """One datagram. True if it was a valid packet (accepted, duplicate or late); False if dropped."""
        # Fast path for the usual datagram: a known board, its exact size and channel count, "TS" v1,
        # CRC good (the CRC-32 over the packet including its stored CRC is the constant residue iff the
        # stored CRC is right), readings <= 4095, from the board's bound address. Anything else takes
        # the full checks below, which name the reason it is dropped for.
        b = self.boards.get(data[3]) if len(data) > 15 else None
        if (b is not None and len(data) == b.size and data[14] == b.n and data[:3] == _PREFIX and addr == b.addr
                and zlib.crc32(data) == _CRC32_RESIDUE and max(data[17:-4:2]) <= _ADC_HIGH_MAX):
            _, seq, board_us, battery = _FAST_HEADER.unpack_from(data)
            self._sequence(b, seq, board_us, recv_ns, data, battery)
            return True
        try:
            board_id, seq, board_us, battery, n = pk.parse_header(data)
            if board_id not in self.boards:
                raise pk.PacketError("unknown_board", f"board {board_id}")
            if self.channels[board_id] != n:
                raise pk.PacketError("channel_count", f"{n} channels from board {board_id}")
            if not pk.in_adc_range(data):
                raise pk.PacketError("out_of_range")
            b = self.boards[board_id]
            if b.addr is not None and addr != b.addr:
                stale = b.last_recv_ns is None or recv_ns - b.last_recv_ns > self._timeout_ns
                if not stale:
                    raise pk.PacketError("source_mismatch", f"board {board_id} from {addr}, bound to {b.addr}")
        except pk.PacketError as exc:
            self._drop(exc.reason, addr, recv_ns)
            return False
        if b.addr != addr:
            if b.addr is not None:
                self._addr_board.pop(b.addr, None)
            b.addr = addr
            self._addr_board[addr] = board_id
        self._sequence(b, seq, board_us, recv_ns, data, battery)
        return True

    def _drop(self, reason: str, addr, recv_ns: int) -> None:
        self.dropped[reason] = self.dropped.get(reason, 0) + 1
        board_id = self._addr_board.get(addr)
        if board_id is not None:
            b = self.boards[board_id]
            b.c.dropped[reason] = b.c.dropped.get(reason, 0) + 1
            b.flag(PadStatus.CORRUPT, recv_ns + self._hold_ns)

    def _sequence(self, b: _Board, seq: int, board_us: int, recv_ns: int, data: bytes, battery: int) -> None:
        c = b.c
        c.battery_mv = battery
        b.last_recv_ns = recv_ns
        if b.highest is None or seq == (b.highest + 1) & 0xFFFFFFFF:  # first, or the next in order (usual)
            b.highest = seq
        else:
            d = (seq - b.highest) % _WRAP
            if d == 0:
                return self._duplicate(b, recv_ns)
            if d < _WRAP // 2:  # ahead
                for k in range(1, min(d, 8192)):  # the gap (a huge one is counted without tracking each seq)
                    b.missing[(b.highest + k) % _WRAP] = recv_ns
                c.lost += max(0, d - 8192)
                b.highest = seq
            elif seq in b.missing:  # fills a gap: reordered
                del b.missing[seq]
                b.out_of_order = True
                c.reordered += 1
                b.flag(PadStatus.REORDERED, recv_ns + self._hold_ns)
            elif seq in b.expired:  # its gap was already counted lost
                b.expired.remove(seq)
                c.lost -= 1
                c.late += 1
                c.received += 1
                b.flag(PadStatus.REORDERED, recv_ns + self._hold_ns)
                return
            elif _WRAP - d > _RESTART_BEHIND:
                b.out_of_order = True
                c.restarts += 1
                b.highest, b.last_used = seq, None
                b.missing.clear()
            else:
                return self._duplicate(b, recv_ns)
        c.received += 1
        b.pending.append((seq, board_us, recv_ns, data[pk.HEADER_SIZE:-pk.CRC_SIZE]))

    def _duplicate(self, b: _Board, recv_ns: int) -> None:
        b.c.duplicates += 1
        b.flag(PadStatus.DUPLICATE, recv_ns + self._hold_ns)

    # -- publish ---------------------------------------------------------------------------------------------
    def publish(self, now_ns: int) -> SkinFrame:
        """Filter what arrived since the last tick, run the watchdogs, and publish one frame."""
        boards = self._board_list
        lat: list[tuple[int, int]] = []
        fresh = [self._take_fresh(b) for b in boards]
        n = len(fresh[0])
        if n and self._all_started and all(len(f) == n for f in fresh):
            # the usual tick: every board sent the same number of packets -> one pass over all channels
            raw = np.frombuffer(b"".join([it[3] for row in zip(*fresh) for it in row]),
                                dtype="<u2").reshape(n, N_PADS).astype(float)
            self._filter(raw)
            self._watch_inactive(self._unchanged, self._prev, raw, first=False)
            for b, f in zip(boards, fresh):
                self._account(b, f, raw[:, b.sl], lat)
        else:
            for b, f in zip(boards, fresh):
                if f:
                    raw = np.frombuffer(b"".join([it[3] for it in f]), dtype="<u2").reshape(len(f), -1).astype(float)
                    b.filter(raw)
                    self._watch_inactive(b.unchanged, b.prev_row, raw, first=b.count == 0)
                    self._account(b, f, raw, lat)
            if not self._all_started and all(b.count for b in boards):
                self._all_started = self._filter.started = True
        status = np.zeros(N_PADS, np.uint16)  # channel order until the end
        age = np.full(len(boards), np.inf)
        board_us = np.full(len(boards), -1, np.int64)
        raw_out = self._y.copy()
        for k, b in enumerate(boards):
            self._expire_gaps(b, now_ns)
            if self.cfg.auto_tare and b.tare is None and self.published % 10 == 0:  # tries at 10 Hz
                self._tare_board(b, now_ns)
            status[b.sl] = self._board_flags(b, now_ns)
            if b.last_recv_ns is not None:
                age[k] = (now_ns - b.last_recv_ns) / 1e6
            board_us[k] = b.board_us
            if not b.count:
                raw_out[b.sl] = np.nan
        status[self._unchanged >= self.cfg.inactive_window] |= _INACTIVE
        gain, intercept = self._calibration_channels()
        tare = self._tare
        forces = np.where(np.isnan(tare), gain * raw_out + intercept, gain * (raw_out - tare))
        invalid = (status & _INVALID) != 0
        forces[invalid] = np.nan
        raw_out[invalid] = np.nan
        if not self._pad_order:  # channel order -> pad order
            forces, status, raw_out = (self._to_pads(a) for a in (forces, status, raw_out))
        if self._tare_request is not None:
            done, box = self._tare_request
            self._tare_request = None
            box.append(self._tare_all(now_ns))
            done.set()
        frame = SkinFrame(now_ns, self.published, forces, status, raw_out, age, board_us)
        with self._lock:
            self.published += 1
            self._latest = frame
            self._frames.append(frame)
            if lat:
                self._latency.append((now_ns, lat))
        for fn in self._subscribers:
            fn(frame)
        return frame

    def _to_pads(self, a: np.ndarray) -> np.ndarray:
        out = np.empty_like(a)
        out[self._ch_pads] = a
        return out

    def _calibration_channels(self) -> tuple[np.ndarray, np.ndarray]:
        """The calibration's gain and intercept in channel order (recomputed if the calibration is replaced)."""
        cal = self.calibration
        if self._cal_ch is None or self._cal_ch[0] is not cal:
            self._cal_ch = (cal, np.asarray(cal.gain, float)[self._ch_pads], np.asarray(cal.intercept, float)[self._ch_pads])
        return self._cal_ch[1], self._cal_ch[2]

    def _take_fresh(self, b: _Board) -> list:
        """The packets received since the last tick, in sequence order (older than one filtered: late)."""
        if not b.pending:
            return []
        fresh = b.pending
        b.pending = []
        if b.out_of_order:  # only then can a packet be older than one already filtered, or out of place
            b.out_of_order = False
            base = b.last_used if b.last_used is not None else min(it[0] for it in fresh) - 1
            kept = [it for it in fresh if b.last_used is None or (it[0] - base) % _WRAP < _WRAP // 2]
            b.c.late += len(fresh) - len(kept)  # older than a sample already filtered: its moment has passed
            fresh = sorted(kept, key=lambda it: (it[0] - base) % _WRAP)
        return fresh

    @staticmethod
    def _watch_inactive(unchanged: np.ndarray, prev: np.ndarray, raw: np.ndarray, first: bool) -> None:
        """Inactive-channel watch, in place: length of each channel's run of identical readings (a stuck ADC
        input, or one clipped at 0 / 4095, repeats exactly; a live FSR channel always has some noise)."""
        last, m = raw[-1], raw.shape[0]
        differs = raw != last  # (M, C)
        since = np.argmax(differs[::-1], axis=0)  # readings after the newest one that differs
        constant = ~differs.any(axis=0)
        run = m if first else np.where(prev == last, unchanged + m, m)  # a constant batch continues the run
        unchanged[...] = np.where(constant, run, since)  # only if it equals the previous reading
        prev[...] = last

    @staticmethod
    def _account(b: _Board, fresh: list, raw: np.ndarray, lat: list) -> None:
        b.history.append(raw)
        m = raw.shape[0]
        b.history_n += m
        b.count += m
        while b.history_n - b.history[0].shape[0] >= b.window_n:
            b.history_n -= b.history.popleft().shape[0]
        b.last_used, b.board_us = fresh[-1][0], fresh[-1][1]
        b.c.used += m
        lat.extend([(it[2], it[1]) for it in fresh])

    def _expire_gaps(self, b: _Board, now_ns: int) -> None:
        if not b.missing:
            return
        horizon = now_ns - self.cfg.reorder_window_s * 1e9
        gone = [s for s, t in b.missing.items() if t < horizon]
        for s in gone:
            del b.missing[s]
            b.expired.append(s)
        if gone:
            b.c.lost += len(gone)
            b.flag(PadStatus.PACKET_LOSS, now_ns + self._hold_ns)

    def _board_flags(self, b: _Board, now_ns: int) -> int:
        common = 0  # plain ints: IntFlag arithmetic is slow in this per-tick path
        if b.last_recv_ns is None or now_ns - b.last_recv_ns > self._timeout_ns:
            common |= _DISCONNECTED
        if b.c.battery_mv and b.c.battery_mv < self.cfg.low_battery_mv:
            common |= _LOW_BATTERY
        if b.tare is None:
            common |= _UNTARED
        for f, until in b.flag_until.items():
            if until > now_ns:
                common |= f
        return common  # INACTIVE is per channel: publish() adds it

    # -- tare ------------------------------------------------------------------------------------------------
    def _window(self, b: _Board, now_ns: int) -> tuple[np.ndarray | None, str]:
        n = int(self.cfg.tare_window_s * self.cfg.sample_hz)
        if b.last_recv_ns is None or now_ns - b.last_recv_ns > self.cfg.board_timeout_s * 1e9:
            return None, f"board {b.board.board_id} disconnected"
        if b.history_n < n:
            return None, f"board {b.board.board_id}: {b.history_n}/{n} samples in the window"
        return np.concatenate(b.history)[-n:], ""

    def _tare_board(self, b: _Board, now_ns: int) -> bool:
        w, _ = self._window(b, now_ns)
        if w is None or np.any(w.std(axis=0) > self.cfg.tare_max_std):
            return False
        self._set_tare(b, w.mean(axis=0))
        log.info("skin board %d tared", b.board.board_id)
        return True

    def _set_tare(self, b: _Board, offsets: np.ndarray) -> None:
        b.tare, b.c.tared = offsets, True
        self._tare[b.sl] = offsets

    def _tare_all(self, now_ns: int) -> TareResult:
        offsets, stds, problems, windows = np.full(N_PADS, np.nan), np.full(N_PADS, np.nan), [], {}
        for b in self.boards.values():
            w, why = self._window(b, now_ns)
            if w is None:
                problems.append(why)
                continue
            pads = list(b.board.pads)
            stds[pads] = w.std(axis=0)
            offsets[pads] = w.mean(axis=0)
            unstable = [pads[i] for i in np.flatnonzero(stds[pads] > self.cfg.tare_max_std)]
            if unstable:
                problems.append(f"pads {unstable} unstable (std > {self.cfg.tare_max_std} counts)")
            windows[b.board.board_id] = w
        if problems:
            log.warning("skin tare refused: %s", "; ".join(problems))
            return TareResult(False, offsets, stds, "; ".join(problems))
        for b in self.boards.values():
            self._set_tare(b, windows[b.board.board_id].mean(axis=0))
        log.info("skin tared (max std %.2f counts)", float(np.nanmax(stds)))
        return TareResult(True, offsets, stds)

    # -- the thread --------------------------------------------------------------------------------------------
    def _loop(self) -> None:
        """Sleep to the next publish tick (or poll interval), drain the socket, publish on schedule.

        Waking per datagram would cost more CPU than the packets themselves (3200/s); the socket
        buffer holds a tick's worth of packets easily. With ``poll_interval_s = 0`` a packet's receive
        time is when its tick drained it, so the honest end-to-end figure is the board-clock latency
        (:meth:`board_clock_latency_ms`).
        """
        sock, period = self._sock, int(1e9 / self.cfg.publish_hz)
        poll = self.cfg.poll_interval_s if self.cfg.poll_interval_s > 0 else math.inf
        # SCHED_FIFO for this thread only; a hardware driver's usual setting
        self.realtime = realtime_thread(self.cfg.realtime_priority, "skin driver") is not None
        cpu0, wall0 = time.thread_time_ns(), time.monotonic_ns()
        next_pub = time.monotonic_ns() + period
        next_log = next_pub + int(self.cfg.log_interval_s * 1e9)
        while not self._stop.is_set():
            now = time.monotonic_ns()
            if now < next_pub:
                time.sleep(min(poll, (next_pub - now) / 1e9))
            while True:  # drain what is queued
                try:
                    data, addr = sock.recvfrom(2048)
                except BlockingIOError:
                    break
                except OSError:
                    return
                self.ingest(data, addr, self.clock())
            now = time.monotonic_ns()
            if now >= next_pub:
                self.publish(self.clock())
                next_pub += period
                if now - next_pub > period:
                    self.overruns += 1  # late by more than a period (the next ticks catch up)
                    if now - next_pub > 10 * period:
                        next_pub = now + period  # stalled > 100 ms: resynchronise instead of a burst
                self._cpu_ns, self._wall_ns = time.thread_time_ns() - cpu0, time.monotonic_ns() - wall0
                if self.cfg.log_interval_s > 0 and now >= next_log:
                    next_log = now + int(self.cfg.log_interval_s * 1e9)
                    log.info("skin driver: %s", self._summary())

    def _summary(self) -> str:
        parts = [f"board {k}: {b.c.received} ok, {b.c.lost} lost, {b.c.duplicates} dup, {b.c.reordered} reord"
                 for k, b in self.boards.items()]
        return f"{self.published} frames; " + "; ".join(parts) + f"; dropped {self.dropped}"
