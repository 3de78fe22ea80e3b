<!-- A Unitree Go1-size quadruped: box trunk, capsule legs, sphere feet, 12 position actuators.
     Dimensions, masses and joint ranges follow the Go1's published model (trunk 0.3762 x 0.0935 x
     0.114 m, hips at +-0.1881 x, +-0.04675 y, thigh offset 0.08 m, thigh and calf 0.213 m,
     about 12.7 kg); see robot.py for the same numbers as data. Legs in Unitree's order FR, FL,
     RR, RL; joints hip (abduction, about x), thigh (about y), calf (knee, about y). -->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" cone="pyramidal"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>
  <default>
    <default class="go1">
      <joint damping="1" armature="0.01" frictionloss="0.1"/>
      <geom contype="1" conaffinity="0" condim="3" friction="0.8 0.02 0.01" rgba="0.22 0.22 0.24 1"/>
      <position kp="40" inheritrange="1"/>
      <default class="hip">
        <joint axis="1 0 0" range="-0.863 0.863"/>
        <position forcerange="-23.7 23.7"/>
      </default>
      <default class="thigh">
        <joint axis="0 1 0" range="-0.686 4.501"/>
        <position forcerange="-23.7 23.7"/>
        <geom type="capsule" size="0.0245" fromto="0 0 0 0 0 -0.213" rgba="0.75 0.75 0.78 1"/>
      </default>
      <default class="calf">
        <joint axis="0 1 0" range="-2.818 -0.888"/>
        <position forcerange="-35.55 35.55"/>
        <geom type="capsule" size="0.0125" fromto="0 0 0 0 0 -0.193" rgba="0.15 0.15 0.16 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" pos="0 0 -0.213" friction="1.0 0.02 0.01" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="hip_geom">
        <geom type="cylinder" size="0.046 0.02" euler="1.5708 0 0" rgba="0.3 0.3 0.32 1"/>
      </default>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.36 0.4" rgb2="0.22 0.25 0.28"
             width="512" height="512" mark="edge" markrgb="0.5 0.55 0.6"/>
    <material name="floor" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.1 0.12 0.15"
             width="256" height="256"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="0.3 0.2 -1" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="1"
          condim="3" friction="1.0 0.02 0.01"/>
    <body name="trunk" pos="0 0 0.3" childclass="go1">
      <camera name="track" mode="trackcom" pos="0.6 -1.6 0.55" xyaxes="0.94 0.34 0 -0.1 0.28 0.95"
              fovy="50"/>
      <freejoint name="root"/>
      <inertial pos="0.0223 0.002 -0.0005" mass="5.204"
                diaginertia="0.0168 0.0630 0.0717"/>
      <geom name="trunk" type="box" size="0.1881 0.04675 0.057" rgba="0.78 0.78 0.8 1"/>
      <geom name="head" type="box" size="0.03 0.04 0.03" pos="0.2 0 0.01" rgba="0.2 0.2 0.22 1"/>
      <site name="imu" pos="0 0 0"/>
      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.0054 0.0019 -0.0001" mass="0.68" diaginertia="0.00047 0.00081 0.00055"/>
        <joint name="FR_hip_joint" class="hip"/>
        <geom name="FR_hip" class="hip_geom" pos="0 -0.045 0"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.0037 0.0222 -0.0327" mass="1.009" diaginertia="0.0055 0.0054 0.0010"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom name="FR_thigh" class="thigh"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.0069 0.0 -0.1155" mass="0.196" diaginertia="0.0012 0.0012 0.00003"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom name="FR_calf" class="calf"/>
            <geom name="FR_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.0054 -0.0019 -0.0001" mass="0.68" diaginertia="0.00047 0.00081 0.00055"/>
        <joint name="FL_hip_joint" class="hip"/>
        <geom name="FL_hip" class="hip_geom" pos="0 0.045 0"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.0037 -0.0222 -0.0327" mass="1.009" diaginertia="0.0055 0.0054 0.0010"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom name="FL_thigh" class="thigh"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.0069 0.0 -0.1155" mass="0.196" diaginertia="0.0012 0.0012 0.00003"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom name="FL_calf" class="calf"/>
            <geom name="FL_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.0054 0.0019 -0.0001" mass="0.68" diaginertia="0.00047 0.00081 0.00055"/>
        <joint name="RR_hip_joint" class="hip"/>
        <geom name="RR_hip" class="hip_geom" pos="0 -0.045 0"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.0037 0.0222 -0.0327" mass="1.009" diaginertia="0.0055 0.0054 0.0010"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom name="RR_thigh" class="thigh"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.0069 0.0 -0.1155" mass="0.196" diaginertia="0.0012 0.0012 0.00003"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom name="RR_calf" class="calf"/>
            <geom name="RR_foot" class="foot"/>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.0054 -0.0019 -0.0001" mass="0.68" diaginertia="0.00047 0.00081 0.00055"/>
        <joint name="RL_hip_joint" class="hip"/>
        <geom name="RL_hip" class="hip_geom" pos="0 0.045 0"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.0037 -0.0222 -0.0327" mass="1.009" diaginertia="0.0055 0.0054 0.0010"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom name="RL_thigh" class="thigh"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.0069 0.0 -0.1155" mass="0.196" diaginertia="0.0012 0.0012 0.00003"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom name="RL_calf" class="calf"/>
            <geom name="RL_foot" class="foot"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="FR_hip" joint="FR_hip_joint" class="hip"/>
    <position name="FR_thigh" joint="FR_thigh_joint" class="thigh"/>
    <position name="FR_calf" joint="FR_calf_joint" class="calf"/>
    <position name="FL_hip" joint="FL_hip_joint" class="hip"/>
    <position name="FL_thigh" joint="FL_thigh_joint" class="thigh"/>
    <position name="FL_calf" joint="FL_calf_joint" class="calf"/>
    <position name="RR_hip" joint="RR_hip_joint" class="hip"/>
    <position name="RR_thigh" joint="RR_thigh_joint" class="thigh"/>
    <position name="RR_calf" joint="RR_calf_joint" class="calf"/>
    <position name="RL_hip" joint="RL_hip_joint" class="hip"/>
    <position name="RL_thigh" joint="RL_thigh_joint" class="thigh"/>
    <position name="RL_calf" joint="RL_calf_joint" class="calf"/>
  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <velocimeter name="velocimeter" site="imu"/>
  </sensor>
  <keyframe>
    <key name="stand" qpos="0 0 0.27 1 0 0 0  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"
         ctrl="0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8"/>
  </keyframe>
</mujoco>
