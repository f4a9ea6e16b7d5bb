"""The closed loop in the simulator: plan, execute m actions with the 1 kHz impedance loop, replan.

Two clocks (``deploy.mode``):

* ``lockstep``: the simulator waits for the planner (reproducible: same seed, same run);
* ``realtime``: the simulator keeps running the last command while the planner thinks, for as long as it
  thinks (wall-clock planning time → simulated time); a plan later than ``deadline_ms`` is dropped and the
  arm holds (zero velocity) for that control period.

Every control period is logged (rerun) and summed up (violations = control periods ending with any pad
above F_safe, largest force, planning latency percentiles, holds and why).
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from tactic_deploy.controller import Controller
from tactic_deploy.mppi import GoalPose, PlanResult

log = logging.getLogger(__name__)


@dataclass
class EpisodeLog:
    """What one closed-loop episode did."""

    seed: int
    success: bool = False
    control_steps: int = 0
    violations: int = 0  # control steps with any pad above F_safe
    max_force: float = 0.0  # N, largest pad force seen at a control step
    latencies_ms: list[float] = field(default_factory=list)  # planning time of every replan
    holds: Counter = field(default_factory=Counter)  # reason -> count
    missed_deadlines: int = 0
    time_to_success_s: float | None = None
    final_position_error_m: float | None = None
    final_angle_error_rad: float | None = None
    max_commanded_velocity_ratio: float = 0.0  # max |u| / velocity limit over the episode (must stay <= 1)

    def summary(self) -> dict:
        lat = np.asarray(self.latencies_ms) if self.latencies_ms else np.zeros(1)
        return {
            "seed": self.seed, "success": self.success, "control_steps": self.control_steps,
            "violations": self.violations, "max_force_n": round(self.max_force, 3),
            "planning_latency_ms": {f"p{p}": round(float(np.percentile(lat, p)), 3) for p in (50, 90, 99)},
            "replans": len(self.latencies_ms), "holds": dict(self.holds), "missed_deadlines": self.missed_deadlines,
            "time_to_success_s": self.time_to_success_s, "final_position_error_m": self.final_position_error_m,
            "final_angle_error_rad": self.final_angle_error_rad,
            "max_commanded_velocity_ratio": round(self.max_commanded_velocity_ratio, 4),
        }


class Recorder:
    """Rerun logging of a closed-loop run (no-op when ``rec`` is None)."""

    def __init__(self, rec, n_paths: int = 16):
        self.rec, self.n_paths = rec, n_paths
        if rec is not None:
            from tactic_data.robot import Kinematics

            self.kin = Kinematics(limits="ignore")

    def time(self, episode: int, sim_time_ns: int) -> None:
        if self.rec is not None:
            self.rec.set_time("sim_time", duration=np.timedelta64(int(sim_time_ns), "ns"))
            self.rec.set_time("episode", sequence=episode)

    def goal(self, goal: GoalPose | None) -> None:
        import rerun as rr

        if self.rec is not None and goal is not None:
            self.rec.log("world/goal", rr.Points3D([goal.position.double().cpu().numpy()], radii=0.015,
                                                  colors=[[0, 220, 0]]))

    def state(self, obs: dict, info: dict, command: np.ndarray) -> None:
        import rerun as rr

        from tactic_data.viz import log_arm

        if self.rec is None:
            return
        log_arm(self.rec, self.kin.compute(obs["q"]), obs["tactile"])
        forces = np.asarray(obs["tactile"])
        self.rec.log("forces/max", rr.Scalars(float(forces.max())))
        for k in np.flatnonzero(forces > 0.5):
            self.rec.log(f"forces/pad_{k:02d}", rr.Scalars(float(forces[k])))
        self.rec.log("command/max_abs", rr.Scalars(float(np.abs(command).max())))

    def plan(self, result: PlanResult) -> None:
        import rerun as rr

        if self.rec is None:
            return
        self.rec.log("planner/hold", rr.Scalars(float(result.hold)))
        if result.hold:
            return
        if result.rollout is not None:
            tool = result.rollout.tool_positions.double().cpu().numpy()  # (N, H, 3)
            pick = np.linspace(0, tool.shape[0] - 1, min(self.n_paths, tool.shape[0])).astype(int)
            self.rec.log("world/planner/samples", rr.LineStrips3D(tool[pick], radii=0.002,
                                                                  colors=[[120, 160, 255, 90]]))
        if result.nominal_tool_path is not None:
            self.rec.log("world/planner/chosen", rr.LineStrips3D([result.nominal_tool_path], radii=0.005,
                                                                 colors=[[255, 140, 0]]))
        for name, value in result.terms_best.items():
            self.rec.log(f"costs/best/{name}", rr.Scalars(value))
        for name, value in result.terms_mean.items():
            self.rec.log(f"costs/mean/{name}", rr.Scalars(value))
        self.rec.log("planner/latency_ms", rr.Scalars(sum(result.timings_ms.values())))
        self.rec.log("planner/projection_moved", rr.Scalars(float(result.projection.get("moved", 0))))


class SimLoop:
    """Drives one env episode with a controller; see the module docstring for the two clocks."""

    def __init__(self, env, controller: Controller, mode: str = "lockstep", deadline_ms: float = 50.0,
                 orientation: bool = True, recorder: Recorder | None = None, f_safe: float = 20.0):
        if mode not in ("lockstep", "realtime"):
            raise ValueError(f"deploy.mode must be lockstep or realtime, got {mode!r}")
        self.env, self.controller, self.mode = env, controller, mode
        self.deadline_ms, self.orientation, self.f_safe = deadline_ms, orientation, f_safe
        self.recorder = recorder or Recorder(None)
        self.u_lim = np.asarray(env.action_space.high, dtype=float)

    def goal_of(self, info: dict) -> GoalPose | None:
        return self.controller.goal(info.get("goal_pose"), self.orientation)

    def run(self, seed: int, episode: int = 0, goal_fn=None, on_step=None) -> EpisodeLog:
        """One episode. ``goal_fn(info) -> GoalPose`` overrides the task's goal; ``on_step(env, k)`` runs
        before every control period (the ablation injects contacts there)."""
        env, ctl, rec = self.env, self.controller, self.recorder
        obs, info = env.reset(seed=seed)
        ctl.reset(seed)
        goal = goal_fn(env, info) if goal_fn else self.goal_of(info)
        rec.time(episode, env.sim_time_ns)
        rec.goal(goal)
        ep = EpisodeLog(seed=seed)
        queue: list[np.ndarray] = []
        done = False
        while not done:
            if not queue:
                t0 = time.perf_counter()
                result = ctl.act(obs, goal)
                latency = (time.perf_counter() - t0) * 1e3
                ep.latencies_ms.append(latency)
                rec.plan(result)
                if result.hold:
                    ep.holds[result.reason] += 1
                    log.warning("planner holds: %s", result.reason)
                late = self.mode == "realtime" and latency > self.deadline_ms
                if late:
                    ep.missed_deadlines += 1
                    ep.holds["missed deadline"] += 1
                if self.mode == "realtime":
                    obs = self._think(latency, ep, on_step)  # the world moved on while we planned
                queue = [np.zeros_like(a) for a in result.actions[:1]] if late else list(result.actions)
            command = queue.pop(0)
            if on_step is not None:
                on_step(env, ep.control_steps)
            ep.max_commanded_velocity_ratio = max(ep.max_commanded_velocity_ratio,
                                                  float(np.max(np.abs(command) / self.u_lim)))
            obs, _, terminated, truncated, info = env.step(command)
            self._account(ep, obs, info)
            rec.time(episode, env.sim_time_ns)
            rec.state(obs, info, command)
            done = terminated or truncated
        ep.success = bool(env.succeeded)
        prog = np.asarray(obs.get("progress", []), dtype=float)
        if prog.size >= 2:
            ep.final_position_error_m, ep.final_angle_error_rad = float(prog[0]), float(prog[1])
        return ep

    def _account(self, ep: EpisodeLog, obs: dict, info: dict) -> None:
        ep.control_steps += 1
        fmax = float(np.max(obs["tactile"]))
        ep.max_force = max(ep.max_force, fmax)
        if fmax > self.f_safe:
            ep.violations += 1
        if self.env.succeeded and ep.time_to_success_s is None:
            ep.time_to_success_s = ep.control_steps * self.env.dt

    def _think(self, latency_ms: float, ep: EpisodeLog, on_step) -> dict:
        """Real-time mode: advance the simulator by the planning time, holding the current command,
        closing whole control periods on the way (so safety bookkeeping stays per period)."""
        env = self.env
        steps = int(round(latency_ms * 1e6 / env.world.timestep_ns))
        period = env.world.substeps
        while steps > 0:
            into = env.world.steps % period
            n = min(steps, period - into)
            env.advance(n)
            steps -= n
            if env.world.steps % period == 0:
                env.end_control_step()
                obs = env.observe()
                self._account(ep, obs, {})
                if on_step is not None:
                    on_step(env, ep.control_steps)
        return env.observe()
