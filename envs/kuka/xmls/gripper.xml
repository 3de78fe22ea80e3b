<!-- A simple parallel-jaw gripper (a Robotiq 2F-85-size stand-in for the QT-Opt gripper): a palm
     and two fingers on coupled slide joints (0 to 4 cm each, 8 cm stroke), rubber pads, the TCP
     between the pad centres. Its z axis is the approach direction, the fingers close along its y.
     Attached to an arm's flange with MjSpec (names get the attach prefix). -->
<mujoco model="parallel_gripper">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="gripper">
      <geom contype="2" conaffinity="1" group="2" rgba="0.15 0.15 0.16 1" friction="1 0.005 0.0001"/>
      <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.05" damping="5"/>
      <default class="pad">
        <geom type="box" size="0.009 0.005 0.012" friction="2 0.05 0.001" condim="4"
              solref="0.004 1" rgba="0.3 0.3 0.32 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="gripper" gravcomp="1">
      <inertial pos="0 0 0.04" mass="0.9" diaginertia="0.002 0.001 0.002"/>
      <geom name="coupler" type="cylinder" size="0.035 0.01" pos="0 0 0.01"/>
      <geom name="palm" type="box" size="0.022 0.055 0.03" pos="0 0 0.05" rgba="0.25 0.25 0.27 1"/>
      <site name="tcp" pos="0 0 0.145" size="0.004" rgba="1 0 0 0" group="4"/>
      <body name="left_finger" pos="0 0 0.08" gravcomp="1">
        <inertial pos="0 0.01 0.03" mass="0.08" diaginertia="0.00003 0.00003 0.00001"/>
        <joint name="left_finger"/>
        <geom name="left_link" type="box" size="0.009 0.005 0.035" pos="0 0.011 0.03"/>
        <geom name="left_pad" class="pad" pos="0 0.001 0.065"/>
      </body>
      <body name="right_finger" pos="0 0 0.08" euler="0 0 3.14159265359" gravcomp="1">
        <inertial pos="0 0.01 0.03" mass="0.08" diaginertia="0.00003 0.00003 0.00001"/>
        <joint name="right_finger"/>
        <geom name="right_link" type="box" size="0.009 0.005 0.035" pos="0 0.011 0.03"/>
        <geom name="right_pad" class="pad" pos="0 0.001 0.065"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="right_finger" joint2="left_finger" polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>
  <actuator>
    <position name="gripper" joint="left_finger" ctrlrange="0 0.04" kp="2000" forcerange="-70 70"/>
  </actuator>
  <contact>
    <exclude body1="left_finger" body2="right_finger"/>
    <exclude body1="base" body2="left_finger"/>
    <exclude body1="base" body2="right_finger"/>
  </contact>
</mujoco>
