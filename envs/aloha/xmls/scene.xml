<!-- ALOHA-like bimanual station: a table, two ViperX 300 S arms facing each other across it
     (attached in code, see bimanual.py), the overhead camera and lights. -->
<mujoco model="aloha">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" impratio="10" integrator="implicitfast">
    <flag multiccd="enable"/>
  </option>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <default>
    <default class="prop">
      <geom contype="1" conaffinity="3" condim="4" friction="1 0.01 0.0005" solref="0.004 1"
            group="2"/>
    </default>
  </default>
  <asset>
    <texture name="mat" type="2d" builtin="checker" rgb1="0.18 0.2 0.22" rgb2="0.2 0.22 0.24"
             width="256" height="256"/>
    <material name="table" texture="mat" texrepeat="8 6"/>
    <material name="floor" rgba="0.3 0.3 0.32 1"/>
    <material name="frame" rgba="0.6 0.6 0.62 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0 -0.3 1.5" dir="0 0.2 -1" diffuse="0.6 0.6 0.6"/>
    <light name="fill" pos="0 0.5 1.2" dir="0 -0.4 -1" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="6 6 0.1" material="floor"
          contype="1" conaffinity="3"/>
    <body name="desk">
      <geom name="table" class="prop" type="box" pos="0 0 -0.025" size="0.6 0.4 0.025"
            material="table"/>
    </body>
    <camera name="cam_high" pos="0 -0.22 0.5" xyaxes="1 0 0 0 0.88 0.47" fovy="60"/>
    <frame name="left_mount" pos="-0.469 0 0"/>
    <frame name="right_mount" pos="0.469 0 0" euler="0 0 3.14159265359"/>
  </worldbody>
</mujoco>
