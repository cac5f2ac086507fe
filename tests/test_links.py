"""Link interaction: the closest point of a link to an obstacle (against brute force) and the
link torques against the thesis' planar Jacobians (eq. 7.55)."""

from __future__ import annotations

import mujoco
import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ddarm.potentials import Avoidance, Box, Obstacle, Rectangle
from ddarm.potentials.links import (
    closest_point_on_link,
    closest_samples,
    link_samples,
    link_torques,
)

coord = st.floats(-2.0, 2.0)


@settings(max_examples=15, deadline=None)
@given(ax=coord, ay=coord, bx=coord, by=coord, angle=st.floats(-3.0, 3.0))
@example(ax=0.0, ay=0.0, bx=1.0, by=1.0, angle=2.2250738585e-313)  # a subnormal coordinate
def test_closest_point_matches_brute_force(ax, ay, bx, by, angle):
    """The closest link point's K is the smallest K over 501 points along the link (to 1e-6)."""
    rect = Rectangle(centre=(0.2, -0.1), orientation=angle, width=0.6, height=0.3)
    obs = Obstacle(rect, Avoidance(0.1), alpha=5.0)
    a, b = np.array([ax, ay]), np.array([bx, by])
    _, k, _ = closest_point_on_link(obs, a, b)
    t = np.linspace(0.0, 1.0, 501)[:, None]
    brute = rect.pseudo_distance(a + t * (b - a), 5.0).min()
    assert k <= brute + 1e-6


def test_closest_point_3d_box():
    """In 3D, a link passing over a box touches K's minimum above the box's centre."""
    box = Box(centre=(0.0, 0.0, 0.0), width=0.2, height=0.2, depth=0.2)
    obs = Obstacle(box, Avoidance(0.1), alpha=5.0)
    p, k, t = closest_point_on_link(obs, np.array([-1.0, 0.0, 0.5]), np.array([1.0, 0.0, 0.5]))
    assert abs(t - 0.5) < 1e-4 and abs(p[0]) < 1e-4 and k > 0


def test_unrefined_closest_point_is_the_chain_scans_best_sample():
    """Unrefined, a link's closest point is its minimum-K sample in the scan of the whole
    chain (``link_samples``, ``closest_samples``: the point the planar arms' link force acts
    at); the refinement never finds a larger K."""
    rect = Rectangle(centre=(1.2, 1.0), orientation=0.4, width=0.6, height=0.3)
    obs = Obstacle(rect, Avoidance(0.1), alpha=5.0)
    joints = np.array([[0.0, 0.0], [0.4, 1.6], [2.3, 1.9]])
    pts = link_samples(joints, 17)
    K = obs.distance(pts)
    best = closest_samples(K, 2)
    for i in range(2):
        p, k, _ = closest_point_on_link(obs, joints[i], joints[i + 1], n=17, refine=False)
        np.testing.assert_array_equal(p, pts[best[i]])
        np.testing.assert_allclose(k, K[best[i]], rtol=1e-12)
        assert closest_point_on_link(obs, joints[i], joints[i + 1], n=17)[1] <= k


_PLANAR2 = """<mujoco><compiler angle="radian"/><worldbody>
<body name="l1"><joint name="q1" type="hinge" axis="0 0 1"/>
<geom type="capsule" fromto="0 0 0 1 0 0" size="0.02"/>
<body name="l2" pos="1 0 0"><joint name="q2" type="hinge" axis="0 0 1"/>
<geom type="capsule" fromto="0 0 0 0.8 0 0" size="0.02"/>
</body></body></worldbody></mujoco>"""


def test_link_torques_are_eq_7_55():
    """A force at lever arm a2 on link 2 of a planar two-link arm gives τ = J₂ᵀ F of eq. 7.55,
    J₂ᵀ = [[−l1 S1 − a2 S12, l1 C1 + a2 C12], [−a2 S12, a2 C12]]."""
    m = mujoco.MjModel.from_xml_string(_PLANAR2)
    d = mujoco.MjData(m)
    q1, q2, l1, a2 = 0.4, -0.9, 1.0, 0.5
    d.qpos[:] = [q1, q2]
    mujoco.mj_forward(m, d)
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
    point = np.array([l1 * c1 + a2 * c12, l1 * s1 + a2 * s12, 0.0])
    F = np.array([0.3, -1.2, 0.0])
    tau = link_torques(m, d, m.body("l2").id, point, F)
    JT = np.array([[-l1 * s1 - a2 * s12, l1 * c1 + a2 * c12], [-a2 * s12, a2 * c12]])
    np.testing.assert_allclose(tau, JT @ F[:2], atol=1e-12)
