"""Schema of `tactic record` (conf/record.yaml) and `tactic bench record`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING

from exoskeleton.config import ExoConfig
import tactic_data.exo_stage  # noqa: F401  (registers the exo group schema)
from tactic_data.dataset.build import BuildConfig
from tactic_data.raw.topics import TopicMap
from tactic_data.sim.config import CameraConfig, ControllerConfig
from tactic_data.skin.config import SkinConfig

PLAYS = ("expert", "random", "mixed")


@dataclass
class RecordConfig:
    task: Any = MISSING  # task group option (conf/task): maze, side_rollover, limb_repositioning
    camera: CameraConfig = field(default_factory=CameraConfig)  # camera group option (conf/camera)
    controller: ControllerConfig = field(default_factory=ControllerConfig)  # the simulated arm's impedance controller
    skin: SkinConfig = field(default_factory=SkinConfig)  # skin group option (conf/skin): driver (+ emulator)
    exo: ExoConfig = field(default_factory=ExoConfig)  # exo group option (conf/exo): leader-arm bus, trigger, teleop
    topics: TopicMap = field(default_factory=TopicMap)  # topic names written (conf/topics)
    episodes: int = 2  # episodes to record
    play: str = "mixed"  # simulated operator: expert, random, or mixed (expert and random alternate)
    # scene seed of this run's first episode (episode i uses seed + i); null: go on from the sessions already in
    # `raw` (episode_NNNNNN.mcap gets seed N), so that a re-run records new scenes instead of the same ones again
    seed: int | None = None
    episode_seconds: float = 0.0  # time limit of an episode (0 = the task's own)
    stop_after_success_s: float = 0.5  # the expert releases the trigger this long after success
    operator: str = "simulated"  # who teleoperates (kept in the episode metadata)
    notes: str = ""  # free text for every episode's metadata
    repo_id: str = "local/tactic_sim"  # dataset the recording feeds
    raw: str = "datasets/raw/${repo_id}"  # directory of the raw sessions (episode_NNNNNN.mcap; never overwritten)
    build_after: bool = True  # build (incrementally) the LeRobot dataset from the raw sessions afterwards
    build: BuildConfig = field(default_factory=BuildConfig)  # the build (raw/repo_id are taken from above)
    robot: str = "sim"  # robot backend: sim (the MuJoCo arm)
    camera_source: str = "sim"  # camera backend: sim (rendered) or replay (frames of an MCAP session)
    replay: str = ""  # camera_source=replay: the MCAP file whose colour/depth are replayed (looped)
    skin_source: str = "udp"  # skin backend: udp (emulated boards -> UDP driver) or direct (simulator forces)
    exo_source: str = "emulator"  # exoskeleton: emulator (pty, moved by the simulated operator) or dynamixel (exo=hardware)
    trigger: str = "exo"  # start/stop: exo (trigger handle), auto (headless: start on engage, stop at the end), keyboard (Enter)
    joints_hz: float = 200.0  # robot joint-state sample rate, Hz
    lookahead_ms: float = 10.0  # physics may run this far ahead of the wall clock within a tick (0 = never ahead)
    # a tick up to this late (a host stall) runs at once and the loop catches up; a later one drops ticks: the
    # session clock skips the lost wall time (the simulation pauses)
    catch_up_ms: float = 250.0
    operator_band_rad: float = 0.1  # the simulated operator keeps the leader within this of the robot per joint
    trigger_press_s: float = 0.1  # how long the simulated operator holds the trigger for one press
    engage_timeout_s: float = 5.0  # give up on an episode if teleoperation does not engage within this
    start_timeout_s: float = 30.0  # ... or if the trigger (or Enter) does not start it within this after engaging
    color_format: str = "jpeg"  # colour compression in the raw session: jpeg or png
    jpeg_quality: int = 90  # jpeg quality 1-100
    progress: bool = True  # tqdm bars
    # >0: the control loop's thread runs SCHED_FIFO at this priority while recording (Linux, needs CAP_SYS_NICE;
    # refused -> normal scheduling, logged once); 0: normal scheduling
    realtime_priority: int = 20
    # lock the recorder's memory while recording (mlockall): no tick waits on a page the kernel reclaimed
    lock_memory: bool = True


@dataclass
class RecordBenchConfig:
    seconds: float = 30.0  # length of the recorded episode, s (600 for the 10-minute figure)
    task: str = "maze"  # simulated task
    play: str = "random"  # operator: random play keeps moving for any length
    skin_source: str = "udp"  # udp (emulated boards -> UDP driver) or direct
    trigger: str = "exo"  # exo: the simulated operator starts/stops on the emulated trigger; auto
    camera_fps: float = 60.0  # simulated camera rate
    realtime_priority: int = 20  # SCHED_FIFO priority of the control loop while recording (0: normal scheduling)
    lock_memory: bool = True  # mlockall while recording (see RecordConfig.lock_memory)
    catch_up_ms: float = 250.0  # late ticks up to this are caught up, later ones dropped (RecordConfig.catch_up_ms)
    width: int = 320  # camera width
    height: int = 240  # camera height
    cores: int = 2  # CPU cores the recorder and its emulators may use (sched_setaffinity; 0 = all)
    workdir: str = ""  # where the raw session goes ("" = a temporary directory; 10 min is ~GBs)
    seed: int = 0
    progress: bool = False  # tqdm bar (stderr)
