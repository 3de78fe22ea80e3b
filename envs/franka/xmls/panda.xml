<!-- Franka Emika Panda (7-DoF + parallel gripper): joint origins, axes, limits and link masses
     of the Panda description shipped in pybullet_data (franka_panda/panda.urdf); its low-poly
     meshes are in assets/franka_panda (the env sets meshdir). Included inside a <worldbody>:
     the base sits at the parent frame's origin. -->
<mujoco>
  <body name="panda_link0" childclass="panda">
    <inertial pos="0 0 0.05" mass="2.9" diaginertia="0.012 0.012 0.008"/>
    <geom mesh="panda_link0" material="panda_dark"/>
    <body name="panda_link1" pos="0 0 0.333" gravcomp="1">
      <inertial pos="0 -0.04 -0.05" mass="2.7" diaginertia="0.017 0.017 0.006"/>
      <joint name="panda_joint1" range="-2.9671 2.9671"/>
      <geom mesh="panda_link1"/>
      <body name="panda_link2" euler="-1.57079632679 0 0" gravcomp="1">
        <inertial pos="0 -0.04 0.06" mass="2.73" diaginertia="0.017 0.006 0.017"/>
        <joint name="panda_joint2" range="-1.8326 1.8326"/>
        <geom mesh="panda_link2"/>
        <body name="panda_link3" pos="0 -0.316 0" euler="1.57079632679 0 0" gravcomp="1">
          <inertial pos="0.01 0.01 -0.05" mass="2.04" diaginertia="0.009 0.009 0.005"/>
          <joint name="panda_joint3" range="-2.9671 2.9671"/>
          <geom mesh="panda_link3"/>
          <body name="panda_link4" pos="0.0825 0 0" euler="1.57079632679 0 0" gravcomp="1">
            <inertial pos="-0.03 0.03 0.02" mass="2.08" diaginertia="0.009 0.009 0.005"/>
            <joint name="panda_joint4" range="-3.0718 -0.0698"/>
            <geom mesh="panda_link4"/>
            <body name="panda_link5" pos="-0.0825 0.384 0" euler="-1.57079632679 0 0" gravcomp="1">
              <inertial pos="0 0.04 -0.12" mass="3" diaginertia="0.024 0.022 0.007"/>
              <joint name="panda_joint5" range="-2.9671 2.9671"/>
              <geom mesh="panda_link5"/>
              <body name="panda_link6" euler="1.57079632679 0 0" gravcomp="1">
                <inertial pos="0.04 0 0" mass="1.3" diaginertia="0.003 0.004 0.004"/>
                <joint name="panda_joint6" range="-0.0175 3.7525"/>
                <geom mesh="panda_link6"/>
                <body name="panda_link7" pos="0.088 0 0" euler="1.57079632679 0 0" gravcomp="1">
                  <inertial pos="0 0 0.08" mass="0.2" diaginertia="0.0005 0.0005 0.0005"/>
                  <joint name="panda_joint7" range="-2.9671 2.9671"/>
                  <geom mesh="panda_link7" material="panda_dark"/>
                  <body name="panda_hand" pos="0 0 0.107" euler="0 0 -0.785398163397" gravcomp="1">
                    <inertial pos="0 0 0.04" mass="0.81" diaginertia="0.002 0.0005 0.002"/>
                    <geom mesh="panda_hand"/>
                    <site name="panda_tcp" pos="0 0 0.105" size="0.004" rgba="1 0 0 0" group="4"/>
                    <body name="panda_leftfinger" pos="0 0 0.0584" gravcomp="1">
                      <inertial pos="0 0.01 0.02" mass="0.1" diaginertia="0.00003 0.00003 0.00001"/>
                      <joint name="panda_finger_joint1" type="slide" axis="0 1 0" range="0 0.04"
                             armature="0.05" damping="5"/>
                      <geom mesh="panda_finger" contype="0" conaffinity="0" material="panda_dark"/>
                      <geom name="panda_left_pad" class="panda_pad" pos="0 0.006 0.045"
                            size="0.0085 0.006 0.0095"/>
                    </body>
                    <body name="panda_rightfinger" pos="0 0 0.0584" euler="0 0 3.14159265359"
                          gravcomp="1">
                      <inertial pos="0 0.01 0.02" mass="0.1" diaginertia="0.00003 0.00003 0.00001"/>
                      <joint name="panda_finger_joint2" type="slide" axis="0 1 0" range="0 0.04"
                             armature="0.05" damping="5"/>
                      <geom mesh="panda_finger" contype="0" conaffinity="0" material="panda_dark"/>
                      <geom name="panda_right_pad" class="panda_pad" pos="0 0.006 0.045"
                            size="0.0085 0.006 0.0095"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
