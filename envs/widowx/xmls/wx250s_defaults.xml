<!-- Defaults, materials, actuators and couplings of the WidowX 250 S; included at the top level. -->
<mujoco>
  <default>
    <default class="wx250s">
      <joint armature="0.05" damping="1.0" frictionloss="0.01"/>
      <geom contype="2" conaffinity="1" friction="1 0.005 0.0001" condim="3" group="2"/>
      <position kp="60" forcerange="-20 20"/>
      <default class="wx_pad">
        <geom type="box" friction="2 0.05 0.001" condim="4" solref="0.004 1" material="wx_pad"/>
      </default>
    </default>
  </default>
  <asset>
    <material name="wx_black" rgba="0.08 0.08 0.09 1"/>
    <material name="wx_grey" rgba="0.35 0.36 0.38 1"/>
    <material name="wx_pad" rgba="0.55 0.56 0.58 1"/>
  </asset>
  <equality>
    <joint joint1="right_finger" joint2="left_finger" polycoef="0 1 0 0 0"
           solref="0.005 1"/>
  </equality>
  <actuator>
    <position class="wx250s" name="waist" joint="waist" ctrlrange="-3.14158 3.14158" kp="80" kv="6"/>
    <position class="wx250s" name="shoulder" joint="shoulder" ctrlrange="-1.88496 1.98968" kp="120" kv="8"/>
    <position class="wx250s" name="elbow" joint="elbow" ctrlrange="-2.14675 1.60570" kp="100" kv="5"/>
    <position class="wx250s" name="forearm_roll" joint="forearm_roll" ctrlrange="-3.14158 3.14158" kp="40" kv="3"/>
    <position class="wx250s" name="wrist_angle" joint="wrist_angle" ctrlrange="-1.74533 2.14675" kp="40" kv="3"/>
    <position class="wx250s" name="wrist_rotate" joint="wrist_rotate" ctrlrange="-3.14158 3.14158" kp="20" kv="2"/>
    <position class="wx250s" name="gripper" joint="left_finger" ctrlrange="0 0.022" kp="400"
              forcerange="-6 6"/>
  </actuator>
  <contact>
    <exclude body1="wx_left_finger_link" body2="wx_right_finger_link"/>
  </contact>
</mujoco>
