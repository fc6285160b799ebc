#pragma once
// What docs/viewer.md's block assumes: a cloud's positions, its target, the heat recorded every
// 10 ticks (frames × points) and an agent's path (x, y, z per tick).
#include <tec/tec.hpp>

#include <vector>

inline Eigen::Matrix3Xd X = Eigen::Matrix3Xd::Zero(3, 4);
inline std::vector<double> target(4, 0.0);
inline std::vector<double> u_every_10_ticks(4 * 51, 0.0);
inline std::vector<double> xyz_per_tick(3 * 500, 0.0);
