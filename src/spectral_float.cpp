// tec::compiled: the explicit instantiations of <tec/compiled/spectral.hpp> for float.
#include <tec/compiled/spectral.hpp>

TEC_COMPILED_SPECTRAL(, float)
