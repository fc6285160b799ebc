#pragma once
/// \file
/// Umbrella header of tec/spectral (§IV-A geometry-intrinsic basis): the robust point-cloud
/// and mesh Laplacian, the eigenbasis and the heat integrators.

#include <tec/spectral/laplacian.hpp>
#include <tec/spectral/checks.hpp>
#include <tec/spectral/concepts.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
