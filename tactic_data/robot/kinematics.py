"""Pinocchio-backed kinematics of the Gen3 + skin, one configuration at a time (the reference)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import torch

from tactic_data.robot import gen3
from tactic_data.robot.limits import LimitMode, check_configurations
from tactic_data.robot.skin import TAXELS
from tactic_data.robot.urdf import gen3_urdf_path


@dataclass
class KinematicsResult:
    """Every quantity in the base frame. Shapes for a batch shape ``B`` (empty for one configuration)."""

    link_poses: np.ndarray | torch.Tensor | None  # (*B, 8, 4, 4) base_link .. bracelet_link (None: not asked)
    tool_pose: np.ndarray | torch.Tensor  # (*B, 4, 4)
    taxel_positions: np.ndarray | torch.Tensor  # (*B, K, 3)
    taxel_normals: np.ndarray | torch.Tensor  # (*B, K, 3) outward unit normals
    taxel_jacobians: np.ndarray | torch.Tensor | None  # (*B, K, 3, 7) translational, at the pad centre
    tool_jacobian: np.ndarray | torch.Tensor | None  # (*B, 6, 7) [linear; angular], base-frame axes


class Kinematics:
    """Pinocchio model loaded from :func:`gen3_urdf_path`; methods take one ``q`` of shape (7,)."""

    def __init__(self, urdf_path: str | Path | None = None, limits: LimitMode = "raise"):
        self.model = pin.buildModelFromUrdf(str(urdf_path or gen3_urdf_path()))
        if self.model.nq != gen3.N_JOINTS:
            raise ValueError(f"expected a {gen3.N_JOINTS}-DoF model, the URDF has nq={self.model.nq}")
        self.data = self.model.createData()
        self.limits = limits
        self._link_ids = [self.model.getFrameId(n) for n in gen3.LINK_NAMES]
        self._tool_id = self.model.getFrameId(gen3.TOOL_FRAME)
        self._taxel_ids = [self.model.getFrameId(t.frame) for t in TAXELS]

    def _update(self, q, jacobians: bool) -> np.ndarray:
        q = np.asarray(q, dtype=np.float64)
        q = check_configurations(torch.from_numpy(q), self.limits).numpy()
        if q.shape != (gen3.N_JOINTS,):
            raise ValueError(f"Kinematics takes one configuration of shape (7,), got {q.shape}")
        if jacobians:
            pin.computeJointJacobians(self.model, self.data, q)  # also runs forward kinematics
        else:
            pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return q

    def _jacobian(self, frame_id: int) -> np.ndarray:
        return pin.getFrameJacobian(self.model, self.data, frame_id, pin.LOCAL_WORLD_ALIGNED)

    def compute(self, q, jacobians: bool = True) -> KinematicsResult:
        self._update(q, jacobians)
        frames = self.data.oMf
        taxel_rot = [frames[i].rotation for i in self._taxel_ids]
        return KinematicsResult(
            link_poses=np.stack([frames[i].homogeneous for i in self._link_ids]),
            tool_pose=frames[self._tool_id].homogeneous.copy(),
            taxel_positions=np.stack([frames[i].translation for i in self._taxel_ids]),
            taxel_normals=np.stack([r[:, 2] for r in taxel_rot]),
            taxel_jacobians=np.stack([self._jacobian(i)[:3] for i in self._taxel_ids]) if jacobians else None,
            tool_jacobian=self._jacobian(self._tool_id).copy() if jacobians else None,
        )

    def tool_pose(self, q) -> np.ndarray:
        self._update(q, False)
        return self.data.oMf[self._tool_id].homogeneous.copy()

    def link_poses(self, q) -> np.ndarray:
        return self.compute(q, jacobians=False).link_poses

    def taxel_positions(self, q) -> np.ndarray:
        return self.compute(q, jacobians=False).taxel_positions

    def taxel_normals(self, q) -> np.ndarray:
        return self.compute(q, jacobians=False).taxel_normals

    def taxel_jacobians(self, q) -> np.ndarray:
        return self.compute(q).taxel_jacobians

    def tool_jacobian(self, q) -> np.ndarray:
        self._update(q, True)
        return self._jacobian(self._tool_id).copy()
