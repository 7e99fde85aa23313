<!--
  vsgrasp home scene: a 6 x 5 m room with a coffee table and a shelf, four household
  objects that wear marks, blue distractors that are not marks, and lights whose
  intensity scenarios vary (simulator/world.h, SetLightScale).

  Mark textures are not files: each mark_<object> texture is declared blank here
  and World (simulator/world.cc) paints the mark into it after loading, rendered by
  the project's mark generator (common/mark/mark.h) from the payload in <custom>. Each label is a thin box whose +z face carries the
  mark; the box's local x is the mark image's right, y its up (checked by the QR
  decoding test in tests/simulator/world_test.cc).

  Object sizes match the size field of their mark payload (cm, LL*WW*HH).
  World frame: robot starts at the origin facing +x; z up; metres.
-->
<mujoco model="vsgrasp_home">
  <compiler angle="radian" autolimits="true"/>
  <!-- jacobian="sparse": the constraint Jacobian and the Newton solver's products in
       sparse form. MuJoCo's "auto" picks dense below 60 dofs and this scene has 51, 42
       of them the seven free objects', whose contact rows each touch only six: sparse
       is the same physics with another summation order (a step agrees to rounding;
       closed-loop episodes end alike) at 55-60 instead of 76-88 us a step, measured
       side by side on this machine. The solver converges in one Newton iteration, so
       iterations and tolerance cost nothing here. -->
  <option timestep="0.002" integrator="Euler" cone="elliptic" impratio="5" jacobian="sparse"/>
  <size njmax="3000" nconmax="600"/>
  <visual>
    <global offwidth="800" offheight="600"/>
    <!-- No multisampling: on llvmpipe 4x MSAA costs about half again per frame
         (14.6 against 9.6 ms) and makes --realtime drop frames with perception and
         controller beside it on two cores. The principal-point warp resamples
         bilinearly, which softens the edges a little; a scenario's
         "camera": {"antialias_samples": 4} brings MSAA back. -->
    <quality shadowsize="0" offsamples="0"/>
    <map znear="0.01" zfar="50"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <asset>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.55 0.42 0.30"
             rgb2="0.50 0.38 0.27" width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="12 12" reflectance="0"/>
    <material name="wall_mat" rgba="0.88 0.86 0.80 1" reflectance="0"/>
    <material name="wood_mat" rgba="0.55 0.35 0.18 1" reflectance="0"/>
    <material name="blue_mat" rgba="0.08 0.2 0.8 1" reflectance="0"/>
    <texture name="mark_cup" type="2d" builtin="flat" width="512" height="512" rgb1="1 1 1"/>
    <texture name="mark_bottle" type="2d" builtin="flat" width="512" height="512" rgb1="1 1 1"/>
    <texture name="mark_box" type="2d" builtin="flat" width="512" height="512" rgb1="1 1 1"/>
    <texture name="mark_book" type="2d" builtin="flat" width="512" height="512" rgb1="1 1 1"/>
    <material name="mark_cup" texture="mark_cup" texuniform="false" texrepeat="1 1" emission="0.2"/>
    <material name="mark_bottle" texture="mark_bottle" texuniform="false" texrepeat="1 1" emission="0.2"/>
    <material name="mark_box" texture="mark_box" texuniform="false" texrepeat="1 1" emission="0.2"/>
    <material name="mark_book" texture="mark_book" texuniform="false" texrepeat="1 1" emission="0.2"/>
  </asset>

  <default>
    <default class="label">
      <!-- Labels are printed paper: visual only, no contact, no mass. -->
      <geom type="box" contype="0" conaffinity="0" group="0" mass="0"/>
    </default>
    <default class="object">
      <geom friction="1.0 0.01 0.001" condim="4" solref="0.004 1"/>
    </default>
  </default>

  <include file="robot.xml"/>

  <!-- Marks: text "mark:<body>" is the payload of the mark on body <body>, numeric
       "mark:<body>" its printed outer ring diameter and white margin (mm). By
       convention the texture is mark_<body> and the label geom <body>_label;
       the label side (2 x its geom half-size) equals diameter + 2 margin. -->
  <custom>
    <text name="mark:cup" data="Rc106*06*10pSmf;v1;D036"/>
    <numeric name="mark:cup" data="36 3"/>
    <text name="mark:bottle" data="Wb106*06*24pSmf;v1;D036"/>
    <numeric name="mark:bottle" data="36 3"/>
    <text name="mark:box" data="Cb105*10*14zMmf;v1;D044"/>
    <numeric name="mark:box" data="44 3"/>
    <text name="mark:book" data="Sb103*15*21zMua;v1;D064"/>
    <numeric name="mark:book" data="64 3"/>
  </custom>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 3" dir="0.3 0.2 -1" diffuse="0.5 0.5 0.5"
           specular="0 0 0" castshadow="false"/>
    <light name="lamp_table" pos="1.2 -0.6 2.2" dir="0 0.3 -1" diffuse="0.35 0.33 0.3"
           specular="0 0 0" castshadow="false" attenuation="1 0 0.05"/>
    <light name="lamp_shelf" pos="1.0 1.6 2.2" dir="0.2 -0.2 -1" diffuse="0.3 0.3 0.33"
           specular="0 0 0" castshadow="false" attenuation="1 0 0.05"/>

    <geom name="floor" type="plane" size="3.5 3 0.1" pos="1 0 0" material="floor_mat"/>
    <geom name="wall_front" type="box" pos="3.5 0 1.2" size="0.05 3 1.2" material="wall_mat"/>
    <geom name="wall_back" type="box" pos="-1.5 0 1.2" size="0.05 3 1.2" material="wall_mat"/>
    <geom name="wall_left" type="box" pos="1 2.5 1.2" size="2.5 0.05 1.2" material="wall_mat"/>
    <geom name="wall_right" type="box" pos="1 -2.5 1.2" size="2.5 0.05 1.2" material="wall_mat"/>
    <geom name="ceiling" type="box" pos="1 0 2.45" size="2.5 2.5 0.05" material="wall_mat"/>

    <!-- Coffee table: top at 0.36 m. The arm's shoulder is at 0.25 m and its wrist at
         most 0.535 m, so the eye-in-hand camera looks down on a low table only. -->
    <body name="table" pos="1.3 0 0">
      <geom name="table_top" type="box" pos="0 0 0.34" size="0.3 0.5 0.02" material="wood_mat"/>
      <geom type="box" pos="0.26 0.46 0.16" size="0.02 0.02 0.16" material="wood_mat"/>
      <geom type="box" pos="-0.26 0.46 0.16" size="0.02 0.02 0.16" material="wood_mat"/>
      <geom type="box" pos="0.26 -0.46 0.16" size="0.02 0.02 0.16" material="wood_mat"/>
      <geom type="box" pos="-0.26 -0.46 0.16" size="0.02 0.02 0.16" material="wood_mat"/>
    </body>

    <!-- Open shelf against the left wall, facing -x: boards at 0.25, 0.50 and 0.75 m. -->
    <body name="shelf" pos="1.5 1.6 0">
      <geom type="box" pos="0 0 0.24" size="0.18 0.4 0.01" material="wood_mat"/>
      <geom type="box" pos="0 0 0.49" size="0.18 0.4 0.01" material="wood_mat"/>
      <geom type="box" pos="0 0 0.74" size="0.18 0.4 0.01" material="wood_mat"/>
      <geom type="box" pos="0 0.41 0.375" size="0.18 0.01 0.375" material="wood_mat"/>
      <geom type="box" pos="0 -0.41 0.375" size="0.18 0.01 0.375" material="wood_mat"/>
      <geom type="box" pos="0.18 0 0.375" size="0.01 0.4 0.375" material="wood_mat"/>
    </body>

    <!-- Household objects. Each label faces -x (toward the robot's start). -->
    <!-- A 6 cm cup (the PG70 opens 6.8 cm; an 8 cm mug cannot be grasped across
         its body), its handle away from the robot, at the table's edge: its grasp
         is only 5 cm above the top; 7 cm further back the gripper housing meets
         the table and the jaws close on the cup's front edge. -->
    <body name="cup" pos="1.04 0.15 0.41">
      <freejoint name="cup"/>
      <geom name="cup" class="object" type="cylinder" size="0.03 0.05" mass="0.15" rgba="0.85 0.2 0.2 1"/>
      <geom name="cup_handle" class="object" type="box" pos="0.035 0 0" size="0.008 0.005 0.03" mass="0.01" rgba="0.85 0.2 0.2 1"/>
      <geom name="cup_label" class="label" material="mark_cup" pos="-0.0315 0 0" size="0.021 0.021 0.0005"
            quat="0.5 0.5 -0.5 -0.5"/>
    </body>
    <body name="bottle" pos="1.12 -0.2 0.47">
      <freejoint name="bottle"/>
      <geom name="bottle" class="object" type="cylinder" size="0.03 0.11" mass="0.3" rgba="0.3 0.75 0.35 1"/>
      <geom name="bottle_cap" class="object" type="cylinder" pos="0 0 0.12" size="0.014 0.01" mass="0.01" rgba="0.95 0.95 0.95 1"/>
      <geom name="bottle_label" class="label" material="mark_bottle" pos="-0.0315 0 0.01" size="0.021 0.021 0.0005"
            quat="0.5 0.5 -0.5 -0.5"/>
    </body>
    <!-- The box: 5 cm across its marked face (the payload's length, which the
         gripper opens to: controller/desired_grasp.h), 10 cm deep (width), 14 cm
         high; the label (44 mm mark + margins) fills the face. It stands at the
         table's edge: its grasp centre (the box's centre, operation position m)
         is only 7 cm above the top, and further back the gripper housing, which
         hangs 3-4 cm below the approach axis, would rest on the table top (with
         the box at x = 1.2 an episode stalls so). -->
    <body name="box" pos="1.07 0.35 0.43">
      <freejoint name="box"/>
      <geom name="box" class="object" type="box" size="0.05 0.025 0.07" mass="0.2" rgba="0.95 0.8 0.3 1"/>
      <geom name="box_label" class="label" material="mark_box" pos="-0.051 0 0" size="0.025 0.025 0.0005"
            quat="0.5 0.5 -0.5 -0.5"/>
    </body>
    <body name="book" pos="1.4 1.4 0.605">
      <freejoint name="book"/>
      <geom name="book" class="object" type="box" size="0.015 0.075 0.105" mass="0.4" rgba="0.7 0.7 0.75 1"/>
      <geom name="book_label" class="label" material="mark_book" pos="-0.016 0 0" size="0.035 0.035 0.0005"
            quat="0.5 0.5 -0.5 -0.5"/>
    </body>

    <!-- Blue distractors: blue, round or ring-like, but no code inside. -->
    <body name="blue_ball" pos="0.9 -0.9 0.06">
      <freejoint name="blue_ball"/>
      <geom name="blue_ball" class="object" type="sphere" size="0.06" mass="0.2" material="blue_mat"/>
    </body>
    <body name="blue_coaster" pos="1.4 -0.3 0.364">
      <freejoint name="blue_coaster"/>
      <geom name="blue_coaster" class="object" type="cylinder" size="0.045 0.004" mass="0.02" material="blue_mat"/>
      <geom class="label" type="cylinder" pos="0 0 0.0041" size="0.028 0.0002" rgba="0.95 0.95 0.95 1"/>
    </body>
    <body name="blue_cushion" pos="1.45 1.6 0.31">
      <freejoint name="blue_cushion"/>
      <geom name="blue_cushion" class="object" type="box" size="0.12 0.12 0.06" mass="0.3" material="blue_mat"/>
    </body>
  </worldbody>

  <!-- The room, the table and the shelf are all welded to the world, so MuJoCo never
       lets them collide with each other; it still paired them in its broad phase (90
       geom pairs a step, each rejected). Excluding the body pairs skips that: the same
       contacts. (simulator/contact_filter.h does the same for pairs apart.) -->
  <contact>
    <exclude body1="world" body2="table"/>
    <exclude body1="world" body2="shelf"/>
    <exclude body1="table" body2="shelf"/>
  </contact>
</mujoco>
