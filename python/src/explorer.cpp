// The surface explorer (include/tec/ergodic/explorer.hpp) for Python: tec::Explorer<double>
// with a disk or Gaussian footprint over a cloud, a target and an eigenbasis. The object owns
// its kd-tree and shares the eigenbasis (the C++ explorer references both); step(n) runs n
// ticks with the GIL released. coverage and target are live read-only views of the C++
// buffers; per-agent outputs (a few numbers each) are copied into fresh arrays.

#include "common.hpp"

#include <tec/cloud/kdtree.hpp>
#include <tec/ergodic/explorer.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>

namespace tecpy {
namespace {

using Basis = tec::Eigenbasisd;
using DiskExplorer = tec::Explorer<double, tec::DiskFootprintd>;
using GaussianExplorer = tec::Explorer<double, tec::GaussianFootprintd>;

template <class E>
E choose(const std::string& value, const std::string& what, std::initializer_list<std::pair<const char*, E>> choices) {
  std::string names;
  for (const auto& [name, e] : choices) {
    if (value == name) return e;
    names += (names.empty() ? "'" : ", '") + std::string(name) + "'";
  }
  invalid("Explorer: " + what + " must be one of " + names + ", got '" + value + "'");
}

class PyExplorer {
 public:
  PyExplorer(py::handle points, py::handle target, std::shared_ptr<Basis> basis, py::handle starts,
             py::handle normals, double alpha, double time_step, const std::string& footprint, double radius,
             double sharpness, Index n_fit, Index max_coverage, const std::string& model, double v_max, double a_max,
             const std::string& drive, const std::string& potential, double screening_ticks, double surface_leash,
             bool transport_velocity, const std::string& mode, Index lookahead)
      : basis_(std::move(basis)) {
    if (!basis_) invalid("Explorer: basis is None");
    tree_ = std::make_unique<tec::KdTree<double>>(positions(points, "points"));
    const Index n = tree_->size();
    for (Index i = 0; i < n; ++i)
      if (!tree_->positions().col(i).allFinite()) invalid("Explorer: point " + std::to_string(i) + " has a non-finite coordinate");
    if (n != basis_->n_points())
      invalid("Explorer: the eigenbasis has " + std::to_string(basis_->n_points()) + " points, the cloud " + std::to_string(n));
    const Eigen::VectorXd p = vector(target, "target", n);
    const Eigen::Matrix3Xd S = positions(starts, "starts");
    if (S.cols() == 0) invalid("Explorer: starts is empty (no agents)");
    std::vector<tec::Vector3<double>> start_list;
    for (Index a = 0; a < S.cols(); ++a) start_list.emplace_back(S.col(a));
    Eigen::Matrix3Xd N;
    if (!normals.is_none()) {
      N = positions(normals, "normals");
      if (N.cols() != n) invalid("Explorer: normals has " + std::to_string(N.cols()) + " rows for " + std::to_string(n) + " points");
    }
    h_ = tec::point_spacing(*tree_);
    if (time_step == -1) dt_ = tec::diffusion_time_step(alpha, h_);  // None: Eq. 21
    else if (time_step > 0 && std::isfinite(time_step)) dt_ = time_step;
    else invalid("Explorer: time_step = " + std::to_string(time_step) + " must be positive and finite (or None: alpha h^2)");
    tec::ExplorerOptions<double> opt;
    opt.n_fit = n_fit;
    opt.max_coverage = max_coverage;
    opt.model = choose<tec::AgentModel>(model, "model", {{"second_order", tec::AgentModel::second_order},
                                                         {"first_order", tec::AgentModel::first_order}});
    opt.limits.v_max = v_max;
    opt.limits.a_max = a_max;
    opt.limits.drive = choose<tec::GradientDrive>(drive, "drive", {{"unit", tec::GradientDrive::unit}, {"raw", tec::GradientDrive::raw}});
    opt.potential = choose<tec::PotentialModel>(potential, "potential", {{"screened", tec::PotentialModel::screened},
                                                                         {"accumulating", tec::PotentialModel::accumulating}});
    opt.screening_ticks = screening_ticks;
    opt.surface_leash = surface_leash;
    opt.transport_velocity = transport_velocity;
    opt.lookahead = lookahead;  // ExplorerOptions checks the range by name
    opt.mode = choose<tec::DiffusionMode>(mode, "mode", {{"incremental", tec::DiffusionMode::incremental},
                                                          {"source_support", tec::DiffusionMode::source_support},
                                                          {"dense", tec::DiffusionMode::dense}});
    const tec::SpectralHeatIntegratord heat(*basis_, dt_);
    const Eigen::Matrix3Xd* normals_ptr = N.cols() ? &N : nullptr;
    const std::span<const tec::Vector3<double>> span(start_list);
    const bool disk = choose<bool>(footprint, "footprint", {{"disk", true}, {"gaussian", false}});
    if (disk) disk_ = std::make_unique<DiskExplorer>(*tree_, heat, p, tec::DiskFootprintd(radius), opt, span, normals_ptr);
    else gaussian_ = std::make_unique<GaussianExplorer>(*tree_, heat, p, tec::GaussianFootprintd(radius, sharpness), opt, span, normals_ptr);
  }

