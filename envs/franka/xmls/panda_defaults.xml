<!-- Defaults, meshes, materials, actuators and the finger coupling of the Panda; included at the
     top level. Position actuators with velocity gains (no overshoot), on gravity-compensated links. -->
<mujoco>
  <default>
    <default class="panda">
      <joint axis="0 0 1" armature="0.1" damping="1" frictionloss="0.05"/>
      <geom type="mesh" contype="2" conaffinity="1" group="2" material="panda_white"
            friction="1 0.005 0.0001"/>
      <default class="panda_pad">
        <geom type="box" friction="2 0.05 0.001" condim="4" solref="0.004 1" material="panda_pad"/>
      </default>
    </default>
  </default>
  <asset>
    <mesh name="panda_link0" file="link0.obj"/>
    <mesh name="panda_link1" file="link1.obj"/>
    <mesh name="panda_link2" file="link2.obj"/>
    <mesh name="panda_link3" file="link3.obj"/>
    <mesh name="panda_link4" file="link4.obj"/>
    <mesh name="panda_link5" file="link5.obj"/>
    <mesh name="panda_link6" file="link6.obj"/>
    <mesh name="panda_link7" file="link7.obj"/>
    <mesh name="panda_hand" file="hand.obj"/>
    <mesh name="panda_finger" file="finger.obj"/>
    <material name="panda_white" rgba="0.93 0.93 0.93 1"/>
    <material name="panda_dark" rgba="0.2 0.2 0.22 1"/>
    <material name="panda_pad" rgba="0.3 0.3 0.32 1"/>
  </asset>
  <equality>
    <joint joint1="panda_finger_joint2" joint2="panda_finger_joint1" polycoef="0 1 0 0 0"
           solref="0.005 1"/>
  </equality>
  <actuator>
    <position name="panda_act1" joint="panda_joint1" ctrlrange="-2.9671 2.9671" kp="800" kv="80" forcerange="-87 87"/>
    <position name="panda_act2" joint="panda_joint2" ctrlrange="-1.8326 1.8326" kp="800" kv="80" forcerange="-87 87"/>
    <position name="panda_act3" joint="panda_joint3" ctrlrange="-2.9671 2.9671" kp="600" kv="50" forcerange="-87 87"/>
    <position name="panda_act4" joint="panda_joint4" ctrlrange="-3.0718 -0.0698" kp="600" kv="50" forcerange="-87 87"/>
    <position name="panda_act5" joint="panda_joint5" ctrlrange="-2.9671 2.9671" kp="200" kv="15" forcerange="-12 12"/>
    <position name="panda_act6" joint="panda_joint6" ctrlrange="-0.0175 3.7525" kp="200" kv="15" forcerange="-12 12"/>
    <position name="panda_act7" joint="panda_joint7" ctrlrange="-2.9671 2.9671" kp="100" kv="8" forcerange="-12 12"/>
    <position name="panda_gripper" joint="panda_finger_joint1" ctrlrange="0 0.04" kp="2000"
              forcerange="-70 70"/>
  </actuator>
  <contact>
    <exclude body1="panda_leftfinger" body2="panda_rightfinger"/>
    <exclude body1="panda_hand" body2="panda_leftfinger"/>
    <exclude body1="panda_hand" body2="panda_rightfinger"/>
  </contact>
</mujoco>
