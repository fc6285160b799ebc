// tec::compiled: the explicit instantiations of <tec/compiled/cga.hpp> for double.
#include <tec/compiled/cga.hpp>

TEC_COMPILED_CGA(, double)
