<!-- QT-Opt-like bin-picking cell shared by the Kuka tasks: a grey work table with the iiwa at its
     near edge, a grey tray (bin) placed per episode, a high camera over the robot's right
     shoulder looking down at the table, and a pool of objects (parked under the floor when
     unused). Task files include this and add their own geometry. -->
<mujoco model="kuka_bin_cell">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" impratio="10" integrator="implicitfast">
    <flag multiccd="enable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <include file="iiwa_defaults.xml"/>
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
    <texture name="table" type="2d" builtin="flat" rgb1="0.55 0.56 0.58" mark="random"
             markrgb="0.5 0.5 0.52" random="0.15" width="256" height="256"/>
    <material name="table" texture="table" texrepeat="4 4"/>
    <material name="tray" rgba="0.35 0.37 0.4 1"/>
    <material name="frame" rgba="0.7 0.7 0.72 1" specular="0.5"/>
    <material name="floor" rgba="0.25 0.26 0.28 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.6 0.5 1.6" dir="-0.1 -0.3 -1" diffuse="0.55 0.55 0.55"/>
    <light name="fill" pos="0.2 -0.6 1.2" dir="0.3 0.4 -1" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="6 6 0.1" material="floor"
          contype="1" conaffinity="3"/>
    <body name="cell">
      <geom name="table" class="prop" type="box" pos="0.45 0 -0.025" size="0.6 0.6 0.025"
            material="table"/>
      <geom class="decor" type="box" pos="0 0 -0.01" size="0.14 0.14 0.01" material="frame"/>
      <geom class="decor" type="capsule" fromto="1.05 -0.6 -0.75 1.05 -0.6 1.1" size="0.02"
            material="frame"/>
      <geom class="decor" type="capsule" fromto="1.05 0.6 -0.75 1.05 0.6 1.1" size="0.02"
            material="frame"/>
      <geom class="decor" type="capsule" fromto="1.05 -0.6 1.1 1.05 0.6 1.1" size="0.02"
            material="frame"/>
    </body>
    <body name="workspace_center" pos="0.55 0 0"/>
    <camera name="over_shoulder" mode="targetbody" target="workspace_center"
            pos="-0.3 -0.45 0.95" fovy="50"/>
    <include file="iiwa.xml"/>
    <body name="bin" pos="0.55 0.3 0.005">
      <freejoint name="bin"/>
      <geom name="bin_floor" class="prop" type="box" size="0.12 0.12 0.005" material="tray"
            mass="0.6"/>
      <geom name="bin_wall_px" class="prop" type="box" pos="0.125 0 0.03" size="0.005 0.13 0.03"
            material="tray" mass="0.15"/>
      <geom name="bin_wall_nx" class="prop" type="box" pos="-0.125 0 0.03" size="0.005 0.13 0.03"
            material="tray" mass="0.15"/>
      <geom name="bin_wall_py" class="prop" type="box" pos="0 0.125 0.03" size="0.12 0.005 0.03"
            material="tray" mass="0.15"/>
      <geom name="bin_wall_ny" class="prop" type="box" pos="0 -0.125 0.03" size="0.12 0.005 0.03"
            material="tray" mass="0.15"/>
    </body>
    <body name="block" pos="-3 0 -0.7">
      <freejoint name="block"/>
      <geom name="block" class="prop" type="box" size="0.022 0.022 0.022" rgba="0.8 0.12 0.1 1"
            mass="0.05"/>
    </body>
    <body name="can" pos="-3 0.5 -0.7">
      <freejoint name="can"/>
      <geom name="can" class="prop" type="cylinder" size="0.024 0.04" rgba="0.15 0.6 0.25 1"
            mass="0.08"/>
    </body>
    <body name="sponge" pos="-3 1 -0.7">
      <freejoint name="sponge"/>
      <geom name="sponge" class="prop" type="box" size="0.045 0.024 0.02" rgba="0.95 0.8 0.15 1"
            mass="0.03"/>
    </body>
    <body name="ball" pos="-3 1.5 -0.7">
      <freejoint name="ball"/>
      <geom name="ball" class="prop" type="sphere" size="0.025" rgba="0.2 0.35 0.85 1"
            mass="0.04"/>
    </body>
  </worldbody>
</mujoco>
