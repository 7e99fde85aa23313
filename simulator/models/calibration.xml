<!--
  vsgrasp calibration scene: the robot on an open floor in front of the reference's
  calibration target (docs/method.md §5): a board of 4 x 4 squares of 22 mm (3 x 3 inner
  corners) on a 140 mm white card (the quiet zone findChessboardCorners needs),
  held on a post. Used by vsgrasp-calibrate-handeye (scenario
  simulator/scenarios/calibration.json, "scene": "calibration.xml").

  Placement: with the arm at the scenario's start (M5 modules 1..4 at
  0, 0.6, 0, -1.6 rad), the board's centre is 25 cm along the camera's optical axis
  and the board is turned 20 deg about the camera's x axis (a fronto-parallel board
  makes Zhang's focal lengths ill-conditioned). Computed from robot.xml's kinematics;
  tools/calibrate_handeye/README.md says how. The target frame as the tool sees it
  (OpenCV's board frame) is not needed here: the test compares ee_T_cam only.

  The squares come from MuJoCo's builtin 2x2 "checker" texture repeated 2 x 2 over
  the label's +z face (texuniform false: repeats across the face, as the mark labels
  of home.xml). Specular 0 so no highlight moves across the corners.
-->
<mujoco model="vsgrasp_calibration">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" cone="elliptic" impratio="5"/>
  <size njmax="1000" nconmax="200"/>
  <visual>
    <global offwidth="800" offheight="600"/>
    <quality shadowsize="0" offsamples="4"/>
    <map znear="0.01" zfar="50"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <asset>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.55 0.42 0.30"
             rgb2="0.50 0.38 0.27" width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="12 12" reflectance="0"/>
    <texture name="board_tex" type="2d" builtin="checker" rgb1="0.02 0.02 0.02"
             rgb2="0.95 0.95 0.95" width="512" height="512"/>
    <material name="board_mat" texture="board_tex" texuniform="false" texrepeat="2 2"
              specular="0" shininess="0" reflectance="0" emission="0.3"/>
    <material name="card_mat" rgba="0.95 0.95 0.95 1" specular="0" shininess="0" reflectance="0"
              emission="0.3"/>
    <material name="post_mat" rgba="0.3 0.3 0.32 1" specular="0.1"/>
  </asset>

  <include file="robot.xml"/>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 3" dir="0.3 0.2 -1" diffuse="0.5 0.5 0.5"
           specular="0 0 0" castshadow="false"/>
    <light name="front" pos="0.2 0.3 1.5" dir="0.3 -0.2 -1" diffuse="0.3 0.3 0.3"
           specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" pos="0 0 0" material="floor_mat"/>

    <!-- The board: visual only (no contact, no mass), so a wrong movement cannot
         knock it over; the calibration needs it fixed in the base frame. -->
    <body name="calibration_board" pos="0.51894 0 0.22692"
          quat="0.58292241 0.40025175 -0.40025175 -0.58292241">
      <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="board_squares" type="box" size="0.044 0.044 0.0005" pos="0 0 0.0005"
            material="board_mat" contype="0" conaffinity="0" mass="0"/>
      <geom name="board_card" type="box" size="0.07 0.07 0.002" pos="0 0 -0.002"
            material="card_mat" contype="0" conaffinity="0" mass="0"/>
    </body>
    <geom name="board_post" type="cylinder" fromto="0.545 0 0 0.545 0 0.17" size="0.008"
          material="post_mat" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
