<!-- "uncap the pen": a pen (hexagon-like square barrel) lying on the table with its cap pushed
     onto its tip. The friction fit is a weld that lets go once the cap is pulled 3 mm along the
     pen (see uncap.py); the cap and the barrel do not collide with each other. -->
<mujoco model="aloha_uncap">
  <include file="scene.xml"/>
  <worldbody>
    <body name="pen" pos="0 0 0.006">
      <freejoint name="pen"/>
      <geom name="pen_barrel" class="prop" type="box" size="0.055 0.006 0.006"
            rgba="0.15 0.3 0.75 1" mass="0.015" friction="1.2 0.02 0.001"/>
      <geom name="pen_tip" class="prop" type="box" pos="0.06 0 0" size="0.005 0.003 0.003"
            rgba="0.85 0.85 0.85 1" mass="0.001"/>
    </body>
    <body name="cap" pos="0.05 0 0.006">
      <freejoint name="cap"/>
      <geom name="cap_shell" class="prop" type="box" size="0.022 0.0075 0.0075"
            rgba="0.9 0.9 0.92 1" mass="0.004" friction="1.2 0.02 0.001"/>
      <geom name="cap_clip" class="prop" type="box" pos="-0.005 0 0.0095" size="0.012 0.002 0.002"
            rgba="0.9 0.9 0.92 1" mass="0.001"/>
    </body>
  </worldbody>
  <contact>
    <exclude body1="pen" body2="cap"/>
  </contact>
  <equality>
    <weld name="cap_fit" body1="pen" body2="cap" relpose="0.05 0 0 1 0 0 0" solref="0.02 1"/>
  </equality>
</mujoco>
