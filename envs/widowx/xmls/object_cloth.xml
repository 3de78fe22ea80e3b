<!-- A dish cloth lying on the counter with a bunched fold across its middle, where it is grasped.
     It is one rigid body (a stand-in for a deformable cloth). -->
<mujoco>
  <body name="cloth" pos="0.3 0 0.003">
    <freejoint name="cloth"/>
    <geom name="cloth_sheet" class="prop" type="box" size="0.065 0.065 0.003"
          rgba="0.2 0.45 0.75 1" mass="0.02" friction="1.5 0.02 0.001"/>
    <geom name="cloth_fold" class="prop" type="capsule" fromto="0 -0.05 0.009 0 0.05 0.009"
          size="0.009" rgba="0.18 0.4 0.7 1" mass="0.01" friction="1.5 0.02 0.001"/>
  </body>
</mujoco>
