#pragma once
/// \file
/// The closed loop (Fig. 3, §V-A): surface acquisition and re-measurement, the pre-processed
/// surface model, and the cleaning state machine that runs as a hw::run() law.
#include <tec/pipeline/acquisition.hpp>
#include <tec/pipeline/cleaning.hpp>
#include <tec/pipeline/surface_model.hpp>
