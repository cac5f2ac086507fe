<!-- The steel pedestal's top surface, the stiffest point of the work cell (section 6.6):
     a 1 kg top plate on k = 2e6 N/m, c = 400 N·s/m, pressed along world -z, top at z = 0.30 m. -->
<mujoco model="steel_z">
  <compiler inertiafromgeom="false"/>
  <!-- what ddarm reads of an environment (README, "Your own environment") -->
  <custom>
    <text name="ddarm_description" data="steel pedestal top, the stiffest point: 1 kg on 2e6 N/m, 400 N·s/m, along -z"/>
    <text name="ddarm_pressing_direction" data="-z"/>
    <numeric name="ddarm_timestep_s" data="8.333333333333333e-05"/>
  </custom>
  <worldbody>
    <body name="surface" pos="0.4 0.35 0.30">
      <inertial pos="0 0 0" mass="1.0" diaginertia="1e-4 1e-4 1e-4"/>
      <joint name="normal" type="slide" axis="0 0 1" stiffness="2e6" damping="400"/>
      <geom name="surface" type="box" size="0.08 0.08 0.005" pos="0 0 -0.005"
            contype="0" conaffinity="1" condim="1" solref="0.0007 1"
            solimp="0.99 0.99 0.001 0.5 2" rgba="0.55 0.55 0.6 1"/>
    </body>
  </worldbody>
</mujoco>
