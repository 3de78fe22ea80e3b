<!-- Bridge-like toy-kitchen tabletop shared by every WidowX task: counter, backsplash, sink walls,
     stove and faucet props, lights, the over-the-shoulder camera, the robot and a pool of
     distractors (parked off the table when unused). Task files include this and add objects. -->
<mujoco model="widowx_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" impratio="10" integrator="implicitfast">
    <flag multiccd="enable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <include file="wx250s_defaults.xml"/>
  <default>
    <default class="prop">
      <geom contype="1" conaffinity="3" condim="4" friction="1 0.01 0.0005" solref="0.004 1"
            group="2"/>
    </default>
    <default class="decor">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
  </default>
  <asset>
    <texture name="wood" type="2d" builtin="flat" rgb1="0.62 0.47 0.32" mark="random"
             markrgb="0.5 0.37 0.25" random="0.25" width="256" height="256"/>
    <material name="counter" texture="wood" texrepeat="3 3"/>
    <texture name="tile" type="2d" builtin="checker" rgb1="0.88 0.88 0.84" rgb2="0.8 0.8 0.77"
             width="256" height="256"/>
    <material name="backsplash" texture="tile" texrepeat="6 3"/>
    <material name="sink_wall" rgba="0.86 0.86 0.88 1"/>
    <material name="stove" rgba="0.15 0.15 0.16 1"/>
    <material name="burner" rgba="0.45 0.1 0.08 1"/>
    <material name="metal" rgba="0.7 0.72 0.75 1" specular="0.6"/>
    <material name="floor" rgba="0.3 0.3 0.32 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.4 -0.4 1.2" dir="-0.1 0.3 -1" diffuse="0.55 0.55 0.55"/>
    <light name="fill" pos="-0.3 0.5 1.0" dir="0.4 -0.3 -1" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="6 6 0.1" material="floor"
          contype="1" conaffinity="3"/>
    <body name="counter">
      <geom name="table" class="prop" type="box" pos="0.3 0 -0.025" size="0.36 0.4 0.025"
            material="counter"/>
      <geom name="backsplash" class="prop" type="box" pos="0.67 0 0.15" size="0.01 0.4 0.15"
            material="backsplash"/>
      <geom name="wall_left" class="prop" type="box" pos="0.32 0.41 0.04" size="0.34 0.01 0.04"
            material="sink_wall"/>
      <geom name="wall_right" class="prop" type="box" pos="0.32 -0.41 0.04" size="0.34 0.01 0.04"
            material="sink_wall"/>
      <geom name="stove" class="decor" type="box" pos="0.6 0.31 0.002" size="0.055 0.08 0.002"
            material="stove"/>
      <geom class="decor" type="cylinder" pos="0.6 0.27 0.0045" size="0.025 0.001" material="burner"/>
      <geom class="decor" type="cylinder" pos="0.6 0.35 0.0045" size="0.025 0.001" material="burner"/>
      <geom class="decor" type="capsule" fromto="0.655 -0.3 0.03 0.655 -0.3 0.14" size="0.008"
            material="metal"/>
      <geom class="decor" type="capsule" fromto="0.655 -0.3 0.14 0.6 -0.3 0.14" size="0.007"
            material="metal"/>
    </body>
    <body name="workspace_center" pos="0.33 0 0"/>
    <camera name="over_shoulder" mode="targetbody" target="workspace_center"
            pos="-0.1 -0.3 0.55" fovy="55"/>
    <include file="wx250s.xml"/>
    <body name="distractor_can" pos="-3 0 -0.7">
      <freejoint name="distractor_can"/>
      <geom class="prop" type="cylinder" size="0.022 0.035" rgba="0.75 0.1 0.12 1" mass="0.08"/>
    </body>
    <body name="distractor_block" pos="-3 0.5 -0.7">
      <freejoint name="distractor_block"/>
      <geom class="prop" type="box" size="0.02 0.02 0.02" rgba="0.15 0.35 0.8 1" mass="0.04"/>
    </body>
    <body name="distractor_sponge" pos="-3 1 -0.7">
      <freejoint name="distractor_sponge"/>
      <geom class="prop" type="box" size="0.035 0.022 0.012" rgba="0.95 0.8 0.15 1" mass="0.02"/>
    </body>
    <body name="distractor_ball" pos="-3 1.5 -0.7">
      <freejoint name="distractor_ball"/>
      <geom class="prop" type="sphere" size="0.02" rgba="0.2 0.7 0.3 1" mass="0.03"/>
    </body>
  </worldbody>
</mujoco>
