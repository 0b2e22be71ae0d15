<!--
  Ten toy blocks, beech-wood density (700 kg/m^3), painted. Every block is at most 6 cm across
  the axis a top-down grasp closes along (the gripper opens 8 cm). Two look-alike pairs: red
  cube / red cuboid (size) and blue cylinder / blue hexagon (shape). Each body's origin is the
  centroid of the block's footprint at half its height: where a grasp centres and where the
  wrist camera sees the middle of the block. Mesh vertices are inline; MuJoCo collides with the
  convex hull of each mesh, so the star is built from six convex pieces.
-->
<mujoco model="blocks">
  <default>
    <default class="block">
      <geom contype="1" conaffinity="1" density="700" friction="1 0.01 0.0005" condim="4"
            solref="0.004 1"/>
    </default>
  </default>

  <asset>
    <material name="paint_red" rgba="0.80 0.10 0.09 1" specular="0.3" shininess="0.3"/>
    <material name="paint_blue" rgba="0.10 0.25 0.75 1" specular="0.3" shininess="0.3"/>
    <material name="paint_green" rgba="0.12 0.58 0.20 1" specular="0.3" shininess="0.3"/>
    <material name="paint_yellow" rgba="0.95 0.78 0.10 1" specular="0.3" shininess="0.3"/>
    <material name="paint_orange" rgba="0.95 0.45 0.08 1" specular="0.3" shininess="0.3"/>
    <material name="paint_purple" rgba="0.48 0.18 0.62 1" specular="0.3" shininess="0.3"/>
    <material name="paint_pink" rgba="0.95 0.45 0.65 1" specular="0.3" shininess="0.3"/>
    <material name="paint_teal" rgba="0.05 0.55 0.55 1" specular="0.3" shininess="0.3"/>

    <mesh name="hexagon" vertex="0.02598 0 -0.02 0.01299 0.0225 -0.02 -0.01299 0.0225 -0.02 -0.02598 0 -0.02 -0.01299 -0.0225 -0.02 0.01299 -0.0225 -0.02 0.02598 0 0.02 0.01299 0.0225 0.02 -0.01299 0.0225 0.02 -0.02598 0 0.02 -0.01299 -0.0225 0.02 0.01299 -0.0225 0.02"/>
    <mesh name="triangle" vertex="0 0.03175 -0.015 -0.0275 -0.01588 -0.015 0.0275 -0.01588 -0.015 0 0.03175 0.015 -0.0275 -0.01588 0.015 0.0275 -0.01588 0.015"/>
    <mesh name="half_disc" vertex="0.03 -0.01273 -0.015 0.02898 -0.00497 -0.015 0.02598 0.00227 -0.015 0.02121 0.00848 -0.015 0.015 0.01325 -0.015 0.00776 0.01625 -0.015 0 0.01727 -0.015 -0.00776 0.01625 -0.015 -0.015 0.01325 -0.015 -0.02121 0.00848 -0.015 -0.02598 0.00227 -0.015 -0.02898 -0.00497 -0.015 -0.03 -0.01273 -0.015 0.03 -0.01273 0.015 0.02898 -0.00497 0.015 0.02598 0.00227 0.015 0.02121 0.00848 0.015 0.015 0.01325 0.015 0.00776 0.01625 0.015 0 0.01727 0.015 -0.00776 0.01625 0.015 -0.015 0.01325 0.015 -0.02121 0.00848 0.015 -0.02598 0.00227 0.015 -0.02898 -0.00497 0.015 -0.03 -0.01273 0.015"/>
    <mesh name="pentagon" vertex="0 0.028 -0.0175 -0.02663 0.00865 -0.0175 -0.01646 -0.02265 -0.0175 0.01646 -0.02265 -0.0175 0.02663 0.00865 -0.0175 0 0.028 0.0175 -0.02663 0.00865 0.0175 -0.01646 -0.02265 0.0175 0.01646 -0.02265 0.0175 0.02663 0.00865 0.0175"/>
    <mesh name="star_core" vertex="-0.00718 0.00989 -0.0125 -0.01162 -0.00378 -0.0125 0 -0.01222 -0.0125 0.01162 -0.00378 -0.0125 0.00718 0.00989 -0.0125 -0.00718 0.00989 0.0125 -0.01162 -0.00378 0.0125 0 -0.01222 0.0125 0.01162 -0.00378 0.0125 0.00718 0.00989 0.0125"/>
    <mesh name="star_point0" vertex="0 0.032 -0.0125 0.00718 0.00989 -0.0125 -0.00718 0.00989 -0.0125 0 0.032 0.0125 0.00718 0.00989 0.0125 -0.00718 0.00989 0.0125"/>
    <mesh name="star_point1" vertex="-0.03043 0.00989 -0.0125 -0.00718 0.00989 -0.0125 -0.01162 -0.00378 -0.0125 -0.03043 0.00989 0.0125 -0.00718 0.00989 0.0125 -0.01162 -0.00378 0.0125"/>
    <mesh name="star_point2" vertex="-0.01881 -0.02589 -0.0125 -0.01162 -0.00378 -0.0125 0 -0.01222 -0.0125 -0.01881 -0.02589 0.0125 -0.01162 -0.00378 0.0125 0 -0.01222 0.0125"/>
    <mesh name="star_point3" vertex="0.01881 -0.02589 -0.0125 0 -0.01222 -0.0125 0.01162 -0.00378 -0.0125 0.01881 -0.02589 0.0125 0 -0.01222 0.0125 0.01162 -0.00378 0.0125"/>
    <mesh name="star_point4" vertex="0.03043 0.00989 -0.0125 0.01162 -0.00378 -0.0125 0.00718 0.00989 -0.0125 0.03043 0.00989 0.0125 0.01162 -0.00378 0.0125 0.00718 0.00989 0.0125"/>
  </asset>

  <worldbody>
    <body name="block01" pos="0.42 -0.20 0.02" childclass="block">
      <freejoint name="block01"/>
      <geom type="box" size="0.02 0.02 0.02" material="paint_red"/>
    </body>
    <body name="block02" pos="0.42 -0.10 0.015" childclass="block">
      <freejoint name="block02"/>
      <geom type="box" size="0.02 0.03 0.015" material="paint_red"/>
    </body>
    <body name="block03" pos="0.42 0.0 0.02" childclass="block">
      <freejoint name="block03"/>
      <geom type="cylinder" size="0.0225 0.02" material="paint_blue"/>
    </body>
    <body name="block04" pos="0.42 0.10 0.02" childclass="block">
      <freejoint name="block04"/>
      <geom type="mesh" mesh="hexagon" material="paint_blue"/>
    </body>
    <body name="block05" pos="0.42 0.20 0.015" childclass="block">
      <freejoint name="block05"/>
      <geom type="mesh" mesh="triangle" material="paint_green"/>
    </body>
    <body name="block06" pos="0.58 -0.20 0.015" childclass="block">
      <freejoint name="block06"/>
      <geom type="mesh" mesh="half_disc" material="paint_yellow"/>
    </body>
    <body name="block07" pos="0.58 -0.10 0.015" childclass="block">
      <freejoint name="block07"/>
      <geom type="box" size="0.03 0.01 0.015" material="paint_orange"/>
      <geom type="box" pos="0 0.02 0" size="0.01 0.01 0.015" material="paint_orange"/>
      <geom type="box" pos="0 -0.02 0" size="0.01 0.01 0.015" material="paint_orange"/>
    </body>
    <body name="block08" pos="0.58 0.0 0.015" childclass="block">
      <freejoint name="block08"/>
      <geom type="box" pos="0.005 -0.005 0" size="0.03 0.01 0.015" material="paint_purple"/>
      <geom type="box" pos="-0.015 0.015 0" size="0.01 0.01 0.015" material="paint_purple"/>
    </body>
    <body name="block09" pos="0.58 0.10 0.0125" childclass="block">
      <freejoint name="block09"/>
      <geom type="mesh" mesh="star_core" material="paint_pink"/>
      <geom type="mesh" mesh="star_point0" material="paint_pink"/>
      <geom type="mesh" mesh="star_point1" material="paint_pink"/>
      <geom type="mesh" mesh="star_point2" material="paint_pink"/>
      <geom type="mesh" mesh="star_point3" material="paint_pink"/>
      <geom type="mesh" mesh="star_point4" material="paint_pink"/>
    </body>
    <body name="block10" pos="0.58 0.20 0.0175" childclass="block">
      <freejoint name="block10"/>
      <geom type="mesh" mesh="pentagon" material="paint_teal"/>
    </body>
  </worldbody>
</mujoco>
