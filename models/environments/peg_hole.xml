<!-- A chamfered round hole for a peg (ddarm.plant.fixtures builds it when the model is
     composed), rendered by MuJoCo's contact: the fixture's top face at z = 0.25 m, the hole's
     axis vertical through (0.4, 0.35). The bore's diameter is the tool's (the peg's 10 mm) plus
     the diametral clearance; the chamfer widens the mouth by its width at its angle from the
     axis. The fixture is a ring of boxes 40 mm in radius; its floor, this file's one geom, is
     moved to the hole's depth. plant.environment_params' clearance_m, chamfer_width_m,
     chamfer_angle_deg and hole_depth_m override the defaults below, as stiffness, damping and
     friction do the contact's. -->
<mujoco model="peg_hole">
  <custom>
    <text name="ddarm_description" data="a chamfered hole for a peg, rendered by MuJoCo's contact: 0.1 mm diametral clearance, a 2.5 mm chamfer at 45°, 25 mm deep; 2e5 N/m, 30 N·s/m, μ 0.3"/>
    <text name="ddarm_pressing_direction" data="-z"/>
    <text name="ddarm_fixture" data="chamfered_hole"/>
    <numeric name="ddarm_timestep_s" data="0.0003333333333333333"/>
    <numeric name="ddarm_stiffness_N_per_m" data="200000"/>
    <numeric name="ddarm_damping_Ns_per_m" data="30"/>
    <numeric name="ddarm_friction" data="0.3"/>
    <numeric name="ddarm_clearance_m" data="0.0001"/>
    <numeric name="ddarm_chamfer_width_m" data="0.0025"/>
    <numeric name="ddarm_chamfer_angle_deg" data="45"/>
    <numeric name="ddarm_hole_depth_m" data="0.025"/>
  </custom>
  <worldbody>
    <body name="surface" pos="0.4 0.35 0.25">
      <geom name="hole_floor" type="box" size="0.04 0.04 0.005" pos="0 0 -0.03"
            contype="0" conaffinity="1" rgba="0.5 0.5 0.55 1"/>
    </body>
  </worldbody>
</mujoco>
