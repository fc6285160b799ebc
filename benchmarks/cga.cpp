// benchmarks/cga: tec/cga operations against the obvious Eigen alternative, in the same run.
//
//   cga OUTPUT_DIR [--quick] [--no-callgrind]
//
// Each row: median over repeats of (time of one loop over N inputs) / N, in ns per operation,
// for tec and for the baseline (their runs alternate), and their ratio (tec / baseline: < 1
// is faster). The loop kind is in the row's name:
//   [indep]  N independent (transform_i, x_i) pairs: throughput, each transform used once
//            (Isometry3d matrices are prebuilt outside the timed loop, motors are not
//            expanded: this is the motor's worst case);
//   [one]    one transform, N points one at a time: throughput (the motor→matrix
//            conversion of RigidTransform is inside the timed loop, once per N points);
//   [chain]  x ← T x repeated N times: latency of a dependent chain.
// Then the same loops run once more under callgrind (valgrind re-runs this binary with
// --count): instructions per operation, repeatable on a loaded machine. Columns: ns and
// instructions for tec and baseline, both ratios. Writes OUTPUT_DIR/cga.csv, cga.png/svg (ns)
// and cga_instructions.png/svg.

#include "bench_cli.hpp"

#include <tec/cga/cga.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define TEC_HAVE_CALLGRIND 1
#else
#define TEC_HAVE_CALLGRIND 0
#endif

#include <cstdio>
#include <fstream>
#include <map>
#include <iostream>
#include <random>
#include <string>
#include <vector>

using namespace tec::cga;
using tec::bench::do_not_optimize;
using V3 = Eigen::Vector3d;
using Iso = Eigen::Isometry3d;

namespace {

struct Row {
  std::string op, baseline;
  double tec_ns = 0, base_ns = 0;
  double tec_ir = -1, base_ir = -1;  // instructions per op (callgrind), −1 if not measured
};

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

// Reads the per-dump totals of a callgrind file written with --combine-dumps=yes: each
// dump's "desc: Trigger: Client Request: NAME" line is followed by its "totals: IR" line.
std::map<std::string, double> read_callgrind_totals(const std::filesystem::path& file) {
  std::map<std::string, double> out;
  std::ifstream in(file);
  std::string line, name;
  const std::string trigger = "desc: Trigger: Client Request: ";
  while (std::getline(in, line)) {
    if (line.rfind(trigger, 0) == 0) name = line.substr(trigger.size());
    else if (line.rfind("totals: ", 0) == 0 && !name.empty()) {
      out[name] = std::stod(line.substr(8));
      name.clear();
    }
  }
  return out;
}


// ---- Eigen baselines ------------------------------------------------------------------------
Iso se3_exp_eigen(const V3& w, const V3& v) {
  const double th = w.norm();
  Iso g = Iso::Identity();
  if (th < 1e-9) {
    g.translation() = v;
    return g;
  }
  const Eigen::Matrix3d k = Eigen::AngleAxisd(th, w / th).toRotationMatrix();
  Eigen::Matrix3d wx;
  wx << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  const Eigen::Matrix3d vm = Eigen::Matrix3d::Identity() + (1 - std::cos(th)) / (th * th) * wx + (th - std::sin(th)) / (th * th * th) * wx * wx;
  g.linear() = k;
  g.translation() = vm * v;
  return g;
}

Eigen::Matrix<double, 6, 1> se3_log_eigen(const Iso& g) {
  const Eigen::AngleAxisd aa(g.linear());
  const V3 w = aa.axis() * aa.angle();
  const double th = aa.angle();
  Eigen::Matrix3d wx;
  wx << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  const double c = th < 1e-6 ? 1.0 / 12 : (1 - th * std::sin(th) / (2 * (1 - std::cos(th)))) / (th * th);
  const V3 v = (Eigen::Matrix3d::Identity() - 0.5 * wx + c * wx * wx) * g.translation();
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = w;
  r.tail<3>() = v;
  return r;
}

// rigid motion taking line (p1, d1) to (p2, d2): rotation between directions, then p1 → p2
Iso lines_eigen(const V3& p1, const V3& d1, const V3& p2, const V3& d2) {
  Iso g = Iso::Identity();
  g.linear() = Eigen::Quaterniond::FromTwoVectors(d1, d2).toRotationMatrix();
  const V3 c1 = d1.cross(p1.cross(d1)) / d1.squaredNorm();  // closest points to the origin
  const V3 c2 = d2.cross(p2.cross(d2)) / d2.squaredNorm();
  g.translation() = c2 - g.linear() * c1;
  return g;
}

// algebraic sphere fit |x|² = 2 c·x + k by 4×4 normal equations (the classic Eigen route)
struct EigenSphere {
  V3 c;
  double r;
};
EigenSphere fit4x4(const Eigen::Matrix<double, 3, Eigen::Dynamic>& p) {
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d atb = Eigen::Vector4d::Zero();
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    Eigen::Vector4d a;
    a << 2 * p.col(i), 1;
    ata.noalias() += a * a.transpose();
    atb += a * p.col(i).squaredNorm();
  }
  const Eigen::Vector4d s = ata.ldlt().solve(atb);
  const V3 c = s.head<3>();
  return {c, std::sqrt(s(3) + c.squaredNorm())};
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, count_mode = false, callgrind = TEC_HAVE_CALLGRIND != 0;
  tec::bench::BenchCli cli("cga", "tec/cga operations vs Eigen (ns/op medians and callgrind instructions/op); writes "
                                  "cga.csv and cga.png/svg into OUT.");
  cli.flag("--quick", quick, "fewer repeats (11 instead of 101)");
  cli.flag("--no-callgrind", callgrind, "skip the instruction counts", false);
  cli.flag("--count", count_mode, "internal: the run under callgrind")->group("");  // hidden
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const auto dir = cli.dir();
  const int repeats = quick ? 11 : 101;
  const std::size_t n = 1024;
  const std::string load_before = load_average();
  std::mt19937 gen(12345);
  std::uniform_real_distribution<double> u(-1, 1);
  auto rv = [&] { return V3(u(gen), u(gen), u(gen)); };

