<?xml version="1.0"?>
<!-- A small quadruped with known answers (tests/blocks/locomotion/test_creature_import.py):
     a 10 kg trunk, hips at (+-0.3, +-0.1, 0) with roll and pitch at one point, knees 5 cm
     behind (front) or ahead (hind) of the hip-foot line, feet under the hips 0.6 m down. -->
<robot name="box_dog">
  <link name="base_link"/>
  <joint name="base_to_trunk" type="fixed"><parent link="base_link"/><child link="trunk"/><origin xyz="0 0 0.7" rpy="0 0 0"/></joint>
  <link name="trunk">
    <inertial><origin xyz="0.02 0 0.01" rpy="0 0 0"/><mass value="10"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.45"/></inertial>
  </link>
  <joint name="front_left_roll" type="revolute"><parent link="trunk"/><child link="front_left_hip"/><origin xyz="0.3 0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="front_left_hip"/>
  <joint name="front_left_pitch" type="revolute"><parent link="front_left_hip"/><child link="front_left_thigh"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="front_left_thigh"><inertial><origin xyz="-0.025 0 -0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>
  <joint name="front_left_knee" type="revolute"><parent link="front_left_thigh"/><child link="front_left_shin"/><origin xyz="-0.05 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
  <link name="front_left_shin"><inertial><origin xyz="0.025 0 -0.15"/><mass value="0.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="front_left_ankle" type="fixed"><parent link="front_left_shin"/><child link="front_left_foot"/><origin xyz="0.05 0 -0.3"/></joint>
  <link name="front_left_foot"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="front_right_roll" type="revolute"><parent link="trunk"/><child link="front_right_hip"/><origin xyz="0.3 -0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="front_right_hip"/>
  <joint name="front_right_pitch" type="revolute"><parent link="front_right_hip"/><child link="front_right_thigh"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="front_right_thigh"><inertial><origin xyz="-0.025 0 -0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>
  <joint name="front_right_knee" type="revolute"><parent link="front_right_thigh"/><child link="front_right_shin"/><origin xyz="-0.05 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
  <link name="front_right_shin"><inertial><origin xyz="0.025 0 -0.15"/><mass value="0.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="front_right_ankle" type="fixed"><parent link="front_right_shin"/><child link="front_right_foot"/><origin xyz="0.05 0 -0.3"/></joint>
  <link name="front_right_foot"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="back_left_roll" type="revolute"><parent link="trunk"/><child link="back_left_hip"/><origin xyz="-0.3 0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="back_left_hip"/>
  <joint name="back_left_pitch" type="revolute"><parent link="back_left_hip"/><child link="back_left_thigh"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="back_left_thigh"><inertial><origin xyz="0.025 0 -0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>
  <joint name="back_left_knee" type="revolute"><parent link="back_left_thigh"/><child link="back_left_shin"/><origin xyz="0.05 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
  <link name="back_left_shin"><inertial><origin xyz="-0.025 0 -0.15"/><mass value="0.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="back_left_ankle" type="fixed"><parent link="back_left_shin"/><child link="back_left_foot"/><origin xyz="-0.05 0 -0.3"/></joint>
  <link name="back_left_foot"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="back_right_roll" type="revolute"><parent link="trunk"/><child link="back_right_hip"/><origin xyz="-0.3 -0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="back_right_hip"/>
  <joint name="back_right_pitch" type="revolute"><parent link="back_right_hip"/><child link="back_right_thigh"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
  <link name="back_right_thigh"><inertial><origin xyz="0.025 0 -0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>
  <joint name="back_right_knee" type="revolute"><parent link="back_right_thigh"/><child link="back_right_shin"/><origin xyz="0.05 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
  <link name="back_right_shin"><inertial><origin xyz="-0.025 0 -0.15"/><mass value="0.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="back_right_ankle" type="fixed"><parent link="back_right_shin"/><child link="back_right_foot"/><origin xyz="-0.05 0 -0.3"/></joint>
  <link name="back_right_foot"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
</robot>
