// tec::compiled: the explicit instantiations of <tec/compiled/cloud.hpp> for float.
#include <tec/compiled/cloud.hpp>

TEC_COMPILED_CLOUD(, float)