  std::vector<Motord> ma(n), mb(n), mout(n);
  std::vector<Iso> ia(n), ib(n), iout(n);
  std::vector<Eigen::Quaterniond> qa(n);
  std::vector<V3> ta(n);
  std::vector<V3> pts(n), vout(n), dirs(n), pts2(n), dirs2(n);
  std::vector<Pointd> cpts(n), cout_(n);
  std::vector<Lined> lines(n), lines2(n), lout(n);
  std::vector<Twistd> tw(n), twout(n);
  std::vector<Eigen::Matrix<double, 6, 1>> tw6(n), tw6out(n);
  for (std::size_t i = 0; i < n; ++i) {
    tw[i] = Twistd(rv() * 2.0, rv());
    tw6[i] = tw[i].vector6();
    ma[i] = Motord::exp(Twistd(rv() * 2.0, rv()));
    mb[i] = Motord::exp(Twistd(rv() * 2.0, rv()));
    ia[i] = ma[i].isometry();
    ib[i] = mb[i].isometry();
    qa[i] = ma[i].rotor().quaternion();
    ta[i] = ma[i].translation();
    pts[i] = rv();
    pts2[i] = rv();
    dirs[i] = rv().normalized();
    dirs2[i] = rv().normalized();
    cpts[i] = Pointd(pts[i]);
    lines[i] = Lined(pts[i], dirs[i]);
    lines2[i] = Lined(pts2[i], dirs2[i]);
  }
  std::vector<Row> rows;
  std::vector<std::size_t> row_n;
  const std::size_t total = 20;
  // Times (or, under callgrind, counts) a tec loop and its baseline loop over `count` ops.
  auto measure = [&](const std::string& op, const std::string& base, std::size_t count, auto&& f_tec, auto&& f_base) {
    Row r{op, base};
    if (count_mode) {
#if TEC_HAVE_CALLGRIND
      const std::string k = std::to_string(rows.size());
      f_tec();  // warm (lazy binding, first-touch)
      CALLGRIND_ZERO_STATS;
      f_tec();
      CALLGRIND_DUMP_STATS_AT(("tec:" + k).c_str());
      f_base();
      CALLGRIND_ZERO_STATS;
      f_base();
      CALLGRIND_DUMP_STATS_AT(("base:" + k).c_str());
#endif
    } else {
      // alternate tec and baseline runs, so that a load change on this shared machine hits
      // both medians alike
      std::vector<double> tt, tb;
      for (int w = 0; w < 3; ++w) {
        f_tec();
        f_base();
      }
      for (int k = 0; k < repeats; ++k) {
        tt.push_back(tec::bench::time_runs(f_tec, 1, 0)[0]);
        tb.push_back(tec::bench::time_runs(f_base, 1, 0)[0]);
      }
      r.tec_ns = tec::bench::median(tt) / double(count) * 1e9;
      r.base_ns = tec::bench::median(tb) / double(count) * 1e9;
    }
    rows.push_back(r);
    row_n.push_back(count);
    if (!count_mode) tec::bench::progress(rows.size(), total, op);
  };

