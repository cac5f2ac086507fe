<!-- ddarm planar3: a three-link (redundant) planar arm in a horizontal plane for the
     artificial-potential simulations of thesis §7.6. Links of 3.5, 3.5 and 3 units (the reach
     of planar2), 1 kg per unit length, uniform rods, revolute joints about z, no gravity in
     the plane, torque motors without limits. Sites mark each link's ends. -->
<mujoco model="planar3">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.02" integrator="implicitfast" gravity="0 0 0"/>
  <default>
    <geom contype="0" conaffinity="0" type="capsule" size="0.15" rgba="0.6 0.6 0.65 1"/>
    <joint type="hinge" axis="0 0 1" damping="0.2"/>
    <site size="0.1"/>
  </default>
  <worldbody>
    <geom name="base" type="cylinder" size="0.4 0.1" rgba="0.3 0.3 0.35 1"/>
    <body name="link1">
      <joint name="j1"/>
      <inertial pos="1.75 0 0" mass="0.7" diaginertia="0.001 0.715 0.715"/>
      <geom name="link1" fromto="0 0 0 3.5 0 0"/>
      <site name="link1_start" pos="0 0 0"/>
      <body name="link2" pos="3.5 0 0">
        <joint name="j2"/>
        <inertial pos="1.75 0 0" mass="0.7" diaginertia="0.001 0.715 0.715"/>
        <geom name="link2" fromto="0 0 0 3.5 0 0"/>
        <site name="link2_start" pos="0 0 0"/>
        <body name="link3" pos="3.5 0 0">
          <joint name="j3"/>
          <inertial pos="1.5 0 0" mass="0.6" diaginertia="0.001 0.45 0.45"/>
          <geom name="link3" fromto="0 0 0 3 0 0"/>
          <site name="link3_start" pos="0 0 0"/>
          <site name="tip" pos="3 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" gear="1"/>
    <motor name="m2" joint="j2" gear="1"/>
    <motor name="m3" joint="j3" gear="1"/>
  </actuator>
</mujoco>
