#pragma once
/// \file
/// Surface exploration (paper §III-A, §IV-A): footprints, coverage, the normalised source and
/// its incremental spectral coefficients, the agent's tangent space, the potential's
/// gradient, agents, the metric, the Explorer composing them, and the receding oracle tour
/// that may steer it (OracleTour).

#include <tec/ergodic/agent.hpp>
#include <tec/ergodic/concepts.hpp>
#include <tec/ergodic/coverage.hpp>
#include <tec/ergodic/explorer.hpp>
#include <tec/ergodic/footprint.hpp>
#include <tec/ergodic/gradient.hpp>
#include <tec/ergodic/metric.hpp>
#include <tec/ergodic/oracle_tour.hpp>
#include <tec/ergodic/source.hpp>
#include <tec/ergodic/tangent.hpp>

// With tec::compiled linked (TEC_COMPILED), this module's heavy templates come from the library.
#if defined(TEC_COMPILED)
#include <tec/compiled/ergodic.hpp>
#endif
