// tec::compiled: the explicit instantiations of <tec/compiled/spectral.hpp> for double.
#include <tec/compiled/spectral.hpp>

TEC_COMPILED_SPECTRAL(, double)