  /// Calls f with the explorer, refusing if another thread is inside step().
  template <class F>
  decltype(auto) with(F&& f) {
    if (busy_.load()) throw tec::RuntimeError("Explorer: another thread is running step() on this explorer");
    if (disk_) return f(*disk_);
    return f(*gaussian_);
  }

  py::object step(Index n, bool record) {
    if (n < 0) invalid("Explorer.step: n = " + std::to_string(n) + " must be >= 0");
    return with([&](auto& ex) -> py::object {
      const auto A = static_cast<py::ssize_t>(ex.n_agents());
      const auto N = static_cast<py::ssize_t>(n);
      py::array_t<double> pos, nor, eps, unt;
      double *pp = nullptr, *pn = nullptr, *pe = nullptr, *pu = nullptr;
      if (record) {
        pos = py::array_t<double>({N, A, py::ssize_t(3)});
        nor = py::array_t<double>({N, A, py::ssize_t(3)});
        eps = py::array_t<double>(N);
        unt = py::array_t<double>(N);
        pp = pos.mutable_data(), pn = nor.mutable_data(), pe = eps.mutable_data(), pu = unt.mutable_data();
      }
      busy_ = true;
      {
        py::gil_scoped_release nogil;
        for (Index t = 0; t < n; ++t) {
          ex.step();
          if (!record) continue;
          for (Index a = 0; a < ex.n_agents(); ++a) {
            const auto& o = ex.output(a);
            for (int c = 0; c < 3; ++c) {
              pp[(t * A + a) * 3 + c] = o.position_world[c];
              pn[(t * A + a) * 3 + c] = o.normal_world[c];
            }
          }
          pe[t] = ex.metric();
          pu[t] = ex.untouched();
        }
      }
      busy_ = false;
      if (!record) return py::none();
      py::dict d;
      d["positions"] = pos;
      d["normals"] = nor;
      d["metric"] = eps;
      d["untouched"] = unt;
      return d;
    });
  }

  /// (A, 3) of one vector member of each agent's output.
  template <class Get>
  py::array_t<double> per_agent(Get get) {
    return with([&](auto& ex) {
      py::array_t<double> out({static_cast<py::ssize_t>(ex.n_agents()), py::ssize_t(3)});
      auto w = out.template mutable_unchecked<2>();
      for (Index a = 0; a < ex.n_agents(); ++a) {
        const tec::Vector3<double> v = get(ex, a);
        for (int c = 0; c < 3; ++c) w(a, c) = v[c];
      }
      return out;
    });
  }

  py::array_t<double> normal_lines() {
    return with([&](auto& ex) {
      py::array_t<double> out({static_cast<py::ssize_t>(ex.n_agents()), py::ssize_t(6)});
      auto w = out.template mutable_unchecked<2>();
      for (Index a = 0; a < ex.n_agents(); ++a) {
        const auto& line = ex.output(a).normal_line_world;
        const tec::Vector3<double> d = line.direction(), mo = line.moment();
        for (int c = 0; c < 3; ++c) w(a, c) = d[c], w(a, 3 + c) = mo[c];
      }
      return out;
    });
  }

