<?xml version="1.0"?>
<!--
  human5: the sagittal 5-link body of "Biomechanics of manual material handling
  through simulation", scaled to a subject by the xacro arguments height [m] and
  mass [kg].

  Geometry and inertia: Winter, Biomechanics and Motor Control of Human Movement,
  4th ed. (2009), Table 4.1, with segment lengths from the Drillis & Contini figure
  (fractions of body height H). Both legs and both arms are lumped into one link
  each, carrying twice the single-side mass and inertia; trunk, head and neck is
  one link. The feet (both) are the fixed base; the ankle sits 0.039 H above the
  floor.

  Frames: x forward, z up, y to the subject's left; the origin of the base link
  "feet" is on the floor below the ankle. At q = 0 the subject stands upright with
  the arms hanging. Every joint turns about the normal of the sagittal plane; the
  axis signs make every positive angle an anatomical flexion (dorsiflexion at the
  ankle), so joint ranges read like clinical range-of-motion tables.

  Range of motion (typical adult, clinical tables): ankle dorsiflexion 20 deg,
  plantarflexion 50; knee flexion 0-135; hip flexion 125, extension 30; shoulder
  flexion 180, extension 60; elbow flexion 0-150. Velocity limits: the lower end
  of the ranges implied by Anderson et al. (2007)-type torque models.

  Assumptions not from Winter (also in liftsim/anthropometry.py): the ankle is
  above the foot at 25 % of foot length from the heel; the grip (box centre) is
  grip_along_hand hand lengths beyond the wrist, along the forearm (default half,
  the middle of the hand); L5/S1 is on the hip-shoulder line, 10 % of
  the trunk length above the hip.

  Out-of-plane inertias do not enter sagittal dynamics; they are set so that each
  inertia tensor is physically valid (Ixx = Iyy, Izz = Iyy / 10).
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="human5">
  <xacro:arg name="height" default="1.8"/>
  <xacro:arg name="mass" default="96.8"/>
  <!-- "mesh": example-robot-data human_description meshes; "simple": shapes only -->
  <xacro:arg name="visual" default="mesh"/>
  <!-- the box centre beyond the wrist, along the forearm [hand lengths] -->
  <xacro:arg name="grip_along_hand" default="0.5"/>

  <xacro:property name="H" value="$(arg height)"/>
  <xacro:property name="M" value="$(arg mass)"/>
  <xacro:property name="use_mesh" value="${'$(arg visual)' == 'mesh'}"/>
  <xacro:property name="mesh_dir" value="package://example-robot-data/robots/human_description/meshes"/>
  <xacro:property name="g" value="9.81"/>

  <!-- Winter: lengths (x H) -->
  <xacro:property name="L_foot" value="${0.152 * H}"/>
  <xacro:property name="L_shank" value="${0.246 * H}"/>
  <xacro:property name="L_thigh" value="${0.245 * H}"/>
  <xacro:property name="L_trunk" value="${0.288 * H}"/>
  <xacro:property name="L_uarm" value="${0.186 * H}"/>
  <xacro:property name="L_farm" value="${0.146 * H}"/>
  <xacro:property name="L_hand" value="${0.108 * H}"/>
  <xacro:property name="L_head" value="${0.130 * H}"/>
  <xacro:property name="h_ankle" value="${0.039 * H}"/>
  <xacro:property name="w_hip" value="${0.191 * H}"/>
  <xacro:property name="w_shoulder" value="${0.259 * H}"/>

  <!-- Winter: mass fraction (one side), COM from proximal end, rg about COM -->
  <xacro:property name="m_foot" value="${2 * 0.0145 * M}"/>
  <xacro:property name="m_shank" value="${2 * 0.0465 * M}"/>
  <xacro:property name="m_thigh" value="${2 * 0.100 * M}"/>
  <xacro:property name="m_trunk" value="${0.578 * M}"/>
  <xacro:property name="m_uarm" value="${2 * 0.028 * M}"/>
  <xacro:property name="m_farm" value="${2 * 0.022 * M}"/>

  <!-- joint moment strength for the URDF effort attribute: bilateral peak [N m]
       (Anderson, Madigan & Nussbaum 2007 for the legs; arms from the same
       source's shoulder/elbow figures) -->
  <xacro:property name="Mgh" value="${M * g * H}"/>

  <material name="skin"><color rgba="0.87 0.72 0.60 1"/></material>
  <material name="marker"><color rgba="0.8 0.1 0.1 1"/></material>

  <xacro:macro name="segment_inertia" params="m com rg L">
    <inertial>
      <origin xyz="0 0 ${com}" rpy="0 0 0"/>
      <mass value="${m}"/>
      <inertia ixx="${m * (rg * L) ** 2}" iyy="${m * (rg * L) ** 2}" izz="${0.1 * m * (rg * L) ** 2}"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </xacro:macro>

  <!-- One limb mesh drawn on each side; STL long axis is its y axis, so turn y onto z. -->
  <xacro:macro name="limb_visual" params="mesh z0 sx sy sz side_offset radius length zc">
    <xacro:if value="${use_mesh}">
      <visual>
        <origin xyz="0 ${side_offset} ${z0}" rpy="${pi / 2} 0 0"/>
        <geometry><mesh filename="${mesh_dir}/${mesh}" scale="${sx} ${sy} ${sz}"/></geometry>
        <material name="skin"/>
      </visual>
      <visual>
        <origin xyz="0 ${-side_offset} ${z0}" rpy="${pi / 2} 0 0"/>
        <geometry><mesh filename="${mesh_dir}/${mesh}" scale="${sx} ${sy} ${sz}"/></geometry>
        <material name="skin"/>
      </visual>
    </xacro:if>
    <xacro:unless value="${use_mesh}">
      <visual>
        <origin xyz="0 ${side_offset} ${zc}" rpy="0 0 0"/>
        <geometry><cylinder radius="${radius}" length="${length}"/></geometry>
        <material name="skin"/>
      </visual>
      <visual>
        <origin xyz="0 ${-side_offset} ${zc}" rpy="0 0 0"/>
        <geometry><cylinder radius="${radius}" length="${length}"/></geometry>
        <material name="skin"/>
      </visual>
    </xacro:unless>
  </xacro:macro>

  <!-- One trunk mesh on the mid-plane, its y span [y_lo, y_hi] mapped onto link z
       [z_lo, z_hi]; depth and width are the scales of mesh x (forward) and mesh z. -->
  <xacro:macro name="trunk_visual" params="mesh y_lo y_hi z_lo z_hi depth width">
    <xacro:property name="s_long" value="${(z_hi - z_lo) / (y_hi - y_lo)}"/>
    <visual>
      <origin xyz="0 0 ${z_lo - y_lo * s_long}" rpy="${pi / 2} 0 0"/>
      <geometry><mesh filename="${mesh_dir}/${mesh}" scale="${depth} ${s_long} ${width}"/></geometry>
      <material name="skin"/>
    </visual>
  </xacro:macro>

  <xacro:macro name="point_frame" params="name parent xyz">
    <joint name="${name}_fixed" type="fixed">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="${xyz}" rpy="0 0 0"/>
    </joint>
    <link name="${name}"/>
  </xacro:macro>

  <!-- Base: both feet, resting on the floor. -->
  <link name="feet">
    <inertial>
      <!-- foot COM at mid-length (Winter), at half the ankle height -->
      <origin xyz="${(0.5 - 0.25) * L_foot} 0 ${0.5 * h_ankle}" rpy="0 0 0"/>
      <mass value="${m_foot}"/>
      <inertia ixx="${m_foot * (0.475 * L_foot) ** 2}" iyy="${m_foot * (0.475 * L_foot) ** 2}"
               izz="${m_foot * (0.475 * L_foot) ** 2}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <xacro:if value="${use_mesh}">
      <!-- foot_mesh.STL: heel at x = -9.54, toe at 30.96, sole at y = -11.42, origin at the ankle -->
      <xacro:property name="s_foot" value="${L_foot / 40.5}"/>
      <xacro:property name="sv_foot" value="${h_ankle / 11.42}"/>
      <visual>
        <origin xyz="${-0.25 * L_foot + 9.54 * s_foot} ${0.5 * w_hip * 0.5} ${h_ankle}" rpy="${pi / 2} 0 0"/>
        <geometry><mesh filename="${mesh_dir}/foot_mesh.STL" scale="${s_foot} ${sv_foot} ${s_foot}"/></geometry>
        <material name="skin"/>
      </visual>
      <visual>
        <origin xyz="${-0.25 * L_foot + 9.54 * s_foot} ${-0.5 * w_hip * 0.5} ${h_ankle}" rpy="${pi / 2} 0 0"/>
        <geometry><mesh filename="${mesh_dir}/foot_mesh.STL" scale="${s_foot} ${sv_foot} ${s_foot}"/></geometry>
        <material name="skin"/>
      </visual>
    </xacro:if>
    <xacro:unless value="${use_mesh}">
      <visual>
        <origin xyz="${0.25 * L_foot} 0 ${0.5 * h_ankle}" rpy="0 0 0"/>
        <geometry><box size="${L_foot} ${0.5 * w_hip + 0.055 * H} ${h_ankle}"/></geometry>
        <material name="skin"/>
      </visual>
    </xacro:unless>
  </link>
  <xacro:point_frame name="heel" parent="feet" xyz="${-0.25 * L_foot} 0 0"/>
  <xacro:point_frame name="toe" parent="feet" xyz="${0.75 * L_foot} 0 0"/>

  <!-- Ankle: dorsiflexion positive (shank tilts forward). -->
  <joint name="ankle" type="revolute">
    <parent link="feet"/>
    <child link="shank"/>
    <origin xyz="0 0 ${h_ankle}" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="${radians(-50)}" upper="${radians(20)}" velocity="12.0" effort="${2 * 0.095 * Mgh}"/>
  </joint>
  <link name="shank">
    <!-- Winter: COM 0.433 L from the knee, so 0.567 L from the ankle -->
    <xacro:segment_inertia m="${m_shank}" com="${0.567 * L_shank}" rg="0.302" L="${L_shank}"/>
    <!-- lowerleg_mesh.STL hangs from the knee: y in [-70.25, -3.25] -->
    <xacro:limb_visual mesh="lowerleg_mesh.STL" z0="${L_shank}" sx="${L_shank / 67.0}" sy="${L_shank / 67.0}"
                       sz="${L_shank / 67.0}" side_offset="${0.25 * w_hip}" radius="${0.025 * H}"
                       length="${L_shank}" zc="${0.5 * L_shank}"/>
  </link>

  <!-- Knee: flexion positive (hip moves back relative to the shank). -->
  <joint name="knee" type="revolute">
    <parent link="shank"/>
    <child link="thigh"/>
    <origin xyz="0 0 ${L_shank}" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="${radians(135)}" velocity="17.0" effort="${2 * 0.163 * Mgh}"/>
  </joint>
  <link name="thigh">
    <xacro:segment_inertia m="${m_thigh}" com="${0.567 * L_thigh}" rg="0.323" L="${L_thigh}"/>
    <!-- upperleg_mesh.STL hangs from the hip: y in [-62.28, 6.25] -->
    <xacro:limb_visual mesh="upperleg_mesh.STL" z0="${L_thigh}" sx="${L_thigh / 62.28}" sy="${L_thigh / 62.28}"
                       sz="${L_thigh / 62.28}" side_offset="${0.25 * w_hip}" radius="${0.035 * H}"
                       length="${L_thigh}" zc="${0.5 * L_thigh}"/>
  </link>

  <!-- Hip: flexion positive (trunk tilts forward relative to the thigh). -->
  <joint name="hip" type="revolute">
    <parent link="thigh"/>
    <child link="trunk"/>
    <origin xyz="0 0 ${L_thigh}" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="${radians(-30)}" upper="${radians(125)}" velocity="6.5" effort="${2 * 0.161 * Mgh}"/>
  </joint>
  <link name="trunk">
    <!-- Winter trunk-head-neck: COM 0.66 L from the hip -->
    <xacro:segment_inertia m="${m_trunk}" com="${0.66 * L_trunk}" rg="0.503" L="${L_trunk}"/>
    <xacro:if value="${use_mesh}">
      <!-- Pelvis, abdomen, chest, neck and head meshes stacked from the hip to the
           top of the head (Winter: hip 0.530 H, chin 0.870 H, top 1.000 H above the
           floor), each scaled to its share of the trunk; mesh y spans noted per mesh. -->
      <xacro:trunk_visual mesh="pelvis_mesh.STL" y_lo="-15.92" y_hi="16.63" z_lo="${-0.03 * H}"
                          z_hi="${0.07 * H}" depth="${0.12 * H / 37.05}" width="${0.19 * H / 39.25}"/>
      <xacro:trunk_visual mesh="abdomen_mesh.STL" y_lo="-2.82" y_hi="27.14" z_lo="${0.05 * H}"
                          z_hi="${0.17 * H}" depth="${0.115 * H / 30.0}" width="${0.17 * H / 29.96}"/>
      <xacro:trunk_visual mesh="torso_mesh.STL" y_lo="22.94" y_hi="74.94" z_lo="${0.12 * H}"
                          z_hi="${0.30 * H}" depth="${0.13 * H / 36.99}" width="${0.20 * H / 40.02}"/>
      <xacro:trunk_visual mesh="neck_mesh.STL" y_lo="-9.24" y_hi="9.23" z_lo="${L_trunk - 0.01 * H}"
                          z_hi="${L_trunk + 0.055 * H}" depth="${0.065 * H / 18.5}"
                          width="${0.065 * H / 18.5}"/>
      <xacro:trunk_visual mesh="head_mesh.STL" y_lo="4.16" y_hi="46.16" z_lo="${0.470 * H - L_head}"
                          z_hi="${0.470 * H}" depth="${L_head / 42.0}" width="${L_head / 42.0}"/>
    </xacro:if>
    <xacro:unless value="${use_mesh}">
      <visual>
        <origin xyz="0 0 ${0.5 * L_trunk}" rpy="0 0 0"/>
        <geometry><box size="${0.11 * H} ${0.8 * w_shoulder} ${L_trunk}"/></geometry>
        <material name="skin"/>
      </visual>
      <visual>
        <origin xyz="0 0 ${L_trunk + 0.5 * L_head + 0.02 * H}" rpy="0 0 0"/>
        <geometry><sphere radius="${0.5 * L_head}"/></geometry>
        <material name="skin"/>
      </visual>
    </xacro:unless>
  </link>
  <xacro:point_frame name="l5s1" parent="trunk" xyz="0 0 ${0.10 * L_trunk}"/>
  <xacro:point_frame name="head" parent="trunk" xyz="0 0 ${L_trunk + L_head + 0.02 * H}"/>

  <!-- Shoulder: flexion positive (arm swings forward and up). -->
  <joint name="shoulder" type="revolute">
    <parent link="trunk"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 ${L_trunk}" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="${radians(-60)}" upper="${radians(180)}" velocity="16.0" effort="${2 * 91.0}"/>
  </joint>
  <link name="upper_arm">
    <!-- Winter: COM 0.436 L from the shoulder, segment points down at q = 0 -->
    <xacro:segment_inertia m="${m_uarm}" com="${-0.436 * L_uarm}" rg="0.322" L="${L_uarm}"/>
    <!-- upperarm_mesh.STL hangs from the shoulder: y in [-53.11, -7.11] -->
    <xacro:limb_visual mesh="upperarm_mesh.STL" z0="0" sx="${L_uarm / 53.11}" sy="${L_uarm / 53.11}"
                       sz="${L_uarm / 53.11}" side_offset="${0.5 * w_shoulder}" radius="${0.02 * H}"
                       length="${L_uarm}" zc="${-0.5 * L_uarm}"/>
  </link>

  <!-- Elbow: flexion positive (forearm swings forward and up). -->
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 ${-L_uarm}" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="${radians(150)}" velocity="18.0" effort="${2 * 101.0}"/>
  </joint>
  <link name="forearm">
    <!-- Winter forearm-and-hand: COM 0.682 forearm lengths from the elbow -->
    <xacro:segment_inertia m="${m_farm}" com="${-0.682 * L_farm}" rg="0.468" L="${L_farm}"/>
    <!-- lowerarm_mesh.STL hangs from the elbow: y in [-40.60, -0.10] -->
    <xacro:limb_visual mesh="lowerarm_mesh.STL" z0="0" sx="${L_farm / 40.5}" sy="${L_farm / 40.5}"
                       sz="${L_farm / 40.5}" side_offset="${0.5 * w_shoulder}" radius="${0.017 * H}"
                       length="${L_farm}" zc="${-0.5 * L_farm}"/>
    <!-- hand_mesh.STL hangs from the wrist: y in [-27.49, 4.45] -->
    <xacro:limb_visual mesh="hand_mesh.STL" z0="${-L_farm}" sx="${L_hand / 31.94}" sy="${L_hand / 31.94}"
                       sz="${L_hand / 31.94}" side_offset="${0.5 * w_shoulder}" radius="${0.015 * H}"
                       length="${L_hand}" zc="${-L_farm - 0.5 * L_hand}"/>
  </link>
  <xacro:point_frame name="wrist" parent="forearm" xyz="0 0 ${-L_farm}"/>
  <xacro:point_frame name="grip" parent="forearm" xyz="0 0 ${-L_farm - $(arg grip_along_hand) * L_hand}"/>
</robot>
