<!-- Fractal-like (RT-1 / Google Robot) office counter for the xArm tasks: a counter with the
     arm at its near edge, a back wall and cabinet, and the camera at the height of the Google
     robot's head behind the arm (a little to its left), looking down at the counter; a pool of
     objects (parked under the floor when unused). Task files include this. -->
<mujoco model="xarm_counter">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.00222222222" cone="elliptic" impratio="10" integrator="implicitfast">
    <flag multiccd="enable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <include file="xarm6_defaults.xml"/>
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
    <texture name="counter" type="2d" builtin="flat" rgb1="0.86 0.84 0.8" mark="random"
             markrgb="0.78 0.76 0.72" random="0.2" width="256" height="256"/>
    <material name="counter" texture="counter" texrepeat="3 3"/>
    <material name="wall" rgba="0.7 0.74 0.78 1"/>
    <material name="cabinet" rgba="0.45 0.32 0.22 1"/>
    <material name="floor" rgba="0.4 0.38 0.36 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.3 0.3 1.8" dir="0.1 -0.2 -1" diffuse="0.55 0.55 0.55"/>
    <light name="fill" pos="-0.4 -0.5 1.4" dir="0.4 0.3 -1" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="6 6 0.1" material="floor"
          contype="1" conaffinity="3"/>
    <body name="counter">
      <geom name="table" class="prop" type="box" pos="0.4 0 -0.025" size="0.5 0.6 0.025"
            material="counter"/>
      <geom name="back_wall" class="prop" type="box" pos="0.92 0 0.5" size="0.02 0.9 0.5"
            material="wall"/>
      <geom class="decor" type="box" pos="0.85 0.35 0.2" size="0.05 0.2 0.2" material="cabinet"/>
      <geom class="decor" type="box" pos="-0.05 0 -0.01" size="0.1 0.1 0.01" material="cabinet"/>
    </body>
    <body name="workspace_center" pos="0.45 0 0"/>
    <camera name="over_shoulder" mode="targetbody" target="workspace_center"
            pos="-0.2 0.3 0.8" fovy="55"/>
    <include file="xarm6.xml"/>
    <body name="coke_can" pos="-3 0 -0.7">
      <freejoint name="coke_can"/>
      <geom name="coke_can" class="prop" type="cylinder" size="0.03 0.055" rgba="0.8 0.05 0.08 1"
            mass="0.1"/>
    </body>
    <body name="apple" pos="-3 0.5 -0.7">
      <freejoint name="apple"/>
      <geom name="apple" class="prop" type="sphere" size="0.032" rgba="0.45 0.75 0.2 1"
            mass="0.08"/>
    </body>
    <body name="sponge" pos="-3 1 -0.7">
      <freejoint name="sponge"/>
      <geom name="sponge" class="prop" type="box" size="0.045 0.028 0.02" rgba="0.2 0.4 0.9 1"
            mass="0.03"/>
    </body>
    <body name="orange" pos="-3 1.5 -0.7">
      <freejoint name="orange"/>
      <geom name="orange" class="prop" type="sphere" size="0.033" rgba="0.95 0.55 0.1 1"
            mass="0.09"/>
    </body>
  </worldbody>
</mujoco>
