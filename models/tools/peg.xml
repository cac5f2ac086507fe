<!-- ddarm: a peg, the tool of an insertion (ddarm.plant.compose mounts it in place of the
     force sensor's sphere tip). A cylinder 10 mm in diameter and 40 mm long whose end face's
     centre is the tool tip (the site tool_tip, 0.12 m from the flange, where the sphere tip's
     lowest point was), held by a short shaft. The tool body's mass and inertia stay the force
     sensor file's (0.10 kg beyond the sensor spring). plant.tool_params.diameter_m and
     length_m override the cylinder's size; its end stays at the tool tip.
     A tool file holds a body named "tool" with a geom named "tool_tip" (the one that collides)
     and a site named "tool_tip" (the point the laws control); its other geoms are drawn only. -->
<mujoco model="peg">
  <custom>
    <text name="ddarm_description" data="a cylindrical peg, 10 mm in diameter and 40 mm long, its end face at the tool tip"/>
    <numeric name="ddarm_diameter_m" data="0.01"/>
    <numeric name="ddarm_length_m" data="0.04"/>
  </custom>
  <worldbody>
    <body name="tool">
      <geom name="tool_shaft" type="capsule" fromto="0 0 0 0 0 -0.07" size="0.012"
            contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
      <geom name="tool_tip" type="cylinder" size="0.005 0.02" pos="0 0 -0.1"
            contype="1" conaffinity="0" condim="1" rgba="0.85 0.65 0.2 1"/>
      <site name="tool_tip" pos="0 0 -0.12" size="0.003"/>
    </body>
  </worldbody>
</mujoco>
