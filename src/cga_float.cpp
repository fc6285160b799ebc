// tec::compiled: the explicit instantiations of <tec/compiled/cga.hpp> for float.
#include <tec/compiled/cga.hpp>

TEC_COMPILED_CGA(, float)
