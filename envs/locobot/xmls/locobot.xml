<!-- Each wheel collides as a sphere (one smooth contact), and shows as a cylinder; the casters
     are frictionless (priority 1 makes their condim 1 win over the floor's).
     LoCoBot: a Kobuki differential-drive base (354 mm diameter, 70 mm wheels 230 mm apart,
     front and rear casters) with the LoCoBot mast and its camera 0.55 m above the floor,
     tilted 15 degrees down. Masses after the Kobuki and LoCoBot datasheets (about 6 kg). -->
<mujoco model="locobot">
  <default>
    <geom contype="1" conaffinity="1" friction="1.0 0.01 0.001"/>
    <default class="caster">
      <geom type="sphere" size="0.012" friction="0 0 0" condim="1" priority="1" rgba="0.2 0.2 0.2 1"/>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="root"/>
      <geom name="kobuki" type="cylinder" size="0.177 0.035" pos="0 0 0.058" mass="2.4"
            rgba="0.15 0.15 0.17 1"/>
      <geom name="bumper" type="cylinder" size="0.178 0.012" pos="0 0 0.04" mass="0.1"
            rgba="0.3 0.3 0.32 1"/>
      <geom name="plate" type="cylinder" size="0.15 0.004" pos="0 0 0.2" mass="0.4"
            rgba="0.6 0.6 0.62 1"/>
      <geom name="mast" type="box" size="0.02 0.02 0.2" pos="-0.05 0 0.3" mass="0.8"
            rgba="0.1 0.1 0.1 1"/>
      <geom name="arm_stow" type="box" size="0.06 0.04 0.05" pos="0.05 0 0.26" mass="1.5"
            rgba="0.25 0.25 0.28 1"/>
      <geom name="head" type="box" size="0.015 0.05 0.015" pos="-0.03 0 0.55" mass="0.3"
            rgba="0.05 0.05 0.05 1"/>
      <camera name="nav_cam" pos="-0.015 0 0.55" xyaxes="0 -1 0 0.2588 0 0.9659" fovy="75"/>
      <camera name="chase_cam" pos="-0.8 0 0.95" xyaxes="0 -1 0 0.55 0 0.835" fovy="65"/>
      <geom name="caster_front" class="caster" pos="0.13 0 0.0135" mass="0.05"/>
      <geom name="caster_rear" class="caster" pos="-0.13 0 0.0135" mass="0.05"/>
      <body name="left_wheel" pos="0 0.115 0.035">
        <joint name="left_wheel" type="hinge" axis="0 1 0" damping="0.01" armature="0.002"/>
        <geom type="sphere" size="0.035" mass="0.15" rgba="0 0 0 0" friction="1.2 0.01 0.001"/>
        <geom type="cylinder" size="0.035 0.01" quat="0.7071 0.7071 0 0" contype="0"
              conaffinity="0" mass="0" rgba="0.05 0.05 0.05 1"/>
      </body>
      <body name="right_wheel" pos="0 -0.115 0.035">
        <joint name="right_wheel" type="hinge" axis="0 1 0" damping="0.01" armature="0.002"/>
        <geom type="sphere" size="0.035" mass="0.15" rgba="0 0 0 0" friction="1.2 0.01 0.001"/>
        <geom type="cylinder" size="0.035 0.01" quat="0.7071 0.7071 0 0" contype="0"
              conaffinity="0" mass="0" rgba="0.05 0.05 0.05 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="left_wheel" joint="left_wheel" kv="1.5" ctrlrange="-20 20" forcerange="-2 2"/>
    <velocity name="right_wheel" joint="right_wheel" kv="1.5" ctrlrange="-20 20" forcerange="-2 2"/>
  </actuator>
</mujoco>
