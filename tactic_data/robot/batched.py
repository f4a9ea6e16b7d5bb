"""Batched torch kinematics of the Gen3 + skin: any batch shape, float32/float64, CPU or GPU.

Tested against :class:`tactic_data.robot.Kinematics` (Pinocchio). Planners call it for every particle and
horizon step, so it is written for few, wide tensor ops:

- the batch is the *last* (contiguous) axis internally, so every op is a long vectorised loop and no op
  is a batch of tiny 3x3 products; results are returned as batch-first views (no copies);
- each joint's rotation is formed in closed form from its fixed origin and (cos q, sin q);
- all 22 pad positions and normals come from one matrix product with a constant matrix that holds the
  pads' link-frame coordinates;
- Jacobian columns z_j x (x_k - p_j) are formed component-wise over all (pad, joint) pairs at once.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from tactic_data.robot import gen3
from tactic_data.robot.kinematics import KinematicsResult
from tactic_data.robot.limits import LimitMode, check_configurations
from tactic_data.robot.skin import TAXELS

N_LINKS = len(gen3.LINK_NAMES)


def _pad_geometry_matrix() -> np.ndarray:
    """W (2*22*3, 8*9 + 8*3) with [positions; normals] = W @ [vec(R_links); vec(p_links)] per configuration.

    Row (k, i) of the position block: x_k,i = sum_j R_l(k),ij a_k,j + p_l(k),i ; normals the same with the
    pad normal and no translation.
    """
    n = len(TAXELS)
    W = np.zeros((2, n, 3, N_LINKS * 9 + N_LINKS * 3))
    for k, t in enumerate(TAXELS):
        link = gen3.LINK_NAMES.index(t.link)
        for i in range(3):
            for j in range(3):
                W[0, k, i, link * 9 + i * 3 + j] = t.position[j]
                W[1, k, i, link * 9 + i * 3 + j] = t.normal[j]
            W[0, k, i, N_LINKS * 9 + link * 3 + i] = 1.0
    return W.reshape(2 * n * 3, -1)


class BatchedKinematics(torch.nn.Module):
    """Forward kinematics, taxel geometry and Jacobians for ``q`` of shape ``(..., 7)``.

    ``limits`` sets the policy for configurations beyond the hard joint limits (see
    :func:`tactic_data.robot.check_configurations`): ``"raise"`` (default), ``"clamp"`` or ``"ignore"``.
    Returned tensors are views in the input's batch shape and may be non-contiguous.
    """

    def __init__(self, dtype: torch.dtype = torch.float32, device: str | torch.device = "cpu",
                 limits: LimitMode = "raise"):
        super().__init__()
        origins = np.stack(gen3.joint_origins())  # (7, 4, 4)
        tool = gen3.tool_origin()
        link_index = np.array([gen3.LINK_NAMES.index(t.link) for t in TAXELS])  # 3..6
        self.limits = limits
        as_t = lambda a: torch.tensor(np.asarray(a), dtype=dtype, device=device)  # noqa: E731
        # R_prev @ O for R_prev laid out (3, 3, B) is O^T @ R_prev[i] for each row i: store O^T.
        self.register_buffer("origin_rot_T", as_t(origins[:, :3, :3].transpose(0, 2, 1)))  # (7, 3, 3)
        self.register_buffer("origin_pos", as_t(origins[:, :3, 3]))  # (7, 3)
        self.register_buffer("tool_rot_T", as_t(tool[:3, :3].T))
        self.register_buffer("tool_pos", as_t(tool[:3, 3]))
        self.register_buffer("pad_matrix", as_t(_pad_geometry_matrix()))  # (132, 96)
        mask = np.arange(gen3.N_JOINTS)[None, :] < link_index[:, None]  # joint j moves pad k
        self.register_buffer("taxel_joint_mask", as_t(mask[:, None, :, None]))  # (22, 1, 7, 1)

    # -- internals (batch-last) ------------------------------------------------------------------------
    @staticmethod
    def _apply_rot(R: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
        """R (3, 3, B) times a constant vector v (3,) -> (3, B)."""
        return (R * v[None, :, None]).sum(1)

    def _chain(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Link rotations (8, 3, 3, B) and origins (8, 3, B) for q (B, 7), written in place."""
        qt = q.t()  # (7, B)
        c, s = torch.cos(qt), torch.sin(qt)
        B = q.shape[0]
        R = q.new_empty(N_LINKS, 3, 3, B)
        p = q.new_empty(N_LINKS, 3, B)
        R[0] = torch.eye(3, dtype=q.dtype, device=q.device)[:, :, None]
        p[0] = 0.0
        for j in range(gen3.N_JOINTS):
            torch.add(p[j], self._apply_rot(R[j], self.origin_pos[j]), out=p[j + 1])
            A = torch.matmul(self.origin_rot_T[j], R[j])  # rows of R_j @ O_j: (3, 3, B)
            a0, a1 = A[:, 0], A[:, 1]  # columns, (3, B) each
            # R_{j+1} = R_j @ O_j @ Rz(q_j): mixes the first two columns, keeps the third.
            torch.mul(a0, c[j], out=R[j + 1, :, 0]).addcmul_(a1, s[j])
            torch.mul(a1, c[j], out=R[j + 1, :, 1]).addcmul_(a0, s[j], value=-1.0)
            R[j + 1, :, 2] = A[:, 2]
        return R, p

    @staticmethod
    def _homogeneous(R: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        """(..., 3, 3, B), (..., 3, B) -> (..., 4, 4, B)."""
        T = R.new_zeros(*R.shape[:-3], 4, 4, R.shape[-1])
        T[..., :3, :3, :] = R
        T[..., :3, 3, :] = p
        T[..., 3, 3, :] = 1.0
        return T

    def _tool(self, R: torch.Tensor, p: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        R7, p7 = R[-1], p[-1]
        return torch.matmul(self.tool_rot_T, R7), p7 + self._apply_rot(R7, self.tool_pos)

    @staticmethod
    def _batch_first(t: torch.Tensor, batch: torch.Size) -> torch.Tensor:
        """(..., B) batch-last -> (*batch, ...) view."""
        return t.permute(t.ndim - 1, *range(t.ndim - 1)).reshape(*batch, *t.shape[:-1])

    def _prepare(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Size]:
        q = check_configurations(q, self.limits).to(self.pad_matrix.dtype)
        return q.reshape(-1, gen3.N_JOINTS), q.shape[:-1]

    # -- public API ----------------------------------------------------------------------------------
    def forward(self, q: torch.Tensor, jacobians: bool = True,
                taxels: Sequence[int] | torch.Tensor | None = None, links: bool = True,
                tool_jacobian: bool = True) -> KinematicsResult:
        """Everything at once; ``taxels`` selects a subset of pads (indices into TAXELS).

        ``links=False`` leaves ``link_poses`` out (None) and ``tool_jacobian=False`` the tool Jacobian, for
        callers such as planner rollouts that need only the tool pose and the pads' rows.
        """
        qf, batch = self._prepare(q)
        R, p = self._chain(qf)
        tool_R, tool_p = self._tool(R, p)
        B = qf.shape[0]
        flat = torch.cat([R.reshape(-1, B), p.reshape(-1, B)])  # (96, B)
        mask = self.taxel_joint_mask
        W = self.pad_matrix
        n_pads = len(TAXELS)
        if taxels is not None:
            idx = torch.as_tensor(taxels, device=W.device, dtype=torch.long)
            mask = mask[idx]
            # Only the selected pads' rows of the geometry matrix: [positions; normals] of K pads.
            rows = W.view(2, n_pads, 3, -1)[:, idx]
            n_pads = len(idx)
            W = rows.reshape(2 * n_pads * 3, -1)
        geo = (W @ flat).view(2, n_pads, 3, B)  # positions, normals
        x, n = geo[0], geo[1]

        taxel_J = tool_J = None
        if jacobians:
            z, o = R[1:, :, 2], p[1:]  # joint j turns about z of link j+1 at its origin: (7, 3, B)
            w = torch.linalg.cross(z, o, dim=1)  # z_j x p_j
            J = torch.empty(x.shape[0], 3, gen3.N_JOINTS, B, dtype=x.dtype, device=x.device)
            zc, xc = z[None], x[:, None]  # (1, 7, 3, B), (K, 1, 3, B)
            for a, (b_, c_) in enumerate(((1, 2), (2, 0), (0, 1))):
                torch.mul(zc[:, :, b_], xc[:, :, c_], out=J[:, a])
                J[:, a].addcmul_(zc[:, :, c_], xc[:, :, b_], value=-1.0).sub_(w[None, :, a])
            taxel_J = self._batch_first(J.mul_(mask), batch)  # (..., K, 3, 7)
            if tool_jacobian:
                lin = torch.linalg.cross(z, tool_p[None] - o, dim=1)  # (7, 3, B)
                tool_J = self._batch_first(torch.cat([lin, z], dim=1).transpose(0, 1), batch)  # (..., 6, 7)
        return KinematicsResult(
            link_poses=self._batch_first(self._homogeneous(R, p), batch) if links else None,
            tool_pose=self._batch_first(self._homogeneous(tool_R, tool_p), batch),
            taxel_positions=self._batch_first(x, batch),
            taxel_normals=self._batch_first(n, batch),
            taxel_jacobians=taxel_J,
            tool_jacobian=tool_J,
        )

    def link_frames(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Rotations (..., 8, 3, 3) and origins (..., 8, 3) of base_link..bracelet_link."""
        qf, batch = self._prepare(q)
        R, p = self._chain(qf)
        return self._batch_first(R, batch), self._batch_first(p, batch)

    def tool_pose(self, q: torch.Tensor) -> torch.Tensor:
        """(..., 4, 4) tool flange pose."""
        qf, batch = self._prepare(q)
        tool_R, tool_p = self._tool(*self._chain(qf))
        return self._batch_first(self._homogeneous(tool_R, tool_p), batch)