  // 1. composition
  measure("motor * motor [indep]", "Isometry3d * Isometry3d", n,
          [&] { for (std::size_t i = 0; i < n; ++i) mout[i] = ma[i] * mb[i]; do_not_optimize(mout.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) iout[i] = ia[i] * ib[i]; do_not_optimize(iout.data()); });
  measure("motor * motor [chain]", "Isometry3d * Isometry3d [chain]", n,
          [&] { Motord m = ma[0]; for (std::size_t i = 0; i < n; ++i) m = m * mb[i]; mout[0] = m; do_not_optimize(mout.data()); },
          [&] { Iso g = ia[0]; for (std::size_t i = 0; i < n; ++i) g = g * ib[i]; iout[0] = g; do_not_optimize(iout.data()); });
  // 2. points: independent pairs (each transform used once; the matrices are prebuilt)
  measure("motor_i.apply(Vector3d x_i) [indep]", "Isometry3d_i * x_i (matrices prebuilt)", n,
          [&] { for (std::size_t i = 0; i < n; ++i) vout[i] = ma[i].apply(pts[i]); do_not_optimize(vout.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) vout[i] = ia[i] * pts[i]; do_not_optimize(vout.data()); });
  measure("motor_i.apply(Vector3d x_i) [indep]", "Quaterniond_i * x_i + t_i (same storage)", n,
          [&] { for (std::size_t i = 0; i < n; ++i) vout[i] = ma[i].apply(pts[i]); do_not_optimize(vout.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) vout[i] = qa[i] * pts[i] + ta[i]; do_not_optimize(vout.data()); });
  measure("motor_i.apply(Point P_i) [indep]", "Pointd(Isometry3d_i * x_i) (prebuilt)", n,
          [&] { for (std::size_t i = 0; i < n; ++i) cout_[i] = ma[i].apply(cpts[i]); do_not_optimize(cout_.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) cout_[i] = Pointd(ia[i] * pts[i]); do_not_optimize(cout_.data()); });
  // one transform, many points one at a time
  measure("motor.apply(x_i) [one]", "Isometry3d * x_i [one]", n,
          [&] { const Motord m = ma[0]; for (std::size_t i = 0; i < n; ++i) vout[i] = m.apply(pts[i]); do_not_optimize(vout.data()); },
          [&] { const Iso g = ia[0]; for (std::size_t i = 0; i < n; ++i) vout[i] = g * pts[i]; do_not_optimize(vout.data()); });
  measure("motor.rigid_transform() once, .apply(x_i) [one]", "Isometry3d * x_i [one]", n,
          [&] { const RigidTransformd g = ma[0].rigid_transform(); for (std::size_t i = 0; i < n; ++i) vout[i] = g.apply(pts[i]); do_not_optimize(vout.data()); },
          [&] { const Iso g = ia[0]; for (std::size_t i = 0; i < n; ++i) vout[i] = g * pts[i]; do_not_optimize(vout.data()); });
  measure("motor.apply(Point P_i) [one]", "Pointd(Isometry3d * x_i) [one]", n,
          [&] { const Motord m = ma[0]; for (std::size_t i = 0; i < n; ++i) cout_[i] = m.apply(cpts[i]); do_not_optimize(cout_.data()); },
          [&] { const Iso g = ia[0]; for (std::size_t i = 0; i < n; ++i) cout_[i] = Pointd(g * pts[i]); do_not_optimize(cout_.data()); });
  measure("motor.rigid_transform() once, .apply(P_i) [one]", "Pointd(Isometry3d * x_i) [one]", n,
          [&] { const RigidTransformd g = ma[0].rigid_transform(); for (std::size_t i = 0; i < n; ++i) cout_[i] = g.apply(cpts[i]); do_not_optimize(cout_.data()); },
          [&] { const Iso g = ia[0]; for (std::size_t i = 0; i < n; ++i) cout_[i] = Pointd(g * pts[i]); do_not_optimize(cout_.data()); });
  // latency of a dependent chain x <- T x
  measure("x <- motor.apply(x) [chain]", "x <- Isometry3d * x [chain]", n,
          [&] { const Motord m = ma[0]; V3 x = pts[0]; for (std::size_t i = 0; i < n; ++i) x = m.apply(x); vout[0] = x; do_not_optimize(vout.data()); },
          [&] { const Iso g = ia[0]; V3 x = pts[0]; for (std::size_t i = 0; i < n; ++i) x = g * x; vout[0] = x; do_not_optimize(vout.data()); });
  measure("x <- rigid_transform().apply(x) [chain]", "x <- Isometry3d * x [chain]", n,
          [&] { const RigidTransformd g = ma[0].rigid_transform(); V3 x = pts[0]; for (std::size_t i = 0; i < n; ++i) x = g.apply(x); vout[0] = x; do_not_optimize(vout.data()); },
          [&] { const Iso g = ia[0]; V3 x = pts[0]; for (std::size_t i = 0; i < n; ++i) x = g * x; vout[0] = x; do_not_optimize(vout.data()); });
  {
    Eigen::Matrix<double, 3, Eigen::Dynamic> cloud(3, n), work(3, n);
    for (std::size_t i = 0; i < n; ++i) cloud.col(Eigen::Index(i)) = pts[i];
    measure("motor.transform(3x1024 points) per point", "Isometry3d * Matrix3Xd per point", n,
            [&] { work = cloud; ma[0].transform(work); do_not_optimize(work.data()); },
            [&] { work = (ia[0].linear() * cloud).colwise() + ia[0].translation(); do_not_optimize(work.data()); });
  }
  // 3. lines
  measure("motor.apply(Line)", "Isometry3d on (point, direction)", n,
          [&] { for (std::size_t i = 0; i < n; ++i) lout[i] = ma[i].apply(lines[i]); do_not_optimize(lout.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) { vout[i] = ia[i] * pts[i]; pts2[i] = ia[i].linear() * dirs[i]; } do_not_optimize(vout.data()); do_not_optimize(pts2.data()); });
  // 4. exp / log
  measure("Motor::exp(twist)", "closed-form SE(3) exp with Eigen::AngleAxis", n,
          [&] { for (std::size_t i = 0; i < n; ++i) mout[i] = Motord::exp(tw[i]); do_not_optimize(mout.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) iout[i] = se3_exp_eigen(tw6[i].head<3>(), tw6[i].tail<3>()); do_not_optimize(iout.data()); });
  measure("log(motor)", "SE(3) log with Eigen::AngleAxis(matrix)", n,
          [&] { for (std::size_t i = 0; i < n; ++i) twout[i] = log(ma[i]); do_not_optimize(twout.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) tw6out[i] = se3_log_eigen(ia[i]); do_not_optimize(tw6out.data()); });
  // 5. motor between lines
  measure("motor_between_lines", "Quaterniond::FromTwoVectors + closest points", n,
          [&] { for (std::size_t i = 0; i < n; ++i) mout[i] = motor_between_lines(lines[i], lines2[i]); do_not_optimize(mout.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) iout[i] = lines_eigen(pts[i], dirs[i], pts2[i], dirs2[i]); do_not_optimize(iout.data()); });

