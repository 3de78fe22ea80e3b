<!-- "put the cloth on the saucer": the dish cloth and a saucer with a raised rim. -->
<mujoco model="widowx_cloth_on_saucer">
  <include file="scene.xml"/>
  <worldbody>
    <include file="object_cloth.xml"/>
    <body name="saucer" pos="0.3 0.1 0.006">
      <freejoint name="saucer"/>
      <geom name="saucer_base" class="prop" type="cylinder" size="0.06 0.006"
            rgba="0.85 0.75 0.55 1" mass="0.15"/>
    </body>
  </worldbody>
</mujoco>
