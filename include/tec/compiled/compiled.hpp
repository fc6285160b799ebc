#pragma once
/// \file
/// The compiled part of tec (target `tec::compiled`, docs/build-time.md): explicit
/// instantiations for double and float of the templates that dominate a user's build
/// (the Laplacian, the eigenbasis, the heat integrator, PLY reading, voxel filtering and
/// the kd-tree, the CGA fits, the explorer and its fits, the chains' kinematics and the
/// impedance law for 6, 7 and Dynamic joints). Linking `tec::compiled` defines `TEC_COMPILED`; the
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
/// Class templates are listed as `extern template class`: their heavy members (constructors,
/// ticks, queries) are defined below their class, not in it, because GCC and clang
/// instantiate a member defined in the class (inline) at -O1 and above even when the class
/// is declared extern, to be able to inline it; a member defined outside is taken from the
/// library. Small accessors stay in the class and inline.

#include <tec/compiled/cga.hpp>
#include <tec/compiled/cloud.hpp>
#include <tec/compiled/control.hpp>
#include <tec/compiled/ergodic.hpp>
#include <tec/compiled/robot.hpp>
#include <tec/compiled/spectral.hpp>
