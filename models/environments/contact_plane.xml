<!-- A plane rendered by MuJoCo's own contact (ddarm.plant.contact): fixed, 0.8 m square and 0.1 m thick (a hard impact cannot punch through its soft contact), its
     top face at z = 0.30 m through the tool's start (0.4, 0.35, 0.30). Its stiffness, damping
     and friction are the scenario's plant.environment_params (stiffness_N_per_m,
     damping_Ns_per_m, friction), the numerics below where it sets none; tilt_deg turns it
     about the world y axis through the start. -->
<mujoco model="contact_plane">
  <custom>
    <text name="ddarm_description" data="a fixed plane rendered by MuJoCo's contact: 13000 N/m, 26.3 N·s/m, μ 0.3 (tilt_deg turns it)"/>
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
    </body>
  </worldbody>
</mujoco>
