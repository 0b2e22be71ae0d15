<!--
  The panda-blocks cell: a Panda on a work table with ten toy blocks and two bins.
  World frame = robot base frame: x forward, z up, origin at the base on the table top (z = 0).
  The wrist camera looks down at the table from the hover height of cell.yaml.
-->
<mujoco model="panda-blocks">
  <compiler angle="radian" autolimits="true"/>
  <!--
    1/600 s steps: 20 physics steps per 30 Hz camera frame, 6 per 100 Hz state message.
    Elliptic friction cones with impratio 10: blocks do not creep out of a grasp.
  -->
  <option timestep="0.0016666666666666668" integrator="implicitfast" cone="elliptic" impratio="10">
    <flag sleep="enable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="150" elevation="-30"/>
    <quality shadowsize="1024" offsamples="0"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.3 0.3 0.3" specular="0.05 0.05 0.05"/>
    <map znear="0.01" zfar="20" shadowclip="1.2" shadowscale="0.6"/>
  </visual>

  <statistic center="0.4 0 0.3" extent="1.2"/>

  <include file="panda.xml"/>
  <include file="blocks.xml"/>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.78 0.82 0.86" rgb2="0.45 0.5 0.55"
             width="256" height="256"/>
    <texture name="table_wood" type="2d" file="assets/table_wood.png"/>
    <material name="table_top" texture="table_wood" texrepeat="1 1" texuniform="false"
              specular="0.15" shininess="0.2"/>
    <texture name="floor_tiles" type="2d" builtin="checker" rgb1="0.42 0.44 0.46" rgb2="0.36 0.38 0.40"
             width="256" height="256" mark="edge" markrgb="0.3 0.3 0.32"/>
    <material name="floor" texture="floor_tiles" texrepeat="6 6" reflectance="0"/>
    <material name="steel" rgba="0.55 0.57 0.6 1" specular="0.6" shininess="0.6"/>
    <material name="bin_grey" rgba="0.3 0.33 0.36 1" specular="0.2"/>
  </asset>

  <worldbody>
    <!--
      The key light comes from the side, high (like a window or a side lamp): the hand's shadow
      then always falls outside the wrist image, so a block under the gripper is never half in
      shadow, while the blocks still cast shadows. A fill light from the other side and the
      headlight soften the shadows.
    -->
    <light name="key" type="spot" pos="0.55 -1.6 1.9" dir="-0.03 0.64 -0.76" cutoff="35" exponent="1"
           diffuse="0.45 0.44 0.42" specular="0.2 0.2 0.2" ambient="0.05 0.05 0.05" castshadow="true"/>
    <light name="fill" type="directional" pos="0.4 1.5 1.5" dir="0 -0.6 -0.8"
           diffuse="0.22 0.23 0.25" specular="0 0 0" castshadow="false"/>

    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.05" material="floor"/>

    <!-- work table: 1.3 x 1.3 m top, 4 cm plywood, steel legs -->
    <body name="table">
      <geom name="table_top" type="box" pos="0.3 0 -0.02" size="0.65 0.65 0.02" material="table_top"
            friction="0.8 0.005 0.0001"/>
      <geom type="box" pos="-0.3 -0.6 -0.395" size="0.025 0.025 0.355" material="steel"/>
      <geom type="box" pos="-0.3 0.6 -0.395" size="0.025 0.025 0.355" material="steel"/>
      <geom type="box" pos="0.9 -0.6 -0.395" size="0.025 0.025 0.355" material="steel"/>
      <geom type="box" pos="0.9 0.6 -0.395" size="0.025 0.025 0.355" material="steel"/>
    </body>

    <!-- two bins, 18 x 18 cm, 5 cm walls -->
    <body name="bin_left" pos="0.45 0.42 0">
      <geom type="box" pos="0 0 0.003" size="0.09 0.09 0.003" material="bin_grey"/>
      <geom type="box" pos="0.088 0 0.028" size="0.002 0.09 0.022" material="bin_grey"/>
      <geom type="box" pos="-0.088 0 0.028" size="0.002 0.09 0.022" material="bin_grey"/>
      <geom type="box" pos="0 0.088 0.028" size="0.09 0.002 0.022" material="bin_grey"/>
      <geom type="box" pos="0 -0.088 0.028" size="0.09 0.002 0.022" material="bin_grey"/>
    </body>
    <body name="bin_right" pos="0.45 -0.42 0">
      <geom type="box" pos="0 0 0.003" size="0.09 0.09 0.003" material="bin_grey"/>
      <geom type="box" pos="0.088 0 0.028" size="0.002 0.09 0.022" material="bin_grey"/>
      <geom type="box" pos="-0.088 0 0.028" size="0.002 0.09 0.022" material="bin_grey"/>
      <geom type="box" pos="0 0.088 0.028" size="0.09 0.002 0.022" material="bin_grey"/>
      <geom type="box" pos="0 -0.088 0.028" size="0.09 0.002 0.022" material="bin_grey"/>
    </body>

    <camera name="overview" pos="1.55 -1.05 1.2" xyaxes="0.6432 0.7657 0 -0.3851 0.3235 0.8643" fovy="45"/>
    <camera name="top" pos="0.35 0 1.9" xyaxes="0 -1 0 1 0 0" fovy="45"/>
  </worldbody>
</mujoco>
