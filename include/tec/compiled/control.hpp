#pragma once
/// \file
/// tec::compiled's instantiations for <tec/control/>: the line-tracking impedance law
/// (`LineImpedanceController`, its constructor and its tick) for 6, 7 and a run-time number
/// of joints (see <tec/compiled/compiled.hpp>).

#include <tec/compiled/robot.hpp>
#include <tec/control/impedance.hpp>

#define TEC_COMPILED_CONTROL(PREFIX, S)                                   \
  PREFIX template class tec::control::LineImpedanceController<S, 6>;      \
  PREFIX template class tec::control::LineImpedanceController<S, 7>;      \
  PREFIX template class tec::control::LineImpedanceController<S, Eigen::Dynamic>;

#if defined(TEC_COMPILED)
TEC_COMPILED_CONTROL(extern, double)
TEC_COMPILED_CONTROL(extern, float)
#endif
