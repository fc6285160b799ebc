#pragma once
/// \file
/// Umbrella header of tec/cloud (§V-A1 surface acquisition).

#include <tec/cloud/checks.hpp>
#include <tec/cloud/filters.hpp>
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/mask.hpp>
#include <tec/cloud/ply.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/cloud/shapes.hpp>
#include <tec/cloud/surface_normal.hpp>
#include <tec/cloud/target.hpp>
#include <tec/cloud/target_deconvolution.hpp>
#include <tec/cloud/triangle_mesh.hpp>

// With tec::compiled linked (TEC_COMPILED), this module's heavy templates come from the library.
#if defined(TEC_COMPILED)
#include <tec/compiled/cloud.hpp>
#endif
