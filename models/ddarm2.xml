<!-- ddarm: a CMU DD Arm II-like six-DOF direct-drive SCARA with a compliant force-sensor joint.
     Joint 1 (shoulder) and joint 2 (elbow) turn about vertical axes, joint 3 slides along
     vertical z, joints 4-6 are a roll-pitch-roll wrist. Between the wrist's flange and the tool
     ddarm composes three slide joints along the tool's axes (models/sensors/force_sensor.xml):
     the lumped stiffness k2 and damping c2 of the force sensor and the outer arm (thesis
     eqs. 2.33-2.35, parameters of section 2.7.5).
     Masses: everything that moves with joint 3 up to the sensor spring weighs m_A = 1.46 kg;
     the tool beyond the spring weighs 0.10 kg and the soft environment's moving surface
     0.04 kg, so m_B = 0.14 kg. Units: m, kg, s, N, rad. Only the tool tip collides. -->
<mujoco model="ddarm2">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.000333333333333" integrator="implicitfast" gravity="0 0 -9.81" cone="pyramidal"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
    <joint armature="0" damping="0"/>
    <default class="wrist">
      <joint armature="0.02" damping="0.05"/>
    </default>
  </default>
  <custom>
    <!-- the Cartesian force drives joints 1-3 (through J_v transpose); the laws hold the wrist,
         joints 4-6, in joint space (section 6.1) -->
    <numeric name="ddarm_force_joints" data="3"/>
  </custom>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="base" type="cylinder" size="0.12 0.35" pos="0 0 0.35" rgba="0.3 0.3 0.35 1"/>
    <body name="link1" pos="0 0 0.7">
      <inertial pos="0.2 0 0" mass="8" diaginertia="0.0144 0.114 0.114"/>
      <joint name="j1" type="hinge" axis="0 0 1" range="-2.8 2.8"/>
      <geom name="link1" type="capsule" fromto="0 0 0 0.4 0 0" size="0.06"/>
      <body name="link2" pos="0.4 0 0">
        <inertial pos="0.175 0 0" mass="4" diaginertia="0.005 0.0433 0.0433"/>
        <joint name="j2" type="hinge" axis="0 0 1" range="-2.7 2.7"/>
        <geom name="link2" type="capsule" fromto="0 0 0 0.35 0 0" size="0.05"/>
        <body name="quill" pos="0.35 0 0">
          <inertial pos="0 0 0.1" mass="0.9" diaginertia="0.00695 0.00695 0.000405"/>
          <joint name="j3" type="slide" axis="0 0 1" range="-0.35 0.05"/>
          <geom name="quill" type="cylinder" size="0.03 0.15" pos="0 0 0.1"/>
          <body name="wrist_roll" pos="0 0 -0.06">
            <inertial pos="0 0 0" mass="0.2" diaginertia="6.8e-5 6.8e-5 1.23e-4"/>
            <joint name="j4" class="wrist" type="hinge" axis="0 0 1" range="-3.1 3.1"/>
            <geom name="wrist_roll" type="cylinder" size="0.035 0.01"/>
            <body name="wrist_pitch" pos="0 0 -0.03">
              <inertial pos="0 0 0" mass="0.16" diaginertia="5.76e-5 5.76e-5 5.76e-5"/>
              <joint name="j5" class="wrist" type="hinge" axis="0 1 0" range="-2.0 2.0"/>
              <geom name="wrist_pitch" type="sphere" size="0.03"/>
              <body name="wrist_flange" pos="0 0 -0.04">
                <inertial pos="0 0 -0.011" mass="0.2" diaginertia="1.0e-4 1.0e-4 1.6e-4"/>
                <joint name="j6" class="wrist" type="hinge" axis="0 0 1" range="-3.1 3.1"/>
                <geom name="wrist_flange" type="cylinder" size="0.03 0.01"/>
                <geom name="sensor_housing" type="cylinder" size="0.04 0.012" pos="0 0 -0.022" rgba="0.8 0.6 0.2 1"/>
                <!-- the force sensor and the tool are composed here (models/sensors/force_sensor.xml) -->
                <site name="flange" pos="0 0 -0.034" size="0.003"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" gear="1" ctrlrange="-200 200"/>
    <motor name="m2" joint="j2" gear="1" ctrlrange="-100 100"/>
    <motor name="m3" joint="j3" gear="1" ctrlrange="-150 150"/>
    <motor name="m4" joint="j4" gear="1" ctrlrange="-10 10"/>
    <motor name="m5" joint="j5" gear="1" ctrlrange="-10 10"/>
    <motor name="m6" joint="j6" gear="1" ctrlrange="-5 5"/>
  </actuator>
</mujoco>