  py::array_t<bool> ok() {
    return with([&](auto& ex) {
      py::array_t<bool> out(static_cast<py::ssize_t>(ex.n_agents()));
      for (Index a = 0; a < ex.n_agents(); ++a) out.mutable_at(a) = ex.output(a).ok;
      return out;
    });
  }

  py::array_t<double> potential() {
    return with([&](auto& ex) {
      py::array_t<double> out(static_cast<py::ssize_t>(ex.size()));
      Eigen::Map<Eigen::VectorXd> u(out.mutable_data(), ex.size());
      busy_ = true;
      {
        py::gil_scoped_release nogil;
        for (Index i = 0; i < ex.size(); ++i) u[i] = ex.potential(i);
      }
      busy_ = false;
      return out;
    });
  }

  void set_target(py::handle target, bool reset_coverage, bool reset_potential) {
    with([&](auto& ex) {
      const Eigen::VectorXd p = vector(target, "target", ex.size());
      ex.set_target(p, reset_coverage, reset_potential);
      return 0;
    });
  }

  void set_object_pose(py::handle pose) {
    auto a = real_array(pose, "world_T_object", 2);
    if (a.shape(0) != 4 || a.shape(1) != 4) invalid("world_T_object must be a 4x4 homogeneous transform");
    Eigen::Matrix4d T;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T(r, c) = a.at(r, c);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    if (!T.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9 ||
        std::abs(R.determinant() - 1) > 1e-9 || T.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
      invalid("world_T_object must be a rigid transform: finite, rotation orthonormal with det +1 (to 1e-9), last row 0 0 0 1");
    Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
    iso.linear() = R;
    iso.translation() = T.topRightCorner<3, 1>();
    with([&](auto& ex) {
      ex.set_object_pose(iso);
      return 0;
    });
  }

  py::array_t<double> object_pose() {
    return with([&](auto& ex) {
      py::array_t<double> out({py::ssize_t(4), py::ssize_t(4)});
      const Eigen::Matrix4d T = ex.object_pose().matrix();
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) out.mutable_at(r, c) = T(r, c);
      return out;
    });
  }

  void set_agent_position_world(Index a, py::handle x) {
    const Eigen::VectorXd v = vector(x, "position", 3);
    if (!v.allFinite()) invalid("Explorer.set_agent_position_world: the position is not finite");
    with([&](auto& ex) {
      if (a < 0 || a >= ex.n_agents())
        invalid("Explorer.set_agent_position_world: agent " + std::to_string(a) + " of " + std::to_string(ex.n_agents()));
      ex.set_agent_position_world(a, tec::Vector3<double>(v));
      return 0;
    });
  }

  double spacing() const noexcept { return h_; }
  double time_step() const noexcept { return dt_; }
  const std::shared_ptr<Basis>& basis() const noexcept { return basis_; }

