<!-- "put the carrot on the plate": a toy carrot (tapered body, leaves) and a plate with a rim
     (the rim segments are generated in code, see carrot_on_plate.py). -->
<mujoco model="widowx_carrot_on_plate">
  <include file="scene.xml"/>
  <worldbody>
    <body name="carrot" pos="0.3 0 0.012">
      <freejoint name="carrot"/>
      <geom name="carrot_body" class="prop" type="capsule" fromto="-0.035 0 0 0.02 0 0"
            size="0.012" rgba="0.95 0.45 0.08 1" mass="0.03"/>
      <geom name="carrot_tip" class="prop" type="capsule" fromto="0.02 0 -0.002 0.045 0 -0.006"
            size="0.006" rgba="0.95 0.45 0.08 1" mass="0.005"/>
      <geom name="carrot_leaves" class="prop" type="capsule" fromto="-0.05 0 0 -0.065 0 0.004"
            size="0.005" rgba="0.2 0.6 0.15 1" mass="0.002"/>
    </body>
    <body name="plate" pos="0.3 0.1 0.004">
      <freejoint name="plate"/>
      <geom name="plate_base" class="prop" type="cylinder" size="0.08 0.004"
            rgba="0.92 0.92 0.95 1" mass="0.25"/>
    </body>
  </worldbody>
</mujoco>
