#pragma once
/// \file
/// Umbrella header of tec/control (§IV-B): line tracking (Eqs. 35-38), the wrench PID
/// (Eqs. 39-41), the task-space impedance law with null-space posture (Eqs. 46-47) and the
/// safety limits of a control tick. Guide: docs/adapters.md.

#include <tec/control/line_tracking.hpp>
#include <tec/control/wrench_pid.hpp>
#include <tec/control/safety.hpp>
#include <tec/control/impedance.hpp>
#include <tec/control/joint_impedance.hpp>

// With tec::compiled linked (TEC_COMPILED), this module's heavy templates come from the library.
#if defined(TEC_COMPILED)
#include <tec/compiled/control.hpp>
#endif
