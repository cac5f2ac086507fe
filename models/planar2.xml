<!-- ddarm planar2: a two-link planar arm in a horizontal plane for the artificial-potential
     simulations of thesis §7.6. Links of 5 units and 1 kg, uniform rods, revolute joints about z,
     no gravity in the plane, torque motors without limits. The sites mark each link's ends:
     the link interaction of §7.6.2 samples the segments between them. Units are the thesis'
     (unit lengths, unit masses, seconds). -->
<mujoco model="planar2">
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
      <inertial pos="2.5 0 0" mass="1" diaginertia="0.001 2.083 2.083"/>
      <geom name="link1" fromto="0 0 0 5 0 0"/>
      <site name="link1_start" pos="0 0 0"/>
      <body name="link2" pos="5 0 0">
        <joint name="j2"/>
        <inertial pos="2.5 0 0" mass="1" diaginertia="0.001 2.083 2.083"/>
        <geom name="link2" fromto="0 0 0 5 0 0"/>
        <site name="link2_start" pos="0 0 0"/>
        <site name="tip" pos="5 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" gear="1"/>
    <motor name="m2" joint="j2" gear="1"/>
  </actuator>
</mujoco>
