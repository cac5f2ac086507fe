"""The pose error and the null-space projection that a redundant arm's hold and its start's
inverse kinematics share (:mod:`ddarm.control.posture`,
:meth:`ddarm.dynamics.ArmModel.inverse_kinematics_pose`)."""

from __future__ import annotations

import numpy as np

#: The damping of J Jᵀ's inverse near a singular configuration (added to its diagonal).
_DAMPING = 1e-8


def orientation_error(R_world: np.ndarray, R_ref_world: np.ndarray) -> np.ndarray:
    """e_o = ½ Σᵢ rᵢ × r_d,i (3,) of the frame R = [r₁ r₂ r₃] against R_d: for a small
    rotation δθ (world frame) that takes R to R_d, e_o ≈ δθ."""
    return 0.5 * (
        np.cross(R_world[:, 0], R_ref_world[:, 0])
        + np.cross(R_world[:, 1], R_ref_world[:, 1])
        + np.cross(R_world[:, 2], R_ref_world[:, 2])
    )


def null_space_projection(J: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """(I − Jᵀ J⁺ᵀ) τ (n,): the part of ``tau`` that applies no wrench at the tool, with
    J⁺ᵀ = (J Jᵀ)⁻¹ J (J (6, n) of full row rank; lightly damped near a singularity)."""
    JJt = J @ J.T
    JJt[np.diag_indices(JJt.shape[0])] += _DAMPING
    return tau - J.T @ np.linalg.solve(JJt, J @ tau)
