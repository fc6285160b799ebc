#pragma once
/// \file
/// Everything in tec, except tec/sim (which needs MuJoCo).

#include <tec/core/core.hpp>
#include <tec/cloud/cloud.hpp>
#include <tec/spectral/spectral.hpp>
#include <tec/cga/cga.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/robot/robot.hpp>
#include <tec/control/control.hpp>
#include <tec/hw/hw.hpp>
#include <tec/pipeline/pipeline.hpp>
#include <tec/io/io.hpp>