 private:
  std::shared_ptr<Basis> basis_;  // referenced by the explorer's integrator
  std::unique_ptr<tec::KdTree<double>> tree_;  // referenced by the explorer
  std::unique_ptr<DiskExplorer> disk_;
  std::unique_ptr<GaussianExplorer> gaussian_;
  double h_ = 0, dt_ = 0;
  std::atomic<bool> busy_{false};
};

}  // namespace

void init_explorer(py::module_& m) {
  py::class_<PyExplorer>(m, "Explorer")
      .def(py::init<py::handle, py::handle, std::shared_ptr<Basis>, py::handle, py::handle, double, double,
                    const std::string&, double, double, Index, Index, const std::string&, double, double,
                    const std::string&, const std::string&, double, double, bool, const std::string&, Index>(),
           py::arg("points"), py::arg("target"), py::arg("basis"), py::arg("starts"), py::arg("normals"),
           py::arg("alpha"), py::arg("time_step"), py::arg("footprint"), py::arg("radius"), py::arg("sharpness"),
           py::arg("n_fit"), py::arg("max_coverage"), py::arg("model"), py::arg("v_max"), py::arg("a_max"),
           py::arg("drive"), py::arg("potential"), py::arg("screening_ticks"), py::arg("surface_leash"),
           py::arg("transport_velocity"), py::arg("mode"), py::arg("lookahead"))
      .def("step", &PyExplorer::step, py::arg("n") = 1, py::arg("record") = false)
      .def_property_readonly("positions", [](PyExplorer& e) { return e.per_agent([](auto& ex, Index a) { return ex.output(a).position; }); })
      .def_property_readonly("positions_world", [](PyExplorer& e) { return e.per_agent([](auto& ex, Index a) { return ex.output(a).position_world; }); })
      .def_property_readonly("normals", [](PyExplorer& e) { return e.per_agent([](auto& ex, Index a) { return ex.output(a).normal; }); })
      .def_property_readonly("normals_world", [](PyExplorer& e) { return e.per_agent([](auto& ex, Index a) { return ex.output(a).normal_world; }); })
      .def_property_readonly("gradients", [](PyExplorer& e) { return e.per_agent([](auto& ex, Index a) { return ex.output(a).gradient; }); })
      .def_property_readonly("agent_positions", [](PyExplorer& e) { return e.per_agent([](auto& ex, Index a) { return ex.agent_position(a); }); })
      .def_property_readonly("agent_velocities", [](PyExplorer& e) { return e.per_agent([](auto& ex, Index a) { return ex.agent_velocity(a); }); })
      .def_property_readonly("normal_lines", &PyExplorer::normal_lines)
      .def_property_readonly("ok", &PyExplorer::ok)
      .def("potential", &PyExplorer::potential)
      .def_property_readonly("coverage", [](py::object self) {
        auto& e = self.cast<PyExplorer&>();
        return e.with([&](auto& ex) {
          const auto& c = ex.coverage().values();
          return view(c.data(), {static_cast<py::ssize_t>(c.size())}, self, false);
        });
      })
      .def_property_readonly("coverage_total", [](PyExplorer& e) { return e.with([](auto& ex) { return ex.coverage().total(); }); })
      .def_property_readonly("target", [](py::object self) {
        auto& e = self.cast<PyExplorer&>();
        return e.with([&](auto& ex) {
          const auto& p = ex.target();
          return view(p.data(), {static_cast<py::ssize_t>(p.size())}, self, false);
        });
      })
      .def_property_readonly("metric", [](PyExplorer& e) { return e.with([](auto& ex) { return ex.metric(); }); })
      .def_property_readonly("untouched", [](PyExplorer& e) { return e.with([](auto& ex) { return ex.untouched(); }); })
      .def_property_readonly("ticks", [](PyExplorer& e) { return e.with([](auto& ex) { return ex.ticks(); }); })
      .def_property_readonly("n_agents", [](PyExplorer& e) { return e.with([](auto& ex) { return ex.n_agents(); }); })
      .def_property_readonly("size", [](PyExplorer& e) { return e.with([](auto& ex) { return ex.size(); }); })
      .def_property_readonly("spacing", &PyExplorer::spacing)
      .def_property_readonly("time_step", &PyExplorer::time_step)
      .def_property_readonly("basis", &PyExplorer::basis)
      .def("set_target", &PyExplorer::set_target, py::arg("target"), py::arg("reset_coverage") = true,
           py::arg("reset_potential") = false)
      .def("set_object_pose", &PyExplorer::set_object_pose, py::arg("world_T_object"))
      .def_property_readonly("object_pose", &PyExplorer::object_pose)
      .def("set_agent_position_world", &PyExplorer::set_agent_position_world, py::arg("agent"), py::arg("position"));

  m.def(
      "random_start_points",
      [](Index n, Index count, std::uint64_t seed) {
        const std::vector<Index> idx = tec::random_start_points(n, count, seed);
        py::array_t<std::int64_t> out(static_cast<py::ssize_t>(idx.size()));
        for (std::size_t k = 0; k < idx.size(); ++k) out.mutable_at(static_cast<py::ssize_t>(k)) = idx[k];
        return out;
      },
      py::arg("n"), py::arg("count"), py::arg("seed"),
      "`count` distinct seeded point indices in [0, n) (the starts tec-explore picks for --seed).");

  m.def("diffusion_time_step", &tec::diffusion_time_step<double>, py::arg("alpha"), py::arg("h"),
        "dt = alpha h^2 (Eq. 21).");
}

}  // namespace tecpy
