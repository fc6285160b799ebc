#pragma once
/// \file
/// Dirt that a sponge wipes off (the cleaning task of §V-C, Fig. 12 of the paper, made
/// measurable in simulation): a set of particles on an object's surface, each alive or
/// removed, that the pad removes where it presses hard enough, and that the simulated camera
/// (camera.hpp) sees in the dirt colour, so surface acquisition re-segments what is left.
///
/// ## Frames
/// Particles (positions and optional unit normals pointing out of the material, to the side a
/// camera and a sponge see) are stored in the **object body's frame** — MuJoCo's body frame
/// (`d->xpos`, `d->xmat`), not its inertial frame — so they move with the body when it is
/// moved rigidly (a mocap body, a free joint, a kinematic change of qpos). The procedural
/// clouds of tec/cloud/shapes.hpp are in such a frame when the object body's origin is the
/// object's base centre.
///
/// ## The removal rule (evaluated by `update(m, d)`, once per physics step)
/// 1. F = Σ mj_contactForce(m, d, i)[0] over the contacts i < d->ncon that take part in the
///    solver (`efc_address ≥ 0`) between the pad geom and an object geom (either order):
///    the total normal force (N, ≥ 0) between pad and object.
/// 2. If F ≥ `min_normal_force` (default 1 N), every live particle x is removed (its removal
///    time = d->time) for which, with c the pad face centre, a the unit pad axis, g the pad
///    geom's centre (all at the state in `d`):
///    - |(x − c)·a| ≤ `tolerance` (within the slab around the face plane, default 3 mm), and
///    - |(x − c) − ((x − c)·a) a| ≤ `radius` (within the disk's radius of the pad axis), and
///    - if `require_facing` (default) and the particles have normals: n·(g − x) > 0 (the
///      particle faces the pad: the dirt on the far side of a thin wall stays).
///    Otherwise nothing is removed.
/// The face: with `PadGeometry::site` ≥ 0, c = that site's position and a = its z axis; else
/// c = geom centre + `face_offset` · (geom z axis) and a = the geom's z axis. The sign of a
/// does not matter.
/// After `mj_step`, `d` holds the contacts and forces of the step just taken together with the
/// positions (xpos, geom_xpos, site_xpos) at its start, i.e. a consistent state: call
/// `update(m, d)` right after each `mj_step` (or after `mj_forward`).
///
/// ## What the camera sees
/// `color_at` (the camera's colour hook, `color_hook()`): a camera hit on an object geom whose
/// noise-free point lies within `particle_radius` of a live particle (object frame), and — if
/// the particles have normals — on the side the particle faces (n · hit normal > 0), gets the
/// dirt colour (default pure red (255, 0, 0), which `tec::rules::pure_red()` segments).
/// `particle_radius` defaults to 0.8 × the particles' mean distance to their 3 nearest
/// neighbours, so a uniformly sampled dirty area is painted without holes.
///
/// ## Cost and memory
/// Construction O(n log n) (kd-tree for the default radius; a uniform grid in the object
/// frame, cell = particle_radius, at most 8n + 4096 cells). `update()` is O(ncon) plus, when
/// pressed, O(cells meeting the disk's bounding box + live particles in them) — the particles
/// under the pad; a cell keeps its live particles first, so removed ones are never visited
/// again. `color_at` visits the cells within particle_radius of the hit. Measured (plate blob
/// of `plate_cloud`, 20 mm pad pressed at 5 N, medians over 2000 steps, machine under load):
/// 0.9 µs per pressed update at 2 mm spacing (1587 particles), 3.6 µs at 1 mm (6365), 0.03 µs
/// when not pressed; for comparison mj_step of that 2-body scene took 2.6 µs. `update()`,
/// `color_at()` and `reset()` never allocate nor throw.
///
/// \code
/// tec::PointCloudd plate = tec::plate_cloud<double>({}, 0.002);           // field "target"
/// tec::sim::PadGeometry<double> pad;
/// pad.geom = mj_name2id(m, mjOBJ_GEOM, "sponge");
/// pad.site = mj_name2id(m, mjOBJ_SITE, "sponge_face");
/// pad.radius = 0.02;
/// auto dirt = tec::sim::DirtModel<double>::from_cloud(m, mj_name2id(m, mjOBJ_BODY, "plate"), plate, pad);
/// camera.set_color_hook(dirt.color_hook());        // the camera sees the remaining dirt
/// for (int k = 0; k < steps; ++k) { mj_step(m, d); dirt.update(m, d); }
/// std::printf("%.1f%% left\n", 100 * dirt.remaining_fraction());
/// \endcode

