"""The hold of an arm whose every joint the Cartesian force drives: the tool's orientation and,
for a redundant arm, its posture in the null space of the tool Jacobian.

The DD Arm II drives the Cartesian force through joints 1-3 and its laws hold the wrist,
joints 4-6, in joint space (§6.1). A general arm (a seven-joint Panda) has no such split: the
force acts through J_vᵀ on every joint, and the loop adds, as it adds gravity,

    τ_hold = J_ωᵀ (K_o e_o − D_o ω) + (I − Jᵀ J⁺ᵀ) (K_n (q_r − q) − D_n q̇),

with e_o = ½ Σᵢ rᵢ × r_d,i the orientation error of the tool frame R = [r₁ r₂ r₃] against its
reference R_d, ω = J_ω q̇, J = [J_v; J_ω] (6, n) the tool Jacobian and J⁺ = Jᵀ (J Jᵀ)⁻¹.
The first term is a pure moment at the tool (J⁺ᵀ J_ωᵀ m = (0, m)); the second is the posture
law, projected so that it applies no wrench at the tool (J⁺ᵀ (I − Jᵀ J⁺ᵀ) = 0): it settles the
arm's self-motion, which neither the force nor the orientation sees, toward the start posture
q_r. Neither term is dynamically consistent (no M⁻¹ weighting): what the posture law
accelerates through the inertia couples into the tool's motion while it moves, and nothing at
rest.
"""

from __future__ import annotations

import numpy as np

from ddarm.control.gains import check_range, gains
from ddarm.dynamics.pose import null_space_projection, orientation_error


@gains
class PostureGains:
    """The orientation PD on the tool frame and the null-space posture PD (scenario
    ``[posture]``; used by arms whose Cartesian force drives every joint)."""

    orientation_kp_Nm_per_rad: float = 40.0
    orientation_kd_Nms_per_rad: float = 2.0
    null_kp_Nm_per_rad: float = 10.0
    null_kd_Nms_per_rad: float = 2.0

    def __post_init__(self) -> None:
        check_range("orientation_kp_Nm_per_rad", self.orientation_kp_Nm_per_rad, 0.0, 1e4)
        check_range("orientation_kd_Nms_per_rad", self.orientation_kd_Nms_per_rad, 0.0, 1e3)
        check_range("null_kp_Nm_per_rad", self.null_kp_Nm_per_rad, 0.0, 1e4)
        check_range("null_kd_Nms_per_rad", self.null_kd_Nms_per_rad, 0.0, 1e3)


class PostureHold:
    """τ_hold (see the module) for a reference orientation ``R_ref_world`` (3, 3) and rest
    posture ``q_rest`` (n,)."""

    def __init__(self, gains: PostureGains, R_ref_world: np.ndarray, q_rest: np.ndarray) -> None:
        self.gains = gains
        self.R_ref_world = np.array(R_ref_world, dtype=float)
        self.q_rest = np.array(q_rest, dtype=float)

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, R_world: np.ndarray, J: np.ndarray
    ) -> np.ndarray:
        """The hold's joint torques (n,) at the readings ``q``, ``qd``, the tool frame
        ``R_world`` and Jacobian ``J`` (6, n) the controller's model gives there."""
        g = self.gains
        Jw = J[3:]
        moment = g.orientation_kp_Nm_per_rad * orientation_error(R_world, self.R_ref_world)
        moment -= g.orientation_kd_Nms_per_rad * (Jw @ qd)
        posture = g.null_kp_Nm_per_rad * (self.q_rest - q) - g.null_kd_Nms_per_rad * qd
        return Jw.T @ moment + null_space_projection(J, posture)


__all__ = ["PostureGains", "PostureHold", "null_space_projection", "orientation_error"]
