#pragma once
/// \file
/// Rigid-body inertias of links and the joint-space inertia matrix of a serial chain,
/// M(q) = Σ_i m_i J_{c,i}ᵀ J_{c,i} + J_{ω,i}ᵀ R_i I_i R_iᵀ J_{ω,i}, with J_{c,i} the linear
/// Jacobian of link i's centre of mass and J_{ω,i} its angular Jacobian (both from the
/// chain's world Jacobian, columns j ≤ i). Used by the reference robot of tests, by the
/// null-space term's dynamically consistent variant, and by anyone wanting a plausible
/// mass model of the Panda (Gaz et al. 2019 parameters in panda.hpp).
///
/// Conventions: the CoM and inertia of link i are expressed in its link frame
/// (`ChainData::world_M_link[i]`; the DH frames for DH chains), inertia about the CoM.
/// Precondition: forward_kinematics and compute_jacobians have been called on `data`.
/// Complexity: O(N²) per call; no allocation when `out` is preallocated (N×N).
///
/// \code
/// Eigen::Matrix<double, 7, 7> m;
/// tec::robot::joint_space_inertia(chain, data, tec::robot::panda_inertias<double>(), m);
/// \endcode

#include <tec/robot/serial_chain.hpp>

#include <Eigen/Core>

#include <vector>

namespace tec::robot {

/// Mass (kg), centre of mass (m, link frame), inertia about the CoM (kg m², link frame axes).
template <RealScalar Scalar>
struct LinkInertia {
  Scalar mass{0};
  Vector3<Scalar> com = Vector3<Scalar>::Zero();
  Eigen::Matrix<Scalar, 3, 3> inertia = Eigen::Matrix<Scalar, 3, 3>::Zero();
  /// From ixx iyy izz ixy ixz iyz (the order of URDFs and the robot note).
  static LinkInertia from_components(Scalar m, const Vector3<Scalar>& c, Scalar ixx, Scalar iyy, Scalar izz, Scalar ixy, Scalar ixz, Scalar iyz) {
    LinkInertia l;
    l.mass = m;
    l.com = c;
    l.inertia << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
    return l;
  }
};

/// Joint-space inertia M(q) (see the file docs); `links[i]` belongs to link i, an optional extra
/// entry links[N] is a load rigidly attached to the flange frame (e.g. the hand or sensor).
template <RealScalar Scalar, int Dof, class Derived>
void joint_space_inertia(const SerialChain<Scalar, Dof>& chain, const ChainData<Scalar, Dof>& data,
                         const std::vector<LinkInertia<Scalar>>& links, Eigen::MatrixBase<Derived>& out) noexcept {
  const Index n = chain.dof();
  out.setZero();
  const Index nl = static_cast<Index>(links.size()) < n + 1 ? static_cast<Index>(links.size()) : n + 1;
  for (Index i = 0; i < nl; ++i) {
    const auto& l = links[static_cast<std::size_t>(i)];
    const auto& frame = i < n ? data.world_M_link[static_cast<std::size_t>(i)] : data.world_M_flange;
    const Eigen::Matrix<Scalar, 3, 3> r = frame.rotation_matrix();
    const Vector3<Scalar> c = frame.translation() + r * l.com;
    const Eigen::Matrix<Scalar, 3, 3> iw = r * l.inertia * r.transpose();
    const Index last = i < n ? i : n - 1;  // columns j ≤ i move link i
    for (Index a = 0; a <= last; ++a) {
      const Vector3<Scalar> wa = data.world_J_q.col(a).template head<3>();
      const Vector3<Scalar> va = data.world_J_q.col(a).template tail<3>() + wa.cross(c);
      for (Index b = a; b <= last; ++b) {
        const Vector3<Scalar> wb = data.world_J_q.col(b).template head<3>();
        const Vector3<Scalar> vb = data.world_J_q.col(b).template tail<3>() + wb.cross(c);
        const Scalar e = l.mass * va.dot(vb) + wa.dot(iw * wb);
        out(a, b) += e;
        if (a != b) out(b, a) += e;
      }
    }
  }
}

}  // namespace tec::robot
