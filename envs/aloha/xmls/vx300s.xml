<!-- ViperX 300 S (6-DoF + parallel gripper), one ALOHA arm: joint origins, axes and limits of the
     Interbotix vx300s description; primitive geoms stand in for the meshes. The bimanual scene
     attaches it twice (prefixes left_ / right_). The wrist camera looks along the gripper. -->
<mujoco model="vx300s">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="vx">
      <joint armature="0.05" damping="1.0" frictionloss="0.01"/>
      <geom contype="2" conaffinity="1" friction="1 0.005 0.0001" group="2" material="vx_black"/>
      <default class="vx_pad">
        <geom type="box" friction="2 0.05 0.001" condim="4" solref="0.004 1" material="vx_pad"/>
      </default>
    </default>
  </default>
  <asset>
    <material name="vx_black" rgba="0.08 0.08 0.09 1"/>
    <material name="vx_grey" rgba="0.35 0.36 0.38 1"/>
    <material name="vx_pad" rgba="0.55 0.56 0.58 1"/>
  </asset>
  <worldbody>
    <body name="base_link" childclass="vx">
      <inertial pos="0 0 0.03" mass="0.97" diaginertia="0.006 0.004 0.008"/>
      <geom type="box" pos="-0.03 0 0.02" size="0.09 0.07 0.02"/>
      <geom type="cylinder" pos="0 0 0.055" size="0.05 0.02"/>
      <body name="shoulder_link" pos="0 0 0.079" gravcomp="1">
        <inertial pos="0 0 0.01" mass="0.8" diaginertia="0.001 0.001 0.001"/>
        <joint name="waist" axis="0 0 1" range="-3.14158 3.14158"/>
        <geom type="cylinder" pos="0 0 0.015" size="0.045 0.025"/>
        <body name="upper_arm_link" pos="0 0 0.04805" gravcomp="1">
          <inertial pos="0.025 0 0.2" mass="0.79" diaginertia="0.008 0.008 0.001"/>
          <joint name="shoulder" axis="0 1 0" range="-1.85005 1.25664"/>
          <geom type="capsule" fromto="0 0 0 0.05955 0 0.3" size="0.025"/>
          <body name="upper_forearm_link" pos="0.05955 0 0.3" gravcomp="1">
            <inertial pos="0.12 0 0" mass="0.32" diaginertia="0.0002 0.0015 0.0015"/>
            <joint name="elbow" axis="0 1 0" range="-1.76278 1.6057"/>
            <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.022"/>
            <body name="lower_forearm_link" pos="0.2 0 0" gravcomp="1">
              <inertial pos="0.05 0 0" mass="0.41" diaginertia="0.0002 0.0006 0.0006"/>
              <joint name="forearm_roll" axis="1 0 0" range="-3.14158 3.14158"/>
              <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.02" material="vx_grey"/>
              <body name="wrist_link" pos="0.1 0 0" gravcomp="1">
                <inertial pos="0.045 0 0.01" mass="0.12" diaginertia="0.00005 0.00005 0.00005"/>
                <joint name="wrist_angle" axis="0 1 0" range="-1.8675 2.23402"/>
                <geom type="capsule" fromto="0 0 0 0.05 0 0" size="0.018"/>
                <body name="gripper_link" pos="0.069744 0 0" gravcomp="1">
                  <inertial pos="0.03 0 0.01" mass="0.2" diaginertia="0.0001 0.0001 0.0001"/>
                  <joint name="wrist_rotate" axis="1 0 0" range="-3.14158 3.14158"/>
                  <geom type="box" pos="0.035 0 0" size="0.03 0.05 0.02"/>
                  <site name="tcp" pos="0.1 0 0" size="0.004" rgba="1 0 0 0" group="4"/>
                  <camera name="wrist_cam" pos="0.07 0 0.045" xyaxes="0 -1 0 0.643 0 0.766" fovy="75"/>
                  <!-- Finger travel: the real fingers slide 0.021-0.057 m from the centre; here
                       the joints read one pad's opening, 0 (closed) to 0.036 m. -->
                  <body name="left_finger_link" pos="0.07 0 0" gravcomp="1">
                    <inertial pos="0.015 0 0" mass="0.03" diaginertia="0.00001 0.00001 0.00001"/>
                    <joint name="left_finger" type="slide" axis="0 1 0" range="0 0.036" solreflimit="0.004 1"
                           armature="0.01" damping="2"/>
                    <geom name="left_pad" class="vx_pad" pos="0.02 0.005 0" size="0.015 0.005 0.012"/>
                  </body>
                  <body name="right_finger_link" pos="0.07 0 0" gravcomp="1">
                    <inertial pos="0.015 0 0" mass="0.03" diaginertia="0.00001 0.00001 0.00001"/>
                    <joint name="right_finger" type="slide" axis="0 -1 0" range="0 0.036" solreflimit="0.004 1"
                           armature="0.01" damping="2"/>
                    <geom name="right_pad" class="vx_pad" pos="0.02 -0.005 0" size="0.015 0.005 0.012"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="right_finger" joint2="left_finger" polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>
  <actuator>
    <position name="waist" joint="waist" ctrlrange="-3.14158 3.14158" kp="150" kv="12" forcerange="-35 35"/>
    <position name="shoulder" joint="shoulder" ctrlrange="-1.85005 1.25664" kp="300" kv="25" forcerange="-60 60"/>
    <position name="elbow" joint="elbow" ctrlrange="-1.76278 1.6057" kp="250" kv="18" forcerange="-40 40"/>
    <position name="forearm_roll" joint="forearm_roll" ctrlrange="-3.14158 3.14158" kp="60" kv="5" forcerange="-10 10"/>
    <position name="wrist_angle" joint="wrist_angle" ctrlrange="-1.8675 2.23402" kp="60" kv="5" forcerange="-10 10"/>
    <position name="wrist_rotate" joint="wrist_rotate" ctrlrange="-3.14158 3.14158" kp="30" kv="3" forcerange="-5 5"/>
    <position name="gripper" joint="left_finger" ctrlrange="0 0.036" kp="400" forcerange="-8 8"/>
  </actuator>
  <contact>
    <exclude body1="left_finger_link" body2="right_finger_link"/>
  </contact>
</mujoco>
