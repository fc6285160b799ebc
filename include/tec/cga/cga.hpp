#pragma once
/// \file
/// Umbrella header of tec/cga (§III-B conformal geometric algebra): typed multivectors,
/// primitives, motors with exp/log, twists and wrenches, the motor between two lines, and
/// the sphere/plane fit with projections for the tangent space. Guide: docs/cga.md.

#include <tec/cga/multivector.hpp>
#include <tec/cga/primitives.hpp>
#include <tec/cga/twist.hpp>
#include <tec/cga/motor.hpp>
#include <tec/cga/motor_between_lines.hpp>
#include <tec/cga/fit.hpp>
#include <tec/cga/tangent_space.hpp>

// With tec::compiled linked (TEC_COMPILED), this module's heavy templates come from the library.
#if defined(TEC_COMPILED)
#include <tec/compiled/cga.hpp>
#endif
