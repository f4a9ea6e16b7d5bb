"""Velocity-level tool tracking for the scripted experts: damped least squares with a posture null space.

:class:`ToolTracker` turns a target tool pose into 7 joint velocities (rad/s) from the measured q, using
the Pinocchio model of :mod:`tactic_data.robot` (the same kinematics the rest of the product uses).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from tactic_data.robot import Kinematics, gen3


def rotation_error(R_current: np.ndarray, R_target: np.ndarray) -> np.ndarray:
    """Rotation vector (base frame) taking R_current to R_target."""
    return Rotation.from_matrix(R_target @ R_current.T).as_rotvec()


def angle_between(R_a: np.ndarray, R_b: np.ndarray) -> float:
    return float(np.linalg.norm(rotation_error(R_a, R_b)))


class ToolTracker:
    """q̇ = J⁺_λ [k_p e_p; k_r e_r] + (I − J⁺J) k_null (q_posture − q) − k_f Σ_k (f_k − f_ref)⁺ J_kᵀ n_k.

    The last term is the whole-arm contact regulation: a pad pressing harder than ``force_ref`` newtons
    is moved back along its outward normal n_k (v_k = n_kᵀ J_k q̇ > 0 means into the object), so the
    arm keeps leaning on obstacles but gently. The result is speed-limited (uniform scaling).
    """

    def __init__(self, kin: Kinematics | None = None, gain_pos: float = 3.0, gain_rot: float = 2.0,
                 max_speed: float = 0.15, max_rot_speed: float = 0.8, damping: float = 0.05,
                 null_gain: float = 0.5, posture: np.ndarray | None = None, force_ref: float = 6.0,
                 force_gain: float = 0.03):
        self.kin = kin or Kinematics(limits="ignore")
        self.gain_pos, self.gain_rot = gain_pos, gain_rot
        self.max_speed, self.max_rot_speed = max_speed, max_rot_speed
        self.damping, self.null_gain = damping, null_gain
        self.posture = posture
        self.force_ref, self.force_gain = force_ref, force_gain
        self.vel_limit = gen3.velocity_limits()

    def tool_pose(self, q: np.ndarray) -> np.ndarray:
        return self.kin.tool_pose(q)

    def __call__(self, q: np.ndarray, target: np.ndarray, rot_weight: float = 1.0,
                 forces: np.ndarray | None = None) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        res = self.kin.compute(q)
        T = res.tool_pose
        e_p = target[:3, 3] - T[:3, 3]
        e_r = rotation_error(T[:3, :3], target[:3, :3])
        v = self.gain_pos * e_p
        speed = np.linalg.norm(v)
        if speed > self.max_speed:
            v *= self.max_speed / speed
        w = self.gain_rot * e_r
        wn = np.linalg.norm(w)
        if wn > self.max_rot_speed:
            w *= self.max_rot_speed / wn
        J = np.asarray(res.tool_jacobian)
        W = np.diag([1.0, 1.0, 1.0, rot_weight, rot_weight, rot_weight])
        Jw = W @ J
        JJt = Jw @ Jw.T + self.damping**2 * np.eye(6)
        J_pinv = Jw.T @ np.linalg.solve(JJt, np.eye(6))
        dq = J_pinv @ (W @ np.concatenate([v, w]))
        if self.posture is not None:
            dq += (np.eye(7) - J_pinv @ Jw) @ (self.null_gain * (self.posture - q))
        if forces is not None and self.force_gain > 0:
            excess = np.clip(np.asarray(forces, float) - self.force_ref, 0.0, None)
            if excess.any():
                Jn = np.einsum("kd,kdj->kj", np.asarray(res.taxel_normals), np.asarray(res.taxel_jacobians))
                dq -= self.force_gain * Jn.T @ excess
        # Scale uniformly (keeps the direction) rather than clipping joint by joint.
        ratio = np.max(np.abs(dq) / self.vel_limit)
        if ratio > 1.0:
            dq /= ratio
        return dq

    def solve(self, q0: np.ndarray, target: np.ndarray, iterations: int = 300, dt: float = 0.05) -> np.ndarray:
        """Position IK by integrating the tracker (used to find start configurations)."""
        q = np.asarray(q0, dtype=float).copy()
        for _ in range(iterations):
            q = q + dt * self(q, target)
        return q
