<?xml version="1.0" encoding="utf-8"?>
<!--
  canine.urdf: foothold's default quadruped, shaped like the paper's "Canine".

  Conventions: z up, x forward, y left, SI units (m, kg, kg m^2, rad, N m, rad/s).
  Mass budget: trunk 12.0 kg + 4 legs x 1.5 kg (hip 0.55, thigh 0.60, shank 0.25, foot 0.10)
  = 18.0 kg.

  Each leg, in order from the trunk:
    <L>_haa        hip ab/adduction, revolute about x, at (+-0.22, +-0.09, 0) in the trunk frame
    <L>_hip        motor housing; the hip flexion joint sits 0.07 m further out (lateral offset)
    <L>_hfe        hip flexion/extension, revolute about y
    <L>_thigh      0.225 m long, pointing down (-z) at q = 0
    <L>_kfe        knee flexion/extension, revolute about y, at the thigh's end
    <L>_shank      0.225 m long
    <L>_foot_fixed fixed joint at the shank's end
    <L>_foot       ball foot: collision sphere of radius 0.02 m centred on the link origin

  Angle conventions (right-hand rule about the joint axis): at q = 0 the leg hangs straight down.
  Positive hfe swings the thigh backwards (the knee moves to -x); the knee only bends one way
  (kfe < 0, shank swings forwards), so the knees point backwards, like the Unitree A1.
  Nominal stance: haa = 0, hfe = 0.68, kfe = -1.36 puts the foot centre 0.35 m below the hip,
  directly under the hip flexion axis: the trunk origin stands about 0.37 m above the ground.

  Link inertias are those of simple solids (box trunk, cylinder hips, rods for thigh and shank,
  solid sphere foot) with the mass budget above. Thigh and shank collisions are thin cylinders that
  stop short of the joints; only the foot spheres are meant to touch the ground (a simulator may
  disable self contacts).
