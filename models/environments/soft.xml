<!-- The thesis' modelled environment (section 2.7.5): a 0.04 kg surface on a spring-damper,
     k3 = 13000 N/m, c3 = 26.3 N·s/m, pressed along world -z. Its top face is at z = 0.30 m. -->
<mujoco model="soft">
  <compiler inertiafromgeom="false"/>
  <!-- what ddarm reads of an environment (README, "Your own environment") -->
  <custom>
    <text name="ddarm_description" data="the thesis' modelled surface: 0.04 kg on k3 = 13000 N/m, c3 = 26.3 N·s/m, along -z"/>
    <text name="ddarm_pressing_direction" data="-z"/>
    <numeric name="ddarm_timestep_s" data="0.0003333333333333333"/>
  </custom>
  <worldbody>
    <body name="surface" pos="0.4 0.35 0.30">
      <inertial pos="0 0 0" mass="0.04" diaginertia="1e-4 1e-4 1e-4"/>
      <joint name="normal" type="slide" axis="0 0 1" stiffness="13000" damping="26.3"/>
      <geom name="surface" type="box" size="0.08 0.08 0.005" pos="0 0 -0.005"
            contype="0" conaffinity="1" condim="1" solref="0.0007 1"
            solimp="0.99 0.99 0.001 0.5 2" rgba="0.2 0.5 0.8 1"/>
    </body>
  </worldbody>
</mujoco>
