<!-- "put the mushroom in the pot": a toy mushroom (stem and cap) and a cooking pot (base and
     handles here; its wall segments are generated in code, see mushroom_in_pot.py). -->
<mujoco model="widowx_mushroom_in_pot">
  <include file="scene.xml"/>
  <worldbody>
    <body name="mushroom" pos="0.3 0 0.012">
      <freejoint name="mushroom"/>
      <geom name="mushroom_stem" class="prop" type="cylinder" size="0.009 0.012"
            rgba="0.93 0.88 0.78 1" mass="0.01"/>
      <geom name="mushroom_cap" class="prop" type="cylinder" pos="0 0 0.019"
            size="0.016 0.007" rgba="0.55 0.35 0.2 1" mass="0.008"/>
      <geom name="mushroom_dome" class="prop" type="ellipsoid" pos="0 0 0.026"
            size="0.016 0.016 0.008" rgba="0.55 0.35 0.2 1" mass="0.004"/>
    </body>
    <body name="pot" pos="0.3 0.1 0.003">
      <freejoint name="pot"/>
      <geom name="pot_base" class="prop" type="cylinder" size="0.068 0.003"
            rgba="0.6 0.62 0.66 1" mass="0.25"/>
      <geom name="pot_handle_a" class="prop" type="box" pos="0.085 0 0.05" size="0.015 0.012 0.004"
            rgba="0.1 0.1 0.1 1" mass="0.02"/>
      <geom name="pot_handle_b" class="prop" type="box" pos="-0.085 0 0.05" size="0.015 0.012 0.004"
            rgba="0.1 0.1 0.1 1" mass="0.02"/>
    </body>
  </worldbody>
</mujoco>
