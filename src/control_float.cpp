// tec::compiled: the explicit instantiations of <tec/compiled/robot.hpp> and
// <tec/compiled/control.hpp> for float.
#include <tec/compiled/control.hpp>

TEC_COMPILED_ROBOT(, float)
TEC_COMPILED_CONTROL(, float)
