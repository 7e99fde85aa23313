<!--
  vsgrasp robot: tracked differential-drive base + 4-DOF Schunk PowerCube arm +
  PG70-like parallel gripper + eye-in-hand camera. Included by the scenes.

  THIS FILE IS THE ROBOT CONFIGURATION: geometry, masses, joint ranges, and (in
  <custom>) the speed/acceleration limits the simulated drivers enforce. C++ reads
  the numerics by name (simulator/world.cc); nothing is duplicated in code.
  Units: metres, kilograms, seconds, radians (MuJoCo's); the math core uses cm.

  Frames follow docs/method.md §2 exactly (modified DH, checked by
  tests/simulator/world_test.cc against ForwardKinematics):
    base        frame 0 of the generalized chain when theta1 = d2 = theta3 = 0:
                on the ground under the turning centre, x forward, z up.
    arm_mount   frame 3: 25 cm above the base frame, same orientation.
    link4..6    frames 4..6 of docs/method.md's DH table (hinge about each local z, no offset:
                the MuJoCo joint angle IS theta4..theta6).
    ee          the tool frame {E}: 28 cm past frame 6; z_E is the approach direction,
                the jaws close along x_E, the grasp centre (TCP) is the origin.
  The arm's first PowerCube module (vertical axis, coincident with theta3) is
  modelled as joint arm_j1; docs/method.md holds it fixed (its driver keeps it at 0), and
  any angle it has simply adds to theta3.

  [assumed] The Grandar AS-RF has no public specification (docs/hardware.md): the
  size (0.60 x 0.50 m footprint, Pioneer-3AT-like), masses and limits below are
  assumptions. PowerCube limits follow HARDWARE.md's "up to about 2 rad/s, a few
  rad/s^2"; the real ones are read from each module.
