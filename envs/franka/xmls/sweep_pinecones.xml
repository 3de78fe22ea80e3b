<!-- "sweep the pinecones into the dustpan": a sponge used as the broom, five pinecones and a
     dustpan (floor, back wall, side walls; open toward the pinecones) held in place (a mocap body:
     the layout places it, nothing pushes it), its floor's edge 0.8 mm above the desk. A pinecone collides as a
     small box (it rests still and slides when pushed) and looks like an ellipsoid. -->
<mujoco model="franka_sweep_pinecones">
  <include file="scene.xml"/>
  <worldbody>
    <body name="sponge" pos="0.5 -0.2 0.016">
      <freejoint name="sponge"/>
      <geom name="sponge_body" class="prop" type="box" size="0.045 0.025 0.012"
            rgba="0.95 0.85 0.2 1" mass="0.03" friction="1.2 0.02 0.001"/>
      <geom name="sponge_scrub" class="prop" type="box" pos="0 0 -0.013" size="0.045 0.025 0.003"
            rgba="0.2 0.55 0.25 1" mass="0.005" friction="1.2 0.02 0.001"/>
    </body>
    <body name="dustpan" pos="0.55 0.2 0.0" mocap="true">
      <geom name="dustpan_floor" class="prop" type="box" pos="0 0 0" size="0.075 0.065 0.0008"
            rgba="0.2 0.3 0.7 1" mass="0.3" friction="1.5 0.02 0.001"/>
      <geom name="dustpan_back" class="prop" type="box" pos="0 0.065 0.02" size="0.075 0.004 0.02"
            rgba="0.2 0.3 0.7 1" mass="0.1"/>
      <geom name="dustpan_left" class="prop" type="box" pos="-0.075 0.0 0.015" size="0.004 0.065 0.015"
            rgba="0.2 0.3 0.7 1" mass="0.05"/>
      <geom name="dustpan_right" class="prop" type="box" pos="0.075 0.0 0.015" size="0.004 0.065 0.015"
            rgba="0.2 0.3 0.7 1" mass="0.05"/>
      <geom name="dustpan_handle" class="prop" type="box" pos="0 0.11 0.03" size="0.012 0.045 0.006"
            rgba="0.15 0.2 0.5 1" mass="0.05"/>
    </body>
    <body name="pinecone_0" pos="0.5 0 0.009"><freejoint name="pinecone_0"/>
      <geom class="prop" type="box" size="0.012 0.008 0.007" rgba="0.45 0.28 0.12 0" mass="0.012"/>
      <geom class="decor" type="ellipsoid" size="0.014 0.01 0.0085" rgba="0.45 0.28 0.12 1"/></body>
    <body name="pinecone_1" pos="0.52 0 0.009"><freejoint name="pinecone_1"/>
      <geom class="prop" type="box" size="0.012 0.008 0.007" rgba="0.45 0.28 0.12 0" mass="0.012"/>
      <geom class="decor" type="ellipsoid" size="0.014 0.01 0.0085" rgba="0.45 0.28 0.12 1"/></body>
    <body name="pinecone_2" pos="0.54 0 0.009"><freejoint name="pinecone_2"/>
      <geom class="prop" type="box" size="0.012 0.008 0.007" rgba="0.45 0.28 0.12 0" mass="0.012"/>
      <geom class="decor" type="ellipsoid" size="0.014 0.01 0.0085" rgba="0.45 0.28 0.12 1"/></body>
    <body name="pinecone_3" pos="0.56 0 0.009"><freejoint name="pinecone_3"/>
      <geom class="prop" type="box" size="0.012 0.008 0.007" rgba="0.45 0.28 0.12 0" mass="0.012"/>
      <geom class="decor" type="ellipsoid" size="0.014 0.01 0.0085" rgba="0.45 0.28 0.12 1"/></body>
    <body name="pinecone_4" pos="0.58 0 0.009"><freejoint name="pinecone_4"/>
      <geom class="prop" type="box" size="0.012 0.008 0.007" rgba="0.45 0.28 0.12 0" mass="0.012"/>
      <geom class="decor" type="ellipsoid" size="0.014 0.01 0.0085" rgba="0.45 0.28 0.12 1"/></body>
  </worldbody>
</mujoco>
