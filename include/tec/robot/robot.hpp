#pragma once
/// \file
/// Umbrella header of tec/robot (§III-B, Eqs. 14-16, 42-45): serial chains built from screw
/// axes or DH tables, forward kinematics with motors, space and tool-frame Jacobians, link
/// inertias and the joint-space inertia, the Panda, the FR3, a UR5 and a planar arm. Guide:
/// docs/adapters.md (robot side).

#include <tec/robot/serial_chain.hpp>
#include <tec/robot/inertia.hpp>
#include <tec/robot/panda.hpp>
#include <tec/robot/fr3.hpp>
#include <tec/robot/models.hpp>
#include <tec/robot/inverse_kinematics.hpp>

// With tec::compiled linked (TEC_COMPILED), this module's heavy templates come from the library.
#if defined(TEC_COMPILED)
#include <tec/compiled/robot.hpp>
#endif
