#pragma once
/// \file
/// Umbrella header of tec/io: writing what a run did for people to look at (view.hpp: one
/// self-contained HTML page with a WebGL viewer). Depends on the standard library and
/// tec/core only.

#include <tec/io/view.hpp>
