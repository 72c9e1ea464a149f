<!-- Standalone scene for viewing and tests: the Bebop 2 over a checker ground under a gradient sky,
     with two landmark boxes and a magenta point-of-interest marker. It is also the base of every
     scenario world: longtake.sim.world.build_world loads it with MjSpec, removes the landmarks
     (building_0, building_1, poi_marker), sizes the ground and adds the seeded buildings, the POI
     markers on their posts and the drag actuators. -->
<mujoco model="bebop2 scene">
  <include file="bebop2.xml"/>

  <statistic center="0 0 1" extent="4"/>

  <visual>
    <global offwidth="1920" offheight="1080" azimuth="-120" elevation="-20"/>
    <quality shadowsize="0" offsamples="0"/>
    <map haze="0.2"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0 0 0"/>
    <rgba haze="0.72 0.82 0.95 1"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.45 0.65 0.95" rgb2="0.95 0.97 1" width="512" height="512"/>
    <texture name="ground" type="2d" builtin="checker" rgb1="0.36 0.52 0.28" rgb2="0.28 0.42 0.22"
             mark="edge" markrgb="0.75 0.75 0.65" width="512" height="512"/>
    <material name="ground" texture="ground" texrepeat="25 25" reflectance="0"/>
    <texture name="facade" type="2d" builtin="checker" rgb1="0.78 0.74 0.68" rgb2="0.45 0.5 0.58" width="256" height="256"/>
    <material name="building" texture="facade" texrepeat="2 4" texuniform="false" reflectance="0"/>
    <material name="building_b" rgba="0.62 0.36 0.3 1" reflectance="0"/>
    <material name="poi" rgba="1 0 1 1" emission="0.6" reflectance="0"/>
    <material name="post" rgba="0.55 0.55 0.55 1" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 50" dir="-0.3 -0.4 -1" diffuse="0.6 0.6 0.6" castshadow="false"/>
    <geom name="ground" type="plane" size="50 50 0.1" material="ground"/>
    <geom name="building_0" type="box" size="3 3 6" pos="15 10 6" material="building"/>
    <geom name="building_1" type="box" size="2 4 4" pos="-12 8 4" material="building"/>
    <geom name="poi_marker" type="sphere" size="0.5" pos="8 0 2" material="poi" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
