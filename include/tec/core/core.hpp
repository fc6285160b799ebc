#pragma once
/// \file
/// Umbrella header of tec/core: version, errors, small types.

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/core/version.hpp>