#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/target.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/sim/camera.hpp>

#include <mujoco/mujoco.h>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace tec::sim {

/// The sponge pad's contact disk (see the removal rule in the file documentation).
template <RealScalar Scalar>
struct PadGeometry {
  int geom = -1;                    ///< the pad geom: its contacts with the object count
  int site = -1;                    ///< optional site at the face centre, z axis = pad axis
  Scalar face_offset = Scalar(0);   ///< without a site: face centre = geom centre + face_offset · geom z (m)
  Scalar radius = Scalar(0.02);     ///< disk radius (m)
  Scalar tolerance = Scalar(0.003); ///< max distance of a particle from the face plane (m)
};

template <RealScalar Scalar>
struct DirtOptions {
  Scalar min_normal_force = Scalar(1);  ///< N: below it nothing is removed
  Scalar particle_radius = Scalar(0);   ///< m: what the camera paints around a live particle; 0 = auto
  Rgb color{255, 0, 0};                 ///< colour the camera sees on live dirt
  bool require_facing = true;           ///< only particles facing the pad are removed
  std::vector<int> object_geoms;        ///< the object's geoms; empty = all geoms of the object body
};

/// Dirt particles on one object body; see the file documentation.
template <RealScalar Scalar_>
class DirtModel {
 public:
  using Scalar = Scalar_;
  using Points = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;

