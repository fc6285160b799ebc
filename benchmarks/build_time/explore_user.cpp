// A user's exploration program, fixed for the build-time benchmark (benchmarks/build_time.cpp):
// read a cloud, filter it, build L, M and Φ, and run the explorer, for double and float.
// Compiled, never run, by the benchmark; the test suite builds it once so it stays valid.
#include <tec/tec.hpp>

#include <cstdio>
#include <vector>

namespace {

template <class Scalar>
Scalar explore(const char* file, int ticks) {
  auto cloud = tec::read_ply<Scalar>(file);
  cloud = tec::voxel_grid(cloud, Scalar(0.003));
  tec::KdTree<Scalar> tree(cloud);
  const Scalar h = tec::point_spacing(tree);
  const auto p = tec::target_from_colors(cloud, tec::rules::pure_red());
  const auto LM = tec::point_cloud_laplacian(cloud);
  const auto basis = tec::compute_eigenbasis(LM, 100);
  tec::SpectralHeatIntegrator<Scalar> heat(basis, tec::diffusion_time_step(Scalar(10), h));
  tec::ExplorerOptions<Scalar> options;
  std::vector<tec::Vector3<Scalar>> starts{cloud.positions.col(0)};
  tec::Explorer<Scalar> explorer(tree, heat, p, tec::GaussianFootprint<Scalar>(Scalar(7.5e-3)), options, starts);
  for (int t = 0; t < ticks; ++t) explorer.step();
  return explorer.metric();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  std::printf("double: %g\n", double(explore<double>(argv[1], 100)));
  std::printf("float: %g\n", double(explore<float>(argv[1], 100)));
  return 0;
}