  // 6. fits on 20 neighbours (sphere patches of 5 cm radius, 0.05 mm noise, 0.4 m from origin)
  const std::size_t nf = 256;
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> patches(nf);
  std::vector<V3> agents(nf);
  for (std::size_t k = 0; k < nf; ++k) {
    const V3 c = V3(0.4, 0, 0) + 0.1 * rv();
    const V3 axis = rv().normalized();
    patches[k].resize(3, 20);
    for (int i = 0; i < 20; ++i) {
      const V3 d = (axis + 0.3 * rv()).normalized();
      patches[k].col(i) = c + d * (0.05 + 5e-5 * u(gen));
    }
    agents[k] = c + axis * 0.052;
  }
  std::vector<SurfaceFitd> fits(nf);
  std::vector<EigenSphere> efits(nf);
  measure("fit_sphere_or_plane (20 pts)", "4x4 normal equations + LDLT", nf,
          [&] { for (std::size_t k = 0; k < nf; ++k) fits[k] = fit_sphere_or_plane(patches[k]); do_not_optimize(fits.data()); },
          [&] { for (std::size_t k = 0; k < nf; ++k) efits[k] = fit4x4(patches[k]); do_not_optimize(efits.data()); });
  {
    std::vector<Eigen::Matrix<double, 5, 5>> bs(nf);
    for (std::size_t k = 0; k < nf; ++k) {
      Eigen::Matrix<double, 5, 5> b = Eigen::Matrix<double, 5, 5>::Zero();
      for (int i = 0; i < 20; ++i) {
        const V3 y = (patches[k].col(i) - patches[k].rowwise().mean()) / 0.05;
        Eigen::Matrix<double, 5, 1> w;
        w << y, -1, -0.5 * y.squaredNorm();
        b += w * w.transpose();
      }
      bs[k] = b;
    }
    std::vector<Eigen::Matrix<double, 5, 1>> vals(nf);
    std::vector<Eigen::Matrix<double, 5, 5>> vecs(nf);
    measure("5x5 smallest eigenpair (inverse iteration)", "Eigen::SelfAdjointEigenSolver<5x5>", nf,
          [&] { for (std::size_t k = 0; k < nf; ++k) vals[k] = tec::cga::detail::smallest_eigen(bs[k]).vector; do_not_optimize(vals.data()); },
          [&] { for (std::size_t k = 0; k < nf; ++k) { Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> es(bs[k]); vals[k] = es.eigenvectors().col(0); } do_not_optimize(vals.data()); });
  }
  // 7. the whole tangent-space step
  std::vector<TangentSpaced> steps(nf);
  std::vector<V3> eproj(nf);
  measure("tangent_space step (fit+Eq.27+Eq.28+Eq.29, 20 pts)", "4x4 fit + Euclidean projection/normal", nf,
          [&] { for (std::size_t k = 0; k < nf; ++k) steps[k] = tangent_space(patches[k], agents[k]); do_not_optimize(steps.data()); },
          [&] {
        for (std::size_t k = 0; k < nf; ++k) {
          const EigenSphere s = fit4x4(patches[k]);
          const V3 nrm = (agents[k] - s.c).normalized();
          eproj[k] = s.c + s.r * nrm;
        }
        do_not_optimize(eproj.data());
      });
  // 8. Eq. 27 alone
  {
    const Sphered sp(V3(0.1, 0.2, 0.3), 0.5);
    std::vector<std::optional<Pointd>> pr(n);
    measure("project(Point, Sphere) Eq. 27", "c + r (x - c)/|x - c|", n,
          [&] { for (std::size_t i = 0; i < n; ++i) pr[i] = project(cpts[i], sp); do_not_optimize(pr.data()); },
          [&] { for (std::size_t i = 0; i < n; ++i) vout[i] = V3(0.1, 0.2, 0.3) + 0.5 * (pts[i] - V3(0.1, 0.2, 0.3)).normalized(); do_not_optimize(vout.data()); });
  }

