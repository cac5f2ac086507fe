<!-- ddarm: a geared seven-joint arm after the Franka Emika Panda, written from published
     parameters (shipped with ddarm: nothing is downloaded). The arm alone, without a force
     sensor or tool: ddarm composes those onto its flange (the site "flange") as for the DD Arm II.

     Kinematics: the manufacturer's modified Denavit-Hartenberg table (Craig's convention),
       joint  a [m]     d [m]   alpha [rad]
       1      0         0.333   0
       2      0         0       -pi/2
       3      0         0.316   pi/2
       4      0.0825    0       pi/2
       5      -0.0825   0.384   -pi/2
       6      0         0       pi/2
       7      0.088     0       pi/2
       flange 0         0.107   0
     each body placed at (a, -d sin alpha, d cos alpha), turned by alpha about x, its joint
     about its own z. At q = 0 the flange sits at (0.088, 0, 0.926) m, facing down. The site
     "flange" is the DH flange frame turned half a turn about x: ddarm's sensor part extends
     its tool along the site's -z (as on the DD Arm II, whose flange site points up).
     Link masses, centres of mass and inertias (in the link frames above): the feasible set
     identified by Gaz, Cognetti, Oliva, Robuffo Giordano and De Luca, "Dynamic identification
     of the Franka Emika Panda robot with retrieval of feasible parameters using
     penalty-based optimization", IEEE Robotics and Automation Letters 4(4), 2019.
     Joint friction: the same paper's sigmoid model saturates at phi1 / 2, taken here as each
     joint's Coulomb friction (frictionloss); it identifies no viscous term.
     Drives: harmonic gears, whose ratios and rotor inertias the manufacturer does not publish;
     the reflected rotor inertia N^2 J_rotor is taken as 0.1 kg m^2 on joints 1-4 (N = 100, a
     1e-5 kg m^2 rotor) and 0.03 on joints 5-7 (the smaller motors), as armature.
     Position and torque limits: the manufacturer's datasheet. Units: m, kg, s, N, rad. -->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.000333333333333" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.92 0.92 0.95 1"/>
    <joint type="hinge" axis="0 0 1" damping="0"/>
    <default class="large">
      <joint armature="0.1"/>
    </default>
    <default class="small">
      <joint armature="0.03"/>
    </default>
  </default>
  <custom>
    <!-- the posture a scenario starts from unless it sets start.posture_rad: the tool's
         orientation is this posture's, the start's inverse kinematics begins here, and the
         null-space posture law holds the self-motion nearest it (the manufacturer's "ready"
         posture, the flange facing down). No ddarm_force_joints: the force drives all seven. -->
    <numeric name="ddarm_posture" data="0 -0.785 0 -2.356 0 1.571 0.785"/>
  </custom>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="link0" type="cylinder" size="0.07 0.07" pos="0 0 0.07" rgba="0.3 0.3 0.35 1"/>
    <body name="link1" pos="0 0 0.333">
      <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684"
                fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
      <joint name="j1" class="large" range="-2.8973 2.8973" frictionloss="0.27308"/>
      <geom type="capsule" fromto="0 0 -0.26 0 0 0" size="0.06"/>
      <body name="link2" quat="0.70710678 -0.70710678 0 0">
        <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926"
                  fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
        <joint name="j2" class="large" range="-1.7628 1.7628" frictionloss="0.43612"/>
        <geom type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
        <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
          <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604"
                    fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
          <joint name="j3" class="large" range="-2.8973 2.8973" frictionloss="0.32034"/>
          <geom type="capsule" fromto="0 0 -0.2 0 0 0" size="0.06"/>
          <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
            <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895"
                      fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
            <joint name="j4" class="large" range="-3.0718 -0.0698" frictionloss="0.6397"/>
            <geom type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
            <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
              <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946"
                        fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
              <joint name="j5" class="small" range="-2.8973 2.8973" frictionloss="0.41952"/>
              <geom type="capsule" fromto="0 0 -0.26 0 0 0" size="0.05"/>
              <body name="link6" quat="0.70710678 0.70710678 0 0">
                <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555"
                          fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                <joint name="j6" class="small" range="-0.0175 3.7525" frictionloss="0.151505"/>
                <geom type="capsule" fromto="0 0 -0.03 0 0 0.03" size="0.05"/>
                <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                  <inertial pos="0.010517 -0.004252 0.061597" mass="0.735522"
                            fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                  <joint name="j7" class="small" range="-2.8973 2.8973" frictionloss="0.282445"/>
                  <geom type="cylinder" size="0.04 0.03" pos="0 0 0.077"/>
                  <site name="flange" pos="0 0 0.107" quat="0 1 0 0" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" ctrlrange="-87 87"/>
    <motor name="m2" joint="j2" ctrlrange="-87 87"/>
    <motor name="m3" joint="j3" ctrlrange="-87 87"/>
    <motor name="m4" joint="j4" ctrlrange="-87 87"/>
    <motor name="m5" joint="j5" ctrlrange="-12 12"/>
    <motor name="m6" joint="j6" ctrlrange="-12 12"/>
    <motor name="m7" joint="j7" ctrlrange="-12 12"/>
  </actuator>
</mujoco>
