<!-- "put the spoon on the cloth": a spoon (handle + bowl) and a cloth lying flat. -->
<mujoco model="widowx_spoon_on_cloth">
  <include file="scene.xml"/>
  <worldbody>
    <include file="object_cloth.xml"/>
    <body name="spoon" pos="0.3 0 0.01">
      <freejoint name="spoon"/>
      <geom name="spoon_handle" class="prop" type="capsule" fromto="-0.06 0 0 0.03 0 0"
            size="0.007" rgba="0.75 0.76 0.8 1" mass="0.02"/>
      <geom name="spoon_bowl" class="prop" type="ellipsoid" pos="0.052 0 -0.001"
            size="0.024 0.016 0.006" rgba="0.75 0.76 0.8 1" mass="0.01"/>
    </body>
  </worldbody>
</mujoco>
