<!-- ddarm: the compliant force-sensor joint and the tool, composed onto an arm's "flange"
     site (ddarm.plant.compose): three slide joints along the tool's axes carry the lumped
     stiffness k2 and damping c2 of the force sensor (thesis eqs. 2.33-2.35, the DD Arm II's
     parameters of section 2.7.5: k2 = 5e5 N/m, c2 = 3651 N s/m), and the tool beyond them
     weighs 0.10 kg, its tip 0.12 m from the flange. Only the tool tip collides.
     plant.sensor_stiffness_N_per_m and plant.sensor_damping_Ns_per_m override k2 and c2. -->
<mujoco model="force_sensor">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
    <default class="sensor">
      <joint type="slide" stiffness="5e5" damping="3651" armature="0"/>
    </default>
  </default>
  <worldbody>
    <body name="tool">
      <inertial pos="0 0 -0.06" mass="0.1" diaginertia="1.05e-4 1.05e-4 7.2e-6"/>
      <joint name="sensor_x" class="sensor" axis="1 0 0"/>
      <joint name="sensor_y" class="sensor" axis="0 1 0"/>
      <joint name="sensor_z" class="sensor" axis="0 0 1"/>
      <geom name="tool_shaft" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.012"/>
      <geom name="tool_tip" type="sphere" size="0.01" pos="0 0 -0.11"
            contype="1" conaffinity="0" condim="1" solref="0.0007 1"
            solimp="0.99 0.99 0.001 0.5 2" rgba="0.9 0.2 0.2 1"/>
      <site name="tool_tip" pos="0 0 -0.12" size="0.003"/>
    </body>
  </worldbody>
</mujoco>