-->
<mujoco model="vsgrasp_robot">
  <custom>
    <!-- Base drive limits [assumed]. -->
    <numeric name="base_max_v" data="0.6"/>            <!-- m/s forward/backward -->
    <numeric name="base_max_w" data="1.5"/>            <!-- rad/s yaw rate -->
    <numeric name="base_max_acc" data="0.8"/>          <!-- m/s^2 -->
    <numeric name="base_max_wacc" data="3.0"/>         <!-- rad/s^2 -->
    <numeric name="base_watchdog_s" data="0.25"/>      <!-- stop when commands cease -->
    <!-- Track-ground model (simulator/world.h, "base motion model"). -->
    <numeric name="base_track_mu" data="0.9"/>         <!-- longitudinal friction coeff. -->
    <numeric name="base_lateral_mu" data="1.2"/>       <!-- lateral (tracks resist sideways) -->
    <numeric name="base_slip_long" data="0.01"/>       <!-- speed lost to slip, forward -->
    <numeric name="base_slip_yaw" data="0.05"/>        <!-- skid-steer turning loses more -->
    <numeric name="base_tau_s" data="0.05"/>           <!-- track velocity time constant -->
    <!-- PowerCube modules 1..4 (arm_j1, theta4, theta5, theta6) [assumed]. -->
    <numeric name="arm_max_vel" data="1.5 1.5 2.0 2.0"/>     <!-- rad/s -->
    <numeric name="arm_max_acc" data="3.0 3.0 4.0 4.0"/>     <!-- rad/s^2 -->
    <numeric name="arm_soft_min" data="-2.9 -2.0 -2.9 -2.0"/> <!-- rad; hard = joint range -->
    <numeric name="arm_soft_max" data="2.9 2.0 2.9 2.0"/>
    <numeric name="arm_tow_limit" data="0.15"/>        <!-- rad, tracking-error fault -->
    <numeric name="arm_kp" data="2000 2000 800 800"/>  <!-- servo stiffness, Nm/rad -->
    <numeric name="arm_kd" data="90 90 30 30"/>        <!-- Nm s/rad -->
    <!-- PG70-like gripper: 0..68 mm total opening, up to ~0.08 m/s, ~200 N. -->
    <numeric name="grip_max_width" data="0.068"/>
    <numeric name="grip_max_speed" data="0.08"/>       <!-- m/s, total opening rate -->
    <numeric name="grip_max_force" data="200"/>        <!-- N -->
    <numeric name="grip_kp" data="4000"/>              <!-- N/m, jaw position servo -->
    <numeric name="grip_kd" data="40"/>
  </custom>

  <default>
    <default class="robot">
      <!-- Robot links collide with the world (contype 1 objects) but not with each
           other: contype 2 / conaffinity 1. Nested classes inherit this. -->
      <geom contype="2" conaffinity="1" rgba="0.75 0.75 0.78 1" condim="3"/>
      <joint armature="0.5" damping="0.5"/>
      <default class="track">
        <geom type="box" rgba="0.12 0.12 0.12 1"/>
      </default>
      <default class="module">
        <geom rgba="0.15 0.2 0.45 1"/>
      </default>
      <default class="pad">
        <!-- Rubber jaw pads: high friction, torsional friction so held objects do not spin. -->
        <geom type="box" size="0.005 0.012 0.022" friction="1.5 0.02 0.002" condim="6"
              rgba="0.25 0.25 0.25 1" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0" childclass="robot">
      <!-- Planar chain: the tracks' ground contact is replaced by friction-limited
           generalized forces on these three joints (world.cc). -->
      <joint name="base_x" type="slide" axis="1 0 0" armature="0" damping="0"/>
      <joint name="base_y" type="slide" axis="0 1 0" armature="0" damping="0"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1" armature="0" damping="0"/>
      <inertial pos="0 0 0.12" mass="45" diaginertia="1.4 1.9 2.6"/>
      <geom name="chassis" type="box" pos="0 0 0.125" size="0.28 0.18 0.07" rgba="0.85 0.55 0.15 1"/>
      <geom name="track_l" class="track" pos="0 0.215 0.07" size="0.30 0.035 0.065"/>
      <geom name="track_r" class="track" pos="0 -0.215 0.07" size="0.30 0.035 0.065"/>
      <geom name="deck" type="box" pos="0 0 0.2" size="0.2 0.15 0.005" rgba="0.3 0.3 0.3 1"/>
      <geom name="column" type="cylinder" fromto="0 0 0.2 0 0 0.205" size="0.05" class="module"/>
      <site name="base_frame" pos="0 0 0" size="0.01" rgba="1 0 0 0"/>

      <body name="arm_mount" pos="0 0 0.25">
        <!-- PowerCube module 1: vertical axis, coincident with theta3; held fixed. -->
        <joint name="arm_j1" type="hinge" axis="0 0 1" range="-3.0 3.0"/>
        <inertial pos="0 0 -0.02" mass="1.8" diaginertia="0.004 0.004 0.003"/>
        <geom type="cylinder" fromto="0 0 -0.045 0 0 0.0" size="0.045" class="module"/>
        <geom type="box" pos="-0.035 0 0.0" size="0.04 0.045 0.03" class="module"/>

        <body name="link4" pos="-0.065 0 0" quat="0.70710678 -0.70710678 0 0">
          <!-- PowerCube module 2: theta4, shoulder pitch. -->
          <joint name="theta4" type="hinge" axis="0 0 1" range="-2.1 2.1"/>
          <inertial pos="0.05 -0.14 0" mass="2.5" diaginertia="0.02 0.004 0.02"/>
          <geom type="cylinder" fromto="0 0 -0.045 0 0 0.045" size="0.04" class="module"/>
          <geom type="box" pos="0.035 0 0" size="0.035 0.03 0.03"/>
          <geom type="capsule" fromto="0.065 -0.03 0 0.065 -0.24 0" size="0.03"/>

          <body name="link5" pos="0.065 -0.285 0" quat="0.70710678 0.70710678 0 0">
            <!-- PowerCube module 3: theta5, roll about the upper arm. -->
            <joint name="theta5" type="hinge" axis="0 0 1" range="-3.0 3.0"/>
            <inertial pos="0 0 -0.02" mass="1.5" diaginertia="0.003 0.003 0.002"/>
            <geom type="cylinder" fromto="0 0 -0.045 0 0 -0.01" size="0.04" class="module"/>

            <body name="link6" pos="0 0 0" quat="0.70710678 0.70710678 0 0">
              <!-- PowerCube module 4: theta6, wrist pitch. -->
              <joint name="theta6" type="hinge" axis="0 0 1" range="-2.1 2.1"/>
              <inertial pos="0 0.1 0" mass="1.6" diaginertia="0.008 0.002 0.008"/>
              <geom type="cylinder" fromto="0 0 -0.04 0 0 0.04" size="0.038" class="module"/>
              <geom type="capsule" fromto="0 0.04 0 0 0.15 0" size="0.03"/>

              <body name="ee" pos="0 0.28 0" quat="0.70710678 -0.70710678 0 0">
                <!-- Tool frame {E} = grasp centre between the jaw pads. -->
                <site name="ee" pos="0 0 0" size="0.004" rgba="0 1 0 0"/>
                <inertial pos="0 0 -0.09" mass="1.4" diaginertia="0.003 0.003 0.002"/>
                <!-- PG70-like gripper housing, behind the jaws. -->
                <geom name="gripper_housing" type="box" pos="0 0 -0.105" size="0.047 0.035 0.03"
                      rgba="0.55 0.55 0.6 1"/>
                <!-- Eye-in-hand camera on top of the gripper. ee_T_cam (OpenCV camera
                     frame {c}: x right, y down, z optical axis): the camera sits 6 cm
                     along -x_E and 10 cm behind the TCP (2.5 cm behind the housing's front, so
                     the housing stays out of view; open jaws show at the image bottom); with R0 = [-y_E x_E z_E] (image
                     "down" is the jaw axis x_E, which points down when the arm reaches
                     forward), ER_c = R0 RotX(-5 deg): tilted 5 deg toward the approach
                     axis. MuJoCo cameras look along their -z with y up, i.e. {c} turned
                     by pi about x, so the MuJoCo quat is R0 RotX(175 deg). -->
                <geom name="camera_body" type="box" pos="-0.06 0 -0.112" size="0.012 0.02 0.012"
                      rgba="0.1 0.1 0.1 1"/>
                <camera name="eye_in_hand" pos="-0.06 0 -0.10"
                        quat="0.03084356 0.70643384 -0.70643384 -0.03084356" fovy="33.3806"/>
                <body name="finger_l" pos="0 0 0">
                  <!-- Each jaw moves half the opening; a joint equality couples them
                       like the PG70's mechanism. -->
                  <joint name="finger_l" type="slide" axis="1 0 0" range="0 0.034"
                         armature="0.05" damping="2"/>
                  <inertial pos="0.01 0 -0.02" mass="0.08" diaginertia="2e-5 2e-5 1e-5"/>
                  <geom type="box" pos="0.012 0 -0.04" size="0.007 0.012 0.016" rgba="0.6 0.6 0.65 1"/>
                  <geom name="pad_l" class="pad" pos="0.005 0 0"/>
                </body>
                <body name="finger_r" pos="0 0 0">
                  <joint name="finger_r" type="slide" axis="-1 0 0" range="0 0.034"
                         armature="0.05" damping="2"/>
                  <inertial pos="-0.01 0 -0.02" mass="0.08" diaginertia="2e-5 2e-5 1e-5"/>
                  <geom type="box" pos="-0.012 0 -0.04" size="0.007 0.012 0.016" rgba="0.6 0.6 0.65 1"/>
                  <geom name="pad_r" class="pad" pos="-0.005 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- The robot's links never collide with each other (class "robot": contype 2,
       conaffinity 1), but MuJoCo's broad phase still paired every two links whose
       bounding boxes overlap (about 100 geom pairs a step, each rejected). Excluding
       every pair of robot bodies skips that: the same contacts. A link that is to
       collide with another one needs its pair removed here as well as its contype. -->
  <contact>
    <exclude body1="base" body2="arm_mount"/>
    <exclude body1="base" body2="link4"/>
    <exclude body1="base" body2="link5"/>
    <exclude body1="base" body2="link6"/>
    <exclude body1="base" body2="ee"/>
    <exclude body1="base" body2="finger_l"/>
    <exclude body1="base" body2="finger_r"/>
    <exclude body1="arm_mount" body2="link4"/>
    <exclude body1="arm_mount" body2="link5"/>
    <exclude body1="arm_mount" body2="link6"/>
    <exclude body1="arm_mount" body2="ee"/>
    <exclude body1="arm_mount" body2="finger_l"/>
    <exclude body1="arm_mount" body2="finger_r"/>
    <exclude body1="link4" body2="link5"/>
    <exclude body1="link4" body2="link6"/>
    <exclude body1="link4" body2="ee"/>
    <exclude body1="link4" body2="finger_l"/>
    <exclude body1="link4" body2="finger_r"/>
    <exclude body1="link5" body2="link6"/>
    <exclude body1="link5" body2="ee"/>
    <exclude body1="link5" body2="finger_l"/>
    <exclude body1="link5" body2="finger_r"/>
    <exclude body1="link6" body2="ee"/>
    <exclude body1="link6" body2="finger_l"/>
    <exclude body1="link6" body2="finger_r"/>
    <exclude body1="ee" body2="finger_l"/>
    <exclude body1="ee" body2="finger_r"/>
    <exclude body1="finger_l" body2="finger_r"/>
  </contact>

  <equality>
    <joint name="jaw_coupling" joint1="finger_r" joint2="finger_l" polycoef="0 1 0 0 0"/>
  </equality>

  <actuator>
    <!-- Joint torques/forces computed by the simulated drivers (world.cc). -->
    <motor name="arm_j1" joint="arm_j1" ctrllimited="true" ctrlrange="-150 150"/>
    <motor name="theta4" joint="theta4" ctrllimited="true" ctrlrange="-150 150"/>
    <motor name="theta5" joint="theta5" ctrllimited="true" ctrlrange="-60 60"/>
    <motor name="theta6" joint="theta6" ctrllimited="true" ctrlrange="-60 60"/>
    <motor name="finger" joint="finger_l" ctrllimited="true" ctrlrange="-400 400"/>
  </actuator>
</mujoco>
