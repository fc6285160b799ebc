#pragma once
/// \file
/// Umbrella header of tec/spectral (§IV-A geometry-intrinsic basis): the robust point-cloud
/// and mesh Laplacian, the eigenbasis and the heat integrators.

#include <tec/spectral/laplacian.hpp>
#include <tec/spectral/checks.hpp>
#include <tec/spectral/concepts.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
#include <tec/spectral/subspace_eigenbasis.hpp>

// With tec::compiled linked (TEC_COMPILED), this module's heavy templates come from the library.
#if defined(TEC_COMPILED)
#include <tec/compiled/spectral.hpp>
#endif