  /// Particles at `positions` (3 × n, object body frame) with optional unit `normals` (3 × n
  /// or empty; normalised here).
  /// \throws InvalidArgument for a null model, a body/geom/site id out of range, no object
  ///         geom, the pad geom among the object geoms, n = 0, non-finite or zero-length
  ///         input, a normals size mismatch, radius ≤ 0, tolerance < 0, min_normal_force < 0,
  ///         particle_radius < 0, or an automatic particle_radius with fewer than 2 particles.
  DirtModel(const mjModel* m, int object_body, const Points& positions, const Points& normals,
            const PadGeometry<Scalar>& pad, DirtOptions<Scalar> options = {})
      : pad_(pad), opt_(std::move(options)), body_(object_body) {
    if (m == nullptr) throw InvalidArgument("DirtModel: mjModel must not be null");
    ngeom_ = m->ngeom;
    if (object_body < 0 || object_body >= m->nbody)
      throw InvalidArgument("DirtModel: object body id " + std::to_string(object_body) + " is not in [0, " +
                            std::to_string(m->nbody) + ")");
    if (pad.geom < 0 || pad.geom >= m->ngeom)
      throw InvalidArgument("DirtModel: pad geom id " + std::to_string(pad.geom) + " is not in [0, " +
                            std::to_string(m->ngeom) + ")");
    if (pad.site < -1 || pad.site >= m->nsite)
      throw InvalidArgument("DirtModel: pad site id " + std::to_string(pad.site) + " is neither -1 nor a site id");
    auto finite = [](Scalar x) { return std::isfinite(static_cast<double>(x)); };
    if (!(pad.radius > Scalar(0)) || !finite(pad.radius))
      throw InvalidArgument("DirtModel: pad radius = " + std::to_string(static_cast<double>(pad.radius)) +
                            " must be finite and > 0");
    if (!(pad.tolerance >= Scalar(0)) || !finite(pad.tolerance) || !finite(pad.face_offset))
      throw InvalidArgument("DirtModel: pad tolerance must be finite and >= 0, face_offset finite");
    if (!(opt_.min_normal_force >= Scalar(0)) || !finite(opt_.min_normal_force))
      throw InvalidArgument("DirtModel: min_normal_force must be finite and >= 0");
    if (!(opt_.particle_radius >= Scalar(0)) || !finite(opt_.particle_radius))
      throw InvalidArgument("DirtModel: particle_radius must be finite and >= 0");
    const Index n = positions.cols();
    if (n == 0) throw InvalidArgument("DirtModel: no particles");
    if (normals.cols() != 0 && normals.cols() != n)
      throw InvalidArgument("DirtModel: " + std::to_string(normals.cols()) + " normals for " + std::to_string(n) +
                            " particles");

    object_geom_.assign(static_cast<std::size_t>(m->ngeom), 0);
    if (opt_.object_geoms.empty()) {
      for (int g = 0; g < m->ngeom; ++g)
        if (m->geom_bodyid[g] == object_body) object_geom_[static_cast<std::size_t>(g)] = 1;
    } else {
      for (int g : opt_.object_geoms) {
        if (g < 0 || g >= m->ngeom)
          throw InvalidArgument("DirtModel: object geom id " + std::to_string(g) + " is not a geom id");
        object_geom_[static_cast<std::size_t>(g)] = 1;
      }
    }
    if (std::find(object_geom_.begin(), object_geom_.end(), char(1)) == object_geom_.end())
      throw InvalidArgument("DirtModel: object body " + std::to_string(object_body) + " has no geoms");
    if (object_geom_[static_cast<std::size_t>(pad.geom)])
      throw InvalidArgument("DirtModel: the pad geom is one of the object's geoms");

    pos_.resize(3, n);
    for (Index i = 0; i < n; ++i)
      for (Index r = 0; r < 3; ++r) {
        pos_(r, i) = static_cast<double>(positions(r, i));
        if (!std::isfinite(pos_(r, i)))
          throw InvalidArgument("DirtModel: particle " + std::to_string(i) + " has a non-finite coordinate");
      }
    if (normals.cols() != 0) {
      nrm_.resize(3, n);
      for (Index i = 0; i < n; ++i) {
        Eigen::Vector3d v(static_cast<double>(normals(0, i)), static_cast<double>(normals(1, i)),
                          static_cast<double>(normals(2, i)));
        const double len = v.norm();
        if (!(len > 0) || !std::isfinite(len))
          throw InvalidArgument("DirtModel: normal " + std::to_string(i) + " is zero or not finite");
        nrm_.col(i) = v / len;
      }
    }

    radius_ = static_cast<double>(opt_.particle_radius);
    if (radius_ == 0) {
      if (n < 2) throw InvalidArgument("DirtModel: an automatic particle_radius needs at least 2 particles");
      KdTree<double> tree(pos_);
      radius_ = 0.8 * point_spacing(tree, 3);
      if (!(radius_ > 0)) radius_ = 1e-4;  // all particles coincide
    }
    build_grid();
    alive_.assign(static_cast<std::size_t>(n), 1);
    time_.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
    live_ = n;
  }

  /// The points of `cloud` (object frame) whose field `field` is ≥ `threshold` — e.g. the
  /// procedural clouds' "target" — with their normals if the cloud has them. If the cloud has
  /// no such field, all its points.
  /// \throws InvalidArgument as the constructor (e.g. when no point is selected).
  [[nodiscard]] static DirtModel from_cloud(const mjModel* m, int object_body, const PointCloud<Scalar>& cloud,
                                            const PadGeometry<Scalar>& pad, DirtOptions<Scalar> options = {},
                                            const std::string& field = "target", Scalar threshold = Scalar(0.5)) {
    const auto* f = cloud.field(field);
    std::vector<Index> keep;
    for (Index i = 0; i < cloud.size(); ++i)
      if (f == nullptr || f->values(i) >= threshold) keep.push_back(i);
    Points p(3, static_cast<Index>(keep.size())), nn;
    if (cloud.has_normals()) nn.resize(3, static_cast<Index>(keep.size()));
    for (std::size_t k = 0; k < keep.size(); ++k) {
      p.col(static_cast<Index>(k)) = cloud.positions.col(keep[k]);
      if (cloud.has_normals()) nn.col(static_cast<Index>(k)) = cloud.normals.col(keep[k]);
    }
    return DirtModel(m, object_body, p, nn, pad, std::move(options));
  }

