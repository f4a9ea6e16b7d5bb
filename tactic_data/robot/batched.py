"""Batched torch kinematics of the Gen3 + skin: any batch shape, float32/float64, CPU or GPU.

Tested against :class:`tactic_data.robot.Kinematics` (Pinocchio). Used by planners for rollouts, so it
avoids 4x4 products: each joint's rotation is formed in closed form from its fixed origin and
(cos q, sin q), and the chain is 7 small batched matmuls.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from tactic_data.robot import gen3
from tactic_data.robot.kinematics import KinematicsResult
from tactic_data.robot.limits import LimitMode, check_configurations
from tactic_data.robot.skin import TAXELS


class BatchedKinematics(torch.nn.Module):
    """Forward kinematics, taxel geometry and Jacobians for ``q`` of shape ``(..., 7)``.

    ``limits`` sets the policy for configurations beyond the hard joint limits (see
    :func:`check_configurations`): ``"raise"`` (default), ``"clamp"`` or ``"ignore"``.
    """

    def __init__(self, dtype: torch.dtype = torch.float32, device: str | torch.device = "cpu",
                 limits: LimitMode = "raise"):
        super().__init__()
        origins = np.stack(gen3.joint_origins())  # (7, 4, 4)
        link_index = np.array([gen3.LINK_NAMES.index(t.link) for t in TAXELS])  # 1..7
        self.limits = limits
        self.register_buffer("origin_rot", torch.tensor(origins[:, :3, :3], dtype=dtype, device=device))
        self.register_buffer("origin_pos", torch.tensor(origins[:, :3, 3], dtype=dtype, device=device))
        tool = gen3.tool_origin()
        self.register_buffer("tool_rot", torch.tensor(tool[:3, :3], dtype=dtype, device=device))
        self.register_buffer("tool_pos", torch.tensor(tool[:3, 3], dtype=dtype, device=device))
        self.register_buffer("taxel_link", torch.tensor(link_index, device=device))
        self.register_buffer("taxel_local_pos", torch.tensor(np.stack([t.position for t in TAXELS]), dtype=dtype, device=device))
        self.register_buffer("taxel_local_normal", torch.tensor(np.stack([t.normal for t in TAXELS]), dtype=dtype, device=device))
        # joint j (0-based) moves taxel k iff j < link index of k
        mask = np.arange(gen3.N_JOINTS)[None, :] < link_index[:, None]
        self.register_buffer("taxel_joint_mask", torch.tensor(mask, dtype=dtype, device=device))  # (22, 7)

    # -- chain ---------------------------------------------------------------------------------------
    def link_frames(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Rotations (..., 8, 3, 3) and origins (..., 8, 3) of base_link..bracelet_link."""
        q = check_configurations(q, self.limits).to(self.origin_rot.dtype)
        c, s = torch.cos(q), torch.sin(q)  # (..., 7)
        o0, o1, o2 = self.origin_rot[..., 0], self.origin_rot[..., 1], self.origin_rot[..., 2]  # (7, 3)
        # origin_rot @ Rz(q): columns (c*o0 + s*o1, -s*o0 + c*o1, o2)
        col0 = c[..., None] * o0 + s[..., None] * o1
        col1 = -s[..., None] * o0 + c[..., None] * o1
        local = torch.stack([col0, col1, o2.expand_as(col0)], dim=-1)  # (..., 7, 3, 3)
        batch = q.shape[:-1]
        R = torch.eye(3, dtype=q.dtype, device=q.device).expand(*batch, 3, 3)
        p = torch.zeros(*batch, 3, dtype=q.dtype, device=q.device)
        rots, poss = [R], [p]
        for j in range(gen3.N_JOINTS):
            p = p + (R @ self.origin_pos[j].unsqueeze(-1)).squeeze(-1)
            R = R @ local[..., j, :, :]
            rots.append(R)
            poss.append(p)
        return torch.stack(rots, dim=-3), torch.stack(poss, dim=-2)

    @staticmethod
    def _skew(v: torch.Tensor) -> torch.Tensor:
        """(..., 3) -> (..., 3, 3) with skew(v) @ w = v x w."""
        zero = torch.zeros_like(v[..., 0])
        x, y, z = v.unbind(-1)
        return torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], dim=-1).unflatten(-1, (3, 3))

    @staticmethod
    def _homogeneous(R: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        T = torch.zeros(*R.shape[:-2], 4, 4, dtype=R.dtype, device=R.device)
        T[..., :3, :3] = R
        T[..., :3, 3] = p
        T[..., 3, 3] = 1.0
        return T

    # -- public API ----------------------------------------------------------------------------------
    def forward(self, q: torch.Tensor, jacobians: bool = True,
                taxels: Sequence[int] | torch.Tensor | None = None) -> KinematicsResult:
        """Everything at once; ``taxels`` selects a subset of pads (indices into TAXELS)."""
        R, p = self.link_frames(q)
        tool_R = R[..., -1, :, :] @ self.tool_rot
        tool_p = p[..., -1, :] + (R[..., -1, :, :] @ self.tool_pos.unsqueeze(-1)).squeeze(-1)

        idx = slice(None) if taxels is None else torch.as_tensor(taxels, device=self.taxel_link.device)
        link = self.taxel_link[idx]
        R_link, p_link = R[..., link, :, :], p[..., link, :]  # (..., K, 3, 3), (..., K, 3)
        x = p_link + (R_link @ self.taxel_local_pos[idx].unsqueeze(-1)).squeeze(-1)
        n = (R_link @ self.taxel_local_normal[idx].unsqueeze(-1)).squeeze(-1)

        taxel_J = tool_J = None
        if jacobians:
            # Column j of a point's Jacobian is z_j x (x - p_j) = S(z_j) x - z_j x p_j, with S the skew
            # matrix: one batched matmul for all (joint, pad) pairs instead of K*7 cross products.
            axes, origins = R[..., 1:, :, 2], p[..., 1:, :]  # joint j turns about z of link j+1: (..., 7, 3)
            moment = torch.linalg.cross(axes, origins)  # (..., 7, 3)
            skew = self._skew(axes).flatten(-3, -2)  # (..., 21, 3)
            zx = (skew @ x.transpose(-1, -2)).unflatten(-2, (gen3.N_JOINTS, 3))  # (..., 7, 3, K)
            taxel_J = (zx - moment.unsqueeze(-1)).permute(*range(zx.ndim - 3), -1, -2, -3)  # (..., K, 3, 7)
            taxel_J = taxel_J * self.taxel_joint_mask[idx].unsqueeze(-2)
            lin = torch.linalg.cross(axes, tool_p.unsqueeze(-2) - origins)  # (..., 7, 3)
            tool_J = torch.cat([lin, axes], dim=-1).transpose(-1, -2)  # (..., 6, 7)
        return KinematicsResult(
            link_poses=self._homogeneous(R, p),
            tool_pose=self._homogeneous(tool_R, tool_p),
            taxel_positions=x,
            taxel_normals=n,
            taxel_jacobians=taxel_J,
            tool_jacobian=tool_J,
        )

    def tool_pose(self, q: torch.Tensor) -> torch.Tensor:
        """(..., 4, 4) tool flange pose."""
        R, p = self.link_frames(q)
        tool_p = p[..., -1, :] + (R[..., -1, :, :] @ self.tool_pos.unsqueeze(-1)).squeeze(-1)
        return self._homogeneous(R[..., -1, :, :] @ self.tool_rot, tool_p)
