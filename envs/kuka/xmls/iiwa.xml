<!-- KUKA LBR iiwa 14 R820 (7-DoF), converted once from pybullet_data's kuka_iiwa/model.urdf with
     MuJoCo's URDF compiler (mj_saveLastXML) and tidied: joint origins, axes, limits, damping and
     link masses are the URDF's; the link meshes (assets/kuka_iiwa, the env sets their paths) are
     for display only. Links are gravity compensated; the parallel-jaw gripper (gripper.xml) is
     attached at the "iiwa_flange" site with MjSpec. Included inside a <worldbody>: the base sits
     at the parent frame's origin. -->
<mujoco>
  <body name="iiwa_link_0" childclass="iiwa">
    <inertial pos="-0.1 0 0.07" mass="5" diaginertia="0.06 0.05 0.03"/>
    <geom mesh="iiwa_link_0" material="iiwa_dark"/>
    <body name="iiwa_link_1" pos="0 0 0.1575" gravcomp="1">
      <inertial pos="0 -0.03 0.12" mass="4" diaginertia="0.1 0.09 0.02"/>
      <joint name="iiwa_joint_1" range="-2.96706 2.96706"/>
      <geom mesh="iiwa_link_1"/>
      <body name="iiwa_link_2" pos="0 0 0.2025" quat="0 0 0.707107 0.707107" gravcomp="1">
        <inertial pos="0.0003 0.059 0.042" quat="0.707107 0.707107 0 0" mass="4"
                  diaginertia="0.05 0.044 0.018"/>
        <joint name="iiwa_joint_2" range="-2.0944 2.0944"/>
        <geom mesh="iiwa_link_2"/>
        <body name="iiwa_link_3" pos="0 0.2045 0" quat="0 0 0.707107 0.707107" gravcomp="1">
          <inertial pos="0 0.03 0.13" mass="3" diaginertia="0.08 0.075 0.01"/>
          <joint name="iiwa_joint_3" range="-2.96706 2.96706"/>
          <geom mesh="iiwa_link_3" material="iiwa_orange"/>
          <body name="iiwa_link_4" pos="0 0 0.2155" quat="0.707107 0.707107 0 0" gravcomp="1">
            <inertial pos="0 0.067 0.034" quat="0.707107 0.707107 0 0" mass="2.7"
                      diaginertia="0.03 0.029 0.01"/>
            <joint name="iiwa_joint_4" range="-2.0944 2.0944"/>
            <geom mesh="iiwa_link_4"/>
            <body name="iiwa_link_5" pos="0 0.1845 0" quat="0 0 0.707107 0.707107" gravcomp="1">
              <inertial pos="0.0001 0.021 0.076" mass="1.7" diaginertia="0.02 0.018 0.005"/>
              <joint name="iiwa_joint_5" range="-2.96706 2.96706"/>
              <geom mesh="iiwa_link_5"/>
              <body name="iiwa_link_6" pos="0 0 0.2155" quat="0.707107 0.707107 0 0" gravcomp="1">
                <inertial pos="0 0.0006 0.0004" quat="0.707107 0.707107 0 0" mass="1.8"
                          diaginertia="0.005 0.0047 0.0036"/>
                <joint name="iiwa_joint_6" range="-2.0944 2.0944"/>
                <geom mesh="iiwa_link_6" material="iiwa_orange"/>
                <body name="iiwa_link_7" pos="0 0.081 0" quat="0 0 0.707107 0.707107" gravcomp="1">
                  <inertial pos="0 0 0.02" mass="0.3" diaginertia="0.001 0.001 0.001"/>
                  <joint name="iiwa_joint_7" range="-3.05433 3.05433"/>
                  <geom mesh="iiwa_link_7" material="iiwa_dark"/>
                  <site name="iiwa_flange" pos="0 0 0.045" size="0.005" rgba="1 0 0 0" group="4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