  if (count_mode) return 0;  // the callgrind child: the parent reads the dumps
  const std::string load_after = load_average();

  // instructions per operation: the same loops once more under callgrind
  if (callgrind) {
    const auto out_file = dir / "cga.callgrind.out";
    std::filesystem::remove(out_file);
    const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
    const std::string cmd = "valgrind --tool=callgrind --combine-dumps=yes --dump-line=no --callgrind-out-file='" + out_file.string() +
                            "' '" + self + "' '" + dir.string() + "' --count > '" + (dir / "cga.callgrind.log").string() + "' 2>&1";
    std::cerr << "counting instructions under callgrind ...\n";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "warning: callgrind run failed (see cga.callgrind.log); instruction counts omitted\n";
    } else {
      const auto totals = read_callgrind_totals(out_file);
      for (std::size_t k = 0; k < rows.size(); ++k) {
        const auto t = totals.find("tec:" + std::to_string(k)), b = totals.find("base:" + std::to_string(k));
        if (t != totals.end()) rows[k].tec_ir = t->second / double(row_n[k]);
        if (b != totals.end()) rows[k].base_ir = b->second / double(row_n[k]);
      }
    }
  }

  // sanity: the tec and Eigen results agree (so the timings compare like with like)
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    worst = std::max(worst, ((ma[i] * mb[i]).matrix4() - (ia[i] * ib[i]).matrix()).cwiseAbs().maxCoeff());
    worst = std::max(worst, (ma[i].apply(pts[i]) - ia[i] * pts[i]).norm());
    worst = std::max(worst, (ma[i].rigid_transform().apply(pts[i]) - ia[i] * pts[i]).norm());
    worst = std::max(worst, (ma[i].apply(cpts[i]).position() - ia[i] * pts[i]).norm());
    worst = std::max(worst, (Motord::exp(tw[i]).matrix4() - se3_exp_eigen(tw6[i].head<3>(), tw6[i].tail<3>()).matrix()).cwiseAbs().maxCoeff());
  }
  double fit_gap = 0;  // the two fits differ legitimately under noise: report, do not mix in
  for (std::size_t k = 0; k < nf; ++k) fit_gap = std::max(fit_gap, (steps[k].position - eproj[k]).norm());

  tec::bench::Csv csv(dir / "cga.csv", {"operation", "tec_ns", "baseline", "baseline_ns", "ratio", "tec_instructions",
                                        "baseline_instructions", "instruction_ratio"});
  std::printf("%-48s %8s %8s   %-40s %8s %8s %6s %6s\n", "operation", "tec ns", "tec Ir", "baseline", "base ns", "base Ir", "ns x",
              "Ir x");
  for (const Row& r : rows) {
    const double ir_ratio = r.tec_ir > 0 && r.base_ir > 0 ? r.tec_ir / r.base_ir : -1;
    std::printf("%-48s %8.1f %8s   %-40s %8.1f %8s %6.2f %6s\n", r.op.c_str(), r.tec_ns, tec::bench::format_fixed(r.tec_ir).c_str(),
                r.baseline.c_str(), r.base_ns, tec::bench::format_fixed(r.base_ir).c_str(), r.tec_ns / r.base_ns,
                tec::bench::format_fixed(ir_ratio, 2).c_str());
    csv.row("\"" + r.op + "\"", r.tec_ns, "\"" + r.baseline + "\"", r.base_ns, r.tec_ns / r.base_ns, r.tec_ir, r.base_ir, ir_ratio);
  }
  std::printf("ns: median over %d repeats of one loop / ops; Ir: callgrind instructions per op (one loop); x: tec / baseline\n",
              repeats);
  std::printf("load average before: %s, after: %s (2 cores)\n", load_before.c_str(), load_after.c_str());
  std::printf("max |tec - Eigen| over the compared results: %.2e (motor products, points, exp)\n", worst);
  std::printf("max distance between the tangent-step and 4x4-fit projections: %.2e m (noise 5e-5 m)\n", fit_gap);
  std::printf("goals: motor*motor and point transform <= Isometry3d; tangent-space step < 2000 ns\n");
  tec::bench::gnuplot(dir, "cga",
                      "set style data histograms\nset style histogram clustered\nset style fill solid 0.8\n"
                      "set ylabel 'ns per operation (median)'\nset logscale y\nset xtics rotate by -40 scale 0 font ',8'\n"
                      "set key top left\nset bmargin 14\nset rmargin 16\nset title 'tec/cga vs Eigen baselines'\n"
                      "plot 'cga.csv' using 2:xtic(1) title 'tec', '' using 4 title 'Eigen baseline'");
  if (callgrind)
    tec::bench::gnuplot(dir, "cga_instructions",
                        "set style data histograms\nset style histogram clustered\nset style fill solid 0.8\n"
                        "set ylabel 'instructions per operation (callgrind)'\nset logscale y\nset xtics rotate by -40 scale 0 font ',8'\n"
                        "set key top left\nset bmargin 14\nset rmargin 16\nset title 'tec/cga vs Eigen baselines: instructions'\n"
                        "plot 'cga.csv' using 6:xtic(1) title 'tec', '' using 7 title 'Eigen baseline'");
  return 0;
}
