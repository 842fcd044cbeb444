<!--
  KR 500-class arm on a floor-mounted linear axis, carrying a seat cell with a 100 kg pilot.
  One source of truth for MuJoCo and Pinocchio (pinocchio.buildModelFromMJCF). Provenance of every
  number: robot/README.md. Speed, acceleration and torque limits and the A2 counterbalance are NOT
  here; they live in robot/limits.toml and app/robot.py writes the torque limits into the actuators.

  Frames: W z up, x along the linear axis. Every body frame is parallel to W at q = 0 (the arm
  stretched horizontally along +x), so link inertias are given in W-aligned axes (fullinertia:
  ixx iyy izz ixy ixz iyz). Joint senses follow KUKA: A1 and A4/A6 turn about -z / -x.
  Geometry is visual only (contype = conaffinity = 0, contacts disabled): the plant stays fast.
-->
<mujoco model="kr500_cell">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.80665">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" group="1"/>
    <joint damping="0" frictionloss="0" limited="true"/>
  </default>

  <visual>
    <global offwidth="1280" offheight="960"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.34 0.36" rgb2="0.26 0.28 0.30"
      width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="kuka" rgba="0.96 0.45 0.05 1"/>
    <material name="dark" rgba="0.18 0.18 0.20 1"/>
    <material name="steel" rgba="0.62 0.64 0.68 1"/>
    <material name="seat" rgba="0.10 0.12 0.35 1"/>
    <material name="pilot" rgba="0.20 0.45 0.25 1"/>
    <material name="skin" rgba="0.93 0.76 0.62 1"/>
  </asset>

  <worldbody>
    <light pos="0 -4 8" dir="0.2 0.5 -1" diffuse="0.8 0.8 0.8"/>
    <light pos="4 4 6" dir="-0.3 -0.4 -1" diffuse="0.4 0.4 0.4"/>
    <geom name="floor" type="plane" size="8 5 0.1" material="floor"/>
    <!-- linear axis rail: 10 m of track, travel +-4.5 m (limits in the joint range below) -->
    <geom name="rail_bed" type="box" pos="0 0 0.15" size="5.4 0.6 0.15" material="dark"/>
    <geom name="rail_left" type="box" pos="0 0.45 0.33" size="5.4 0.05 0.03" material="steel"/>
    <geom name="rail_right" type="box" pos="0 -0.45 0.33" size="5.4 0.05 0.03" material="steel"/>

    <!-- q[0]: carriage on the linear axis; robot base plane at z = 0.6 m -->
    <body name="carriage" pos="0 0 0.6">
      <joint name="linear_axis" type="slide" axis="1 0 0" range="-4.5 4.5" armature="200"/>
      <inertial pos="0 0 -0.12" mass="800" diaginertia="80 110 170"/>
      <geom type="box" pos="0 0 -0.12" size="0.75 0.7 0.12" material="dark"/>

      <!-- KR 500 R2800-2 base frame (link "base_link"), welded to the carriage -->
      <body name="kr_base" pos="0 0 0">
        <inertial pos="-0.0296669 0.000758154 0.224174" mass="315.2"
          fullinertia="21.6373 21.9925 29.1405 -0.0145915 -0.848138 -0.0320317"/>
        <geom type="cylinder" pos="0 0 0.18" size="0.45 0.18" material="kuka"/>

        <body name="link1" pos="0 0 0.3646">
          <joint name="a1" axis="0 0 -1" range="-3.2288591125 3.2288591125" armature="150"/>
          <inertial pos="0.136871 -0.0185059 0.33114" mass="587.48"
            fullinertia="29.5812 85.0751 81.8985 -7.08164 -7.47951 1.15288"/>
          <geom type="cylinder" pos="0 0 0.08" size="0.42 0.08" material="kuka"/>
          <geom type="box" pos="0.25 0 0.30" size="0.35 0.33 0.22" material="kuka"/>

          <body name="link2" pos="0.5 0 0.4354">
            <joint name="a2" axis="0 1 0" range="-1.745329252 -0.3490658504" armature="150"/>
            <inertial pos="0.56484 -0.238411 0.017862" mass="318.2"
              fullinertia="9.50395 95.8155 92.9777 6.73151 2.37277 0.410532"/>
            <geom type="cylinder" pos="0 -0.24 0" euler="1.5707963 0 0" size="0.26 0.09"
              material="kuka"/>
            <geom type="capsule" fromto="0 -0.24 0 1.25 -0.24 0" size="0.17" material="kuka"/>
            <geom type="cylinder" pos="1.25 -0.2 0" euler="1.5707963 0 0" size="0.22 0.08"
              material="kuka"/>

            <body name="link3" pos="1.25 0 0">
              <joint name="a3" axis="0 1 0" range="0.5235987756 2.617993878" armature="100"/>
              <inertial pos="0.1095 -0.0581702 0.082152" mass="287.76"
                fullinertia="7.50807 27.4289 26.9959 -1.5542 -1.21225 -1.28925"/>
              <geom type="box" pos="0.05 0 0.08" size="0.30 0.22 0.18" material="kuka"/>
              <geom type="capsule" fromto="0.2 0 0.15 0.72 0 0.15" size="0.15" material="kuka"/>

              <body name="link4" pos="0.7217 0 0.15">
                <joint name="a4" axis="-1 0 0" range="-2.094395102 2.094395102" armature="30"/>
                <inertial pos="0.18393 0.0412027 0" mass="91.737"
                  fullinertia="0.739762 2.29461 2.5234 -0.50844 -1.57878e-06 2.31062e-05"/>
                <geom type="capsule" fromto="0 0 0 0.22 0 0" size="0.13" material="kuka"/>
                <geom type="box" pos="0.27 0.1 0" size="0.07 0.04 0.11" material="kuka"/>
                <geom type="box" pos="0.27 -0.1 0" size="0.07 0.04 0.11" material="kuka"/>

                <body name="link5" pos="0.3178 0 0">
                  <joint name="a5" axis="0 1 0" range="-1.832595715 0.7853981634" armature="30"/>
                  <inertial pos="0.06857 0.0233447 -7e-06" mass="46.6909"
                    fullinertia="0.756953 0.721959 0.966022 0.104735 -0.000899091 1.48732e-05"/>
                  <geom type="cylinder" euler="1.5707963 0 0" size="0.1 0.06" material="kuka"/>
                  <geom type="capsule" fromto="0 0 0 0.18 0 0" size="0.09" material="kuka"/>

                  <body name="link6" pos="0.2052 0 0">
                    <joint name="a6" axis="-1 0 0" range="-6.108652375 6.108652375" armature="15"/>
                    <inertial pos="0.02362 -7.16762e-05 5e-06" mass="23.3927"
                      fullinertia="0.132839 0.101105 0.101067 6.52606e-05 -1.682e-06 1.69621e-07"/>
                    <geom type="cylinder" pos="0.04 0 0" euler="0 1.5707963 0" size="0.125 0.04"
                      material="dark"/>

                    <!-- payload: cell structure, seat and pilot; origin at the flange centre,
                         x along the A6 axis (forward), z up at home; the head sits on the A6 axis -->
                    <site name="flange" pos="0.0808 0 0" size="0.02" rgba="1 1 1 0.5"/>
                    <site name="head" pos="0.4008 0 0" size="0.03" rgba="1 0 0 1"/>

                    <body name="cell_structure" pos="0.0808 0 0">
                        <inertial pos="0.341389 0 -0.569028" mass="180"
                          fullinertia="50.3102 72.1013 34.3527 0 12.812 0"/>
                        <geom name="adapter" type="box" pos="0.06 0 -0.1" size="0.06 0.25 0.25"
                          material="steel"/>
                        <geom name="spine" type="box" pos="0.08 0 -0.65" size="0.05 0.1 0.55"
                          material="steel"/>
                        <geom name="floor_pan" type="box" pos="0.6 0 -1.22" size="0.55 0.38 0.03"
                          material="steel"/>
                        <geom name="panel" type="box" pos="1.05 0 -0.35" size="0.05 0.3 0.2"
                          material="dark"/>
                        <geom name="panel_strut" type="capsule" fromto="1.05 0 -0.55 1.05 0 -1.2"
                          size="0.03" material="steel"/>
                        <geom name="hoop_left" type="capsule" fromto="0.1 0.38 -1.2 0.1 0.38 0.25"
                          size="0.025" material="steel"/>
                        <geom name="hoop_right" type="capsule"
                          fromto="0.1 -0.38 -1.2 0.1 -0.38 0.25" size="0.025" material="steel"/>
                        <geom name="hoop_top" type="capsule" fromto="0.1 0.38 0.25 0.1 -0.38 0.25"
                          size="0.025" material="steel"/>
                      </body>
                    <body name="seat" pos="0.0808 0 0">
                        <inertial pos="0.332857 0 -0.585714" mass="35"
                          fullinertia="4.68002 5.59124 2.36955 0 1.79143 0"/>
                        <geom name="seat_back" type="box" pos="0.17 0 -0.35" size="0.04 0.25 0.45"
                          material="seat"/>
                        <geom name="seat_pan" type="box" pos="0.55 0 -0.9" size="0.28 0.25 0.04"
                          material="seat"/>
                      </body>
                    <body name="pilot" pos="0.0808 0 0">
                        <inertial pos="0.4759 0 -0.577" mass="100"
                          fullinertia="10.4076 13.8902 5.61423 0 4.84577 0"/>
                        <geom name="pilot_head" type="sphere" pos="0.3 0 0.02" size="0.11"
                          material="skin"/>
                        <geom name="pilot_torso" type="box" pos="0.33 0 -0.42" size="0.12 0.2 0.3"
                          material="pilot"/>
                        <geom name="pilot_thighs" type="box" pos="0.58 0 -0.78"
                          size="0.25 0.17 0.08" material="pilot"/>
                        <geom name="pilot_shins" type="box" pos="0.85 0 -1.0" size="0.07 0.15 0.2"
                          material="pilot"/>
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

  <!-- home pose = q_ref of eq. 33: A2 = -60 deg, A3 = +90 deg (forearm 30 deg down),
       A5 = -30 deg (flange axis level), cell upright, pilot facing +x of W -->
  <keyframe>
    <key name="home" qpos="0 0 -1.0471975511965976 1.5707963267948966 0 -0.5235987755982988 0"/>
  </keyframe>

  <actuator>
    <motor name="linear_axis" joint="linear_axis"/>
    <motor name="a1" joint="a1"/>
    <motor name="a2" joint="a2"/>
    <motor name="a3" joint="a3"/>
    <motor name="a4" joint="a4"/>
    <motor name="a5" joint="a5"/>
    <motor name="a6" joint="a6"/>
  </actuator>

  <sensor>
    <accelerometer name="head_accel" site="head"/>
    <gyro name="head_gyro" site="head"/>
    <framepos name="head_pos" objtype="site" objname="head"/>
    <framequat name="head_quat" objtype="site" objname="head"/>
  </sensor>
</mujoco>
