<!--
  tec: a Franka Emika Panda built from primitives, with a 6-axis F/T sensor on the flange and
  a compliant sponge, standing on a table (MuJoCo 2.2.2 MJCF; also loads with later 2.x/3.x).

  Frames. World = robot base; the table top is the plane z = 0 in front of the robot.
  Body "linkN" (N = 1..7) is the modified-DH (Craig) link frame N of tec::robot::panda_dh():
  its pose in the parent is Rx(alpha_{N-1}) Tx(a_{N-1}) Tz(d_N), joint "jointN" turns about
  its z axis. The flange is 0.107 m along link7's z (site "flange"). Inertias: Gaz et al. 2019
  (links 1..7 in the DH frames, fullinertia = ixx iyy izz ixy ixz iyz), the same numbers as
  tec::robot::panda_inertias(). Joint ranges and the motor ctrlranges are libfranka's
  q_min/q_max and tau_max (tec::robot::panda_limits()).

  Tool (body "ft_sensor", fixed on the flange, no rotation):
    site "ft_site"      the sensor frame (= flange frame); sensors "ft_force", "ft_torque"
                        measure the wrench between link7 and the tool sub-tree there.
    body "tool_mount"   at the sensor face, 0.03 m along the flange z; holds everything below.
                        Straight here; tec::sim::SceneOptions::tool_mount_angle turns it about
                        the flange y axis (an angled holder, for bowls: docs/closed-loop.md).
    site "tool_site"    the tool point: the pad's contact face centre with the sponge at rest,
                        0.100 m along the flange z (straight mount). tec's flange_M_tool is
                        read from here.
    site "wrist_camera" the camera beside the sponge (like the paper's RealSense):
                        +z = viewing direction (parallel to the tool axis), +x image right,
                        +y image down.
    body "sponge"       slide joint "sponge" along the tool axis: a Hookean sponge, k = 2000
                        N/m, d = 10 Ns/m, 20 mm travel (qpos < 0: compressed).
    geom "pad"          sphere, radius 15 mm: the sponge, the only geom that should touch.
    site "pad_site"     the pad's contact face centre (moves with the sponge).

  Collision filter: robot and tool geoms have contype = conaffinity = 0 except the pad
  (contype 0, conaffinity 2); environment geoms (table, objects) have contype 2,
  conaffinity 0: only pad-environment pairs collide. SceneOptions::tool_collides turns on,
  after loading, the tool's rigid parts near the surface, geoms "ft_housing",
  "sponge_holder", "camera_body" and link7's "link7_flange" (conaffinity 2): a contact of
  any of them with an object is a collision the run must report (tec::sim::CleaningWorld
  counts them).
  Geom groups: 0 environment, 1 robot links, 2 tool.
-->
<mujoco model="tec_panda_sponge">
  <compiler angle="radian" autolimits="true" inertiafromgeom="auto"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>
  <size nconmax="200" njmax="600"/>

  <default>
    <joint armature="0.1" damping="0.5" limited="true"/>
    <geom contype="0" conaffinity="0" group="1" rgba="0.92 0.92 0.95 1"/>
    <motor ctrllimited="true" gear="1"/>
    <default class="environment">
      <geom contype="2" conaffinity="0" group="0" condim="3" friction="0.4 0.005 0.0001"
            solref="0.005 1" solimp="0.9 0.95 0.001" rgba="0.8 0.8 0.78 1"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0.4 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="table" class="environment" type="box" size="0.6 0.6 0.025" pos="0.45 0 -0.025"
          rgba="0.55 0.45 0.35 1"/>

    <body name="link0" pos="0 0 0">
      <geom type="cylinder" size="0.07 0.07" pos="0 0 0.07"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
                  fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom type="capsule" size="0.06" fromto="0 0 -0.19 0 0 0.05"/>
        <body name="link2" pos="0 0 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom type="capsule" size="0.06" fromto="0 0 -0.06 0 0 0.06"/>
          <geom type="capsule" size="0.055" fromto="0 0 0 0 -0.2 0"/>
          <body name="link3" pos="0 -0.316 0" quat="0.7071067811865476 0.7071067811865476 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom type="capsule" size="0.055" fromto="0 0 -0.12 0 0 0"/>
            <geom type="capsule" size="0.05" fromto="0 0 0 0.0825 0 0"/>
            <body name="link4" pos="0.0825 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom type="capsule" size="0.055" fromto="0 0 -0.05 0 0 0.05"/>
              <geom type="capsule" size="0.05" fromto="0 0 0 -0.0825 0.12 0"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom type="capsule" size="0.05" fromto="0 0 -0.26 0 0 0"/>
                <geom type="capsule" size="0.035" fromto="0 0.08 -0.22 0 0.08 -0.05"/>
                <body name="link6" pos="0 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom type="capsule" size="0.05" fromto="0 0 -0.05 0 0 0.03"/>
                  <geom type="capsule" size="0.045" fromto="0 0 0 0.088 0 0"/>
                  <body name="link7" pos="0.088 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                              fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" range="-2.8973 2.8973"/>
                    <geom name="link7_flange" type="cylinder" size="0.045 0.04" pos="0 0 0.06"/>
                    <site name="flange" pos="0 0 0.107" size="0.005"/>

                    <!-- F/T sensor + camera mount + sponge; sensor frame = flange frame -->
                    <body name="ft_sensor" pos="0 0 0.107">
                      <inertial mass="0.25" pos="0.01 0 0.02" diaginertia="0.0003 0.0003 0.0002"/>
                      <site name="ft_site" pos="0 0 0" size="0.004"/>
                      <geom name="ft_housing" type="cylinder" size="0.035 0.015" pos="0 0 0.015" group="2"
                            rgba="0.2 0.2 0.22 1"/>
                      <!-- The tool mount at the sensor face: straight in this file; SceneOptions::
                           tool_mount_angle turns it about the flange y axis after loading. Its
                           geoms are visual only and its mass is a token 1 mg (MuJoCo wants a
                           mass on a body with children): the tool's mass stays on ft_sensor and
                           sponge whatever the angle. -->
                      <body name="tool_mount" pos="0 0 0.03">
                        <inertial mass="1e-6" pos="0 0 0" diaginertia="1e-12 1e-12 1e-12"/>
                        <geom name="sponge_holder" type="cylinder" size="0.012 0.02" pos="0 0 0.02" group="2"
                              rgba="0.3 0.3 0.3 1"/>
                        <geom name="camera_body" type="box" size="0.0125 0.05 0.0115" pos="0.055 0 0.015"
                              group="2" rgba="0.1 0.1 0.1 1"/>
                        <site name="wrist_camera" pos="0.055 0 0.0265" size="0.004"/>
                        <site name="tool_site" pos="0 0 0.07" size="0.004"/>
                        <body name="sponge" pos="0 0 0.04">
                          <inertial mass="0.03" pos="0 0 0.015" diaginertia="3e-6 3e-6 3e-6"/>
                          <joint name="sponge" type="slide" axis="0 0 1" range="-0.02 0.005"
                                 stiffness="2000" springref="0" damping="10" armature="0.001"/>
                          <geom name="pad" type="sphere" size="0.015" pos="0 0 0.015" group="2"
                                contype="0" conaffinity="2" condim="3" friction="0.4 0.005 0.0001"
                                solref="0.005 1" solimp="0.9 0.95 0.001" rgba="0.95 0.8 0.2 1"/>
                          <site name="pad_site" pos="0 0 0.03" size="0.003"/>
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
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" joint="joint1" ctrlrange="-87 87"/>
    <motor name="motor2" joint="joint2" ctrlrange="-87 87"/>
    <motor name="motor3" joint="joint3" ctrlrange="-87 87"/>
    <motor name="motor4" joint="joint4" ctrlrange="-87 87"/>
    <motor name="motor5" joint="joint5" ctrlrange="-12 12"/>
    <motor name="motor6" joint="joint6" ctrlrange="-12 12"/>
    <motor name="motor7" joint="joint7" ctrlrange="-12 12"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_site"/>
    <torque name="ft_torque" site="ft_site"/>
  </sensor>

  <keyframe>
    <!-- tec::robot::panda_ready_pose(): tool pointing down in front of the robot -->
    <key name="home" qpos="0 -0.7853981633974483 0 -2.356194490192345 0 1.5707963267948966 0.7853981633974483 0"/>
  </keyframe>
</mujoco>
