<!-- UFACTORY xArm 6 with the xArm gripper, converted once from pybullet_data's
     xarm/xarm6_with_gripper.urdf (package:// prefixes stripped, MuJoCo's URDF compiler,
     mj_saveLastXML) and tidied: joint origins, axes, limits, damping and masses are the URDF's,
     its mimic tags are the joint equalities of xarm6_defaults.xml. Meshes (assets/xarm6, the env
     sets their paths) are for display; the fingertips collide through box pads. The gripper's
     drive joint is re-referenced (ref 0.85, axis flipped) so that its value is the opening:
     0.85 open (the URDF's 0), 0 closed (the URDF's 0.85). Links are gravity compensated.
     Included inside a <worldbody>: the base sits at the parent frame's origin. -->
<mujoco>
  <body name="xarm_link_base" childclass="xarm">
    <inertial pos="0 0 0.09103" quat="0.981065 0.000747228 -0.0021866 -0.193666" mass="2.7"
              diaginertia="0.00495024 0.00494031 0.00221894"/>
    <geom mesh="xarm_base"/>
    <body name="xarm_link1" pos="0 0 0.267" gravcomp="1">
      <inertial pos="-0.002 0.02692 -0.01332" quat="0.98314 0.180751 -0.00455223 0.0272973"
                mass="2.16" diaginertia="0.00539487 0.00519906 0.00281397"/>
      <joint name="xarm_joint1" range="-6.28319 6.28319"/>
      <geom mesh="xarm_link1"/>
      <body name="xarm_link2" quat="0.707105 -0.707108 0 0" gravcomp="1">
        <inertial pos="0.03531 -0.21398 0.03386" quat="0.71118 0.614686 0.139936 -0.311132"
                  mass="1.71" diaginertia="0.017867 0.017867 0.017867"/>
        <joint name="xarm_joint2" range="-2.059 2.0944"/>
        <geom mesh="xarm_link2"/>
        <body name="xarm_link3" pos="0.0535 -0.2845 0" gravcomp="1">
          <inertial pos="0.06781 0.10749 0.01457" quat="0.119516 0.409082 -0.734824 0.527638"
                    mass="1.384" diaginertia="0.004543 0.004543 0.004543"/>
          <joint name="xarm_joint3" range="-3.927 0.19198"/>
          <geom mesh="xarm_link3"/>
          <body name="xarm_link4" pos="0.0775 0.3425 0" quat="0.707105 -0.707108 0 0" gravcomp="1">
            <inertial pos="-0.00021 0.02578 -0.02538" quat="0.994019 0.0752563 -0.00686804 0.0788347"
                      mass="1.115" diaginertia="0.00440091 0.00406855 0.00103407"/>
            <joint name="xarm_joint4" range="-6.28319 6.28319"/>
            <geom mesh="xarm_link4"/>
            <body name="xarm_link5" quat="0.707105 0.707108 0 0" gravcomp="1">
              <inertial pos="0.05428 0.01781 0.00543" quat="-0.0766302 0.578118 -0.269638 0.766291"
                        mass="1.275" diaginertia="0.00289757 0.0023276 0.000951789"/>
              <joint name="xarm_joint5" range="-1.69297 3.14159"/>
              <geom mesh="xarm_link5"/>
              <body name="xarm_link6" pos="0.076 0.097 0" quat="0.707105 -0.707108 0 0" gravcomp="1">
                <inertial pos="0 0.00064 -0.00952" quat="0 0.707107 0 0.707107" mass="0.1096"
                          diaginertia="7.9715e-05 4.8111e-05 4.5293e-05"/>
                <joint name="xarm_joint6" range="-6.28319 6.28319"/>
                <geom mesh="xarm_link6" material="xarm_grey"/>
                <body name="xarm_gripper_base_link" gravcomp="1">
                  <inertial pos="-0.00065489 -0.0018497 0.048028"
                            quat="0.997403 -0.0717512 -0.0061836 0.000477479" mass="0.54156"
                            diaginertia="0.000471093 0.000332307 0.000254799"/>
                  <geom mesh="xarm_gripper_base" material="xarm_dark"/>
                  <site name="xarm_tcp" pos="0 0 0.155" size="0.004" rgba="1 0 0 0" group="4"/>
                  <body name="xarm_left_outer_knuckle" pos="0 0.035 0.059098" gravcomp="1">
                    <inertial pos="0 0.021559 0.015181" quat="0.47789 0.87842 0 0" mass="0.033618"
                              diaginertia="1.9111e-05 1.79089e-05 1.90167e-06"/>
                    <joint name="xarm_drive_joint" class="xarm_finger" axis="-1 0 0" ref="0.85"/>
                    <geom mesh="xarm_left_outer_knuckle" material="xarm_grey"/>
                    <body name="xarm_left_finger" pos="0 0.035465 0.042039" gravcomp="1">
                      <inertial pos="0 -0.016413 0.029258" quat="0.697634 0.115353 -0.115353 0.697634"
                                mass="0.048304" diaginertia="1.88037e-05 1.7493e-05 3.56792e-06"/>
                      <joint name="xarm_left_finger_joint" class="xarm_finger" axis="-1 0 0"/>
                      <geom mesh="xarm_left_finger" material="xarm_grey"/>
                      <geom name="xarm_left_pad" class="xarm_pad" pos="0 -0.0225 0.052"/>
                    </body>
                  </body>
                  <body name="xarm_left_inner_knuckle" pos="0 0.02 0.074098" gravcomp="1">
                    <inertial pos="0 0.0220468 0.0261335" quat="0.664139 -0.242732 0.242713 0.664146"
                              mass="0.0230126" diaginertia="8.34216e-06 6.0949e-06 2.75601e-06"/>
                    <joint name="xarm_left_inner_knuckle_joint" class="xarm_finger" axis="1 0 0"/>
                    <geom mesh="xarm_left_inner_knuckle" material="xarm_grey"/>
                  </body>
                  <body name="xarm_right_outer_knuckle" pos="0 -0.035 0.059098" gravcomp="1">
                    <inertial pos="0 -0.021559 0.015181" quat="0.87842 0.47789 0 0" mass="0.033618"
                              diaginertia="1.9111e-05 1.79089e-05 1.90167e-06"/>
                    <joint name="xarm_right_outer_knuckle_joint" class="xarm_finger" axis="-1 0 0"/>
                    <geom mesh="xarm_right_outer_knuckle" material="xarm_grey"/>
                    <body name="xarm_right_finger" pos="0 -0.035465 0.042039" gravcomp="1">
                      <inertial pos="0 0.016413 0.029258" quat="0.697634 -0.115356 0.115356 0.697634"
                                mass="0.048304" diaginertia="1.88038e-05 1.7493e-05 3.56779e-06"/>
                      <joint name="xarm_right_finger_joint" class="xarm_finger" axis="1 0 0"/>
                      <geom mesh="xarm_right_finger" material="xarm_grey"/>
                      <geom name="xarm_right_pad" class="xarm_pad" pos="0 0.0225 0.052"/>
                    </body>
                  </body>
                  <body name="xarm_right_inner_knuckle" pos="0 -0.02 0.074098" gravcomp="1">
                    <inertial pos="0 -0.022047 0.026133" quat="0.66415 0.242702 -0.242721 0.664144"
                              mass="0.023013" diaginertia="8.34209e-06 6.0949e-06 2.75601e-06"/>
                    <joint name="xarm_right_inner_knuckle_joint" class="xarm_finger" axis="-1 0 0"/>
                    <geom mesh="xarm_right_inner_knuckle" material="xarm_grey"/>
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
