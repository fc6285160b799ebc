// Control-tick benchmark (Panda, double): forward kinematics with motors, + both Jacobians,
// and the full tick (FK + Jacobians + line tracking + wrench PID + null space + safety), each
// the median over many batches of ticks. Baseline measured in the same run: FK + space
// Jacobian with textbook 4x4 homogeneous DH matrices in Eigen. Goal: <= 20 us per full tick
// (the 1 kHz tick budget is 1000 us).
//
// usage: control OUTPUT_DIR   -> control.csv, control.png, control.svg
#include "bench_cli.hpp"

#include <tec/control/control.hpp>
#include <tec/robot/robot.hpp>

#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <random>

using namespace tec;
using Vec7 = Eigen::Matrix<double, 7, 1>;

namespace {

// Baseline: FK and space Jacobian (columns [ω; v]) from 4x4 matrices, modified DH.
struct MatrixDh {
  double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  double al[7] = {0, -M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, M_PI / 2};
  Eigen::Matrix4d tool;
  Eigen::Matrix<double, 6, 7> jac;
  void run(const Vec7& q) {
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 7; ++i) {
      Eigen::Matrix4d x = Eigen::Matrix4d::Identity(), z = Eigen::Matrix4d::Identity();
      const double ca = std::cos(al[i]), sa = std::sin(al[i]), cq = std::cos(q(i)), sq = std::sin(q(i));
      x(1, 1) = ca; x(1, 2) = -sa; x(2, 1) = sa; x(2, 2) = ca; x(0, 3) = a[i];
      z(0, 0) = cq; z(0, 1) = -sq; z(1, 0) = sq; z(1, 1) = cq; z(2, 3) = d[i];
      t = t * x * z;
      const Eigen::Vector3d w = t.block<3, 1>(0, 2), p = t.block<3, 1>(0, 3);
      jac.col(i) << w, p.cross(w);  // velocity of the point at the origin: −ω × p = p × ω
    }
    Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
    f(2, 3) = 0.107 + 0.15;
    tool = t * f;
  }
};

}  // namespace

int main(int argc, char** argv) {
  bench::BenchCli cli("control", "Control-tick benchmark for the Panda: forward kinematics, Jacobians and the "
                                 "line-tracking law against a matrix baseline; writes control.csv and plots into OUT.");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const auto dir = cli.dir();
  const int batch = 1000, batches = 301;
  const auto chain = robot::panda<double>(cga::Motord(cga::Rotord(), Eigen::Vector3d(0, 0, 0.15)));
  robot::ChainData<double, 7> data(chain);
  control::LineImpedanceController<double, 7> ctrl(chain);
  MatrixDh baseline;

  // A slowly varying state, so that nothing is constant-folded.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::vector<Vec7> qs(batch), dqs(batch);
  for (int i = 0; i < batch; ++i) {
    for (int j = 0; j < 7; ++j) {
      qs[static_cast<std::size_t>(i)](j) = robot::panda_ready_pose<double>()(j) + u(rng);
      dqs[static_cast<std::size_t>(i)](j) = u(rng);
    }
  }
  robot::update_kinematics(chain, data, qs[0]);
  const cga::Lined target = robot::tool_z_line(cga::Motord(data.world_M_tool * cga::Motord(cga::Rotord(Eigen::Vector3d::UnitX(), 0.05), Eigen::Vector3d(0.01, 0, 0)))).flipped();  // an outward normal line, as the explorer gives
  control::MeasuredWrench<double> w;
  w.valid = true;
  w.wrench << 0.01, -0.02, 0.0, 0.3, -0.2, 4.5;
  Vec7 tau;
  double sink = 0;

  struct Stage {
    const char* name;
    std::function<void()> f;
  };
  std::vector<Stage> stages = {
      {"baseline_matrix_fk_jacobian", [&] { for (const auto& q : qs) { baseline.run(q); sink += baseline.jac(0, 0); } }},
      {"fk_motors", [&] { for (const auto& q : qs) { robot::forward_kinematics(chain, data, q); sink += data.world_M_tool[0]; } }},
      {"fk_and_jacobians", [&] { for (const auto& q : qs) { robot::update_kinematics(chain, data, q); sink += data.tool_J_q(0, 0); } }},
      {"full_tick", [&] {
         for (std::size_t i = 0; i < qs.size(); ++i) {
           ctrl.step(qs[i], dqs[i], target, w, 0.001, tau);
           sink += tau(0);
         }
       }},
  };
  std::vector<double> med(stages.size()), cpu(stages.size());
  for (std::size_t s = 0; s < stages.size(); ++s) {
    bench::progress(s, stages.size(), stages[s].name);
    const double c0 = bench::thread_cpu_seconds();
    const auto times = bench::time_runs(stages[s].f, batches, 5);
    cpu[s] = (bench::thread_cpu_seconds() - c0) / (batches + 5) / batch * 1e6;
    med[s] = bench::median(times) / batch * 1e6;
  }
  bench::progress(stages.size(), stages.size(), "done");
  bench::do_not_optimize(sink);

  bench::Csv csv(dir / "control.csv", {"stage", "median_us_per_tick", "cpu_us_per_tick", "ratio_to_baseline", "goal_us", "budget_us"});
  std::cout << "\nControl tick, Panda (7 DoF, double), median of " << batches << " batches of " << batch << " ticks\n";
  std::cout << std::left << std::setw(30) << "stage" << std::right << std::setw(12) << "us/tick" << std::setw(12) << "cpu us" << std::setw(14)
            << "x baseline" << std::setw(10) << "goal" << std::setw(10) << "budget\n";
  for (std::size_t s = 0; s < stages.size(); ++s) {
    const double ratio = med[s] / med[0];
    csv.row(stages[s].name, med[s], cpu[s], ratio, 20, 1000);
    std::cout << std::left << std::setw(30) << stages[s].name << std::right << std::fixed << std::setprecision(3) << std::setw(12) << med[s]
              << std::setw(12) << cpu[s] << std::setw(14) << ratio << std::setw(10) << "20" << std::setw(10) << "1000" << "\n";
  }
  const double full = med.back();
  std::cout << "full tick: " << full << " us = " << full / 20.0 * 100 << " % of the 20 us goal, " << full / 1000.0 * 100
            << " % of the 1 ms tick; " << (full <= 20 ? "goal met" : "GOAL MISSED") << "\n";
  bench::gnuplot(dir, "control",
                 "set title 'Control tick (Panda): median us per tick'\n"
                 "set style fill solid 0.6\nset boxwidth 0.6\nset yrange [0:25]\nset ylabel 'us per tick'\n"
                 "set xtics rotate by -20\n"
                 "plot 'control.csv' every ::1 using 0:2:xtic(1) with boxes title 'median', 20 with lines lw 2 title 'goal 20 us'\n");
  return 0;
}
