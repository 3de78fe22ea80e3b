<!-- DJI/Ryze Tello: 80 g, 98 x 92.5 x 41 mm, four rotors on an X frame (hubs 45 mm from the
     centre along each axis), front camera tilted 5 degrees down. Each rotor is a thrust actuator
     at its hub (up to 0.45 N, thrust-to-weight about 2.3) whose gear also gives the reaction yaw
     torque (0.006 N m per N, alternating in sign). Inertia from the body box. -->
<mujoco model="tello">
  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="0.08" diaginertia="6.8e-5 7.5e-5 1.2e-4"/>
      <geom name="body" type="box" size="0.03 0.025 0.018" rgba="0.92 0.92 0.9 1" mass="0"/>
      <geom name="guard_fl" type="cylinder" size="0.035 0.006" pos="0.045 0.045 0.008"
            rgba="0.85 0.85 0.85 0.9" mass="0"/>
      <geom name="guard_fr" type="cylinder" size="0.035 0.006" pos="0.045 -0.045 0.008"
            rgba="0.85 0.85 0.85 0.9" mass="0"/>
      <geom name="guard_rl" type="cylinder" size="0.035 0.006" pos="-0.045 0.045 0.008"
            rgba="0.85 0.85 0.85 0.9" mass="0"/>
      <geom name="guard_rr" type="cylinder" size="0.035 0.006" pos="-0.045 -0.045 0.008"
            rgba="0.85 0.85 0.85 0.9" mass="0"/>
      <geom name="lens" type="cylinder" size="0.006 0.002" pos="0.031 0 0.004"
            quat="0.7071 0 0.7071 0" rgba="0.05 0.05 0.05 1" mass="0" contype="0"
            conaffinity="0"/>
      <camera name="nav_cam" pos="0.033 0 0.004" xyaxes="0 -1 0 0.0872 0 0.9962" fovy="70"/>
      <camera name="chase_cam" pos="-0.9 0 0.35" xyaxes="0 -1 0 0.3 0 0.954" fovy="60"/>
      <site name="rotor_fl" pos="0.045 0.045 0.012"/>
      <site name="rotor_fr" pos="0.045 -0.045 0.012"/>
      <site name="rotor_rl" pos="-0.045 0.045 0.012"/>
      <site name="rotor_rr" pos="-0.045 -0.045 0.012"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="rotor_fl" site="rotor_fl" gear="0 0 1 0 0 0.006" ctrlrange="0 0.45"/>
    <motor name="rotor_fr" site="rotor_fr" gear="0 0 1 0 0 -0.006" ctrlrange="0 0.45"/>
    <motor name="rotor_rl" site="rotor_rl" gear="0 0 1 0 0 -0.006" ctrlrange="0 0.45"/>
    <motor name="rotor_rr" site="rotor_rr" gear="0 0 1 0 0 0.006" ctrlrange="0 0.45"/>
  </actuator>
</mujoco>
