// tec::compiled: the explicit instantiations of <tec/compiled/robot.hpp> and
// <tec/compiled/control.hpp> for double.
#include <tec/compiled/control.hpp>

TEC_COMPILED_ROBOT(, double)
TEC_COMPILED_CONTROL(, double)
