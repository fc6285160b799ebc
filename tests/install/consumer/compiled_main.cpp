// A user's exploration program on tec::compiled (the library's explicit instantiations, with
// the module headers declaring them extern): the installed bunny, its Laplacian and
// eigenbasis, a few explorer ticks, and one tick of the impedance law on the Panda chain, for
// double and float (each a class the library instantiates, declared extern here).
#include <tec/tec.hpp>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#if !defined(TEC_COMPILED)
#error "linking tec::compiled must define TEC_COMPILED"
#endif

template <class Scalar>
Scalar explore(const std::string& data_dir) {
  auto cloud = tec::read_ply<Scalar>(data_dir + "/bunny.ply");
  cloud = tec::voxel_grid(cloud, Scalar(0.01));
  tec::KdTree<Scalar> tree(cloud);
  const Scalar h = tec::point_spacing(tree);
  const auto LM = tec::point_cloud_laplacian(cloud);
  const auto basis = tec::compute_eigenbasis(LM, 20);
  tec::SpectralHeatIntegrator<Scalar> heat(basis, tec::diffusion_time_step(10.0, h));
  const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> target = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Ones(cloud.size());
  std::vector<tec::Vector3<Scalar>> starts{cloud.positions.col(0)};
  tec::Explorer<Scalar> explorer(tree, heat, target, tec::GaussianFootprint<Scalar>(Scalar(0.02)), {}, starts);
  for (int t = 0; t < 20; ++t) explorer.step();
  return explorer.metric();
}

template <class Scalar>
Scalar control_tick() {
  const auto chain = tec::robot::panda<Scalar>();
  tec::robot::ChainData<Scalar, 7> data(chain);
  tec::control::LineImpedanceController<Scalar, 7> controller(chain);
  const Eigen::Matrix<Scalar, 7, 1> q = tec::robot::panda_ready_pose<Scalar>();
  const Eigen::Matrix<Scalar, 7, 1> dq = Eigen::Matrix<Scalar, 7, 1>::Zero();
  tec::robot::update_kinematics(chain, data, q);
  const auto target = tec::robot::tool_z_line(tec::cga::Motor<Scalar>(data.world_M_tool)).flipped();
  tec::control::MeasuredWrench<Scalar> wrench;
  wrench.valid = true;
  Eigen::Matrix<Scalar, 7, 1> tau;
  controller.step(q, dq, target, wrench, Scalar(0.001), tau);
  return tau.norm();
}

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const double e_double = explore<double>(argv[1]);
  const double e_float = explore<float>(argv[1]);
  const double tau_double = control_tick<double>();
  const double tau_float = control_tick<float>();
  std::cout << "consumer on tec::compiled: epsilon after 20 ticks " << e_double << " (double), " << e_float
            << " (float); |tau| after one control tick " << tau_double << " (double), " << tau_float << " (float)\n";
  return std::isfinite(e_double) && std::isfinite(e_float) && std::isfinite(tau_double) && std::isfinite(tau_float) ? 0 : 1;
}
