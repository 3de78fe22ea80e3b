<!-- Defaults, meshes, materials, the gripper's mimic equalities and the actuators of the xArm 6;
     included at the top level. Position actuators with velocity gains on gravity-compensated
     links, torque limits of the URDF (50, 50, 32, 32, 32, 20 N m). The mimic joints follow the
     URDF angle of the drive joint, 0.85 minus its (re-referenced) value. -->
<mujoco>
  <default>
    <default class="xarm">
      <joint axis="0 0 1" armature="0.05" damping="1" frictionloss="0.5"/>
      <geom type="mesh" contype="0" conaffinity="0" group="1" material="xarm_white"/>
      <default class="xarm_finger">
        <joint range="0 0.85" armature="0.001" damping="0.05" frictionloss="0"/>
      </default>
      <default class="xarm_pad">
        <geom type="box" size="0.012 0.003 0.009" contype="2" conaffinity="1" group="2"
              friction="2 0.05 0.001" condim="4" solref="0.004 1" material="xarm_dark"/>
      </default>
    </default>
  </default>
  <asset>
    <mesh name="xarm_base" file="base_vhacd.obj"/>
    <mesh name="xarm_link1" file="link1_vhacd.obj"/>
    <mesh name="xarm_link2" file="link2_vhacd2.obj"/>
    <mesh name="xarm_link3" file="link3_vhacd.obj"/>
    <mesh name="xarm_link4" file="link4_vhacd.obj"/>
    <mesh name="xarm_link5" file="link5_vhacd.obj"/>
    <mesh name="xarm_link6" file="link6.stl"/>
    <mesh name="xarm_gripper_base" file="base_link.STL"/>
    <mesh name="xarm_left_outer_knuckle" file="left_outer_knuckle.STL"/>
    <mesh name="xarm_left_finger" file="left_finger.STL"/>
    <mesh name="xarm_left_inner_knuckle" file="left_inner_knuckle.STL"/>
    <mesh name="xarm_right_outer_knuckle" file="right_outer_knuckle.STL"/>
    <mesh name="xarm_right_finger" file="right_finger.STL"/>
    <mesh name="xarm_right_inner_knuckle" file="right_inner_knuckle.STL"/>
    <material name="xarm_white" rgba="0.93 0.93 0.93 1"/>
    <material name="xarm_grey" rgba="0.75 0.75 0.75 1"/>
    <material name="xarm_dark" rgba="0.2 0.2 0.22 1"/>
  </asset>
  <equality>
    <joint joint1="xarm_left_finger_joint" joint2="xarm_drive_joint" polycoef="0 -1 0 0 0" solref="0.005 1"/>
    <joint joint1="xarm_left_inner_knuckle_joint" joint2="xarm_drive_joint" polycoef="0 -1 0 0 0" solref="0.005 1"/>
    <joint joint1="xarm_right_outer_knuckle_joint" joint2="xarm_drive_joint" polycoef="0 -1 0 0 0" solref="0.005 1"/>
    <joint joint1="xarm_right_finger_joint" joint2="xarm_drive_joint" polycoef="0 -1 0 0 0" solref="0.005 1"/>
    <joint joint1="xarm_right_inner_knuckle_joint" joint2="xarm_drive_joint" polycoef="0 -1 0 0 0" solref="0.005 1"/>
  </equality>
  <actuator>
    <position name="xarm_act1" joint="xarm_joint1" ctrlrange="-6.28319 6.28319" kp="600" kv="60" forcerange="-50 50"/>
    <position name="xarm_act2" joint="xarm_joint2" ctrlrange="-2.059 2.0944" kp="600" kv="60" forcerange="-50 50"/>
    <position name="xarm_act3" joint="xarm_joint3" ctrlrange="-3.927 0.19198" kp="500" kv="50" forcerange="-32 32"/>
    <position name="xarm_act4" joint="xarm_joint4" ctrlrange="-6.28319 6.28319" kp="200" kv="15" forcerange="-32 32"/>
    <position name="xarm_act5" joint="xarm_joint5" ctrlrange="-1.69297 3.14159" kp="200" kv="15" forcerange="-32 32"/>
    <position name="xarm_act6" joint="xarm_joint6" ctrlrange="-6.28319 6.28319" kp="100" kv="8" forcerange="-20 20"/>
    <position name="xarm_gripper" joint="xarm_drive_joint" ctrlrange="0 0.85" kp="20" kv="0.5" forcerange="-3 3"/>
  </actuator>
  <contact>
    <exclude body1="xarm_left_finger" body2="xarm_right_finger"/>
  </contact>
</mujoco>
