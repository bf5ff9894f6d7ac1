<?xml version="1.0" encoding="utf-8"?>
<!--
  floatbase's NAO H25 V5 model: 26 joints (head 2, legs 2 x 6, arms 2 x 6), written for floatbase from
  the published NAO V5 figures of nao_description (ros-naoqi). Joint origins, axes, limits (lower,
  upper, effort, velocity), inertial figures and sensor frames are those figures unchanged; the layout
  and the collision shapes are floatbase's own. Load it with a free-flyer root:
  nq = 33, nv = 32, total mass 5.305402 kg.

  Against the published description:
  - the 16 finger and thumb joints are fixed (their links and inertias are kept);
  - LHipYawPitch and RHipYawPitch are two joints of the tree with no <mimic> (on the robot one motor
    drives both; floatbase's Model.nao() declares that coupling in code, and URDF readers that build
    mimic joints would otherwise change the tree Pinocchio is compared on);
  - no meshes, visuals, Gazebo or transmission elements.

  Collision shapes (floatbase's, for contact simulation): a 0.16 x 0.09 x 0.015 m box under each foot
  whose bottom face is the sole plane, a box trunk, a sphere head, and capsules for thighs, tibias,
  upper arms, forearms and hands, so that a falling robot lands on its knees, hands or back. Standing
  at q = 0 on a floor through the soles, only the sole boxes touch the floor, and shapes of bodies not
  joined by a joint are apart.

  Capsules: standard URDF has no capsule, and urdfdom (ROS, Pinocchio) drops a <collision> whose
  geometry it does not know. So a capsule is written as the URDF cylinder of its cylindrical part,
  marked floatbase:capsule="true" (an attribute in floatbase's namespace, which urdfdom ignores):
  floatbase reads a capsule of that radius whose hemispherical caps are centred on the cylinder's end
  faces; other tools read a valid, slightly shorter cylinder.

  Figures: nao_description, Copyright (c) 2009-2013, A. Hornung, University of Freiburg. All rights
  reserved. Redistribution and use in source and binary forms, with or without modification, are
  permitted provided that the following conditions are met: Redistributions of source code must retain
  the above copyright notice, this list of conditions and the following disclaimer. Redistributions in
  binary form must reproduce the above copyright notice, this list of conditions and the following
  disclaimer in the documentation and/or other materials provided with the distribution. Neither the
  name of the University of Freiburg nor the names of its contributors may be used to endorse or
  promote products derived from this software without specific prior written permission.
  THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS" AND ANY EXPRESS OR IMPLIED
  WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A
  PARTICULAR PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT OWNER OR CONTRIBUTORS BE LIABLE
  FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT
  LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
  INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY,
  OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN
  IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
-->
<robot name="nao_h25v50" xmlns:floatbase="urn:floatbase">

  <!-- ==== Trunk: base_link (ROS convention) carries the torso =================================== -->
  <link name="base_link"/>
  <joint name="base_link_fixedjoint" type="fixed"><parent link="base_link"/><child link="torso"/></joint>
  <link name="torso">
    <inertial>
      <origin xyz="-0.00413 0 0.04342"/>
      <mass value="1.04956"/>
      <inertia ixx="0.00308361" ixy="1.43116e-05" ixz="-3.30211e-05" iyy="0.0028835" iyz="-2.70793e-05" izz="0.0015924"/>
    </inertial>
    <!-- trunk, from just above the hips to just below the neck -->
    <collision><origin xyz="-0.004 0 0.025"/><geometry><box size="0.09 0.13 0.18"/></geometry></collision>
  </link>
  <!-- Inertial unit, chest button, sonars -->
  <joint name="Accelerometer_sensor_fixedjoint" type="fixed"><parent link="torso"/><child link="ImuTorsoAccelerometer_frame"/><origin xyz="-0.008 0.00606 0.027"/></joint>
  <link name="ImuTorsoAccelerometer_frame"/>
  <joint name="Gyrometer_sensor_fixedjoint" type="fixed"><parent link="torso"/><child link="ImuTorsoGyrometer_frame"/><origin xyz="-0.008 0.006 0.029"/></joint>
  <link name="ImuTorsoGyrometer_frame"/>
  <joint name="ChestBoard/Button_sensor_fixedjoint" type="fixed"><parent link="torso"/><child link="ChestButton_frame"/><origin xyz="0.049871 0.001588 0.055163"/></joint>
  <link name="ChestButton_frame"/>
  <joint name="Sonar/Left_sensor_fixedjoint" type="fixed"><parent link="torso"/><child link="LSonar_frame"/><origin xyz="0.00558253 0.0192068 0.0623853" rpy="-0.00478508 0.0436497 0.392441"/></joint>
  <link name="LSonar_frame"/>
  <joint name="Sonar/Right_sensor_fixedjoint" type="fixed"><parent link="torso"/><child link="RSonar_frame"/><origin xyz="0.00558253 -0.0192068 0.0623853" rpy="0.00478508 0.0436497 -0.392441"/></joint>
  <link name="RSonar_frame"/>

  <!-- ==== Head ================================================================================== -->
  <joint name="HeadYaw" type="revolute">
    <parent link="torso"/><child link="Neck"/>
    <origin xyz="0 0 0.1265"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.08567" upper="2.08567" effort="1.547" velocity="8.26797"/>
  </joint>
  <link name="Neck">
    <inertial>
      <origin xyz="-1e-05 0 -0.02742"/>
      <mass value="0.07842"/>
      <inertia ixx="1.60324e-05" ixy="1.57e-09" ixz="3.16276e-09" iyy="1.70394e-05" iyz="-5.295e-08" izz="5.53372e-06"/>
    </inertial>
  </link>
  <joint name="HeadPitch" type="revolute">
    <parent link="Neck"/><child link="Head"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.671952" upper="0.514872" effort="1.532" velocity="7.19407"/>
  </joint>
  <link name="Head">
    <inertial>
      <origin xyz="-0.00112 0 0.05258"/>
      <mass value="0.60533"/>
      <inertia ixx="0.000957766" ixy="8.78814e-06" ixz="5.33702e-06" iyy="0.000816836" iyz="-2.99579e-05" izz="0.000984976"/>
    </inertial>
    <!-- around the head's centre of mass -->
    <collision><origin xyz="-0.00112 0 0.05258"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <!-- Cameras (sensor and optical frames), gaze, infrared, tactile head -->
  <joint name="gaze_joint" type="fixed"><parent link="Head"/><child link="gaze"/><origin xyz="0.05871 0 0.06364"/></joint>
  <link name="gaze"/>
  <joint name="CameraBottom_sensor_fixedjoint" type="fixed"><parent link="Head"/><child link="CameraBottom_frame"/><origin xyz="0.05071 0 0.01774" rpy="0 0.692896 0"/></joint>
  <link name="CameraBottom_frame"/>
  <joint name="CameraBottom_optical_frame_fixedjoint" type="fixed"><parent link="CameraBottom_frame"/><child link="CameraBottom_optical_frame"/><origin rpy="-1.57079632679 0 -1.57079632679"/></joint>
  <link name="CameraBottom_optical_frame"/>
  <joint name="CameraTop_sensor_fixedjoint" type="fixed"><parent link="Head"/><child link="CameraTop_frame"/><origin xyz="0.05871 0 0.06364" rpy="0 0.0209435 0"/></joint>
  <link name="CameraTop_frame"/>
  <joint name="CameraTop_optical_frame_fixedjoint" type="fixed"><parent link="CameraTop_frame"/><child link="CameraTop_optical_frame"/><origin rpy="-1.57079632679 0 -1.57079632679"/></joint>
  <link name="CameraTop_optical_frame"/>
  <joint name="InfraredL_sensor_fixedjoint" type="fixed"><parent link="Head"/><child link="LInfraRed_frame"/><origin xyz="0.0441 0.0257 0.0466"/></joint>
  <link name="LInfraRed_frame"/>
  <joint name="InfraredR_sensor_fixedjoint" type="fixed"><parent link="Head"/><child link="RInfraRed_frame"/><origin xyz="0.0441 -0.0257 0.0466"/></joint>
  <link name="RInfraRed_frame"/>
  <joint name="Head/Touch/Front_sensor_fixedjoint" type="fixed"><parent link="Head"/><child link="HeadTouchFront_frame"/><origin xyz="0.0312 0 0.1014" rpy="0 -1.1861 0"/></joint>
  <link name="HeadTouchFront_frame"/>
  <joint name="Head/Touch/Middle_sensor_fixedjoint" type="fixed"><parent link="Head"/><child link="HeadTouchMiddle_frame"/><origin xyz="0.001 0 0.1099" rpy="3.14159 -1.57079 -3.14159"/></joint>
  <link name="HeadTouchMiddle_frame"/>
  <joint name="Head/Touch/Rear_sensor_fixedjoint" type="fixed"><parent link="Head"/><child link="HeadTouchRear_frame"/><origin xyz="-0.0257 0 0.1045" rpy="3.14159 -1.33319 -3.14159"/></joint>
  <link name="HeadTouchRear_frame"/>

  <!-- ==== Left leg ============================================================================== -->
  <joint name="LHipYawPitch" type="revolute">
    <parent link="torso"/><child link="LPelvis"/>
    <origin xyz="0 0.05 -0.085"/>
    <axis xyz="0 0.707106 -0.707106"/>
    <limit lower="-1.14529" upper="0.740718" effort="3.348" velocity="4.16174"/>
  </joint>
  <link name="LPelvis">
    <inertial>
      <origin xyz="-0.00781 -0.01114 0.02661"/>
      <mass value="0.06981"/>
      <inertia ixx="2.3407e-05" ixy="1.07922e-06" ixz="-1.76003e-06" iyy="4.76355e-05" iyz="2.76058e-06" izz="4.97021e-05"/>
    </inertial>
  </link>
  <joint name="LHipRoll" type="revolute">
    <parent link="LPelvis"/><child link="LHip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.379435" upper="0.79046" effort="3.348" velocity="4.16174"/>
  </joint>
  <link name="LHip">
    <inertial>
      <origin xyz="-0.01549 0.00029 -0.00515"/>
      <mass value="0.14053"/>
      <inertia ixx="2.38445e-05" ixy="-6.53605e-07" ixz="7.12893e-06" iyy="6.08246e-05" iyz="-2.14072e-07" izz="5.43691e-05"/>
    </inertial>
  </link>
  <joint name="LHipPitch" type="revolute">
    <parent link="LHip"/><child link="LThigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.53589" upper="0.48398" effort="3.023" velocity="6.40239"/>
  </joint>
  <link name="LThigh">
    <inertial>
      <origin xyz="0.00138 0.00221 -0.05373"/>
      <mass value="0.38968"/>
      <inertia ixx="0.000509844" ixy="2.11296e-06" ixz="5.64129e-05" iyy="0.000465358" iyz="-7.91029e-06" izz="0.000301098"/>
    </inertial>
    <collision><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.035" length="0.03" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="LKneePitch" type="revolute">
    <parent link="LThigh"/><child link="LTibia"/>
    <origin xyz="0 0 -0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.0923279" upper="2.11255" effort="3.023" velocity="6.40239"/>
  </joint>
  <link name="LTibia">
    <inertial>
      <origin xyz="0.00453 0.00225 -0.04936"/>
      <mass value="0.30142"/>
      <inertia ixx="0.000446171" ixy="3.70584e-06" ixz="-3.09008e-05" iyy="0.000388084" iyz="6.01953e-06" izz="0.000185516"/>
    </inertial>
    <collision><origin xyz="0 0 -0.052"/><geometry><cylinder radius="0.03" length="0.04" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="LAnklePitch" type="revolute">
    <parent link="LTibia"/><child link="LAnklePitch"/>
    <origin xyz="0 0 -0.1029"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.18944" upper="0.922581" effort="3.023" velocity="6.40239"/>
  </joint>
  <link name="LAnklePitch">
    <inertial>
      <origin xyz="0.00045 0.00029 0.00685"/>
      <mass value="0.13416"/>
      <inertia ixx="3.22034e-05" ixy="-8.83212e-09" ixz="4.27549e-06" iyy="6.7943e-05" iyz="2.84849e-07" izz="5.48269e-05"/>
    </inertial>
  </link>
  <joint name="LAnkleRoll" type="revolute">
    <parent link="LAnklePitch"/><child link="l_ankle"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.397761" upper="0.768992" effort="3.348" velocity="4.16174"/>
  </joint>
  <link name="l_ankle">
    <inertial>
      <origin xyz="0.02542 0.0033 -0.03239"/>
      <mass value="0.17184"/>
      <inertia ixx="8.72911e-05" ixy="8.71925e-06" ixz="-2.10563e-06" iyy="0.000353024" iyz="3.73459e-07" izz="0.000412846"/>
    </inertial>
  </link>
  <!-- Left foot: sole frame (45.11 mm below the ankle), four FSRs in the sole plane, two bumpers -->
  <joint name="LLeg_effector_fixedjoint" type="fixed"><parent link="l_ankle"/><child link="l_sole"/><origin xyz="0 0 -0.04511"/></joint>
  <link name="l_sole">
    <!-- sole: bottom face in the sole plane, 2 cm ahead of the ankle, covering the FSRs -->
    <collision><origin xyz="0.02 0 0.0075"/><geometry><box size="0.16 0.09 0.015"/></geometry></collision>
  </link>
  <joint name="LFoot/FSR/FrontLeft_sensor_fixedjoint" type="fixed"><parent link="l_ankle"/><child link="LFsrFL_frame"/><origin xyz="0.07025 0.0299 -0.04511"/></joint>
  <link name="LFsrFL_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFoot/FSR/FrontRight_sensor_fixedjoint" type="fixed"><parent link="l_ankle"/><child link="LFsrFR_frame"/><origin xyz="0.07025 -0.0231 -0.04511"/></joint>
  <link name="LFsrFR_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFoot/FSR/RearLeft_sensor_fixedjoint" type="fixed"><parent link="l_ankle"/><child link="LFsrRL_frame"/><origin xyz="-0.03025 0.0299 -0.04511"/></joint>
  <link name="LFsrRL_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFoot/FSR/RearRight_sensor_fixedjoint" type="fixed"><parent link="l_ankle"/><child link="LFsrRR_frame"/><origin xyz="-0.02965 -0.0191 -0.04511"/></joint>
  <link name="LFsrRR_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFoot/Bumper/Left_sensor_fixedjoint" type="fixed"><parent link="l_ankle"/><child link="LFootBumperLeft_frame"/><origin xyz="0.0876 0.019 -0.0353"/></joint>
  <link name="LFootBumperLeft_frame"/>
  <joint name="LFoot/Bumper/Right_sensor_fixedjoint" type="fixed"><parent link="l_ankle"/><child link="LFootBumperRight_frame"/><origin xyz="0.0876 -0.014 -0.0353"/></joint>
  <link name="LFootBumperRight_frame"/>

  <!-- ==== Right leg ============================================================================= -->
  <joint name="RHipYawPitch" type="revolute">
    <parent link="torso"/><child link="RPelvis"/>
    <origin xyz="0 -0.05 -0.085"/>
    <axis xyz="0 0.707106 0.707106"/>
    <limit lower="-1.14529" upper="0.740718" effort="3.348" velocity="4.16174"/>
  </joint>
  <link name="RPelvis">
    <inertial>
      <origin xyz="-0.00781 0.01114 0.02661"/>
      <mass value="0.06981"/>
      <inertia ixx="3.18766e-05" ixy="-1.07152e-06" ixz="-1.77295e-06" iyy="5.18361e-05" iyz="-7.00664e-06" izz="5.39657e-05"/>
    </inertial>
  </link>
  <joint name="RHipRoll" type="revolute">
    <parent link="RPelvis"/><child link="RHip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.79046" upper="0.379435" effort="3.348" velocity="4.16174"/>
  </joint>
  <link name="RHip">
    <inertial>
      <origin xyz="-0.01549 -0.00029 -0.00515"/>
      <mass value="0.14053"/>
      <inertia ixx="2.38475e-05" ixy="6.12085e-07" ixz="7.10235e-06" iyy="6.0824e-05" iyz="2.12392e-07" izz="5.43727e-05"/>
    </inertial>
  </link>
  <joint name="RHipPitch" type="revolute">
    <parent link="RHip"/><child link="RThigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.53589" upper="0.48398" effort="3.0226" velocity="6.40239"/>
  </joint>
  <link name="RThigh">
    <inertial>
      <origin xyz="0.00138 -0.00221 -0.05373"/>
      <mass value="0.38968"/>
      <inertia ixx="0.000510607" ixy="-2.02799e-06" ixz="5.69893e-05" iyy="0.0004665" iyz="7.09563e-06" izz="0.000301333"/>
    </inertial>
    <collision><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.035" length="0.03" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="RKneePitch" type="revolute">
    <parent link="RThigh"/><child link="RTibia"/>
    <origin xyz="0 0 -0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.0923279" upper="2.11255" effort="3.0226" velocity="6.40239"/>
  </joint>
  <link name="RTibia">
    <inertial>
      <origin xyz="0.00453 -0.00225 -0.04936"/>
      <mass value="0.30142"/>
      <inertia ixx="0.000446921" ixy="-3.96872e-06" ixz="-3.94009e-05" iyy="0.000387711" iyz="-5.00034e-06" izz="0.000183741"/>
    </inertial>
    <collision><origin xyz="0 0 -0.052"/><geometry><cylinder radius="0.03" length="0.04" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="RAnklePitch" type="revolute">
    <parent link="RTibia"/><child link="RAnklePitch"/>
    <origin xyz="0 0 -0.1029"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.1863" upper="0.932006" effort="3.0226" velocity="6.40239"/>
  </joint>
  <link name="RAnklePitch">
    <inertial>
      <origin xyz="0.00045 -0.00029 0.00685"/>
      <mass value="0.13416"/>
      <inertia ixx="3.22017e-05" ixy="4.68321e-08" ixz="4.28821e-06" iyy="6.79885e-05" iyz="-2.71089e-07" izz="5.48747e-05"/>
    </inertial>
  </link>
  <joint name="RAnkleRoll" type="revolute">
    <parent link="RAnklePitch"/><child link="r_ankle"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.768992" upper="0.397761" effort="3.348" velocity="4.16174"/>
  </joint>
  <link name="r_ankle">
    <inertial>
      <origin xyz="0.02542 -0.0033 -0.03239"/>
      <mass value="0.17184"/>
      <inertia ixx="8.71513e-05" ixy="-8.53992e-06" ixz="-2.35184e-06" iyy="0.000352156" iyz="-4.81708e-07" izz="0.000412125"/>
    </inertial>
  </link>
  <!-- Right foot: sole frame (45.11 mm below the ankle), four FSRs in the sole plane, two bumpers -->
  <joint name="RLeg_effector_fixedjoint" type="fixed"><parent link="r_ankle"/><child link="r_sole"/><origin xyz="0 0 -0.04511"/></joint>
  <link name="r_sole">
    <!-- sole: bottom face in the sole plane, 2 cm ahead of the ankle, covering the FSRs -->
    <collision><origin xyz="0.02 0 0.0075"/><geometry><box size="0.16 0.09 0.015"/></geometry></collision>
  </link>
  <joint name="RFoot/FSR/FrontLeft_sensor_fixedjoint" type="fixed"><parent link="r_ankle"/><child link="RFsrFL_frame"/><origin xyz="0.07025 0.0231 -0.04511"/></joint>
  <link name="RFsrFL_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFoot/FSR/FrontRight_sensor_fixedjoint" type="fixed"><parent link="r_ankle"/><child link="RFsrFR_frame"/><origin xyz="0.07025 -0.0299 -0.04511"/></joint>
  <link name="RFsrFR_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFoot/FSR/RearLeft_sensor_fixedjoint" type="fixed"><parent link="r_ankle"/><child link="RFsrRL_frame"/><origin xyz="-0.03025 0.0191 -0.04511"/></joint>
  <link name="RFsrRL_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFoot/FSR/RearRight_sensor_fixedjoint" type="fixed"><parent link="r_ankle"/><child link="RFsrRR_frame"/><origin xyz="-0.02965 -0.0299 -0.04511"/></joint>
  <link name="RFsrRR_frame">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFoot/Bumper/Left_sensor_fixedjoint" type="fixed"><parent link="r_ankle"/><child link="RFootBumperLeft_frame"/><origin xyz="0.0876 0.014 -0.0353"/></joint>
  <link name="RFootBumperLeft_frame"/>
  <joint name="RFoot/Bumper/Right_sensor_fixedjoint" type="fixed"><parent link="r_ankle"/><child link="RFootBumperRight_frame"/><origin xyz="0.0876 -0.019 -0.0353"/></joint>
  <link name="RFootBumperRight_frame"/>

  <!-- ==== Left arm ============================================================================== -->
  <joint name="LShoulderPitch" type="revolute">
    <parent link="torso"/><child link="LShoulder"/>
    <origin xyz="0 0.098 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="1.329" velocity="8.26797"/>
  </joint>
  <link name="LShoulder">
    <inertial>
      <origin xyz="-0.00165 -0.02663 0.00014"/>
      <mass value="0.09304"/>
      <inertia ixx="1.83025e-05" ixy="2.06011e-06" ixz="1.88776e-09" iyy="1.39005e-05" iyz="-3.66592e-07" izz="2.01862e-05"/>
    </inertial>
  </link>
  <joint name="LShoulderRoll" type="revolute">
    <parent link="LShoulder"/><child link="LBicep"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.314159" upper="1.32645" effort="1.7835" velocity="7.19407"/>
  </joint>
  <link name="LBicep">
    <inertial>
      <origin xyz="0.02455 0.00563 0.0033"/>
      <mass value="0.15777"/>
      <inertia ixx="8.7181e-05" ixy="-2.53381e-05" ixz="-1.4213e-05" iyy="0.000274712" iyz="4.71439e-07" izz="0.000241812"/>
    </inertial>
    <collision><origin xyz="0.05 0.0075 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.025" length="0.05" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="LElbowYaw" type="revolute">
    <parent link="LBicep"/><child link="LElbow"/>
    <origin xyz="0.105 0.015 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="1.547" velocity="8.26797"/>
  </joint>
  <link name="LElbow">
    <inertial>
      <origin xyz="-0.02744 0 -0.00014"/>
      <mass value="0.06483"/>
      <inertia ixx="5.59588e-06" ixy="4.21e-09" ixz="2.92241e-07" iyy="2.66179e-05" iyz="-1.84e-09" izz="2.76294e-05"/>
    </inertial>
  </link>
  <joint name="LElbowRoll" type="revolute">
    <parent link="LElbow"/><child link="LForeArm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.54462" upper="-0.0349066" effort="1.532" velocity="7.19407"/>
  </joint>
  <link name="LForeArm">
    <inertial>
      <origin xyz="0.02556 0.00281 0.00076"/>
      <mass value="0.07761"/>
      <inertia ixx="2.46746e-05" ixy="3.23152e-06" ixz="1.58221e-06" iyy="3.83837e-05" iyz="1.39194e-07" izz="3.59708e-05"/>
    </inertial>
    <collision><origin xyz="0.028 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.022" length="0.02" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="LWristYaw" type="revolute">
    <parent link="LForeArm"/><child link="l_wrist"/>
    <origin xyz="0.05595 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" effort="0.4075" velocity="24.6229"/>
  </joint>
  <link name="l_wrist">
    <inertial>
      <origin xyz="0.03434 -0.00088 0.00308"/>
      <mass value="0.18533"/>
      <inertia ixx="6.86477e-05" ixy="1.15465e-07" ixz="-2.87254e-06" iyy="0.000135756" iyz="2.67539e-06" izz="0.000133228"/>
    </inertial>
    <collision><origin xyz="0.055 0 -0.008" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.025" length="0.05" floatbase:capsule="true"/></geometry></collision>
  </link>
  <!-- Left hand: opening (one joint), fingers and thumb (fixed), tactile sensors -->
  <joint name="LHand" type="revolute">
    <parent link="l_wrist"/><child link="l_gripper"/>
    <origin xyz="0.05775 0 -0.01231"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1" effort="0.292" velocity="8.33"/>
  </joint>
  <link name="l_gripper">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFinger11" type="fixed"><parent link="l_wrist"/><child link="LFinger11_link"/><origin xyz="0.06907 0.01157 -0.00304" rpy="1.8862 0.976662 0.264067"/></joint>
  <link name="LFinger11_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFinger12" type="fixed"><parent link="LFinger11_link"/><child link="LFinger12_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="LFinger12_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFinger13" type="fixed"><parent link="LFinger12_link"/><child link="LFinger13_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="LFinger13_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFinger21" type="fixed"><parent link="l_wrist"/><child link="LFinger21_link"/><origin xyz="0.06907 -0.01157 -0.00304" rpy="1.25539 0.976662 -0.264067"/></joint>
  <link name="LFinger21_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFinger22" type="fixed"><parent link="LFinger21_link"/><child link="LFinger22_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="LFinger22_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LFinger23" type="fixed"><parent link="LFinger22_link"/><child link="LFinger23_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="LFinger23_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LThumb1" type="fixed"><parent link="l_wrist"/><child link="LThumb1_link"/><origin xyz="0.04895 0 -0.02638" rpy="-1.5708 0.0472984 -3.26826e-08"/></joint>
  <link name="LThumb1_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LThumb2" type="fixed"><parent link="LThumb1_link"/><child link="LThumb2_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="LThumb2_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="LHand/Touch/Back_sensor_fixedjoint" type="fixed"><parent link="l_wrist"/><child link="LHandTouchBack_frame"/><origin xyz="0.038 0 0.025" rpy="3.14159 -1.5708 3.14159"/></joint>
  <link name="LHandTouchBack_frame"/>
  <joint name="LHand/Touch/Left_sensor_fixedjoint" type="fixed"><parent link="l_wrist"/><child link="LHandTouchLeft_frame"/><origin xyz="0.032 0.025 0.003" rpy="0 0 1.5708"/></joint>
  <link name="LHandTouchLeft_frame"/>
  <joint name="LHand/Touch/Right_sensor_fixedjoint" type="fixed"><parent link="l_wrist"/><child link="LHandTouchRight_frame"/><origin xyz="0.035 -0.025 0.0035" rpy="0 0 -1.5708"/></joint>
  <link name="LHandTouchRight_frame"/>

  <!-- ==== Right arm ============================================================================= -->
  <joint name="RShoulderPitch" type="revolute">
    <parent link="torso"/><child link="RShoulder"/>
    <origin xyz="0 -0.098 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="1.329" velocity="8.26797"/>
  </joint>
  <link name="RShoulder">
    <inertial>
      <origin xyz="-0.00165 0.02663 0.00014"/>
      <mass value="0.09304"/>
      <inertia ixx="1.83025e-05" ixy="-2.06011e-06" ixz="1.88776e-09" iyy="1.39005e-05" iyz="3.66592e-07" izz="2.01862e-05"/>
    </inertial>
  </link>
  <joint name="RShoulderRoll" type="revolute">
    <parent link="RShoulder"/><child link="RBicep"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.32645" upper="0.314159" effort="1.783" velocity="7.19407"/>
  </joint>
  <link name="RBicep">
    <inertial>
      <origin xyz="0.02455 -0.00563 0.0033"/>
      <mass value="0.15777"/>
      <inertia ixx="0.000103401" ixy="5.48849e-05" ixz="-1.32643e-05" iyy="0.00027077" iyz="9.16707e-06" izz="0.000254529"/>
    </inertial>
    <collision><origin xyz="0.05 -0.0075 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.025" length="0.05" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="RElbowYaw" type="revolute">
    <parent link="RBicep"/><child link="RElbow"/>
    <origin xyz="0.105 -0.015 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" effort="1.547" velocity="8.26797"/>
  </joint>
  <link name="RElbow">
    <inertial>
      <origin xyz="-0.02744 0 -0.00014"/>
      <mass value="0.06483"/>
      <inertia ixx="5.59588e-06" ixy="4.21e-09" ixz="2.92241e-07" iyy="2.66179e-05" iyz="-1.84e-09" izz="2.76294e-05"/>
    </inertial>
  </link>
  <joint name="RElbowRoll" type="revolute">
    <parent link="RElbow"/><child link="RForeArm"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0349066" upper="1.54462" effort="1.532" velocity="7.19407"/>
  </joint>
  <link name="RForeArm">
    <inertial>
      <origin xyz="0.02556 -0.00281 0.00076"/>
      <mass value="0.07761"/>
      <inertia ixx="2.47331e-05" ixy="-3.2418e-06" ixz="9.06451e-07" iyy="3.84719e-05" iyz="-1.38804e-07" izz="3.59319e-05"/>
    </inertial>
    <collision><origin xyz="0.028 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.022" length="0.02" floatbase:capsule="true"/></geometry></collision>
  </link>
  <joint name="RWristYaw" type="revolute">
    <parent link="RForeArm"/><child link="r_wrist"/>
    <origin xyz="0.05595 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" effort="0.4075" velocity="24.6229"/>
  </joint>
  <link name="r_wrist">
    <inertial>
      <origin xyz="0.03434 0.00088 0.00308"/>
      <mass value="0.18533"/>
      <inertia ixx="6.86477e-05" ixy="1.13165e-05" ixz="-2.87254e-06" iyy="0.000135756" iyz="3.68003e-06" izz="0.000133228"/>
    </inertial>
    <collision><origin xyz="0.055 0 -0.008" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.025" length="0.05" floatbase:capsule="true"/></geometry></collision>
  </link>
  <!-- Right hand: opening (one joint), fingers and thumb (fixed), tactile sensors -->
  <joint name="RHand" type="revolute">
    <parent link="r_wrist"/><child link="r_gripper"/>
    <origin xyz="0.05775 0 -0.01213"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1" effort="0.292" velocity="8.33"/>
  </joint>
  <link name="r_gripper">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFinger11" type="fixed"><parent link="r_wrist"/><child link="RFinger11_link"/><origin xyz="0.06907 0.01157 -0.00304" rpy="1.8862 0.976662 0.264067"/></joint>
  <link name="RFinger11_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFinger12" type="fixed"><parent link="RFinger11_link"/><child link="RFinger12_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="RFinger12_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFinger13" type="fixed"><parent link="RFinger12_link"/><child link="RFinger13_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="RFinger13_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFinger21" type="fixed"><parent link="r_wrist"/><child link="RFinger21_link"/><origin xyz="0.06907 -0.01157 -0.00304" rpy="1.25539 0.976662 -0.264067"/></joint>
  <link name="RFinger21_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFinger22" type="fixed"><parent link="RFinger21_link"/><child link="RFinger22_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="RFinger22_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RFinger23" type="fixed"><parent link="RFinger22_link"/><child link="RFinger23_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="RFinger23_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RThumb1" type="fixed"><parent link="r_wrist"/><child link="RThumb1_link"/><origin xyz="0.04895 0 -0.02638" rpy="-1.5708 0.0472984 -3.26826e-08"/></joint>
  <link name="RThumb1_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RThumb2" type="fixed"><parent link="RThumb1_link"/><child link="RThumb2_link"/><origin xyz="0.01436 0 0" rpy="0 0 -0.999899"/></joint>
  <link name="RThumb2_link">
    <inertial><mass value="2e-06"/><inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/></inertial>
  </link>
  <joint name="RHand/Touch/Back_sensor_fixedjoint" type="fixed"><parent link="r_wrist"/><child link="RHandTouchBack_frame"/><origin xyz="0.038 0 0.025" rpy="3.14159 -1.5708 3.14159"/></joint>
  <link name="RHandTouchBack_frame"/>
  <joint name="RHand/Touch/Left_sensor_fixedjoint" type="fixed"><parent link="r_wrist"/><child link="RHandTouchLeft_frame"/><origin xyz="0.032 0.025 0.003" rpy="0 0 1.5708"/></joint>
  <link name="RHandTouchLeft_frame"/>
  <joint name="RHand/Touch/Right_sensor_fixedjoint" type="fixed"><parent link="r_wrist"/><child link="RHandTouchRight_frame"/><origin xyz="0.035 -0.025 0.0035" rpy="0 0 -1.5708"/></joint>
  <link name="RHandTouchRight_frame"/>
</robot>
