<!-- "use the knife to cut the sushi": a cutting board, a sushi roll piece (two halves joined by a
     weld that the env releases when the blade has passed through the roll's middle plane down to
     the board, see cut_sushi.py), and a knife standing blade-down in a knife block. The blade does
     not collide with the sushi (a cut is decided geometrically); everything else collides. -->
<mujoco model="aloha_cut_sushi">
  <include file="scene.xml"/>
  <worldbody>
    <body name="board" pos="0 0.05 0.006" mocap="true">
      <geom name="board" class="prop" type="box" size="0.12 0.08 0.006" rgba="0.75 0.6 0.4 1"/>
    </body>
    <body name="sushi_a" pos="-0.0175 0.05 0.03">
      <freejoint name="sushi_a"/>
      <geom name="sushi_a_rice" class="prop" type="box" size="0.0175 0.018 0.018"
            rgba="0.95 0.95 0.93 1" mass="0.01"/>
      <geom name="sushi_a_nori" class="prop" type="box" pos="0 0 0.0185" size="0.0176 0.0181 0.0006"
            rgba="0.1 0.2 0.12 1" mass="0.001"/>
    </body>
    <body name="sushi_b" pos="0.0175 0.05 0.03">
      <freejoint name="sushi_b"/>
      <geom name="sushi_b_rice" class="prop" type="box" size="0.0175 0.018 0.018"
            rgba="0.95 0.95 0.93 1" mass="0.01"/>
      <geom name="sushi_b_nori" class="prop" type="box" pos="0 0 0.0185" size="0.0176 0.0181 0.0006"
            rgba="0.1 0.2 0.12 1" mass="0.001"/>
    </body>
    <body name="knife_block" pos="0.2 -0.1 0.03" mocap="true">
      <geom class="prop" type="box" pos="0 0.012 0" size="0.05 0.008 0.03" rgba="0.35 0.22 0.12 1"/>
      <geom class="prop" type="box" pos="0 -0.012 0" size="0.05 0.008 0.03" rgba="0.35 0.22 0.12 1"/>
    </body>
    <body name="knife" pos="0.2 -0.1 0.055">
      <freejoint name="knife"/>
      <geom name="knife_handle" class="prop" type="box" pos="0 0 0.05" size="0.01 0.009 0.035"
            rgba="0.1 0.1 0.1 1" mass="0.03" friction="1.5 0.02 0.001"/>
      <geom name="knife_blade" class="prop" type="box" pos="0 0 -0.02" size="0.03 0.001 0.035"
            rgba="0.8 0.82 0.85 1" mass="0.02"/>
    </body>
  </worldbody>
  <contact>
    <exclude body1="sushi_a" body2="sushi_b"/>
    <exclude body1="knife" body2="sushi_a"/>
    <exclude body1="knife" body2="sushi_b"/>
  </contact>
  <equality>
    <weld name="sushi_whole" body1="sushi_a" body2="sushi_b" relpose="0.035 0 0 1 0 0 0"/>
  </equality>
</mujoco>
