<?xml version="1.0"?>
<!-- A table-top cabinet with one drawer, for Mug Cleanup (worlds/mug_cleanup.yaml).
     Frame of the cabinet: origin at the centre of its footprint on the table,
     x towards its back, z up; the drawer opens towards -x. Units: SI.
     Outer size 0.30 x 0.32 x 0.18 m; the opening is 0.28 wide and 0.14 high.
     The drawer's inside is 0.25 deep (x), 0.24 wide and 0.09 high; its handle
     is a T: a 2.5 cm stem from the front panel and a crossbar 4.5 cm wide (y),
     1.5 cm deep and 2 cm high, which a top-down grasp closing along y pinches
     by its ends. -->
<robot name="cabinet_drawer">
  <material name="cabinet_white"><color rgba="0.86 0.85 0.80 1.0"/></material>
  <material name="drawer_wood"><color rgba="0.70 0.52 0.34 1.0"/></material>
  <material name="handle_steel"><color rgba="0.45 0.47 0.50 1.0"/></material>

  <link name="cabinet">
    <inertial><mass value="10.0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <!-- bottom, top, left, right and back walls -->
    <visual><origin xyz="0 0 0.01"/><geometry><box size="0.30 0.32 0.02"/></geometry><material name="cabinet_white"/></visual>
    <visual><origin xyz="0 0 0.17"/><geometry><box size="0.30 0.32 0.02"/></geometry><material name="cabinet_white"/></visual>
    <visual><origin xyz="0 0.15 0.09"/><geometry><box size="0.30 0.02 0.14"/></geometry><material name="cabinet_white"/></visual>
    <visual><origin xyz="0 -0.15 0.09"/><geometry><box size="0.30 0.02 0.14"/></geometry><material name="cabinet_white"/></visual>
    <visual><origin xyz="0.14 0 0.09"/><geometry><box size="0.02 0.28 0.14"/></geometry><material name="cabinet_white"/></visual>
    <collision><origin xyz="0 0 0.01"/><geometry><box size="0.30 0.32 0.02"/></geometry></collision>
    <collision><origin xyz="0 0 0.17"/><geometry><box size="0.30 0.32 0.02"/></geometry></collision>
    <collision><origin xyz="0 0.15 0.09"/><geometry><box size="0.30 0.02 0.14"/></geometry></collision>
    <collision><origin xyz="0 -0.15 0.09"/><geometry><box size="0.30 0.02 0.14"/></geometry></collision>
    <collision><origin xyz="0.14 0 0.09"/><geometry><box size="0.02 0.28 0.14"/></geometry></collision>
  </link>

  <!-- The drawer frame sits 2.5 mm above the cabinet's floor; q = 0 is
       closed, q = 0.22 m fully open. Damping and Coulomb friction make it
       slide as a wooden drawer does, and stay where it is left. -->
  <joint name="drawer_slide" type="prismatic">
    <parent link="cabinet"/>
    <child link="drawer"/>
    <origin xyz="0 0 0.0225"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.0" upper="0.22" effort="100" velocity="1.0"/>
    <dynamics damping="4.0" friction="1.5"/>
  </joint>

  <link name="drawer">
    <inertial><origin xyz="-0.03 0 0.04"/><mass value="0.6"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.006"/></inertial>
    <!-- floor, side walls, back wall, front panel, handle bar and its two standoffs -->
    <visual><origin xyz="-0.015 0 0.005"/><geometry><box size="0.27 0.26 0.01"/></geometry><material name="drawer_wood"/></visual>
    <visual><origin xyz="-0.015 0.125 0.055"/><geometry><box size="0.27 0.01 0.09"/></geometry><material name="drawer_wood"/></visual>
    <visual><origin xyz="-0.015 -0.125 0.055"/><geometry><box size="0.27 0.01 0.09"/></geometry><material name="drawer_wood"/></visual>
    <visual><origin xyz="0.115 0 0.055"/><geometry><box size="0.01 0.24 0.09"/></geometry><material name="drawer_wood"/></visual>
    <visual><origin xyz="-0.1605 0 0.0675"/><geometry><box size="0.015 0.32 0.135"/></geometry><material name="drawer_wood"/></visual>
    <visual><origin xyz="-0.1805 0 0.08"/><geometry><box size="0.025 0.015 0.015"/></geometry><material name="handle_steel"/></visual>
    <visual><origin xyz="-0.2005 0 0.08"/><geometry><box size="0.015 0.045 0.02"/></geometry><material name="handle_steel"/></visual>
    <collision><origin xyz="-0.015 0 0.005"/><geometry><box size="0.27 0.26 0.01"/></geometry></collision>
    <collision><origin xyz="-0.015 0.125 0.055"/><geometry><box size="0.27 0.01 0.09"/></geometry></collision>
    <collision><origin xyz="-0.015 -0.125 0.055"/><geometry><box size="0.27 0.01 0.09"/></geometry></collision>
    <collision><origin xyz="0.115 0 0.055"/><geometry><box size="0.01 0.24 0.09"/></geometry></collision>
    <collision><origin xyz="-0.1605 0 0.0675"/><geometry><box size="0.015 0.32 0.135"/></geometry></collision>
    <collision><origin xyz="-0.1805 0 0.08"/><geometry><box size="0.025 0.015 0.015"/></geometry></collision>
    <collision><origin xyz="-0.2005 0 0.08"/><geometry><box size="0.015 0.045 0.02"/></geometry></collision>
  </link>
</robot>