  /// One physics step of the removal rule (file documentation). Returns the number of
  /// particles removed now. Precondition: `m`, `d` are the model the dirt was built for and
  /// its data, after `mj_step` or `mj_forward`.
  Index update(const mjModel* m, const mjData* d) noexcept {
    removed_now_ = 0;
    double force = 0;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (c.efc_address < 0) continue;
      const bool ours = (c.geom1 == pad_.geom && c.geom2 >= 0 && c.geom2 < ngeom_ && object_geom_[static_cast<std::size_t>(c.geom2)]) ||
                        (c.geom2 == pad_.geom && c.geom1 >= 0 && c.geom1 < ngeom_ && object_geom_[static_cast<std::size_t>(c.geom1)]);
      if (!ours) continue;
      mjtNum f[6];
      mj_contactForce(m, d, i, f);
      force += f[0];
    }
    force_ = force;
    pressed_ = force >= static_cast<double>(opt_.min_normal_force);
    if (!pressed_ || live_ == 0) return 0;

    Eigen::Vector3d c = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::UnitZ();
    pad_face(d, c, a);
    Eigen::Matrix3d Rb = Eigen::Matrix3d::Identity();
    Eigen::Vector3d tb = Eigen::Vector3d::Zero();
    body_pose(d, Rb, tb);
    const Eigen::Vector3d co = Rb.transpose() * (c - tb), ao = Rb.transpose() * a;
    const Eigen::Vector3d gpos(d->geom_xpos[3 * pad_.geom], d->geom_xpos[3 * pad_.geom + 1], d->geom_xpos[3 * pad_.geom + 2]);
    const Eigen::Vector3d go = Rb.transpose() * (gpos - tb);
    const double R = static_cast<double>(pad_.radius), tol = static_cast<double>(pad_.tolerance);
    Eigen::Vector3d ext;
    for (int i = 0; i < 3; ++i) ext[i] = R * std::sqrt(std::max(0.0, 1.0 - ao[i] * ao[i])) + tol * std::abs(ao[i]);
    std::array<Index, 3> lo{}, hi{};
    if (!cell_range(co - ext, co + ext, lo, hi)) return 0;
    const bool facing = opt_.require_facing && nrm_.cols() != 0;
    const double now = d->time;
    for (Index z = lo[2]; z <= hi[2]; ++z)
      for (Index y = lo[1]; y <= hi[1]; ++y)
        for (Index x = lo[0]; x <= hi[0]; ++x) {
          const Index cell = (z * dims_[1] + y) * dims_[0] + x;
          const Index start = cell_start_[static_cast<std::size_t>(cell)];
          Index& live = cell_live_[static_cast<std::size_t>(cell)];
          for (Index j = start; j < start + live;) {
            const Index k = items_[static_cast<std::size_t>(j)];
            const Eigen::Vector3d dx = pos_.col(k) - co;
            const double along = dx.dot(ao);
            const double radial2 = dx.squaredNorm() - along * along;
            if (std::abs(along) <= tol && radial2 <= R * R && (!facing || nrm_.col(k).dot(go - pos_.col(k)) > 0)) {
              alive_[static_cast<std::size_t>(k)] = 0;
              time_[static_cast<std::size_t>(k)] = now;
              std::swap(items_[static_cast<std::size_t>(j)], items_[static_cast<std::size_t>(start + live - 1)]);
              --live;
              ++removed_now_;
            } else {
              ++j;
            }
          }
        }
    live_ -= removed_now_;
    return removed_now_;
  }

  /// All particles alive again, times and counters cleared.
  void reset() noexcept {
    std::copy(items_initial_.begin(), items_initial_.end(), items_.begin());
    for (std::size_t c = 0; c < cell_live_.size(); ++c) cell_live_[c] = cell_start_[c + 1] - cell_start_[c];
    std::fill(alive_.begin(), alive_.end(), char(1));
    std::fill(time_.begin(), time_.end(), std::numeric_limits<double>::infinity());
    live_ = size();
    removed_now_ = 0;
    force_ = 0;
    pressed_ = false;
  }

  /// The camera's colour rule (file documentation); `hit` in world coordinates.
  bool color_at(const mjModel*, const mjData* d, const RayHit& hit, Rgb& color) const noexcept {
    if (hit.geom < 0 || hit.geom >= ngeom_ || !object_geom_[static_cast<std::size_t>(hit.geom)] || live_ == 0)
      return false;
    Eigen::Matrix3d Rb = Eigen::Matrix3d::Identity();
    Eigen::Vector3d tb = Eigen::Vector3d::Zero();
    body_pose(d, Rb, tb);
    const Eigen::Vector3d q = Rb.transpose() * (hit.point - tb);
    const Eigen::Vector3d nq = Rb.transpose() * hit.normal;
    const Eigen::Vector3d e = Eigen::Vector3d::Constant(radius_);
    std::array<Index, 3> lo{}, hi{};
    if (!cell_range(q - e, q + e, lo, hi)) return false;
    const double r2 = radius_ * radius_;
    const bool facing = nrm_.cols() != 0;
    for (Index z = lo[2]; z <= hi[2]; ++z)
      for (Index y = lo[1]; y <= hi[1]; ++y)
        for (Index x = lo[0]; x <= hi[0]; ++x) {
          const Index cell = (z * dims_[1] + y) * dims_[0] + x;
          const Index start = cell_start_[static_cast<std::size_t>(cell)];
          const Index live = cell_live_[static_cast<std::size_t>(cell)];
          for (Index j = start; j < start + live; ++j) {
            const Index k = items_[static_cast<std::size_t>(j)];
            if ((pos_.col(k) - q).squaredNorm() <= r2 && (!facing || nrm_.col(k).dot(nq) > 0)) {
              color = opt_.color;
              return true;
            }
          }
        }
    return false;
  }

  /// A colour hook for `RayCastCamera::set_color_hook`. It refers to this object: keep the
  /// DirtModel alive and in place (not moved) while the camera uses it.
  [[nodiscard]] ColorHook color_hook() const {
    return [this](const mjModel* m, const mjData* d, const RayHit& hit, Rgb& c) { return color_at(m, d, hit, c); };
  }

  /// The pad face centre c and unit axis a (world) at the state in `d`.
  void pad_face(const mjData* d, Eigen::Vector3d& centre, Eigen::Vector3d& axis) const noexcept {
    if (pad_.site >= 0) {
      const mjtNum* p = d->site_xpos + 3 * pad_.site;
      const mjtNum* R = d->site_xmat + 9 * pad_.site;
      centre = Eigen::Vector3d(p[0], p[1], p[2]);
      axis = Eigen::Vector3d(R[2], R[5], R[8]);  // z column of the row-major matrix
    } else {
      const mjtNum* p = d->geom_xpos + 3 * pad_.geom;
      const mjtNum* R = d->geom_xmat + 9 * pad_.geom;
      axis = Eigen::Vector3d(R[2], R[5], R[8]);
      centre = Eigen::Vector3d(p[0], p[1], p[2]) + static_cast<double>(pad_.face_offset) * axis;
    }
  }

  /// Particles as a coloured cloud in the world frame at the state in `d`: the live ones in
  /// the dirt colour (normals if the particles have them). With `alive_only = false` all of
  /// them, removed ones grey (128, 128, 128), with a field "alive" (1/0) and a field
  /// "removal_time" (s; −1 while alive). For snapshots (PLY); allocates.
  [[nodiscard]] PointCloud<Scalar> world_cloud(const mjData* d, bool alive_only = true) const {
    Eigen::Matrix3d Rb = Eigen::Matrix3d::Identity();
    Eigen::Vector3d tb = Eigen::Vector3d::Zero();
    body_pose(d, Rb, tb);
    const Index n = alive_only ? live_ : size();
    PointCloud<Scalar> out;
    out.positions.resize(3, n);
    out.colors.resize(3, n);
    if (nrm_.cols() != 0) out.normals.resize(3, n);
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1> alive_field(n), time_field(n);
    Index j = 0;
    for (Index i = 0; i < size(); ++i) {
      const bool a = alive_[static_cast<std::size_t>(i)] != 0;
      if (alive_only && !a) continue;
      const Eigen::Vector3d p = Rb * pos_.col(i) + tb;
      for (Index r = 0; r < 3; ++r) out.positions(r, j) = Scalar(p[r]);
      if (nrm_.cols() != 0) {
        const Eigen::Vector3d nn = Rb * nrm_.col(i);
        for (Index r = 0; r < 3; ++r) out.normals(r, j) = Scalar(nn[r]);
      }
      const Rgb c = a ? opt_.color : Rgb{128, 128, 128};
      out.colors(0, j) = c.r;
      out.colors(1, j) = c.g;
      out.colors(2, j) = c.b;
      alive_field(j) = a ? Scalar(1) : Scalar(0);
      time_field(j) = a ? Scalar(-1) : Scalar(time_[static_cast<std::size_t>(i)]);
      ++j;
    }
    if (!alive_only) {
      out.set_field("alive", alive_field);
      out.set_field("removal_time", time_field);
    }
    return out;
  }

  [[nodiscard]] Index size() const noexcept { return pos_.cols(); }
  [[nodiscard]] Index live_count() const noexcept { return live_; }
  [[nodiscard]] Index removed_count() const noexcept { return size() - live_; }
  /// live / total.
  [[nodiscard]] Scalar remaining_fraction() const noexcept { return Scalar(double(live_) / double(size())); }
  /// Removed by the last update().
  [[nodiscard]] Index removed_last_update() const noexcept { return removed_now_; }
  /// Total pad–object normal force F of the last update() (N).
  [[nodiscard]] Scalar last_normal_force() const noexcept { return Scalar(force_); }
  /// F ≥ min_normal_force at the last update().
  [[nodiscard]] bool last_pressed() const noexcept { return pressed_; }
  [[nodiscard]] bool alive(Index i) const noexcept { return alive_[static_cast<std::size_t>(i)] != 0; }
  /// d->time when particle i was removed; +∞ while it is alive.
  [[nodiscard]] double removal_time(Index i) const noexcept { return time_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] const std::vector<double>& removal_times() const noexcept { return time_; }
  /// Object-frame positions and normals (3 × n, normals possibly empty).
  [[nodiscard]] const Eigen::Matrix<double, 3, Eigen::Dynamic>& object_positions() const noexcept { return pos_; }
  [[nodiscard]] const Eigen::Matrix<double, 3, Eigen::Dynamic>& object_normals() const noexcept { return nrm_; }
  /// The radius the camera paints around a live particle (m), automatic or given.
  [[nodiscard]] double particle_radius() const noexcept { return radius_; }
  [[nodiscard]] int object_body() const noexcept { return body_; }
  [[nodiscard]] bool is_object_geom(int g) const noexcept {
    return g >= 0 && g < ngeom_ && object_geom_[static_cast<std::size_t>(g)] != 0;
  }
  [[nodiscard]] const PadGeometry<Scalar>& pad() const noexcept { return pad_; }
  [[nodiscard]] const DirtOptions<Scalar>& options() const noexcept { return opt_; }

 private:
  void body_pose(const mjData* d, Eigen::Matrix3d& R, Eigen::Vector3d& t) const noexcept {
    const mjtNum* p = d->xpos + 3 * body_;
    const mjtNum* M = d->xmat + 9 * body_;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = M[3 * r + c];
    t = Eigen::Vector3d(p[0], p[1], p[2]);
  }

  /// Cells meeting the box [a, b] (object frame), clamped; false if none.
  bool cell_range(const Eigen::Vector3d& a, const Eigen::Vector3d& b, std::array<Index, 3>& lo,
                  std::array<Index, 3>& hi) const noexcept {
    for (int i = 0; i < 3; ++i) {
      const double fa = std::floor((a[i] - origin_[i]) / cell_), fb = std::floor((b[i] - origin_[i]) / cell_);
      if (!(fb >= 0) || !(fa < double(dims_[static_cast<std::size_t>(i)]))) return false;
      lo[static_cast<std::size_t>(i)] = static_cast<Index>(std::max(0.0, fa));
      hi[static_cast<std::size_t>(i)] = static_cast<Index>(std::min(double(dims_[static_cast<std::size_t>(i)] - 1), fb));
    }
    return true;
  }

  void build_grid() {
    const Index n = size();
    const Eigen::Vector3d mn = pos_.rowwise().minCoeff(), mx = pos_.rowwise().maxCoeff();
    cell_ = radius_;
    const double max_cells = 8.0 * double(n) + 4096.0;
    for (;;) {
      double total = 1;
      for (int i = 0; i < 3; ++i) {
        dims_[static_cast<std::size_t>(i)] = static_cast<Index>(std::floor((mx[i] - mn[i]) / cell_)) + 1;
        total *= double(dims_[static_cast<std::size_t>(i)]);
      }
      if (total <= max_cells) break;
      cell_ *= 1.5;
    }
    origin_ = mn;
    const Index ncell = dims_[0] * dims_[1] * dims_[2];
    std::vector<Index> cell_of(static_cast<std::size_t>(n));
    cell_start_.assign(static_cast<std::size_t>(ncell + 1), 0);
    for (Index k = 0; k < n; ++k) {
      Index idx[3];
      for (int i = 0; i < 3; ++i)
        idx[i] = std::clamp<Index>(static_cast<Index>(std::floor((pos_(i, k) - origin_[i]) / cell_)), 0,
                                   dims_[static_cast<std::size_t>(i)] - 1);
      const Index c = (idx[2] * dims_[1] + idx[1]) * dims_[0] + idx[0];
      cell_of[static_cast<std::size_t>(k)] = c;
      ++cell_start_[static_cast<std::size_t>(c + 1)];
    }
    for (Index c = 0; c < ncell; ++c) cell_start_[static_cast<std::size_t>(c + 1)] += cell_start_[static_cast<std::size_t>(c)];
    items_initial_.assign(static_cast<std::size_t>(n), 0);
    std::vector<Index> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (Index k = 0; k < n; ++k) items_initial_[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[static_cast<std::size_t>(k)])]++)] = k;
    items_ = items_initial_;
    cell_live_.assign(static_cast<std::size_t>(ncell), 0);
    for (Index c = 0; c < ncell; ++c)
      cell_live_[static_cast<std::size_t>(c)] = cell_start_[static_cast<std::size_t>(c + 1)] - cell_start_[static_cast<std::size_t>(c)];
  }

  PadGeometry<Scalar> pad_;
  DirtOptions<Scalar> opt_;
  int body_ = 0;
  int ngeom_ = 0;
  std::vector<char> object_geom_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> pos_, nrm_;
  double radius_ = 0;
  // Grid (object frame): cell c holds items_[cell_start_[c] .. cell_start_[c+1]), its live
  // particles first (cell_live_[c] of them).
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_ = 1;
  std::array<Index, 3> dims_{1, 1, 1};
  std::vector<Index> cell_start_, items_, items_initial_, cell_live_;
  std::vector<char> alive_;
  std::vector<double> time_;
  Index live_ = 0;
  Index removed_now_ = 0;
  double force_ = 0;
  bool pressed_ = false;
};

using DirtModeld = DirtModel<double>;
using DirtModelf = DirtModel<float>;

}  // namespace tec::sim
