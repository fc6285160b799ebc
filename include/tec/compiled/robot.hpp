#pragma once
/// \file
/// tec::compiled's instantiations for <tec/robot/>: forward kinematics and the Jacobians of a
/// serial chain with 6, 7 and a run-time number of joints, for q of the chain's own vector
/// type (see <tec/compiled/compiled.hpp>).

#include <tec/robot/serial_chain.hpp>

#define TEC_COMPILED_ROBOT_DOF(PREFIX, S, N)                                                                    \
  PREFIX template void tec::robot::forward_kinematics<S, N, Eigen::Matrix<S, N, 1>>(                           \
      const ::tec::robot::SerialChain<S, N>&, ::tec::robot::ChainData<S, N>&,                                  \
      const Eigen::MatrixBase<Eigen::Matrix<S, N, 1>>&) noexcept;                                               \
  PREFIX template void tec::robot::compute_jacobians<S, N>(const ::tec::robot::SerialChain<S, N>&,             \
                                                           ::tec::robot::ChainData<S, N>&) noexcept;           \
  PREFIX template void tec::robot::update_kinematics<S, N, Eigen::Matrix<S, N, 1>>(                            \
      const ::tec::robot::SerialChain<S, N>&, ::tec::robot::ChainData<S, N>&,                                  \
      const Eigen::MatrixBase<Eigen::Matrix<S, N, 1>>&) noexcept;

#define TEC_COMPILED_ROBOT(PREFIX, S)     \
  TEC_COMPILED_ROBOT_DOF(PREFIX, S, 6)    \
  TEC_COMPILED_ROBOT_DOF(PREFIX, S, 7)    \
  TEC_COMPILED_ROBOT_DOF(PREFIX, S, Eigen::Dynamic)

#if defined(TEC_COMPILED)
TEC_COMPILED_ROBOT(extern, double)
TEC_COMPILED_ROBOT(extern, float)
#endif
