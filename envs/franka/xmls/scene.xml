<!-- DROID-like tabletop shared by the Franka tasks: a desk with the Panda at its near edge, a
     wall behind, lights and the over-the-shoulder camera. Task files include this and add objects. -->
<mujoco model="franka_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.00222222222" cone="elliptic" impratio="10" integrator="implicitfast">
    <flag multiccd="enable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <include file="panda_defaults.xml"/>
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
    <texture name="desk" type="2d" builtin="flat" rgb1="0.78 0.76 0.72" mark="random"
             markrgb="0.7 0.68 0.64" random="0.2" width="256" height="256"/>
    <material name="desk" texture="desk" texrepeat="4 4"/>
    <material name="wall" rgba="0.82 0.84 0.86 1"/>
    <material name="stand" rgba="0.25 0.25 0.27 1"/>
    <material name="floor" rgba="0.35 0.33 0.3 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.5 -0.5 1.5" dir="0 0.3 -1" diffuse="0.55 0.55 0.55"/>
    <light name="fill" pos="0.2 0.7 1.2" dir="0.2 -0.4 -1" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="6 6 0.1" material="floor"
          contype="1" conaffinity="3"/>
    <body name="desk">
      <geom name="table" class="prop" type="box" pos="0.5 0 -0.025" size="0.6 0.6 0.025"
            material="desk"/>
      <geom name="back_wall" class="prop" type="box" pos="1.12 0 0.4" size="0.02 0.9 0.4"
            material="wall"/>
      <geom class="decor" type="box" pos="-0.05 0 -0.01" size="0.12 0.12 0.01" material="stand"/>
    </body>
    <body name="workspace_center" pos="0.6 0 0.05"/>
    <camera name="over_shoulder" mode="targetbody" target="workspace_center"
            pos="-0.2 -0.35 0.6" fovy="45"/>
    <include file="panda.xml"/>
  </worldbody>
</mujoco>
