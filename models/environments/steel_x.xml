<!-- The angle-iron face (section 6.6): a vertical face pressed along world +x, less stiff than
     the pedestal top but much stiffer than the soft surface: 1 kg on k = 4e5 N/m,
     c = 200 N·s/m. The face is at x = 0.42 m, facing -x, centred on the tool at y = 0.35 m. -->
<mujoco model="steel_x">
  <compiler inertiafromgeom="false"/>
  <!-- what ddarm reads of an environment (README, "Your own environment") -->
  <custom>
    <text name="ddarm_description" data="angle-iron face, pressed along +x: 1 kg on 4e5 N/m, 200 N·s/m"/>
    <text name="ddarm_pressing_direction" data="+x"/>
    <numeric name="ddarm_timestep_s" data="8.333333333333333e-05"/>
  </custom>
  <worldbody>
    <body name="surface" pos="0.42 0.35 0.35">
      <inertial pos="0 0 0" mass="1.0" diaginertia="1e-4 1e-4 1e-4"/>
      <joint name="normal" type="slide" axis="1 0 0" stiffness="4e5" damping="200"/>
      <geom name="surface" type="box" size="0.005 0.08 0.08" pos="0.005 0 0"
            contype="0" conaffinity="1" condim="1" solref="0.0007 1"
            solimp="0.99 0.99 0.001 0.5 2" rgba="0.55 0.55 0.6 1"/>
    </body>
  </worldbody>
</mujoco>
