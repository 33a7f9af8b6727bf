<?xml version="1.0"?>
<!-- A countertop combi oven with a side-hinged door, for Baking (worlds/baking.yaml).
     Frame of the oven: origin at the centre of its footprint on the table,
     x towards its back, z up; the opening faces -x. Units: SI.
     Outer size 0.34 x 0.34 x 0.50 m (walls 2 cm, floor and roof 3 cm); the
     chamber is 0.32 deep (x from -0.17 to 0.15), 0.30 wide and 0.44 high
     (z from 0.03 to 0.47). Rails on the side walls carry one wire rack whose
     top is at z 0.10: a frame with nine wires along x, 3 cm apart, which
     spans x from -0.16 to 0.14. Two more pairs of rails (z 0.22 and 0.34) are
     empty, as in a real combi oven. -->
<robot name="combi_oven">
  <material name="oven_steel"><color rgba="0.72 0.73 0.75 1.0"/></material>
  <material name="chamber_dark"><color rgba="0.25 0.25 0.27 1.0"/></material>
  <material name="rack_chrome"><color rgba="0.85 0.86 0.88 1.0"/></material>
  <material name="door_glass"><color rgba="0.12 0.14 0.16 1.0"/></material>
  <material name="handle_black"><color rgba="0.08 0.08 0.08 1.0"/></material>

  <link name="oven">
    <inertial><mass value="30.0"/><inertia ixx="1.0" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="1.0"/></inertial>
    <!-- floor, roof, left (+y) and right (-y) walls, back wall -->
    <visual><origin xyz="0 0 0.015"/><geometry><box size="0.34 0.34 0.03"/></geometry><material name="oven_steel"/></visual>
    <visual><origin xyz="0 0 0.485"/><geometry><box size="0.34 0.34 0.03"/></geometry><material name="oven_steel"/></visual>
    <visual><origin xyz="0 0.16 0.25"/><geometry><box size="0.34 0.02 0.44"/></geometry><material name="oven_steel"/></visual>
    <visual><origin xyz="0 -0.16 0.25"/><geometry><box size="0.34 0.02 0.44"/></geometry><material name="oven_steel"/></visual>
    <visual><origin xyz="0.16 0 0.25"/><geometry><box size="0.02 0.30 0.44"/></geometry><material name="chamber_dark"/></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><box size="0.34 0.34 0.03"/></geometry></collision>
    <collision><origin xyz="0 0 0.485"/><geometry><box size="0.34 0.34 0.03"/></geometry></collision>
    <collision><origin xyz="0 0.16 0.25"/><geometry><box size="0.34 0.02 0.44"/></geometry></collision>
    <collision><origin xyz="0 -0.16 0.25"/><geometry><box size="0.34 0.02 0.44"/></geometry></collision>
    <collision><origin xyz="0.16 0 0.25"/><geometry><box size="0.02 0.30 0.44"/></geometry></collision>
    <!-- rails: 1.2 cm ledges on the side walls at three heights -->
    <visual><origin xyz="-0.01 0.144 0.091"/><geometry><box size="0.30 0.012 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 -0.144 0.091"/><geometry><box size="0.30 0.012 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 0.144 0.22"/><geometry><box size="0.30 0.012 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 -0.144 0.22"/><geometry><box size="0.30 0.012 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 0.144 0.34"/><geometry><box size="0.30 0.012 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 -0.144 0.34"/><geometry><box size="0.30 0.012 0.006"/></geometry><material name="rack_chrome"/></visual>
    <collision><origin xyz="-0.01 0.144 0.091"/><geometry><box size="0.30 0.012 0.006"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.144 0.091"/><geometry><box size="0.30 0.012 0.006"/></geometry></collision>
    <collision><origin xyz="-0.01 0.144 0.22"/><geometry><box size="0.30 0.012 0.006"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.144 0.22"/><geometry><box size="0.30 0.012 0.006"/></geometry></collision>
    <collision><origin xyz="-0.01 0.144 0.34"/><geometry><box size="0.30 0.012 0.006"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.144 0.34"/><geometry><box size="0.30 0.012 0.006"/></geometry></collision>
    <!-- the rack: side, front and back bars (top at 0.100) and nine wires -->
    <visual><origin xyz="-0.01 0.134 0.097"/><geometry><box size="0.30 0.008 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 -0.134 0.097"/><geometry><box size="0.30 0.008 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.156 0 0.097"/><geometry><box size="0.008 0.276 0.006"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="0.136 0 0.097"/><geometry><box size="0.008 0.276 0.006"/></geometry><material name="rack_chrome"/></visual>
    <collision><origin xyz="-0.01 0.134 0.097"/><geometry><box size="0.30 0.008 0.006"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.134 0.097"/><geometry><box size="0.30 0.008 0.006"/></geometry></collision>
    <collision><origin xyz="-0.156 0 0.097"/><geometry><box size="0.008 0.276 0.006"/></geometry></collision>
    <collision><origin xyz="0.136 0 0.097"/><geometry><box size="0.008 0.276 0.006"/></geometry></collision>
    <visual><origin xyz="-0.01 -0.12 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 -0.09 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 -0.06 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 -0.03 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 0.0 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 0.03 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 0.06 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 0.09 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <visual><origin xyz="-0.01 0.12 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry><material name="rack_chrome"/></visual>
    <collision><origin xyz="-0.01 -0.12 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.09 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.06 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 -0.03 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 0.0 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 0.03 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 0.06 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 0.09 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
    <collision><origin xyz="-0.01 0.12 0.098"/><geometry><box size="0.29 0.004 0.004"/></geometry></collision>
  </link>

  <!-- The door hangs on a vertical hinge at the opening's right-hand (-y)
       front edge, 1 cm in front of the oven's front face (the door's
       mid-plane). q = 0 is closed; q > 0 swings the free edge towards the
       arm (-x) and round to the right, up to 1.75 rad (100 degrees).
       Damping and Coulomb friction (0.3 N m, what the closing push must beat)
       keep it where it is left. -->
  <joint name="door_hinge" type="revolute">
    <parent link="oven"/>
    <child link="door"/>
    <origin xyz="-0.18 -0.17 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="1.75" effort="100" velocity="3.0"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>

  <!-- In the door's frame (the hinge's origin) the panel spans y from 0 to
       0.34 and z from 0.005 to 0.495, 2 cm thick; a glass window on its
       outside and a vertical bar handle 3 cm out from it near the free edge
       (y 0.31). -->
  <link name="door">
    <inertial><origin xyz="0 0.17 0.25"/><mass value="2.0"/><inertia ixx="0.06" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.02"/></inertial>
    <visual><origin xyz="0 0.17 0.25"/><geometry><box size="0.02 0.34 0.49"/></geometry><material name="oven_steel"/></visual>
    <visual><origin xyz="-0.0105 0.16 0.26"/><geometry><box size="0.001 0.24 0.32"/></geometry><material name="door_glass"/></visual>
    <visual><origin xyz="-0.03 0.31 0.25"/><geometry><box size="0.012 0.018 0.24"/></geometry><material name="handle_black"/></visual>
    <visual><origin xyz="-0.0175 0.31 0.14"/><geometry><box size="0.015 0.012 0.012"/></geometry><material name="handle_black"/></visual>
    <visual><origin xyz="-0.0175 0.31 0.36"/><geometry><box size="0.015 0.012 0.012"/></geometry><material name="handle_black"/></visual>
    <collision><origin xyz="0 0.17 0.25"/><geometry><box size="0.02 0.34 0.49"/></geometry></collision>
    <collision><origin xyz="-0.03 0.31 0.25"/><geometry><box size="0.012 0.018 0.24"/></geometry></collision>
    <collision><origin xyz="-0.0175 0.31 0.14"/><geometry><box size="0.015 0.012 0.012"/></geometry></collision>
    <collision><origin xyz="-0.0175 0.31 0.36"/><geometry><box size="0.015 0.012 0.012"/></geometry></collision>
  </link>
</robot>
