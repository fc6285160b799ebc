#pragma once
// What docs/adapters.md's F/T sensor block assumes: the sensor's mounting, a raw sample from
// the driver with its clocks, the arm's chain, data, law and target line.
#include <tec/tec.hpp>

inline Eigen::Isometry3d sensor_T_tool = Eigen::Isometry3d::Identity();
inline Eigen::Matrix<double, 6, 1> raw = Eigen::Matrix<double, 6, 1>::Zero();
inline double sensor_seconds = 0, robot_clock_now = 0;
inline bool driver_error = false;
inline const auto chain = tec::robot::panda<double>();
inline tec::robot::ChainData<double, 7> data(chain);
inline tec::control::LineImpedanceController<double, 7> ctrl(chain);
inline tec::cga::Lined line;
