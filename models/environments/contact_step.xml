<!-- A plane with a step edge, rendered by MuJoCo's contact (ddarm.plant.contact): the lower face
     at z = 0.30 m through the tool's start (0.4, 0.35, 0.30), and 0.1 m along -x from it (at
     x = 0.3 m) an edge up to a face 5 mm higher, which runs on to x = 0.0. Both faces are 0.8 m
     wide and 0.1 m thick. -->
<mujoco model="contact_step">
  <custom>
    <text name="ddarm_description" data="a fixed plane with a 5 mm step edge at x = 0.3 m (rising along -x), rendered by MuJoCo's contact: 13000 N/m, 26.3 N·s/m, μ 0.3"/>
    <text name="ddarm_pressing_direction" data="-z"/>
    <numeric name="ddarm_timestep_s" data="0.0003333333333333333"/>
    <numeric name="ddarm_stiffness_N_per_m" data="13000"/>
    <numeric name="ddarm_damping_Ns_per_m" data="26.3"/>
    <numeric name="ddarm_friction" data="0.3"/>
  </custom>
  <worldbody>
    <body name="surface" pos="0.4 0.35 0.30">
      <geom name="surface" type="box" size="0.4 0.4 0.05" pos="0 0 -0.05"
            contype="0" conaffinity="1" rgba="0.2 0.6 0.5 1"/>
      <geom name="step" type="box" size="0.15 0.4 0.0525" pos="-0.25 0 -0.0475"
            contype="0" conaffinity="1" rgba="0.25 0.65 0.55 1"/>
    </body>
  </worldbody>
</mujoco>
