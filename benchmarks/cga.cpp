// benchmarks/cga: tec/cga operations against the obvious Eigen alternative, in the same run.
//
//   cga OUTPUT_DIR [--quick]
//
// Each row: median over repeats of (time of a loop over N independent inputs) / N, in ns per
// operation, for tec and for the baseline, and their ratio (tec / baseline: < 1 is faster).
// Writes OUTPUT_DIR/cga.csv and a bar plot cga.png / cga.svg.

#include "bench_util.hpp"

#include <tec/cga/cga.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cstdio>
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
  double tec_ns, base_ns;
};

template <class F>
double ns_per_op(F&& f, std::size_t n, int repeats) {
  return tec::bench::median(tec::bench::time_runs(f, repeats, 3)) / double(n) * 1e9;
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
  const auto dir = tec::bench::output_dir(argc, argv, "tec/cga operations vs Eigen (ns/op, medians); writes cga.csv and cga.png/svg");
  const bool quick = argc > 2 && std::string(argv[2]) == "--quick";
  const int repeats = quick ? 11 : 101;
  const std::size_t n = 1024;
  std::mt19937 gen(12345);
  std::uniform_real_distribution<double> u(-1, 1);
  auto rv = [&] { return V3(u(gen), u(gen), u(gen)); };

  std::vector<Motord> ma(n), mb(n), mout(n);
  std::vector<Iso> ia(n), ib(n), iout(n);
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
    pts[i] = rv();
    pts2[i] = rv();
    dirs[i] = rv().normalized();
    dirs2[i] = rv().normalized();
    cpts[i] = Pointd(pts[i]);
    lines[i] = Lined(pts[i], dirs[i]);
    lines2[i] = Lined(pts2[i], dirs2[i]);
  }
  std::vector<Row> rows;
  const std::size_t total = 12;
  auto add = [&](const std::string& op, const std::string& base, double t, double b) {
    rows.push_back({op, base, t, b});
    tec::bench::progress(rows.size(), total, op);
  };

  // 1. composition
  add("motor * motor", "Isometry3d * Isometry3d",
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) mout[i] = ma[i] * mb[i]; do_not_optimize(mout.data()); }, n, repeats),
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) iout[i] = ia[i] * ib[i]; do_not_optimize(iout.data()); }, n, repeats));
  // 2. points
  add("motor.apply(Point) sandwich", "Isometry3d * Vector3d",
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) cout_[i] = ma[i].apply(cpts[i]); do_not_optimize(cout_.data()); }, n, repeats),
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) vout[i] = ia[i] * pts[i]; do_not_optimize(vout.data()); }, n, repeats));
  add("motor.apply(Vector3d)", "Isometry3d * Vector3d",
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) vout[i] = ma[i].apply(pts[i]); do_not_optimize(vout.data()); }, n, repeats),
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) vout[i] = ia[i] * pts[i]; do_not_optimize(vout.data()); }, n, repeats));
  {
    Eigen::Matrix<double, 3, Eigen::Dynamic> cloud(3, n), work(3, n);
    for (std::size_t i = 0; i < n; ++i) cloud.col(Eigen::Index(i)) = pts[i];
    add("motor.transform(3x1024 points) per point", "Isometry3d * Matrix3Xd per point",
        ns_per_op([&] { work = cloud; ma[0].transform(work); do_not_optimize(work.data()); }, n, repeats),
        ns_per_op([&] { work = (ia[0].linear() * cloud).colwise() + ia[0].translation(); do_not_optimize(work.data()); }, n, repeats));
  }
  // 3. lines
  add("motor.apply(Line)", "Isometry3d on (point, direction)",
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) lout[i] = ma[i].apply(lines[i]); do_not_optimize(lout.data()); }, n, repeats),
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) { vout[i] = ia[i] * pts[i]; pts2[i] = ia[i].linear() * dirs[i]; } do_not_optimize(vout.data()); do_not_optimize(pts2.data()); }, n, repeats));
  // 4. exp / log
  add("Motor::exp(twist)", "closed-form SE(3) exp with Eigen::AngleAxis",
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) mout[i] = Motord::exp(tw[i]); do_not_optimize(mout.data()); }, n, repeats),
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) iout[i] = se3_exp_eigen(tw6[i].head<3>(), tw6[i].tail<3>()); do_not_optimize(iout.data()); }, n, repeats));
  add("log(motor)", "SE(3) log with Eigen::AngleAxis(matrix)",
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) twout[i] = log(ma[i]); do_not_optimize(twout.data()); }, n, repeats),
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) tw6out[i] = se3_log_eigen(ia[i]); do_not_optimize(tw6out.data()); }, n, repeats));
  // 5. motor between lines
  add("motor_between_lines", "Quaterniond::FromTwoVectors + closest points",
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) mout[i] = motor_between_lines(lines[i], lines2[i]); do_not_optimize(mout.data()); }, n, repeats),
      ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) iout[i] = lines_eigen(pts[i], dirs[i], pts2[i], dirs2[i]); do_not_optimize(iout.data()); }, n, repeats));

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
  add("fit_sphere_or_plane (20 pts)", "4x4 normal equations + LDLT",
      ns_per_op([&] { for (std::size_t k = 0; k < nf; ++k) fits[k] = fit_sphere_or_plane(patches[k]); do_not_optimize(fits.data()); }, nf, repeats),
      ns_per_op([&] { for (std::size_t k = 0; k < nf; ++k) efits[k] = fit4x4(patches[k]); do_not_optimize(efits.data()); }, nf, repeats));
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
    add("5x5 smallest eigenpair (inverse iteration)", "Eigen::SelfAdjointEigenSolver<5x5>",
        ns_per_op([&] { for (std::size_t k = 0; k < nf; ++k) vals[k] = tec::cga::detail::smallest_eigen(bs[k]).vector; do_not_optimize(vals.data()); }, nf, repeats),
        ns_per_op([&] { for (std::size_t k = 0; k < nf; ++k) { Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> es(bs[k]); vals[k] = es.eigenvectors().col(0); } do_not_optimize(vals.data()); }, nf, repeats));
  }
  // 7. the whole tangent-space step
  std::vector<TangentSpaced> steps(nf);
  std::vector<V3> eproj(nf);
  add("tangent_space step (fit+Eq.27+Eq.28+Eq.29, 20 pts)", "4x4 fit + Euclidean projection/normal",
      ns_per_op([&] { for (std::size_t k = 0; k < nf; ++k) steps[k] = tangent_space(patches[k], agents[k]); do_not_optimize(steps.data()); }, nf, repeats),
      ns_per_op([&] {
        for (std::size_t k = 0; k < nf; ++k) {
          const EigenSphere s = fit4x4(patches[k]);
          const V3 nrm = (agents[k] - s.c).normalized();
          eproj[k] = s.c + s.r * nrm;
        }
        do_not_optimize(eproj.data());
      }, nf, repeats));
  // 8. Eq. 27 alone
  {
    const Sphered sp(V3(0.1, 0.2, 0.3), 0.5);
    std::vector<std::optional<Pointd>> pr(n);
    add("project(Point, Sphere) Eq. 27", "c + r (x - c)/|x - c|",
        ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) pr[i] = project(cpts[i], sp); do_not_optimize(pr.data()); }, n, repeats),
        ns_per_op([&] { for (std::size_t i = 0; i < n; ++i) vout[i] = V3(0.1, 0.2, 0.3) + 0.5 * (pts[i] - V3(0.1, 0.2, 0.3)).normalized(); do_not_optimize(vout.data()); }, n, repeats));
  }

  // sanity: the tec and Eigen results agree (so the timings compare like with like)
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    worst = std::max(worst, ((ma[i] * mb[i]).matrix4() - (ia[i] * ib[i]).matrix()).cwiseAbs().maxCoeff());
    worst = std::max(worst, (ma[i].apply(pts[i]) - ia[i] * pts[i]).norm());
    worst = std::max(worst, (Motord::exp(tw[i]).matrix4() - se3_exp_eigen(tw6[i].head<3>(), tw6[i].tail<3>()).matrix()).cwiseAbs().maxCoeff());
  }
  double fit_gap = 0;  // the two fits differ legitimately under noise: report, do not mix in
  for (std::size_t k = 0; k < nf; ++k) fit_gap = std::max(fit_gap, (steps[k].position - eproj[k]).norm());

  tec::bench::Csv csv(dir / "cga.csv", {"operation", "tec_ns", "baseline", "baseline_ns", "ratio"});
  std::printf("%-52s %10s   %-46s %10s %7s\n", "operation", "tec ns/op", "baseline", "base ns/op", "ratio");
  for (const Row& r : rows) {
    std::printf("%-52s %10.1f   %-46s %10.1f %7.2f\n", r.op.c_str(), r.tec_ns, r.baseline.c_str(), r.base_ns, r.tec_ns / r.base_ns);
    csv.row("\"" + r.op + "\"", r.tec_ns, "\"" + r.baseline + "\"", r.base_ns, r.tec_ns / r.base_ns);
  }
  std::printf("max |tec - Eigen| over the compared results: %.2e (motor products, points, exp)\n", worst);
  std::printf("max distance between the tangent-step and 4x4-fit projections: %.2e m (noise 5e-5 m)\n", fit_gap);
  std::printf("goals: motor*motor and point transform <= Isometry3d; tangent-space step < 2000 ns\n");
  tec::bench::gnuplot(dir, "cga",
                      "set style data histograms\nset style histogram clustered\nset style fill solid 0.8\n"
                      "set ylabel 'ns per operation (median)'\nset logscale y\nset xtics rotate by -40 scale 0 font ',8'\n"
                      "set key top left\nset bmargin 12\nset title 'tec/cga vs Eigen baselines'\n"
                      "plot 'cga.csv' using 2:xtic(1) title 'tec', '' using 4 title 'Eigen baseline'");
  return 0;
}
