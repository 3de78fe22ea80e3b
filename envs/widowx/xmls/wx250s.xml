<!-- WidowX 250 S (6-DoF + parallel gripper), from the joint origins, axes and limits of the
     Interbotix wx250s description (link lengths in metres, masses in kg); primitive geoms stand in
     for the meshes. Included inside a <worldbody>: the base sits at the parent frame's origin. -->
<mujoco>
  <body name="wx_base_link" childclass="wx250s">
    <inertial pos="-0.038 0 0.019" mass="0.539" diaginertia="0.0021 0.0007 0.0025"/>
    <geom name="wx_base" type="box" pos="-0.03 0 0.025" size="0.07 0.06 0.025" material="wx_black"/>
    <geom type="cylinder" pos="0 0 0.055" size="0.045 0.017" material="wx_black"/>
    <body name="wx_shoulder_link" pos="0 0 0.072" gravcomp="1">
      <inertial pos="0 0 0.0066" mass="0.481" diaginertia="0.00038 0.00056 0.00059"/>
      <joint name="waist" axis="0 0 1" range="-3.14158 3.14158"/>
      <geom type="cylinder" pos="0 0 0.012" size="0.04 0.02" material="wx_black"/>
      <body name="wx_upper_arm_link" pos="0 0 0.03865" gravcomp="1">
        <inertial pos="0.0172 0 0.1913" mass="0.431" diaginertia="0.00346 0.00359 0.00046"/>
        <joint name="shoulder" axis="0 1 0" range="-1.88496 1.98968"/>
        <geom type="capsule" fromto="0 0 0 0.04975 0 0.25" size="0.022" material="wx_black"/>
        <body name="wx_upper_forearm_link" pos="0.04975 0 0.25" gravcomp="1">
          <inertial pos="0.108 0 0" mass="0.235" diaginertia="0.00004 0.00089 0.00089"/>
          <joint name="elbow" axis="0 1 0" range="-2.14675 1.60570"/>
          <geom type="capsule" fromto="0 0 0 0.175 0 0" size="0.02" material="wx_black"/>
          <body name="wx_lower_forearm_link" pos="0.175 0 0" gravcomp="1">
            <inertial pos="0.0374 0.0052 0" mass="0.221" diaginertia="0.00006 0.00017 0.00018"/>
            <joint name="forearm_roll" axis="1 0 0" range="-3.14158 3.14158"/>
            <geom type="capsule" fromto="0 0 0 0.075 0 0" size="0.018" material="wx_grey"/>
            <body name="wx_wrist_link" pos="0.075 0 0" gravcomp="1">
              <inertial pos="0.0424 0 0.0106" mass="0.085" diaginertia="0.00003 0.00003 0.00003"/>
              <joint name="wrist_angle" axis="0 1 0" range="-1.74533 2.14675"/>
              <geom type="capsule" fromto="0 0 0 0.05 0 0" size="0.017" material="wx_black"/>
              <body name="wx_gripper_link" pos="0.065 0 0" gravcomp="1">
                <inertial pos="0.0216 0 0.0114" mass="0.107" diaginertia="0.00003 0.00002 0.00002"/>
                <joint name="wrist_rotate" axis="1 0 0" range="-3.14158 3.14158"/>
                <geom name="wx_gripper_body" type="box" pos="0.035 0 0" size="0.03 0.045 0.02"
                      material="wx_black"/>
                <site name="tcp" pos="0.093575 0 0" size="0.004" rgba="1 0 0 0" group="4"/>
                <!-- Finger travel: the real fingers slide 0.015-0.037 m from the centre; here the
                     joints read the opening of one finger pad, 0 (closed) to 0.022 m. -->
                <body name="wx_left_finger_link" pos="0.066 0 0" gravcomp="1">
                  <inertial pos="0.014 0 0" mass="0.016" diaginertia="0.0000047 0.0000016 0.0000037"/>
                  <joint name="left_finger" type="slide" axis="0 1 0" range="0 0.022"
                         armature="0.01" damping="2"/>
                  <geom name="left_pad" class="wx_pad" pos="0.0276 0.005 0" size="0.017 0.005 0.011"/>
                  <geom type="box" pos="0.005 0.014 0" size="0.008 0.008 0.012" material="wx_grey"/>
                </body>
                <body name="wx_right_finger_link" pos="0.066 0 0" gravcomp="1">
                  <inertial pos="0.014 0 0" mass="0.016" diaginertia="0.0000047 0.0000016 0.0000037"/>
                  <joint name="right_finger" type="slide" axis="0 -1 0" range="0 0.022"
                         armature="0.01" damping="2"/>
                  <geom name="right_pad" class="wx_pad" pos="0.0276 -0.005 0" size="0.017 0.005 0.011"/>
                  <geom type="box" pos="0.005 -0.014 0" size="0.008 0.008 0.012" material="wx_grey"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
