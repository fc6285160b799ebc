// tec::compiled: the explicit instantiations of <tec/compiled/ergodic.hpp> for double.
#include <tec/compiled/ergodic.hpp>

TEC_COMPILED_ERGODIC(, double)
