<!-- "flip the pot upright": a cooking pot lying on its side (its 12-sided wall is generated in
     code, see flip_pot.py). -->
<mujoco model="franka_flip_pot">
  <include file="scene.xml"/>
  <worldbody>
    <body name="pot" pos="0.55 0 0.07">
      <freejoint name="pot"/>
      <geom name="pot_base" class="prop" type="cylinder" pos="0 0 0.004" size="0.058 0.004"
            rgba="0.6 0.13 0.1 1" mass="0.12"/>
    </body>
  </worldbody>
</mujoco>