-->
<robot name="canine">
  <material name="body_grey">
    <color rgba="0.35 0.37 0.40 1.0"/>
  </material>
  <material name="leg_orange">
    <color rgba="0.95 0.45 0.10 1.0"/>
  </material>
  <material name="foot_black">
    <color rgba="0.05 0.05 0.05 1.0"/>
  </material>

  <!-- ============================ trunk (12 kg) ============================ -->
  <!-- Box 0.50 x 0.22 x 0.12 m: Ixx = m (y^2 + z^2) / 12 etc. -->
  <link name="trunk">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.50 0.22 0.12"/>
      </geometry>
      <material name="body_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.50 0.22 0.12"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.0628" ixy="0" ixz="0" iyy="0.2644" iyz="0" izz="0.2984"/>
    </inertial>
  </link>

  <!-- ============================ LF: left front ============================ -->
  <joint name="LF_haa" type="revolute">
    <origin xyz="0.22 0.09 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="LF_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.70" upper="0.70" effort="30" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <!-- Hip: motor housing, a cylinder along x (r 0.045 m, 0.08 m long), COM half-way to hfe. -->
  <link name="LF_hip">
    <visual>
      <origin xyz="0 0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.035 0" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.00056" ixy="0" ixz="0" iyy="0.00057" iyz="0" izz="0.00057"/>
    </inertial>
  </link>
  <joint name="LF_hfe" type="revolute">
    <origin xyz="0 0.07 0" rpy="0 0 0"/>
    <parent link="LF_hip"/>
    <child link="LF_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.60" upper="2.60" effort="35" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <!-- Thigh: 0.225 m, COM near the hip (knee motor drive sits high): rod inertia plus housing. -->
  <link name="LF_thigh">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="0.60"/>
      <inertia ixx="0.0030" ixy="0" ixz="0" iyy="0.0030" iyz="0" izz="0.00025"/>
    </inertial>
  </link>
  <joint name="LF_kfe" type="revolute">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="LF_thigh"/>
    <child link="LF_shank"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.70" upper="-0.20" effort="40" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <!-- Shank: 0.225 m light rod. -->
  <link name="LF_shank">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.00003"/>
    </inertial>
  </link>
  <joint name="LF_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="LF_shank"/>
    <child link="LF_foot"/>
  </joint>
  <!-- Foot: solid rubber ball, I = 2/5 m r^2. -->
  <link name="LF_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.10"/>
      <inertia ixx="0.000016" ixy="0" ixz="0" iyy="0.000016" iyz="0" izz="0.000016"/>
    </inertial>
  </link>

  <!-- ============================ RF: right front =========================== -->
  <!-- Mirror of LF in y: hip at y = -0.09, hip offset -0.07. -->
  <joint name="RF_haa" type="revolute">
    <origin xyz="0.22 -0.09 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RF_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.70" upper="0.70" effort="30" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="RF_hip">
    <visual>
      <origin xyz="0 -0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.035 0" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.00056" ixy="0" ixz="0" iyy="0.00057" iyz="0" izz="0.00057"/>
    </inertial>
  </link>
  <joint name="RF_hfe" type="revolute">
    <origin xyz="0 -0.07 0" rpy="0 0 0"/>
    <parent link="RF_hip"/>
    <child link="RF_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.60" upper="2.60" effort="35" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="RF_thigh">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="0.60"/>
      <inertia ixx="0.0030" ixy="0" ixz="0" iyy="0.0030" iyz="0" izz="0.00025"/>
    </inertial>
  </link>
  <joint name="RF_kfe" type="revolute">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="RF_thigh"/>
    <child link="RF_shank"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.70" upper="-0.20" effort="40" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="RF_shank">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.00003"/>
    </inertial>
  </link>
  <joint name="RF_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="RF_shank"/>
    <child link="RF_foot"/>
  </joint>
  <link name="RF_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.10"/>
      <inertia ixx="0.000016" ixy="0" ixz="0" iyy="0.000016" iyz="0" izz="0.000016"/>
    </inertial>
  </link>

  <!-- ============================ LB: left back ============================= -->
  <joint name="LB_haa" type="revolute">
    <origin xyz="-0.22 0.09 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="LB_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.70" upper="0.70" effort="30" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="LB_hip">
    <visual>
      <origin xyz="0 0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.035 0" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.00056" ixy="0" ixz="0" iyy="0.00057" iyz="0" izz="0.00057"/>
    </inertial>
  </link>
  <joint name="LB_hfe" type="revolute">
    <origin xyz="0 0.07 0" rpy="0 0 0"/>
    <parent link="LB_hip"/>
    <child link="LB_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.60" upper="2.60" effort="35" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="LB_thigh">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="0.60"/>
      <inertia ixx="0.0030" ixy="0" ixz="0" iyy="0.0030" iyz="0" izz="0.00025"/>
    </inertial>
  </link>
  <joint name="LB_kfe" type="revolute">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="LB_thigh"/>
    <child link="LB_shank"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.70" upper="-0.20" effort="40" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="LB_shank">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.00003"/>
    </inertial>
  </link>
  <joint name="LB_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="LB_shank"/>
    <child link="LB_foot"/>
  </joint>
  <link name="LB_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.10"/>
      <inertia ixx="0.000016" ixy="0" ixz="0" iyy="0.000016" iyz="0" izz="0.000016"/>
    </inertial>
  </link>

  <!-- ============================ RB: right back ============================ -->
  <joint name="RB_haa" type="revolute">
    <origin xyz="-0.22 -0.09 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RB_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.70" upper="0.70" effort="30" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="RB_hip">
    <visual>
      <origin xyz="0 -0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.035 0" rpy="0 1.5707963268 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.08"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.035 0" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.00056" ixy="0" ixz="0" iyy="0.00057" iyz="0" izz="0.00057"/>
    </inertial>
  </link>
  <joint name="RB_hfe" type="revolute">
    <origin xyz="0 -0.07 0" rpy="0 0 0"/>
    <parent link="RB_hip"/>
    <child link="RB_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.60" upper="2.60" effort="35" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="RB_thigh">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.02" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="0.60"/>
      <inertia ixx="0.0030" ixy="0" ixz="0" iyy="0.0030" iyz="0" izz="0.00025"/>
    </inertial>
  </link>
  <joint name="RB_kfe" type="revolute">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="RB_thigh"/>
    <child link="RB_shank"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.70" upper="-0.20" effort="40" velocity="20"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="RB_shank">
    <visual>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.225"/>
      </geometry>
      <material name="leg_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.17"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.00003"/>
    </inertial>
  </link>
  <joint name="RB_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.225" rpy="0 0 0"/>
    <parent link="RB_shank"/>
    <child link="RB_foot"/>
  </joint>
  <link name="RB_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
      <material name="foot_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.10"/>
      <inertia ixx="0.000016" ixy="0" ixz="0" iyy="0.000016" iyz="0" izz="0.000016"/>
    </inertial>
  </link>
</robot>
