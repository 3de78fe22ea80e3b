<!-- Clearpath Husky A200 from its datasheet (and pybullet_data's husky.urdf): chassis 0.99 x
     0.67 x 0.39 m, four 0.33 m wheels (radius 0.165 m) on a 0.512 m wheelbase and a 0.555 m
     track, skid-steered (each side's two wheels share a speed), about 50 kg, camera on a mast
     0.7 m above the ground, tilted 10 degrees down. Each wheel collides as a sphere (one smooth
     contact) and shows as a cylinder. -->
<mujoco model="husky">
  <compiler angle="radian"/>
  <default>
    <geom contype="1" conaffinity="1" friction="0.8 0.01 0.001"/>
    <default class="wheel">
      <joint type="hinge" axis="0 1 0" damping="0.5" armature="0.05"/>
      <default class="wheel_collision">
        <geom type="sphere" size="0.165" mass="2.6" rgba="0 0 0 0"/>
      </default>
      <default class="wheel_visual">
        <geom type="cylinder" size="0.165 0.057" quat="0.7071 0.7071 0 0" contype="0"
              conaffinity="0" mass="0" rgba="0.08 0.08 0.08 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="root"/>
      <geom name="chassis" type="box" size="0.495 0.25 0.1" pos="0 0 0.27" mass="30"
            rgba="0.95 0.75 0.05 1"/>
      <geom name="top_plate" type="box" size="0.4 0.27 0.01" pos="0 0 0.38" mass="3"
            rgba="0.12 0.12 0.12 1"/>
      <geom name="bumper_front" type="box" size="0.03 0.3 0.04" pos="0.47 0 0.2" mass="1"
            rgba="0.12 0.12 0.12 1"/>
      <geom name="bumper_rear" type="box" size="0.03 0.3 0.04" pos="-0.47 0 0.2" mass="1"
            rgba="0.12 0.12 0.12 1"/>
      <geom name="mast" type="cylinder" size="0.02 0.15" pos="0.25 0 0.54" mass="0.5"
            rgba="0.2 0.2 0.2 1"/>
      <geom name="camera_box" type="box" size="0.03 0.06 0.02" pos="0.27 0 0.7" mass="0.3"
            rgba="0.05 0.05 0.05 1"/>
      <camera name="nav_cam" pos="0.3 0 0.7" xyaxes="0 -1 0 0.1736 0 0.9848" fovy="75"/>
      <camera name="chase_cam" pos="-1.6 0 1.4" xyaxes="0 -1 0 0.5 0 0.866" fovy="65"/>
      <body name="front_left_wheel" pos="0.256 0.2775 0.165" childclass="wheel">
        <joint name="front_left_wheel"/>
        <geom class="wheel_collision"/>
        <geom class="wheel_visual"/>
      </body>
      <body name="rear_left_wheel" pos="-0.256 0.2775 0.165" childclass="wheel">
        <joint name="rear_left_wheel"/>
        <geom class="wheel_collision"/>
        <geom class="wheel_visual"/>
      </body>
      <body name="front_right_wheel" pos="0.256 -0.2775 0.165" childclass="wheel">
        <joint name="front_right_wheel"/>
        <geom class="wheel_collision"/>
        <geom class="wheel_visual"/>
      </body>
      <body name="rear_right_wheel" pos="-0.256 -0.2775 0.165" childclass="wheel">
        <joint name="rear_right_wheel"/>
        <geom class="wheel_collision"/>
        <geom class="wheel_visual"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="front_left_wheel" joint="front_left_wheel" kv="40" ctrlrange="-12 12"
              forcerange="-60 60"/>
    <velocity name="rear_left_wheel" joint="rear_left_wheel" kv="40" ctrlrange="-12 12"
              forcerange="-60 60"/>
    <velocity name="front_right_wheel" joint="front_right_wheel" kv="40" ctrlrange="-12 12"
              forcerange="-60 60"/>
    <velocity name="rear_right_wheel" joint="rear_right_wheel" kv="40" ctrlrange="-12 12"
              forcerange="-60 60"/>
  </actuator>
</mujoco>
