#pragma once
/// \file
/// The compiled part of tec (target `tec::compiled`, docs/build-time.md): explicit
/// instantiations for double and float of the templates that dominate a user's build
/// (the Laplacian, the eigenbasis, PLY reading and voxel filtering, the CGA fits and the
/// explorer's tangent fit and gradient). Linking `tec::compiled` defines `TEC_COMPILED`; the
/// module headers (<tec/cloud/cloud.hpp>, <tec/spectral/spectral.hpp>, <tec/cga/cga.hpp>,
/// <tec/ergodic/ergodic.hpp>, <tec/tec.hpp>) then declare these specialisations
/// `extern template`, so a user's translation unit neither instantiates nor optimises them:
/// it calls the library's copies. The code is the same either way (same headers, same
/// templates); without `TEC_COMPILED` tec stays header-only.
///
/// Each module's list is one macro, `TEC_COMPILED_<MODULE>(PREFIX, Scalar)`, expanded with
/// `extern` here and with an empty prefix in src/ (the definitions), so the declarations and
/// the library can never disagree.
///
/// Only free function templates are listed: for the members of a class template (defined in
/// the class, hence inline) GCC and clang instantiate the body at -O1 and above even when the
/// class is declared extern, to be able to inline it, so an extern class saves nothing there.

#include <tec/compiled/cga.hpp>
#include <tec/compiled/cloud.hpp>
#include <tec/compiled/ergodic.hpp>
#include <tec/compiled/spectral.hpp>
