<!--
  Franka Emika Panda with Franka Hand and an in-palm wrist camera, written for cellhost.

  Kinematics: Franka's published modified-DH (Craig) parameters. Body i sits in body i-1 at
  RotX(alpha_i) * TransX(a_i) * TransZ(d_i), i.e. pos = (a, -d sin(alpha), d cos(alpha)),
  quat = (cos(alpha/2), sin(alpha/2), 0, 0); joint i turns about the body's z. All joint offsets
  are zero: q = 0 is the arm standing straight up. Flange d = 0.107; the hand is turned -45 deg
  about the flange z. Masses and centres of mass follow the identified Panda dynamics
  (Gaz et al. 2019, as in MuJoCo Menagerie); the shapes are primitives.

  Actuation: position servos (general, kp / kv per joint group as on the real arm's joint
  impedance controller), gravity compensated through the actuators (actuatorgravcomp), joint
  torques limited to 87 N m (joints 1-4) and 12 N m (5-7). The gripper: two fingers coupled by
  an equality, driven by one force actuator on their sum (the opening width).

  Collision groups: contype 2 / conaffinity 1 for the robot (it collides with the world and the
  blocks, not with itself), contype 1 / conaffinity 1 for everything else.
-->
<mujoco model="panda">
  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" actuatorgravcomp="true"/>
      <general gaintype="fixed" biastype="affine" ctrllimited="false"/>
      <geom contype="2" conaffinity="1" material="panda_white" condim="3"/>
      <default class="j_big">
        <joint actuatorfrcrange="-87 87"/>
        <general gainprm="4500" biasprm="0 -4500 -450" forcerange="-87 87"/>
      </default>
      <default class="j_mid">
        <joint actuatorfrcrange="-87 87"/>
        <general gainprm="3500" biasprm="0 -3500 -350" forcerange="-87 87"/>
      </default>
      <default class="j_small">
        <joint actuatorfrcrange="-12 12"/>
        <general gainprm="2000" biasprm="0 -2000 -200" forcerange="-12 12"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.04" armature="0.01" damping="10" actuatorgravcomp="false"/>
        <geom type="box" material="panda_black" friction="1.5 0.02 0.0005" condim="4"
              solref="0.004 1" solimp="0.95 0.99 0.001"/>
      </default>
      <default class="dark">
        <geom material="panda_black"/>
      </default>
      <!-- trim inside or on the surface of another geom: drawn, never collided -->
      <default class="trim">
        <geom material="panda_black" contype="0" conaffinity="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="panda_white" rgba="0.93 0.93 0.92 1" specular="0.4" shininess="0.4"/>
    <material name="panda_black" rgba="0.16 0.16 0.17 1" specular="0.2" shininess="0.2"/>
    <material name="panda_lens" rgba="0.05 0.05 0.08 1" specular="0.9" shininess="0.9"/>
    <material name="panda_led" rgba="0.2 0.6 1.0 1" emission="0.6"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974"
                fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom type="cylinder" pos="0 0 0.07" size="0.09 0.07"/>
      <geom type="box" pos="-0.09 0 0.05" size="0.07 0.075 0.05"/>
      <geom type="cylinder" class="trim" pos="0 0 0.141" size="0.075 0.002"/>
      <geom type="box" class="trim" pos="-0.161 0 0.05" size="0.002 0.04 0.025"/>

      <body name="link1" gravcomp="1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
                  fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" class="j_big" range="-2.8973 2.8973"/>
        <geom type="cylinder" fromto="0 0 -0.192 0 0 -0.06" size="0.065"/>
        <geom type="sphere" pos="0 0 -0.06" size="0.065"/>

        <body name="link2" gravcomp="1" quat="0.70710678 -0.70710678 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" class="j_big" range="-1.7628 1.7628"/>
          <geom type="cylinder" fromto="0 0 -0.066 0 0 0.066" size="0.065"/>
          <geom type="cylinder" fromto="0 0 -0.0675 0 0 0.0675" size="0.045" class="trim"/>
          <geom type="capsule" fromto="0 -0.04 0 0 -0.2 0" size="0.06"/>

          <body name="link3" gravcomp="1" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" class="j_mid" range="-2.8973 2.8973"/>
            <geom type="cylinder" fromto="0 0 -0.12 0 0 -0.03" size="0.06"/>
            <geom type="capsule" fromto="0 0 -0.03 0.07 0 0" size="0.058"/>
            <geom type="cylinder" fromto="0 0 -0.122 0 0 -0.118" size="0.061" class="trim"/>

            <body name="link4" gravcomp="1" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" class="j_mid" range="-3.0718 -0.0698"/>
              <geom type="cylinder" fromto="0 0 -0.062 0 0 0.062" size="0.058"/>
              <geom type="cylinder" fromto="0 0 -0.0635 0 0 0.0635" size="0.04" class="trim"/>
              <geom type="capsule" fromto="0 0.03 0 -0.07 0.1 0" size="0.056"/>

              <body name="link5" gravcomp="1" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" class="j_small" range="-2.8973 2.8973"/>
                <geom type="cylinder" fromto="0 0 -0.27 0 0 -0.21" size="0.058"/>
                <geom type="capsule" fromto="0 0.025 -0.21 0 0.025 -0.05" size="0.045"/>
                <geom type="capsule" fromto="0 -0.01 -0.21 0 -0.01 -0.06" size="0.05"/>
                <geom type="cylinder" fromto="0 0 -0.272 0 0 -0.268" size="0.059" class="trim"/>

                <body name="link6" gravcomp="1" quat="0.70710678 0.70710678 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" class="j_small" range="-0.0175 3.7525"/>
                  <geom type="cylinder" fromto="0 0 -0.055 0 0 0.055" size="0.055"/>
                  <geom type="cylinder" fromto="0 0 -0.0565 0 0 0.0565" size="0.035" class="trim"/>
                  <geom type="capsule" fromto="0.01 0 0 0.088 0 0" size="0.05"/>

                  <body name="link7" gravcomp="1" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                              fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" class="j_small" range="-2.8973 2.8973"/>
                    <geom type="cylinder" fromto="0 0 -0.055 0 0 0.075" size="0.05"/>
                    <geom type="cylinder" fromto="0 0 0.075 0 0 0.107" size="0.042" class="dark"/>
                    <geom type="box" pos="0.045 0.03 0.06" size="0.012 0.012 0.02" class="trim"/>
                    <geom type="cylinder" pos="0 0 -0.0552" size="0.02 0.0005" class="trim" material="panda_led"/>

                    <body name="hand" gravcomp="1" pos="0 0 0.107" quat="0.92387953 0 0 -0.38268343">
                      <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <geom type="cylinder" fromto="0 0 0 0 0 0.012" size="0.035" class="dark"/>
                      <geom type="box" pos="0 0 0.033" size="0.024 0.092 0.021"/>
                      <geom type="cylinder" fromto="0 -0.068 0.012 0 -0.068 0.054" size="0.024"/>
                      <geom type="cylinder" fromto="0 0.068 0.012 0 0.068 0.054" size="0.024"/>
                      <geom type="box" pos="0 0 0.0555" size="0.018 0.07 0.0015" class="trim"/>
                      <!-- lens of the in-palm camera: just above the camera, so it never shows in its image -->
                      <geom type="cylinder" pos="0 0 0.0565" size="0.006 0.0008" material="panda_lens"
                            contype="0" conaffinity="0"/>
                      <!--
                        Wrist camera in the palm, on the tool axis, looking along +z of the hand
                        (towards the fingertips): MuJoCo cameras look along their -z, hence the
                        180 deg turn about x. Image right = hand +x, image down = hand +y, the
                        direction the fingers open along. Field of view of a RealSense D435 colour
                        stream at 640x480: fovy 42.5 deg (fx = fy = 617.2 px). On the axis, the
                        image centre is the grasp point at any height and a turn of the gripper
                        turns the image about its centre; the open fingers are 36 deg or more off
                        the axis, outside the 21 deg half-angle, so they never hide the image.
                      -->
                      <camera name="wrist" pos="0 0 0.058" quat="0 1 0 0" fovy="42.5"/>
                      <site name="tcp" pos="0 0 0.1034" size="0.004" rgba="1 0 0 0" group="3"/>

                      <body name="left_finger" gravcomp="1" pos="0 0 0.0584">
                        <inertial mass="0.015" pos="0 0.008 0.0225" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_left" class="finger" axis="0 1 0"/>
                        <geom name="left_pad" class="finger" pos="0 0.008 0.0225" size="0.0105 0.008 0.0225"/>
                      </body>
                      <body name="right_finger" gravcomp="1" pos="0 0 0.0584">
                        <inertial mass="0.015" pos="0 -0.008 0.0225" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <joint name="finger_right" class="finger" axis="0 -1 0"/>
                        <geom name="right_pad" class="finger" pos="0 -0.008 0.0225" size="0.0105 0.008 0.0225"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- the opening width: the sum of the two finger travels -->
    <fixed name="gripper_width">
      <joint joint="finger_left" coef="1"/>
      <joint joint="finger_right" coef="1"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_left" joint2="finger_right" solref="0.005 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <general class="j_big" name="act1" joint="joint1"/>
    <general class="j_big" name="act2" joint="joint2"/>
    <general class="j_mid" name="act3" joint="joint3"/>
    <general class="j_mid" name="act4" joint="joint4"/>
    <general class="j_small" name="act5" joint="joint5"/>
    <general class="j_small" name="act6" joint="joint6"/>
    <general class="j_small" name="act7" joint="joint7"/>
    <!-- force on each finger, N (negative closes); the simulator's gripper loop sets it -->
    <motor name="gripper" tendon="gripper_width" ctrllimited="true" ctrlrange="-70 70"/>
  </actuator>
</mujoco>
