"""The task environments: API, timing, determinism, command safety, pad attribution on a maze wall."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tactic_data.sim  # noqa: F401  (registers the environments)
from tactic_data.robot import TAXELS, Kinematics, gen3
from tactic_data.sim import ENV_IDS, TacticEnv


@pytest.fixture(scope="module")
def maze():
    env = TacticEnv("maze")
    yield env
    env.close()


def _rollout(env, seed: int, steps: int = 30):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-0.5, 0.5, 7))
        out.append(obs)
    frame = env.render_camera()
    return out, frame


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_registered_envs_reset_and_step(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=1)
    assert set(obs) == {"q", "dq", "tau", "tactile", "progress", "success"}
    assert obs["tactile"].shape == (len(TAXELS),) and obs["q"].shape == (7,)
    assert info["sim_time_ns"] == 0
    obs, reward, terminated, truncated, info = env.step(np.zeros(7))
    assert info["sim_time_ns"] == 25_000_000 and env.unwrapped.sim_time_ns == 25_000_000
    assert obs["progress"].shape == (len(env.unwrapped.task.progress_names),)
    env.close()


@pytest.mark.parametrize("task", ["maze", "side_rollover", "limb_repositioning"])
def test_same_seed_gives_bit_identical_observations(task):
    env = TacticEnv(task)
    a, fa = _rollout(env, seed=7)
    other = TacticEnv(task)
    _rollout(other, seed=3)  # history must not matter
    b, fb = _rollout(other, seed=7)
    for oa, ob in zip(a, b):
        for key in oa:
            assert np.array_equal(oa[key], ob[key]), key
    assert np.array_equal(fa.rgb, fb.rgb) and np.array_equal(fa.depth, fb.depth)
    assert np.array_equal(fa.segmentation, fb.segmentation)
    c, _ = _rollout(env, seed=8)
    assert not np.array_equal(a[0]["q"], c[0]["q"])
    env.close()
    other.close()


def test_commands_beyond_velocity_limits_are_clipped_and_reported(maze):
    maze.reset(seed=0)
    limit = gen3.velocity_limits()
    cmd = np.array([3.0, -3.0, 0.1, 0.0, 2.0, 0.0, -0.05])
    _, _, _, _, info = maze.step(cmd)
    expected = np.clip(cmd, -limit, limit)
    np.testing.assert_allclose(info["applied_action"], expected)
    assert info["clipped"].tolist() == [True, True, False, False, True, False, False]
    assert info["clipped_commands"] == 1
    for _ in range(20):
        maze.step(cmd)
    assert np.all(np.abs(maze.world.dq) <= limit * 1.05)


def test_nan_action_is_refused_and_the_arm_holds(maze):
    obs, _ = maze.reset(seed=0)
    for _ in range(5):
        obs, *_ = maze.step(np.full(7, 0.3))
    with pytest.raises(ValueError, match="non-finite"):
        maze.step(np.array([0.1, np.nan, 0, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match="7 joint velocities"):
        maze.step(np.zeros(6))
    q_hold = maze.world.q
    maze.advance(500)  # half a second with the refused command: the held command is zero
    assert np.abs(maze.world.q - q_hold).max() < 0.02
    assert np.all(maze.world.data.ctrl == 0.0)


def test_camera_frames_at_60hz_during_steps():
    env = TacticEnv("maze", render_during_step=True)
    _, info = env.reset(seed=0)
    stamps = [f.timestamp_ns for f in info["camera_frames"]]
    for _ in range(8):  # 0.2 s
        _, _, _, _, info = env.step(np.zeros(7))
        stamps += [f.timestamp_ns for f in info["camera_frames"]]
    # frame k is rendered at the first 1 ms physics step at or after k / 60 s
    expected = [-(-k * 1_000_000_000 // 60 // 1_000_000) * 1_000_000 for k in range(13)]
    assert stamps == expected
    f = info["camera_frames"][-1]
    assert f.rgb.shape == (240, 320, 3) and f.depth.dtype == np.uint16 and f.segmentation.dtype == np.uint8
    assert env.K.shape == (3, 3) and env.T_base_camera.shape == (4, 4)
    env.close()


def test_advance_holds_the_command_between_control_steps(maze):
    maze.reset(seed=0)
    maze.set_command(np.array([0.2, 0, 0, 0, 0, 0, 0]))
    q0 = maze.world.q[0]
    maze.advance_ms(10)
    assert maze.sim_time_ns == 10_000_000
    maze.advance(15)
    maze.end_control_step()
    assert maze.sim_time_ns == 25_000_000 and maze.control_steps == 1
    assert maze.world.reference[0] == pytest.approx(q0 + 0.2 * 0.025, abs=1e-3)


def _press_pad(env, kin, k: int, n: np.ndarray) -> np.ndarray:
    """Move pad ``k`` along its normal ``n`` until it feels 3 N, then hold; pad forces of every step."""
    Jn = n @ kin.taxel_jacobians[k]
    cmd = 0.1 * Jn / np.linalg.norm(Jn)
    forces = [env.observe()["tactile"]]
    for _ in range(40):
        obs, *_ = env.step(cmd if forces[-1].max() < 3.0 else np.zeros(7))
        forces.append(obs["tactile"])
    return np.array(forces)


def test_maze_wall_contact_registers_on_the_touching_pad(maze):
    """Put a pillar beside a forearm pad, push that pad into it, and read the force on that pad only."""
    maze.reset(seed=0)
    q = np.deg2rad([0.0, 15.0, 180.0, -130.0, 0.0, 55.0, 90.0])
    kin = Kinematics(limits="ignore").compute(q)
    horizontal = [t.index for t in TAXELS if t.mount == "forearm" and abs(kin.taxel_normals[t.index][2]) < 0.6]
    k = min(horizontal, key=lambda i: kin.taxel_positions[i][2])  # lowest: nothing else below reaches the pillar
    p, n = kin.taxel_positions[k], kin.taxel_normals[k].copy()
    n_h = np.array([n[0], n[1], 0.0]) / np.linalg.norm(n[:2])
    m, d = maze.world.model, maze.world.data
    pillar = maze.task.pillar_bodies[0]
    m.body_pos[maze.task.wall_body] = [3.0, 0.0, 0.0]  # wall out of the way: the pillar is the obstacle
    m.body_pos[pillar] = p + n_h * (0.025 + 0.01) - [0, 0, 0.35 - 0.015]  # top 1.5 cm above the pad centre
    maze.world.reset_arm(q)
    maze.world.forward()
    forces = _press_pad(maze, kin, k, n)
    hit = np.max(forces, axis=0)
    assert forces[0][k] < 1e-9  # not touching at the start
    assert hit[k] > 2.0, hit
    assert int(np.argmax(hit)) == k, hit
    touching = {m.geom(d.contact[i].geom1).name for i in range(d.ncon)} | \
               {m.geom(d.contact[i].geom2).name for i in range(d.ncon)}
    assert f"{TAXELS[k].frame}_pad" in touching
    assert all(hit[j] < 0.5 for j in range(len(TAXELS)) if TAXELS[j].mount != "forearm"), (k, hit.round(1))


def test_arm_pressed_against_the_maze_wall_registers_on_the_touching_pad(maze):
    """Turn the maze wall to face a wrist pad of the task's start pose 1 cm away and press that pad onto
    it: the pad that touches the wall (its contact is in MuJoCo's contact list) reads the force."""
    from scipy.spatial.transform import Rotation

    from tactic_data.sim.tasks.maze import WALL_HALF_HEIGHT, WALL_THICKNESS

    maze.reset(seed=0)
    q = maze.task.q_start_nominal
    kin = Kinematics(limits="ignore").compute(q)
    m, d = maze.world.model, maze.world.data
    wall = maze.task.wall_body
    for pillar in maze.task.pillar_bodies:
        m.body_pos[pillar] = [3.0, 3.0, 0.0]  # out of the way: the wall is the obstacle

    def place_wall(k: int, gap: float) -> np.ndarray:
        p, n = kin.taxel_positions[k], kin.taxel_normals[k]
        n_h = np.array([n[0], n[1], 0.0]) / np.linalg.norm(n[:2])
        m.body_quat[wall] = Rotation.from_euler("z", np.arctan2(n_h[1], n_h[0])).as_quat(scalar_first=True)
        top = p[2] + 0.015  # the wall's top edge 1.5 cm above the pad centre
        m.body_pos[wall] = p + n_h * (gap + WALL_THICKNESS / 2) + [0.0, 0.0, top - WALL_HALF_HEIGHT - p[2]]
        maze.world.reset_arm(q)
        maze.world.forward()
        return n

    def robot_on_wall() -> set:
        pairs = {(m.geom(d.contact[i].geom1).name, m.geom(d.contact[i].geom2).name) for i in range(d.ncon)}
        return {a if b == "obstacle_wall" else b for a, b in pairs if "obstacle_wall" in (a, b)} - {"background_floor"}

    # a pad facing sideways with nothing else of the arm ahead of it (only it meets a wall moved onto it)
    facing = [t.index for t in TAXELS if abs(kin.taxel_normals[t.index][2]) < 0.3]
    def alone_ahead(i: int) -> bool:
        place_wall(i, -0.002)  # 2 mm into the pad
        return robot_on_wall() == {f"{TAXELS[i].frame}_pad"}

    k = next(i for i in facing if alone_ahead(i))
    print(f"pressing pad {k} ({TAXELS[k].frame}, {TAXELS[k].mount}) onto the maze wall")
    n = place_wall(k, 0.01)
    assert not robot_on_wall()  # 1 cm clear of the wall at the start
    forces = _press_pad(maze, kin, k, n)
    hit = np.max(forces, axis=0)
    assert forces[0].max() < 1e-9
    assert hit[k] > 2.0 and int(np.argmax(hit)) == k, hit.round(2)
    assert f"{TAXELS[k].frame}_pad" in robot_on_wall(), robot_on_wall()
    assert np.all(np.delete(hit, k) < 0.5), (k, hit.round(2))
    m.body_quat[wall] = [1.0, 0.0, 0.0, 0.0]
