<!-- MIT racecar (1/10-scale Traxxas Rally chassis), dimensions from pybullet_data's
     racecar.urdf: 0.325 m wheelbase, 0.2 m track, 0.1 m wheels (radius 0.05 m), a 0.55 m long
     body, about 4.8 kg with the compute deck. Ackermann steering: each front wheel turns on its
     own kingpin (position actuators, +-0.34 rad, the real servo's travel), the rear wheels drive
     (velocity actuators whose torque limit caps the acceleration near 3 m/s^2, as the car's).
     Camera (the ZED's place) 0.2 m above the ground at the front, tilted 5 degrees down.
     Each wheel collides as a sphere and shows as a cylinder. -->
<mujoco model="racecar">
  <compiler angle="radian"/>
  <default>
    <geom contype="1" conaffinity="1" friction="1.0 0.01 0.001"/>
    <default class="spin">
      <joint type="hinge" axis="0 1 0" damping="0.002" armature="0.0005"/>
    </default>
    <default class="steer">
      <joint type="hinge" axis="0 0 1" range="-0.34 0.34" damping="0.05" armature="0.001"/>
    </default>
    <default class="wheel_collision">
      <geom type="sphere" size="0.05" mass="0.34" rgba="0 0 0 0"/>
    </default>
    <default class="wheel_visual">
      <geom type="cylinder" size="0.05 0.0225" quat="0.7071 0.7071 0 0" contype="0"
            conaffinity="0" mass="0" rgba="0.08 0.08 0.08 1"/>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="root"/>
      <geom name="chassis" type="box" size="0.2 0.075 0.025" pos="0.1625 0 0.085" mass="3.2"
            rgba="0.15 0.15 0.18 1"/>
      <geom name="shell" type="box" size="0.275 0.1 0.012" pos="0.1625 0 0.06" mass="0.3"
            rgba="0.75 0.08 0.08 1"/>
      <geom name="deck" type="box" size="0.12 0.08 0.005" pos="0.15 0 0.12" mass="0.4"
            rgba="0.3 0.3 0.32 1"/>
      <geom name="lidar" type="cylinder" size="0.025 0.02" pos="0.265 0 0.145" mass="0.1"
            rgba="0.1 0.1 0.1 1"/>
      <geom name="zed" type="box" size="0.015 0.088 0.015" pos="0.33 0 0.2" mass="0.1"
            rgba="0.05 0.05 0.05 1"/>
      <camera name="nav_cam" pos="0.35 0 0.2" xyaxes="0 -1 0 0.0872 0 0.9962" fovy="75"/>
      <camera name="chase_cam" pos="-0.9 0 0.6" xyaxes="0 -1 0 0.45 0 0.893" fovy="65"/>
      <body name="rear_left_wheel" pos="0 0.1 0.05">
        <joint name="rear_left_wheel" class="spin"/>
        <geom class="wheel_collision"/>
        <geom class="wheel_visual"/>
      </body>
      <body name="rear_right_wheel" pos="0 -0.1 0.05">
        <joint name="rear_right_wheel" class="spin"/>
        <geom class="wheel_collision"/>
        <geom class="wheel_visual"/>
      </body>
      <body name="left_steering" pos="0.325 0.1 0.05">
        <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
        <joint name="left_steering" class="steer"/>
        <body name="front_left_wheel">
          <joint name="front_left_wheel" class="spin"/>
          <geom class="wheel_collision"/>
          <geom class="wheel_visual"/>
        </body>
      </body>
      <body name="right_steering" pos="0.325 -0.1 0.05">
        <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
        <joint name="right_steering" class="steer"/>
        <body name="front_right_wheel">
          <joint name="front_right_wheel" class="spin"/>
          <geom class="wheel_collision"/>
          <geom class="wheel_visual"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <!-- The front wheels hang off the steering knuckles, not the base: keep them off the body. -->
    <exclude body1="base" body2="front_left_wheel"/>
    <exclude body1="base" body2="front_right_wheel"/>
  </contact>
  <actuator>
    <velocity name="rear_left_wheel" joint="rear_left_wheel" kv="0.5" ctrlrange="-60 60"
              forcerange="-0.5 0.5"/>
    <velocity name="rear_right_wheel" joint="rear_right_wheel" kv="0.5" ctrlrange="-60 60"
              forcerange="-0.5 0.5"/>
    <position name="left_steering" joint="left_steering" kp="20" ctrlrange="-0.34 0.34"
              forcerange="-5 5"/>
    <position name="right_steering" joint="right_steering" kp="20" ctrlrange="-0.34 0.34"
              forcerange="-5 5"/>
  </actuator>
</mujoco>
