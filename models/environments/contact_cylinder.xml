<!-- A horizontal cylinder rendered by MuJoCo's contact (ddarm.plant.contact): its axis along
     world y, its top line through the tool's start (0.4, 0.35, 0.30), radius 0.1 m
     (plant.environment_params.radius_m sets it; the axis moves down with it), 0.4 m long.
     Following it from the top over 90° of arc ends on its side at x = 0.4 - R. -->
<mujoco model="contact_cylinder">
  <custom>
    <text name="ddarm_description" data="a fixed horizontal cylinder (axis along y) rendered by MuJoCo's contact: R 0.1 m, 13000 N/m, 26.3 N·s/m, μ 0.3"/>
    <text name="ddarm_pressing_direction" data="-z"/>
    <numeric name="ddarm_timestep_s" data="0.0003333333333333333"/>
    <numeric name="ddarm_stiffness_N_per_m" data="13000"/>
    <numeric name="ddarm_damping_Ns_per_m" data="26.3"/>
    <numeric name="ddarm_friction" data="0.3"/>
  </custom>
  <worldbody>
    <body name="surface" pos="0.4 0.35 0.30">
      <geom name="surface" type="cylinder" size="0.1 0.2" pos="0 0 -0.1" quat="0.7071067811865476 0.7071067811865476 0 0"
            contype="0" conaffinity="1" rgba="0.2 0.6 0.5 1"/>
    </body>
  </worldbody>
</mujoco>
