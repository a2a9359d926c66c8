<?xml version="1.0"?>
<!--
  Stand-in for the Samsung Faraman AT2 (PUMA-type, 3 DOF) used by puma_sim_bridge.

  The real arm has no published model; these numbers are plausible values chosen so that
  the joint-space inertia M(q) (links below + reflected rotor inertia Jm*120^2, which is
  added in puma_sim_bridge/model.py and NOT folded in here) keeps
  ||I - M(q)^-1 diag(0.789, 0.713, 0.357)||_2 < 1 over the whole workspace, with and
  without the 3 kg payload (measured about 0.24..0.47 with 0 kg and 0.26..0.74 with 3 kg).

  Kinematics (all lengths in m, angles in rad):
    waist     revolute, vertical axis +z, 0.20 m above the base frame.
    shoulder  revolute, horizontal axis -y, 0.25 m above the waist joint and offset
              0.10 m sideways (+y) like a PUMA shoulder.
    elbow     revolute, axis -y (parallel to the shoulder), 0.25 m along the upper arm.
    payload   fixed joint, 0.25 m along the forearm (the tool tip).
  At q = (0, 0, 0) upper arm and forearm point horizontally along +x (arm stretched out);
  positive shoulder/elbow angles lift the arm, so holding it at q = 0 needs positive torque.

  Inertial parameters (COM in the link frame; inertia about the COM, kg m^2):
    turret     5.0 kg, COM (0, 0, 0.125), solid cylinder r 0.08 m, h 0.25 m:
               ixx = iyy = 5(3*0.08^2 + 0.25^2)/12 = 0.03404, izz = 5*0.08^2/2 = 0.016
    upper_arm  4.0 kg, COM (0.125, 0, 0), rod L 0.25 m, r 0.04 m along x:
               ixx = 4*0.04^2/2 = 0.0032, iyy = izz = 4*0.25^2/12 + 4*0.04^2/4 = 0.022433
    forearm    2.0 kg, COM (0.125, 0, 0), rod L 0.25 m, r 0.03 m along x:
               ixx = 2*0.03^2/2 = 0.0009, iyy = izz = 2*0.25^2/12 + 2*0.03^2/4 = 0.010867
    payload    3.0 kg (default; changed at run time by the model, inertia scaled with the
               mass), point-like solid sphere r 0.05 m: i = 0.4*3*0.05^2 = 0.003 each axis.

  No <dynamics damping/friction>: viscous and Coulomb/stiction friction are applied
  explicitly by the model so their values are known exactly.  No <collision> elements: the
  arm does not touch anything and self-collision is off.

  The <limit lower/upper> values equal the RobotParams defaults (+-170, +-135, +-150 deg).
  PyBullet would enforce them with its own constraint solver; the model widens PyBullet's
  limits and enforces RobotParams.position_lower/upper itself at the velocity level.
  effort = max continuous motor torque 0.637/0.637/0.319 N m times the 120:1 gear.
-->
<robot name="puma_at2">
  <material name="grey">
    <color rgba="0.6 0.6 0.6 1.0"/>
  </material>
  <material name="blue">
    <color rgba="0.2 0.3 0.8 1.0"/>
  </material>
  <material name="orange">
    <color rgba="0.9 0.5 0.1 1.0"/>
  </material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="waist" type="revolute">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="76.0"
           velocity="3.0"/>
  </joint>

  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0340417" ixy="0" ixz="0" iyy="0.0340417" iyz="0" izz="0.016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.25"/>
      </geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0.1 0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" effort="76.0"
           velocity="3.0"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0032" ixy="0" ixz="0" iyy="0.0224333" iyz="0" izz="0.0224333"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.25"/>
      </geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6179938779914944" upper="2.6179938779914944" effort="38.0"
           velocity="3.0"/>
  </joint>

  <link name="forearm">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0108667" iyz="0" izz="0.0108667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.25"/>
      </geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="payload_mount" type="fixed">
    <parent link="forearm"/>
    <child link="payload"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>

  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
      <material name="orange"/>
    </visual>
  </link>
</robot>
