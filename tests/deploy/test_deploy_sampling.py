"""Contact-aware sampling operators and the sampler's contract (nominal particle, shapes, shaping)."""

from __future__ import annotations

import numpy as np
import torch

from tactic_data.robot import N_TAXELS, BatchedKinematics
from tactic_deploy.config import SamplingConfig
from tactic_deploy.contacts import contact_state
from tactic_deploy.sampling import SAMPLERS, contact_operators

Q = torch.tensor([0.1, 0.5, -0.2, 1.6, 0.3, 0.8, 1.0], dtype=torch.float64)


def _contacts(forces: dict[int, float]):
    f = torch.zeros(N_TAXELS, dtype=torch.float64)
    for k, v in forces.items():
        f[k] = v
    return contact_state(Q, f, BatchedKinematics(dtype=torch.float64, limits="ignore"), 2.0, 30.0, 20.0, 6)


def test_operators_are_complementary_projectors():
    c = _contacts({3: 10.0, 9: 25.0, 14: 40.0, 18: 5.0})
    assert c.active.tolist() == [3, 9, 14, 18]
    G_force, G_null = contact_operators(c.normal_rows, c.rho, eps=1e-10)
    eye = torch.eye(7, dtype=torch.float64)
    torch.testing.assert_close(G_force + G_null, eye)
    J_tilde = c.rho[:, None] * c.normal_rows
    ridge_bound = 1e-10 / float(torch.linalg.svdvals(J_tilde).min()) ** 2  # what the ridge implies
    assert float((G_force @ G_force - G_force).abs().max()) < 10 * ridge_bound + 1e-12  # idempotent
    torch.testing.assert_close(G_force, G_force.T, atol=1e-10, rtol=0)
    assert float((J_tilde @ G_null).abs().max()) < 1e-7  # null-space motion leaves every normal distance
    # With the default ridge the identities hold to what the ridge implies.
    G_force, G_null = contact_operators(c.normal_rows, c.rho, eps=1e-4)
    # eigenvalues of G_force are s = σ²/(σ² + ε), so ‖G² − G‖ = max s(1 − s) <= ε / σ_min².
    sigma = torch.linalg.svdvals(J_tilde)
    s = sigma**2 / (sigma**2 + 1e-4)
    spectral = float(torch.linalg.matrix_norm(G_force @ G_force - G_force, ord=2))
    assert abs(spectral - float((s * (1 - s)).max())) < 1e-9
    assert spectral <= 1e-4 / float(sigma.min()) ** 2
    torch.testing.assert_close(G_force + G_null, eye)


def test_no_contact_means_zero_force_operator():
    c = _contacts({})
    G_force, G_null = contact_operators(c.normal_rows, c.rho, eps=1e-4)
    assert c.n_active == 0
    torch.testing.assert_close(G_force, torch.zeros(7, 7, dtype=torch.float64))
    torch.testing.assert_close(G_null, torch.eye(7, dtype=torch.float64))


def test_rho_saturates_and_safe_set_keeps_largest_forces():
    forces = {k: 21.0 + 2 * k for k in range(8)}  # 8 pads above F_safe = 20 N, the last two saturated
    c = _contacts(forces)
    assert float(c.rho.max()) == 1.0 and float(c.rho.min()) == 21.0 / 30.0
    assert c.safe.numel() == 6
    assert sorted(c.active[c.safe].tolist()) == [2, 3, 4, 5, 6, 7]


def test_sampler_keeps_nominal_and_shapes_noise_along_contacts():
    c = _contacts({9: 25.0})
    std = torch.full((7,), 0.3, dtype=torch.float64)
    nominal = torch.randn(8, 7, dtype=torch.float64) * 0.1
    cfg = SamplingConfig(sigma_force=1.0, sigma_null=0.0, sigma_min=0.0)
    g = torch.Generator().manual_seed(0)
    u = SAMPLERS.build("contact_aware", cfg, std).sample(nominal, 200, c, g)
    assert u.shape == (200, 8, 7)
    torch.testing.assert_close(u[0], nominal)
    # sigma_null = sigma_min = 0: every perturbation lies in the row space of the single contact row.
    row = c.normal_rows[0] / c.normal_rows[0].norm()
    noise = (u - nominal).reshape(-1, 7)
    residual = noise - (noise @ row)[:, None] * row
    assert float(residual.norm(dim=-1).max()) < 1e-3 * float(noise.norm(dim=-1).max())
    # The null-space sampler does the opposite: no normal motion at all.
    cfg = SamplingConfig(sigma_force=0.0, sigma_null=1.0, sigma_min=0.0, eps=1e-10)
    u = SAMPLERS.build("contact_aware", cfg, std).sample(nominal, 200, c, g)
    assert float(((u - nominal) @ c.normal_rows[0]).abs().max()) < 1e-6


def test_sigma_min_floor_gives_every_direction_noise():
    c = _contacts({9: 25.0})
    std = torch.full((7,), 0.3, dtype=torch.float64)
    cfg = SamplingConfig(sigma_force=0.0, sigma_null=0.0, sigma_min=0.1)
    u = SAMPLERS.build("contact_aware", cfg, std).sample(torch.zeros(8, 7, dtype=torch.float64), 4000, c,
                                                         torch.Generator().manual_seed(1))
    np.testing.assert_allclose(u[1:].reshape(-1, 7).std(0).numpy(), 0.03, rtol=0.05)


def test_pinocchio_and_torch_kinematics_give_the_same_contact_rows():
    from tactic_data.robot import Kinematics

    f = torch.zeros(N_TAXELS, dtype=torch.float64)
    f[[3, 9, 14, 21]] = torch.tensor([10.0, 25.0, 40.0, 5.0], dtype=torch.float64)
    a = contact_state(Q, f, BatchedKinematics(dtype=torch.float64, limits="ignore"), 2.0, 30.0, 20.0, 6)
    b = contact_state(Q, f, Kinematics(limits="ignore"), 2.0, 30.0, 20.0, 6)
    assert a.active.tolist() == b.active.tolist() and a.safe.tolist() == b.safe.tolist()
    torch.testing.assert_close(a.normal_rows, b.normal_rows, atol=1e-9, rtol=0)
