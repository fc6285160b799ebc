#pragma once
/// \file
/// The MuJoCo simulator module (opt-in: link `tec::sim`, i.e. MuJoCo; `tec/tec.hpp` does not
/// include it, so tec::tec stays free of MuJoCo):
/// - mujoco_model.hpp: `MujocoModel` (RAII mjModel + mjData), the scene's names, scene paths
/// - scene.hpp: `Scene` (the shipped Panda + table + plate/bowl/cup as collision primitives
///   matching cloud/shapes.hpp, movable), `collision_deviation`
/// - mujoco_robot.hpp: `MujocoRobot` (hw::ReadWriteRobot, 1 kHz torque control with
///   libfranka-like gravity semantics), `MujocoWrenchSensor` (hw::WrenchSensor)
/// - camera.hpp: the simulated RGB-D camera (ray casting)
/// - dirt.hpp: dirt on the object's surface removed by the pad
/// - world.hpp: everything wired together for the cleaning loop
/// - reach.hpp: `check_reach`, IK and tool collisions over a target before the arm moves

#include <tec/sim/camera.hpp>
#include <tec/sim/dirt.hpp>
#include <tec/sim/mujoco_model.hpp>
#include <tec/sim/mujoco_robot.hpp>
#include <tec/sim/reach.hpp>
#include <tec/sim/scene.hpp>
#include <tec/sim/world.hpp>
