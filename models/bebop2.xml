<!-- Parrot Bebop 2 quadrotor, X configuration, body frame FLU (x forward, y left, z up).
     Parameter values and their sources: models/README.md. -->
<mujoco model="bebop2">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.001" integrator="Euler">
    <!-- A diverging flight must stop with longtake.sim.errors.FlightError, not be reset silently. -->
    <flag autoreset="disable"/>
  </option>

  <default>
    <default class="bebop2">
      <default class="visual">
        <geom type="box" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom type="box" group="3" density="0" rgba="0.8 0.2 0.2 0.3"/>
      </default>
      <!-- One rotor: thrust along the rotor site's +z with first-order motor lag (time constant
           dynprm [s]); the 6th gear entry is the yaw moment per newton of thrust [m], its sign the
           spin direction. ctrlrange: 0 to the maximum rotor thrust [N]. -->
      <default class="rotor">
        <general dyntype="filterexact" dynprm="0.02" gaintype="fixed" gainprm="1" biastype="none"
                 ctrlrange="0 3.0"/>
      </default>
      <site group="5" size="0.005"/>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.12 0.12 0.14 1" reflectance="0"/>
    <material name="shell_accent" rgba="0.85 0.15 0.1 1" reflectance="0"/>
    <material name="arm" rgba="0.2 0.2 0.22 1" reflectance="0"/>
    <material name="prop" rgba="0.1 0.1 0.1 0.55" reflectance="0"/>
    <material name="lens" rgba="0.05 0.05 0.3 1" reflectance="0"/>
  </asset>

  <worldbody>
    <body name="bebop2" pos="0 0 1" childclass="bebop2">
      <freejoint name="root"/>
      <!-- Explicit inertia: the visual geoms have density 0 and do not change it. -->
      <inertial pos="0 0 0" mass="0.5" diaginertia="1.92e-3 1.85e-3 3.34e-3"/>

      <!-- Visual shape: fuselage, nose, four arms, motor pods and propeller discs. -->
      <geom name="fuselage" class="visual" type="ellipsoid" size="0.075 0.045 0.028" material="shell"/>
      <geom name="canopy" class="visual" type="ellipsoid" size="0.05 0.032 0.012" pos="-0.01 0 0.024" material="shell_accent"/>
      <geom name="nose" class="visual" type="sphere" size="0.018" pos="0.07 0 0" material="shell"/>
      <geom name="arm_fl" class="visual" type="capsule" size="0.007" fromto="0.02 0.02 0 0.088 0.115 0" material="arm"/>
      <geom name="arm_fr" class="visual" type="capsule" size="0.007" fromto="0.02 -0.02 0 0.088 -0.115 0" material="arm"/>
      <geom name="arm_rl" class="visual" type="capsule" size="0.007" fromto="-0.02 0.02 0 -0.088 0.115 0" material="arm"/>
      <geom name="arm_rr" class="visual" type="capsule" size="0.007" fromto="-0.02 -0.02 0 -0.088 -0.115 0" material="arm"/>
      <geom name="motor_fl" class="visual" type="cylinder" size="0.012 0.012" pos="0.088 0.115 0" material="arm"/>
      <geom name="motor_fr" class="visual" type="cylinder" size="0.012 0.012" pos="0.088 -0.115 0" material="arm"/>
      <geom name="motor_rl" class="visual" type="cylinder" size="0.012 0.012" pos="-0.088 0.115 0" material="arm"/>
      <geom name="motor_rr" class="visual" type="cylinder" size="0.012 0.012" pos="-0.088 -0.115 0" material="arm"/>
      <geom name="prop_fl" class="visual" type="cylinder" size="0.075 0.002" pos="0.088 0.115 0.016" material="prop"/>
      <geom name="prop_fr" class="visual" type="cylinder" size="0.075 0.002" pos="0.088 -0.115 0.016" material="prop"/>
      <geom name="prop_rl" class="visual" type="cylinder" size="0.075 0.002" pos="-0.088 0.115 0.016" material="prop"/>
      <geom name="prop_rr" class="visual" type="cylinder" size="0.075 0.002" pos="-0.088 -0.115 0.016" material="prop"/>
      <geom name="leg_l" class="visual" type="capsule" size="0.004" fromto="0 0.03 -0.02 0 0.05 -0.045" material="arm"/>
      <geom name="leg_r" class="visual" type="capsule" size="0.004" fromto="0 -0.03 -0.02 0 -0.05 -0.045" material="arm"/>

      <!-- Collision: one box around frame and rotors (any contact of it is a crash). -->
      <geom name="hull" class="collision" size="0.17 0.2 0.035" pos="0 0 -0.01"/>

      <site name="imu" pos="0 0 0"/>
      <site name="rotor_fl" pos="0.088 0.115 0"/>
      <site name="rotor_fr" pos="0.088 -0.115 0"/>
      <site name="rotor_rl" pos="-0.088 0.115 0"/>
      <site name="rotor_rr" pos="-0.088 -0.115 0"/>

      <!-- Onboard camera. The mount's frame follows MuJoCo's camera convention (look along -z,
           +y up) rotated so that, at the camera's identity cam_quat, the camera looks along the
           body +x axis with the body +z axis up. quat (0.5, 0.5, -0.5, -0.5) maps mount axes to
           body axes: mount x = body -y (image right), mount y = body +z (image up),
           mount z = body -x (behind). The virtual gimbal overwrites model.cam_quat of "onboard". -->
      <!-- The camera sits ahead of the propeller discs' front edge (x = 0.163 m), so that no part
           of the vehicle enters its view over the virtual gimbal's range (tilt -83..+17 deg,
           pan +-35 deg); tests/test_model.py checks it with a segmentation render. -->
      <geom name="camera_pod" class="visual" type="capsule" size="0.012" fromto="0.07 0 -0.004 0.158 0 -0.004" material="shell"/>
      <body name="camera_mount" pos="0.172 0 0" quat="0.5 0.5 -0.5 -0.5">
        <geom name="lens" class="visual" type="sphere" size="0.01" pos="0 0 0.011" material="lens"/>
        <camera name="onboard" mode="fixed" fovy="50"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Spin directions: fl and rr counter-clockwise seen from above (reaction moment -z),
         fr and rl clockwise (reaction moment +z). -->
    <general name="thrust_fl" class="rotor" site="rotor_fl" gear="0 0 1 0 0 -0.016"/>
    <general name="thrust_fr" class="rotor" site="rotor_fr" gear="0 0 1 0 0 0.016"/>
    <general name="thrust_rl" class="rotor" site="rotor_rl" gear="0 0 1 0 0 0.016"/>
    <general name="thrust_rr" class="rotor" site="rotor_rr" gear="0 0 1 0 0 -0.016"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="body_quat" objtype="site" objname="imu"/>
  </sensor>

  <keyframe>
    <!-- Hover at 1 m: each rotor carries m g / 4 = 0.5 * 9.81 / 4 = 1.22625 N, motors settled. -->
    <key name="hover" qpos="0 0 1 1 0 0 0" qvel="0 0 0 0 0 0"
         act="1.22625 1.22625 1.22625 1.22625" ctrl="1.22625 1.22625 1.22625 1.22625"/>
  </keyframe>
</mujoco>
