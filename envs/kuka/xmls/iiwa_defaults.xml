<!-- Defaults, meshes, materials and actuators of the iiwa; included at the top level. Position
     actuators with velocity gains on gravity-compensated links, torque limits of the iiwa 14's
     datasheet (320, 320, 176, 176, 110, 40, 40 N m). -->
<mujoco>
  <default>
    <default class="iiwa">
      <joint axis="0 0 1" armature="0.1" damping="0.5" frictionloss="0.05"/>
      <geom type="mesh" contype="0" conaffinity="0" group="1" material="iiwa_grey"/>
    </default>
  </default>
  <asset>
    <mesh name="iiwa_link_0" file="link_0.stl"/>
    <mesh name="iiwa_link_1" file="link_1.stl"/>
    <mesh name="iiwa_link_2" file="link_2.stl"/>
    <mesh name="iiwa_link_3" file="link_3.stl"/>
    <mesh name="iiwa_link_4" file="link_4.stl"/>
    <mesh name="iiwa_link_5" file="link_5.stl"/>
    <mesh name="iiwa_link_6" file="link_6.stl"/>
    <mesh name="iiwa_link_7" file="link_7.stl"/>
    <material name="iiwa_grey" rgba="0.82 0.83 0.85 1"/>
    <material name="iiwa_orange" rgba="1 0.42 0.04 1"/>
    <material name="iiwa_dark" rgba="0.2 0.2 0.2 1"/>
  </asset>
  <actuator>
    <position name="iiwa_act1" joint="iiwa_joint_1" ctrlrange="-2.96706 2.96706" kp="1000" kv="100" forcerange="-320 320"/>
    <position name="iiwa_act2" joint="iiwa_joint_2" ctrlrange="-2.0944 2.0944" kp="1000" kv="100" forcerange="-320 320"/>
    <position name="iiwa_act3" joint="iiwa_joint_3" ctrlrange="-2.96706 2.96706" kp="800" kv="60" forcerange="-176 176"/>
    <position name="iiwa_act4" joint="iiwa_joint_4" ctrlrange="-2.0944 2.0944" kp="800" kv="60" forcerange="-176 176"/>
    <position name="iiwa_act5" joint="iiwa_joint_5" ctrlrange="-2.96706 2.96706" kp="300" kv="20" forcerange="-110 110"/>
    <position name="iiwa_act6" joint="iiwa_joint_6" ctrlrange="-2.0944 2.0944" kp="200" kv="15" forcerange="-40 40"/>
    <position name="iiwa_act7" joint="iiwa_joint_7" ctrlrange="-3.05433 3.05433" kp="100" kv="8" forcerange="-40 40"/>
  </actuator>
</mujoco>
