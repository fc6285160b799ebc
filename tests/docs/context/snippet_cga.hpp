#pragma once
// What docs/cga.md's blocks assume: an end-effector pose, a target line, a cloud with the
// kNN indices around an agent.
#include <tec/tec.hpp>

#include <vector>

inline Eigen::Isometry3d world_T_ee = Eigen::Isometry3d::Identity();
inline tec::cga::Lined target_line;
inline tec::PointCloudd cloud;
inline std::vector<tec::Index> knn_indices;
inline Eigen::Vector3d agent = Eigen::Vector3d::Zero();
inline Eigen::Vector3d previous_normal = Eigen::Vector3d::UnitZ();
