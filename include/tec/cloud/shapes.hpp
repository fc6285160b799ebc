#pragma once
/// \file
/// Procedural kitchenware clouds (§VI of the paper: a plate, a cup and the bunny were
/// explored; the real clouds were partial and noisy, from one RGB-D frame): a plate, a bowl
/// and a cup as surfaces of revolution with the sizes of real kitchenware, as full clouds and
/// as partial single-view clouds with depth noise, with a "dirt" target painted in red.
///
/// ## Frame, units, sampling
/// Metres. Each object stands on the table plane z = 0 with its axis of revolution on the
/// z axis. Points are placed on rings: along each profile segment, rings every ≈ `spacing`
/// of arc length (at the midpoints of equal sub-arcs), and on a ring of radius r,
/// max(1, round(2πr / spacing)) points at equal angles, each ring turned by a golden-ratio
/// fraction of its angular step. The result is deterministic and close to uniform: about one
/// point per spacing² of area, nearest neighbours ≈ 0.7–1 spacing apart. Normals are unit and
/// point to the side a camera and a sponge see (out of the material). Colours: `color` for
/// the object, pure red (255, 0, 0) on the dirt; field "target" is 1 on the dirt, 0 elsewhere
/// (`rules::pure_red()` on the colours gives the same vector).
///
/// ## Exact geometry (a later collision model must match this)
/// Radii are distances from the z axis, r = √(x² + y²).
/// - **Plate** (`PlateParams`: diameter D = 0.26, base_diameter B = 0.18, rim_height h = 0.02,
///   thickness t = 0.004). Top surface: the flat disk z = t for r ≤ B/2, then the straight
///   cone from (r, z) = (B/2, t) to (D/2, h). The solid is everything between z = 0 and that
///   top surface for r ≤ D/2 (the underside of the rim is filled: nothing fits under a plate
///   on a table). The cloud is the top surface only (what a sponge cleans).
/// - **Bowl** (`BowlParams`: rim_diameter A = 0.16 (inner, at the rim), depth d = 0.065,
///   wall_thickness w = 0.005, bottom_thickness b = 0.003). The inside is a spherical cap of
///   radius R_i = ((A/2)² + d²) / (2d) centred on the axis at z_c = b + R_i, from its lowest
///   point z = b up to the rim plane z_r = b + d. The solid is the spherical shell
///   R_i ≤ |x − c| ≤ R_o = R_i + w clipped to 0 ≤ z ≤ z_r: its flat foot is the disk z = 0,
///   r ≤ √(R_o² − z_c²), its lip the annulus z = z_r, A/2 ≤ r ≤ √(R_o² − (z_c − z_r)²).
///   Requires d ≤ A/2 (at most a hemisphere) and b < w (so the shell reaches the table).
///   `bowl_geometry()` gives these numbers (defaults: R_i = 81.73 mm, z_c = 84.73 mm,
///   z_r = 68 mm, foot radius 18.5 mm, outer rim radius 85.1 mm). The cloud is the inner cap;
///   with `outer_surface` also the lip and the outer sphere down to the foot.
/// - **Cup** (`CupParams`: diameter D = 0.08 (outer), height H = 0.095, wall_thickness
///   w = 0.003, bottom_thickness b = 0.006). The solid is the cylinder r ≤ D/2, 0 ≤ z ≤ H minus
///   the cavity r < D/2 − w, z > b. The cloud is the inner bottom disk (z = b) and the inner
///   wall (r = D/2 − w); with `outer_surface` also the lip (z = H) and the outer wall
///   (r = D/2). With `handle`, a half torus in the xz-plane on the +x side: centre line the
///   circle of radius `handle_radius` = 0.025 around (D/2, 0, `handle_height` = 0.05), the half
///   with x ≥ D/2, tube radius `handle_tube_radius` = 0.005; the handle's surface inside the
///   wall (r < D/2) is left out. The handle is never dirty.
///
/// Dirt (the target) is only on the cleanable surface (plate top, bowl and cup insides; the
/// cup's outer wall and lip instead with `CupParams::dirt_outside`): a blob (points within
/// `radius` of `center`, 3-D distance), a band (z_min ≤ z ≤ z_max), or strokes (points within
/// `radius` of any of the segments, 3-D distance: drawn letters and marks, e.g. the X of the
/// paper's cup, `cup_x_strokes`; a segment may carry its own half-width, so a blob is a
/// segment of length 0: the plate's drawn shapes, `plate_shape_strokes`, and text on the
/// bowl's wall, `bowl_text_strokes`).
///
/// ## Partial views
/// `partial_view(cloud, camera)` keeps what a depth camera at `camera` looking at `look_at`
/// (default: the centroid) sees: a point is kept if it faces the camera (n · (camera − x) > 0,
/// when the cloud has normals) and is not occluded, tested with a z-buffer in which every
/// point (facing or not: thin walls occlude from both sides) is splatted as a disk of radius
/// `surfel_radius` in its tangent plane; a point is visible if its depth is within
/// `depth_tolerance` of the nearest splat at its pixel (both evaluated at the pixel's centre
/// on their tangent planes). The test is slightly conservative: points within about one
/// surfel radius of an occluding edge (a rim seen from above) or seen at grazing angles
/// (n · ray below ≈ 0.2) may be dropped, much as a real depth camera loses them.
/// Then depth noise: each kept point
/// moves along its viewing ray by ε ~ N(0, σ²) (σ = `noise_sigma`, seeded). Normals are kept
/// as they were (unperturbed); re-estimate them from the noisy points if needed.
///
/// Complexity: clouds O(points); partial_view O(n · (surfel pixels)) ≈ O(25 n) with the
/// default pixel size.
///
/// \code
/// tec::PointCloudd plate = tec::plate_cloud<double>();            // 3 mm spacing
/// tec::BowlParams<double> bowl;  bowl.outer_surface = true;
/// tec::PointCloudd view = tec::partial_view(tec::bowl_cloud(bowl), Eigen::Vector3d(0.3, 0, 0.45));
/// Eigen::VectorXd p = tec::target_from_colors(view, tec::rules::pure_red());
/// \endcode

#include <tec/cloud/mask.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/cloud/target.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tec {

/// Where the dirt (the target) is, on the cleanable surface.
template <RealScalar Scalar>
struct Dirt {
  enum class Kind { none, blob, band, strokes };
  /// A straight piece of a stroke, from `a` to `b` (object frame).
  struct Segment {
    Vector3<Scalar> a = Vector3<Scalar>::Zero(), b = Vector3<Scalar>::Zero();
    Scalar radius = Scalar(-1);  ///< this segment's half-width (< 0: the strokes' `radius`)
  };
  Kind kind = Kind::none;
  Vector3<Scalar> center = Vector3<Scalar>::Zero();  ///< blob centre
  Scalar radius = Scalar(0);                         ///< blob radius, or the strokes' half-width (3-D distance)
  Scalar z_min = Scalar(0), z_max = Scalar(0);       ///< band limits
  std::vector<Segment> segments;                     ///< strokes

  [[nodiscard]] static Dirt none() { return {}; }
  [[nodiscard]] static Dirt blob(const Vector3<Scalar>& c, Scalar r) {
    Dirt d;
    d.kind = Kind::blob;
    d.center = c;
    d.radius = r;
    return d;
  }
  [[nodiscard]] static Dirt band(Scalar lo, Scalar hi) {
    Dirt d;
    d.kind = Kind::band;
    d.z_min = lo;
    d.z_max = hi;
    return d;
  }
  /// Strokes of half-width `r` along `segs` (each a polyline piece; a curved stroke is many;
  /// a segment with its own `radius` ≥ 0 keeps it).
  [[nodiscard]] static Dirt strokes(std::vector<Segment> segs, Scalar r) {
    Dirt d;
    d.kind = Kind::strokes;
    d.segments = std::move(segs);
    d.radius = r;
    return d;
  }
  [[nodiscard]] bool contains(const Vector3<Scalar>& x) const {
    switch (kind) {
      case Kind::blob: return (x - center).squaredNorm() <= radius * radius;
      case Kind::band: return x.z() >= z_min && x.z() <= z_max;
      case Kind::strokes:
        for (const Segment& s : segments) {
          const Vector3<Scalar> ab = s.b - s.a;
          const Scalar l2 = ab.squaredNorm();
          const Scalar t = l2 > Scalar(0) ? std::clamp((x - s.a).dot(ab) / l2, Scalar(0), Scalar(1)) : Scalar(0);
          const Scalar r = s.radius >= Scalar(0) ? s.radius : radius;
          if ((x - s.a - t * ab).squaredNorm() <= r * r) return true;
        }
        return false;
      case Kind::none: break;
    }
    return false;
  }
};

/// A plate: see the file's documentation for the exact geometry.
template <RealScalar Scalar>
struct PlateParams {
  Scalar diameter = Scalar(0.26);       ///< outer diameter, at the rim's top edge
  Scalar base_diameter = Scalar(0.18);  ///< diameter of the flat part
  Scalar rim_height = Scalar(0.02);     ///< z of the rim's top edge
  Scalar thickness = Scalar(0.004);     ///< z of the flat part's top surface
  Rgb color{235, 235, 228};
  Dirt<Scalar> dirt = Dirt<Scalar>::blob(Vector3<Scalar>(Scalar(0.03), Scalar(0.02), Scalar(0.004)), Scalar(0.045));
};

/// A bowl: see the file's documentation for the exact geometry.
template <RealScalar Scalar>
struct BowlParams {
  Scalar rim_diameter = Scalar(0.16);     ///< inner diameter at the rim
  Scalar depth = Scalar(0.065);           ///< from the rim plane down to the inner bottom
  Scalar wall_thickness = Scalar(0.005);
  Scalar bottom_thickness = Scalar(0.003);  ///< z of the inner bottom (< wall_thickness)
  bool outer_surface = false;             ///< also the lip and the outer sphere
  Rgb color{225, 230, 240};
  Dirt<Scalar> dirt = Dirt<Scalar>::band(Scalar(0.015), Scalar(0.04));
};

/// A cup: see the file's documentation for the exact geometry.
template <RealScalar Scalar>
struct CupParams {
  Scalar diameter = Scalar(0.08);          ///< outer diameter
  Scalar height = Scalar(0.095);
  Scalar wall_thickness = Scalar(0.003);
  Scalar bottom_thickness = Scalar(0.006);  ///< z of the inner bottom
  bool outer_surface = false;              ///< also the lip and the outer wall
  bool handle = false;                     ///< a half-torus handle on the +x side
  Scalar handle_radius = Scalar(0.025);    ///< radius of the handle's centre circle
  Scalar handle_tube_radius = Scalar(0.005);
  Scalar handle_height = Scalar(0.05);     ///< z of the handle's centre
  /// The dirt on the outer wall and the lip (needs `outer_surface`) instead of the inside:
  /// the paper's cup (§V-C, Fig. 12) has its X on the outer wall.
  bool dirt_outside = false;
  Rgb color{240, 240, 235};
  Dirt<Scalar> dirt = Dirt<Scalar>::band(Scalar(0.035), Scalar(0.075));
};

/// The derived numbers of a bowl (metres).
template <RealScalar Scalar>
struct BowlGeometry {
  Scalar inner_radius;      ///< R_i, sphere of the inside
  Scalar outer_radius;      ///< R_o = R_i + wall_thickness
  Scalar center_z;          ///< z_c of both spheres' centre (0, 0, z_c)
  Scalar rim_z;             ///< z_r of the rim plane
  Scalar rim_radius;        ///< inner radius at the rim (rim_diameter / 2)
  Scalar outer_rim_radius;  ///< outer radius of the lip
  Scalar foot_radius;       ///< radius of the flat foot at z = 0
};

namespace detail::shapes {

template <RealScalar Scalar>
void require_positive(Scalar v, const char* shape, const char* name) {
  if (!(v > Scalar(0)) || !std::isfinite(static_cast<double>(v)))
    throw InvalidArgument(std::string(shape) + ": " + name + " = " + std::to_string(static_cast<double>(v)) +
                          " must be finite and > 0");
}

template <RealScalar Scalar>
constexpr Scalar pi() {
  return Scalar(3.14159265358979323846264338327950288L);
}

/// Collects points, normals and which of them are cleanable.
template <RealScalar Scalar>
struct Builder {
  std::vector<Vector3<Scalar>> points;
  std::vector<Vector3<Scalar>> normals;
  std::vector<bool> cleanable;
  Scalar spacing;
  Index ring_counter = 0;

  void add(const Vector3<Scalar>& p, const Vector3<Scalar>& n, bool clean) {
    points.push_back(p);
    normals.push_back(n);
    cleanable.push_back(clean);
  }

  /// Rings along a profile: at(t) for t ∈ [0, 1] gives (r, z, n_r, n_z), the profile point
  /// and its unit normal in the (r, z) half-plane; `length` is the profile's arc length.
  template <class Profile>
  void revolve(const Profile& at, Scalar length, bool clean) {
    using std::cos;
    using std::round;
    using std::sin;
    const auto rings = std::max<Index>(1, static_cast<Index>(round(length / spacing)));
    for (Index k = 0; k < rings; ++k) {
      const auto [r, z, nr, nz] = at((Scalar(k) + Scalar(0.5)) / Scalar(rings));
      const auto count = std::max<Index>(1, static_cast<Index>(round(Scalar(2) * pi<Scalar>() * r / spacing)));
      // Golden-ratio turn of each ring (decorrelates neighbouring rings).
      const Scalar offset = Scalar(0.6180339887498949) * Scalar(ring_counter++);
      const Scalar turn = offset - Scalar(static_cast<Index>(offset));
      for (Index j = 0; j < count; ++j) {
        const Scalar phi = Scalar(2) * pi<Scalar>() * (Scalar(j) + turn) / Scalar(count);
        const Scalar c = cos(phi), s = sin(phi);
        add(Vector3<Scalar>(r * c, r * s, z), Vector3<Scalar>(nr * c, nr * s, nz), clean);
      }
    }
  }

  /// A straight profile segment from (r0, z0) to (r1, z1); the normal is the tangent turned
  /// by +90° in the (r, z) plane, times `side` (+1 or −1).
  void segment(Scalar r0, Scalar z0, Scalar r1, Scalar z1, Scalar side, bool clean) {
    using std::sqrt;
    const Scalar dr = r1 - r0, dz = z1 - z0;
    const Scalar length = sqrt(dr * dr + dz * dz);
    if (!(length > Scalar(0))) return;
    const Scalar nr = -dz / length * side, nz = dr / length * side;
    revolve([&](Scalar t) { return std::array<Scalar, 4>{r0 + t * dr, z0 + t * dz, nr, nz}; }, length, clean);
  }

  /// A circular profile arc around (0, zc) of radius rho: polar angle ψ from the −z
  /// direction, ψ0 → ψ1; point (rho sin ψ, zc − rho cos ψ); normal towards the centre
  /// (side = +1) or away from it (side = −1).
  void arc(Scalar zc, Scalar rho, Scalar psi0, Scalar psi1, Scalar side, bool clean) {
    using std::abs;
    using std::cos;
    using std::sin;
    revolve(
        [&](Scalar t) {
          const Scalar psi = psi0 + t * (psi1 - psi0);
          const Scalar s = sin(psi), c = cos(psi);
          return std::array<Scalar, 4>{rho * s, zc - rho * c, -s * side, c * side};
        },
        rho * abs(psi1 - psi0), clean);
  }

  [[nodiscard]] PointCloud<Scalar> finish(const Rgb& color, const Dirt<Scalar>& dirt) const {
    PointCloud<Scalar> cloud;
    const auto n = static_cast<Index>(points.size());
    cloud.positions.resize(3, n);
    cloud.normals.resize(3, n);
    cloud.colors.resize(3, n);
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1> target(n);
    for (Index i = 0; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      cloud.positions.col(i) = points[ui];
      cloud.normals.col(i) = normals[ui];
      const bool dirty = cleanable[ui] && dirt.contains(points[ui]);
      target(i) = dirty ? Scalar(1) : Scalar(0);
      if (dirty)
        cloud.colors.col(i) << 255, 0, 0;
      else
        cloud.colors.col(i) << color.r, color.g, color.b;
    }
    cloud.set_field("target", std::move(target));
    return cloud;
  }
};

inline void check_color(const Rgb& color, const char* shape) {
  if (color.r == 255)
    throw InvalidArgument(std::string(shape) + ": the object colour has red = 255, which reads back as pure-red dirt");
}

}  // namespace detail::shapes

/// Derived numbers of a bowl; throws InvalidArgument for parameters outside their domain
/// (non-positive sizes, depth > rim_diameter / 2, bottom_thickness ≥ wall_thickness).
template <RealScalar Scalar>
[[nodiscard]] BowlGeometry<Scalar> bowl_geometry(const BowlParams<Scalar>& p) {
  using std::sqrt;
  namespace s = detail::shapes;
  s::require_positive(p.rim_diameter, "bowl", "rim_diameter");
  s::require_positive(p.depth, "bowl", "depth");
  s::require_positive(p.wall_thickness, "bowl", "wall_thickness");
  s::require_positive(p.bottom_thickness, "bowl", "bottom_thickness");
  const Scalar a = p.rim_diameter / Scalar(2);
  if (p.depth > a)
    throw InvalidArgument("bowl: depth " + std::to_string(static_cast<double>(p.depth)) +
                          " exceeds rim_diameter / 2 (the inside would be more than a hemisphere)");
  if (!(p.bottom_thickness < p.wall_thickness))
    throw InvalidArgument("bowl: bottom_thickness must be < wall_thickness, or the outer sphere does not reach "
                          "the table z = 0");
  BowlGeometry<Scalar> g;
  g.inner_radius = (a * a + p.depth * p.depth) / (Scalar(2) * p.depth);
  g.outer_radius = g.inner_radius + p.wall_thickness;
  g.center_z = p.bottom_thickness + g.inner_radius;
  g.rim_z = p.bottom_thickness + p.depth;
  g.rim_radius = a;
  const Scalar dz = g.center_z - g.rim_z;
  g.outer_rim_radius = sqrt(g.outer_radius * g.outer_radius - dz * dz);
  g.foot_radius = sqrt(g.outer_radius * g.outer_radius - g.center_z * g.center_z);
  return g;
}

/// The plate's top surface sampled at ≈ `spacing` (see the file's documentation).
/// Throws InvalidArgument for non-positive sizes, base_diameter ≥ diameter, thickness ≥
/// rim_height, or an object colour with red = 255.
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> plate_cloud(const PlateParams<Scalar>& p = {}, Scalar spacing = Scalar(0.003)) {
  namespace s = detail::shapes;
  s::require_positive(spacing, "plate", "spacing");
  s::require_positive(p.diameter, "plate", "diameter");
  s::require_positive(p.base_diameter, "plate", "base_diameter");
  s::require_positive(p.rim_height, "plate", "rim_height");
  s::require_positive(p.thickness, "plate", "thickness");
  if (!(p.base_diameter < p.diameter)) throw InvalidArgument("plate: base_diameter must be < diameter");
  if (!(p.thickness < p.rim_height)) throw InvalidArgument("plate: thickness must be < rim_height");
  s::check_color(p.color, "plate");
  s::Builder<Scalar> b{{}, {}, {}, spacing};
  const Scalar rb = p.base_diameter / Scalar(2), R = p.diameter / Scalar(2);
  b.segment(Scalar(0), p.thickness, rb, p.thickness, Scalar(1), true);  // flat, normal +z
  b.segment(rb, p.thickness, R, p.rim_height, Scalar(1), true);         // rim, normal up and in
  return b.finish(p.color, p.dirt);
}

/// The bowl's inside (and with `outer_surface` its lip and outside) sampled at ≈ `spacing`.
/// Throws as `bowl_geometry`, and for a non-positive spacing or red = 255 colour.
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> bowl_cloud(const BowlParams<Scalar>& p = {}, Scalar spacing = Scalar(0.003)) {
  using std::asin;
  namespace s = detail::shapes;
  s::require_positive(spacing, "bowl", "spacing");
  s::check_color(p.color, "bowl");
  const BowlGeometry<Scalar> g = bowl_geometry(p);
  s::Builder<Scalar> b{{}, {}, {}, spacing};
  const Scalar psi_rim = asin(std::min(Scalar(1), g.rim_radius / g.inner_radius));
  b.arc(g.center_z, g.inner_radius, Scalar(0), psi_rim, Scalar(1), true);  // inside, normal to the centre
  if (p.outer_surface) {
    b.segment(g.rim_radius, g.rim_z, g.outer_rim_radius, g.rim_z, Scalar(1), false);  // lip, normal +z
    // Outer sphere from the lip down to the foot. Below the centre plane ψ < π/2, so
    // ψ = asin(r / R_o) on both ends (rim_z ≤ z_c).
    const Scalar psi_lip = asin(std::min(Scalar(1), g.outer_rim_radius / g.outer_radius));
    const Scalar psi_foot = asin(std::min(Scalar(1), g.foot_radius / g.outer_radius));
    b.arc(g.center_z, g.outer_radius, psi_foot, psi_lip, Scalar(-1), false);
  }
  return b.finish(p.color, p.dirt);
}

/// The cup's inside (and with `outer_surface` its lip and outer wall; with `handle` its
/// handle) sampled at ≈ `spacing`. Throws InvalidArgument for non-positive sizes, walls
/// thicker than the cup, a handle outside 0 ≤ z ≤ height, or a red = 255 colour.
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> cup_cloud(const CupParams<Scalar>& p = {}, Scalar spacing = Scalar(0.003)) {
  using std::cos;
  using std::round;
  using std::sin;
  namespace s = detail::shapes;
  s::require_positive(spacing, "cup", "spacing");
  s::require_positive(p.diameter, "cup", "diameter");
  s::require_positive(p.height, "cup", "height");
  s::require_positive(p.wall_thickness, "cup", "wall_thickness");
  s::require_positive(p.bottom_thickness, "cup", "bottom_thickness");
  const Scalar R = p.diameter / Scalar(2), ri = R - p.wall_thickness;
  if (!(ri > Scalar(0))) throw InvalidArgument("cup: wall_thickness must be < diameter / 2");
  if (!(p.bottom_thickness < p.height)) throw InvalidArgument("cup: bottom_thickness must be < height");
  s::check_color(p.color, "cup");
  if (p.handle) {
    s::require_positive(p.handle_radius, "cup", "handle_radius");
    s::require_positive(p.handle_tube_radius, "cup", "handle_tube_radius");
    if (!(p.handle_tube_radius < p.handle_radius))
      throw InvalidArgument("cup: handle_tube_radius must be < handle_radius");
    const Scalar reach = p.handle_radius + p.handle_tube_radius;
    if (p.handle_height - reach < Scalar(0) || p.handle_height + reach > p.height)
      throw InvalidArgument("cup: the handle (height ± radius + tube radius) must lie within 0 <= z <= height");
  }
  s::Builder<Scalar> b{{}, {}, {}, spacing};
  if (p.dirt_outside && !p.outer_surface) throw InvalidArgument("cup: dirt_outside needs outer_surface");
  const bool inside = !p.dirt_outside;
  b.segment(Scalar(0), p.bottom_thickness, ri, p.bottom_thickness, Scalar(1), inside);  // inner bottom, +z
  b.segment(ri, p.bottom_thickness, ri, p.height, Scalar(1), inside);                    // inner wall, normal inwards
  if (p.outer_surface) {
    b.segment(ri, p.height, R, p.height, Scalar(1), !inside);  // lip, +z
    b.segment(R, p.height, R, Scalar(0), Scalar(1), !inside);  // outer wall downwards: normal outwards
  }
  if (p.handle) {
    // Half torus around (R, 0, z_h) in the xz-plane: centre line c + Rh (cos α, 0, sin α),
    // α ∈ [−π/2, π/2]; tube angle β: point = centre line + rh (cos β (cos α, 0, sin α) + sin β e_y).
    const Scalar Rh = p.handle_radius, rh = p.handle_tube_radius;
    const Vector3<Scalar> c(R, Scalar(0), p.handle_height);
    const auto tube = std::max<Index>(6, static_cast<Index>(round(Scalar(2) * s::pi<Scalar>() * rh / spacing)));
    for (Index j = 0; j < tube; ++j) {
      const Scalar beta = Scalar(2) * s::pi<Scalar>() * (Scalar(j) + Scalar(0.5)) / Scalar(tube);
      const Scalar rad = Rh + rh * cos(beta);
      const auto along = std::max<Index>(2, static_cast<Index>(round(s::pi<Scalar>() * rad / spacing)));
      for (Index k = 0; k < along; ++k) {
        const Scalar alpha = s::pi<Scalar>() * ((Scalar(k) + Scalar(0.5)) / Scalar(along) - Scalar(0.5));
        const Vector3<Scalar> radial(cos(alpha), Scalar(0), sin(alpha));
        const Vector3<Scalar> n = cos(beta) * radial + sin(beta) * Vector3<Scalar>::UnitY();
        const Vector3<Scalar> x = c + Rh * radial + rh * n;
        if (x.x() * x.x() + x.y() * x.y() < R * R) continue;  // inside the wall
        b.add(x, n, false);
      }
    }
  }
  return b.finish(p.color, p.dirt);
}

/// An X drawn on a cup's outer wall (object frame; pass it to `Dirt::strokes`): two strokes
/// from (φ_c − `half_angle`, `z_low`) to (φ_c + `half_angle`, `z_high`) and mirrored, each
/// following the wall r = `radius` (as helices, in `pieces` straight pieces each, so that the
/// 3-D distance to the stroke is the distance on the wall to within radius · (1 − cos(Δφ/2))).
/// φ_c = `azimuth` (rad, about the cup's axis from +x). Throws for a non-positive radius or
/// fewer than one piece.
template <RealScalar Scalar>
[[nodiscard]] std::vector<typename Dirt<Scalar>::Segment> cup_x_strokes(Scalar radius, Scalar azimuth, Scalar half_angle, Scalar z_low,
                                                                      Scalar z_high, int pieces = 12) {
  if (!(radius > Scalar(0)) || pieces < 1) throw InvalidArgument("cup_x_strokes: radius must be > 0 and pieces >= 1");
  std::vector<typename Dirt<Scalar>::Segment> out;
  auto at = [&](Scalar phi, Scalar z) { return Vector3<Scalar>(radius * std::cos(phi), radius * std::sin(phi), z); };
  for (int side : {-1, 1})
    for (int k = 0; k < pieces; ++k) {
      const Scalar t0 = Scalar(k) / Scalar(pieces), t1 = Scalar(k + 1) / Scalar(pieces);
      const Scalar p0 = azimuth + Scalar(side) * half_angle * (Scalar(2) * t0 - Scalar(1));
      const Scalar p1 = azimuth + Scalar(side) * half_angle * (Scalar(2) * t1 - Scalar(1));
      out.push_back({at(p0, z_low + t0 * (z_high - z_low)), at(p1, z_low + t1 * (z_high - z_low))});
    }
  return out;
}

/// Text in tec's block font (mask.hpp: 5 × 7 cells a glyph, `letter_spacing` empty columns
/// between glyphs) as dirt strokes on a surface: every run of lit cells in a row and in a
/// column becomes a stroke through the cells' centres, one straight piece per cell, so a
/// curved surface is followed to within the sagitta of one cell. `to_surface(u, v)` maps font
/// coordinates (u in cells from the text's left edge, v in cells up from its bottom edge) to
/// the object frame. Give the strokes a half-width of at least 0.71 cell (`Dirt::strokes`) to
/// join a glyph's diagonal cells (R's leg). Throws for a character the font lacks.
template <RealScalar Scalar, class ToSurface>
[[nodiscard]] std::vector<typename Dirt<Scalar>::Segment> text_strokes(std::string_view text, ToSurface&& to_surface,
                                                                     int letter_spacing = 1) {
  constexpr int cols = detail::glyph_columns, rows = detail::glyph_rows;
  std::vector<typename Dirt<Scalar>::Segment> out;
  auto piece = [&](Scalar u0, Scalar v0, Scalar u1, Scalar v1) { out.push_back({to_surface(u0, v0), to_surface(u1, v1)}); };
  for (std::size_t k = 0; k < text.size(); ++k) {
    const detail::Glyph* g = detail::find_glyph(text[k]);
    if (g == nullptr) throw InvalidArgument(std::string("text_strokes: the block font has no glyph for '") + text[k] + "'");
    const Scalar left = Scalar(k) * Scalar(cols + letter_spacing);
    auto lit = [&](int r, int c) { return r >= 0 && r < rows && c >= 0 && c < cols && g->rows[r * cols + c] == '#'; };
    auto centre_u = [&](int c) { return left + Scalar(c) + Scalar(0.5); };
    auto centre_v = [&](int r) { return Scalar(rows - 1 - r) + Scalar(0.5); };  // row 0 is the top
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        if (!lit(r, c)) continue;
        const bool joined = lit(r, c + 1) || lit(r, c - 1) || lit(r + 1, c) || lit(r - 1, c);
        if (lit(r, c + 1)) piece(centre_u(c), centre_v(r), centre_u(c + 1), centre_v(r));
        if (lit(r + 1, c)) piece(centre_u(c), centre_v(r), centre_u(c), centre_v(r + 1));
        if (!joined) piece(centre_u(c), centre_v(r), centre_u(c), centre_v(r));  // a lone cell: a dot
      }
  }
  return out;
}

/// `text` written on a bowl's inner wall (object frame; pass it to `Dirt::strokes`): the
/// glyphs stand upright on the wall, from height `z_low` to `z_high` (the 7 font rows span that
/// arc of the meridian; a cell is as wide as it is high, measured on the circle at mid height),
/// centred on azimuth `azimuth` (rad about the bowl's axis from +x), and read from left to
/// right by someone looking at that wall from the bowl's axis. Throws as `bowl_geometry`, for
/// heights outside the wall (bottom thickness < z_low < z_high < rim) and as `text_strokes`.
template <RealScalar Scalar>
[[nodiscard]] std::vector<typename Dirt<Scalar>::Segment> bowl_text_strokes(const BowlParams<Scalar>& p, std::string_view text,
                                                                          Scalar azimuth, Scalar z_low, Scalar z_high) {
  const BowlGeometry<Scalar> g = bowl_geometry(p);
  if (!(z_low > p.bottom_thickness && z_low < z_high && z_high < g.rim_z))
    throw InvalidArgument("bowl_text_strokes: need " + std::to_string(double(p.bottom_thickness)) + " < z_low = " +
                          std::to_string(double(z_low)) + " < z_high = " + std::to_string(double(z_high)) + " < rim " +
                          std::to_string(double(g.rim_z)) + " m");
  // Polar angle from the bowl's lowest point: z = z_c − R_i cos θ.
  const Scalar th_low = std::acos((g.center_z - z_low) / g.inner_radius), th_high = std::acos((g.center_z - z_high) / g.inner_radius);
  const Scalar cell = g.inner_radius * (th_high - th_low) / Scalar(detail::glyph_rows);  // m of wall per cell
  const Scalar r_mid = g.inner_radius * std::sin((th_low + th_high) / 2);
  constexpr int spacing = 1;  // empty columns between glyphs
  const Scalar width = text.empty() ? Scalar(0) : Scalar(text.size()) * Scalar(detail::glyph_columns + spacing) - Scalar(spacing);
  return text_strokes<Scalar>(text, [&](Scalar u, Scalar v) {
    const Scalar phi = azimuth - (u - width / 2) * cell / r_mid;  // seen from the axis, +u runs clockwise from above
    const Scalar th = th_low + v * cell / g.inner_radius;
    return Vector3<Scalar>(g.inner_radius * std::sin(th) * std::cos(phi), g.inner_radius * std::sin(th) * std::sin(phi),
                           g.center_z - g.inner_radius * std::cos(th));
  }, spacing);
}

/// Drawn shapes on a plate's flat part (object frame; pass them to `Dirt::strokes` with any
/// half-width: every segment carries its own): two round blobs, one 40 mm across and one
/// 24 mm (narrower than a 30 mm pad), a wavy stroke 8 mm wide and a bent stroke 10 mm wide,
/// 26 mm or more apart. They lie within 80 mm of the centre, on the flat part of the default
/// plate (base_diameter 180 mm). Throws if the flat part is smaller than 170 mm across.
template <RealScalar Scalar>
[[nodiscard]] std::vector<typename Dirt<Scalar>::Segment> plate_shape_strokes(const PlateParams<Scalar>& p) {
  if (!(p.base_diameter >= Scalar(0.17)))
    throw InvalidArgument("plate_shape_strokes: the plate's flat part is " + std::to_string(double(p.base_diameter)) +
                          " m across; the shapes need 0.17 m");
  using V = Vector3<Scalar>;
  const Scalar z = p.thickness;
  std::vector<typename Dirt<Scalar>::Segment> out;
  out.push_back({V(Scalar(0.035), Scalar(0.030), z), V(Scalar(0.035), Scalar(0.030), z), Scalar(0.020)});    // blob, 40 mm
  out.push_back({V(Scalar(-0.040), Scalar(-0.040), z), V(Scalar(-0.040), Scalar(-0.040), z), Scalar(0.012)});  // blob, 24 mm
  // A wave of one and a half periods, 8 mm wide, from (−0.065, 0.010) to (−0.005, 0.060).
  constexpr int pieces = 16;
  const Scalar pi = Scalar(3.14159265358979323846);
  for (int k = 0; k < pieces; ++k) {
    auto at = [&](int i) {
      const Scalar t = Scalar(i) / Scalar(pieces);
      const V a(Scalar(-0.065), Scalar(0.010), z), b(Scalar(-0.005), Scalar(0.060), z);
      const V along = b - a, across = V(-along.y(), along.x(), Scalar(0)).normalized();
      return V(a + t * along + Scalar(0.010) * std::sin(Scalar(3) * pi * t) * across);
    };
    out.push_back({at(k), at(k + 1), Scalar(0.004)});
  }
  // A bent stroke (a tick mark), 10 mm wide.
  const V t0(Scalar(0.010), Scalar(-0.060), z), t1(Scalar(0.030), Scalar(-0.035), z), t2(Scalar(0.060), Scalar(-0.045), z);
  out.push_back({t0, t1, Scalar(0.005)});
  out.push_back({t1, t2, Scalar(0.005)});
  return out;
}

// ---- partial single views -----------------------------------------------------------------

/// Settings of `partial_view`.
template <RealScalar Scalar>
struct PartialViewOptions {
  std::optional<Vector3<Scalar>> look_at;  ///< the optical axis aims here (default: the centroid)
  Scalar surfel_radius = Scalar(0.003);    ///< splat radius for occlusion, ≈ the point spacing
  Scalar depth_tolerance = Scalar(0);      ///< 0: surfel_radius / 2
  Scalar pixel_angle = Scalar(0);          ///< z-buffer pixel (rad); 0: surfel_radius / (2 · distance)
  Scalar noise_sigma = Scalar(0.001);      ///< σ of the depth noise along the viewing ray (m)
  std::uint64_t seed = 1;                  ///< of the noise
  bool back_face_culling = true;           ///< drop points facing away (needs normals)
};

/// The part of `cloud` a depth camera at `camera` sees, with depth noise (see the file's
/// documentation). `kept` (optional) receives the indices of the kept points in `cloud`.
/// Throws InvalidArgument for non-positive surfel radius, negative σ, a camera at the
/// look-at point, or a z-buffer larger than 8192 × 8192 pixels (raise pixel_angle).
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> partial_view(const PointCloud<Scalar>& cloud, const Vector3<Scalar>& camera,
                                              const PartialViewOptions<Scalar>& options = {},
                                              std::vector<Index>* kept = nullptr) {
  using std::abs;
  using std::ceil;
  using std::floor;
  using std::sqrt;
  cloud.validate();
  if (!(options.surfel_radius > Scalar(0)))
    throw InvalidArgument("partial_view: surfel_radius must be > 0");
  if (!(options.noise_sigma >= Scalar(0))) throw InvalidArgument("partial_view: noise_sigma must be >= 0");
  const Index n = cloud.size();
  std::vector<Index> visible;
  if (n == 0) {
    if (kept) kept->clear();
    return cloud;
  }
  const Vector3<Scalar> target = options.look_at ? *options.look_at : centroid(cloud.positions);
  const Vector3<Scalar> to_target = target - camera;
  const Scalar distance = sqrt(to_target.squaredNorm());
  if (!(distance > Scalar(0))) throw InvalidArgument("partial_view: the camera is at the look-at point");
  // Camera frame: forward f, right, down (image x, y).
  const Vector3<Scalar> f = to_target / distance;
  Vector3<Scalar> up = Vector3<Scalar>::UnitZ();
  if (abs(f.dot(up)) > Scalar(0.99)) up = Vector3<Scalar>::UnitY();
  const Vector3<Scalar> right = f.cross(up).normalized();
  const Vector3<Scalar> down = f.cross(right);
  const Scalar pixel = options.pixel_angle > Scalar(0) ? options.pixel_angle
                                                        : options.surfel_radius / (Scalar(2) * distance);
  const Scalar tolerance = options.depth_tolerance > Scalar(0) ? options.depth_tolerance
                                                                : options.surfel_radius / Scalar(2);
  const Scalar near_plane = Scalar(1e-6);

  // Camera coordinates and image positions (in pixels, before offsetting).
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> cam(3, n);
  Scalar umin = std::numeric_limits<Scalar>::max(), vmin = umin, umax = -umin, vmax = -umin;
  Scalar max_radius(0);
  for (Index i = 0; i < n; ++i) {
    const Vector3<Scalar> d = cloud.positions.col(i) - camera;
    cam.col(i) << d.dot(right), d.dot(down), d.dot(f);
    if (cam(2, i) <= near_plane) continue;
    const Scalar u = cam(0, i) / cam(2, i) / pixel, v = cam(1, i) / cam(2, i) / pixel;
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
    max_radius = std::max(max_radius, options.surfel_radius / (cam(2, i) * pixel));
  }
  if (umin > umax) {  // everything behind the camera
    if (kept) kept->clear();
    return cloud.select({});
  }
  const Scalar margin = ceil(max_radius) + Scalar(1);
  const Scalar width_px = ceil(umax - umin + Scalar(2) * margin) + Scalar(1);
  const Scalar height_px = ceil(vmax - vmin + Scalar(2) * margin) + Scalar(1);
  if (width_px > Scalar(8192) || height_px > Scalar(8192))
    throw InvalidArgument("partial_view: the z-buffer would be " + std::to_string(static_cast<double>(width_px)) +
                          " x " + std::to_string(static_cast<double>(height_px)) +
                          " pixels; raise pixel_angle or surfel_radius");
  const auto W = static_cast<Index>(width_px), H = static_cast<Index>(height_px);
  const Scalar u0 = umin - margin, v0 = vmin - margin;
  std::vector<Scalar> zbuf(static_cast<std::size_t>(W * H), std::numeric_limits<Scalar>::infinity());

  const bool normals = cloud.has_normals();
  auto camera_normal = [&](Index i) {
    const auto nw = cloud.normals.col(i);
    return Vector3<Scalar>(nw.dot(right), nw.dot(down), nw.dot(f));
  };
  // The tangent plane n · (y − x) = 0 met by the ray through a lateral offset (dx, dy)
  // (metres at the point's depth z): depth z + g_x dx + g_y dy with
  // g = −(n_x, n_y) / (n · (x/z, y/z, 1)) to first order; the slope is clamped at 4
  // (grazing angles). Without normals the splats face the camera (g = 0).
  auto slope = [&](Index i, Scalar z) {
    std::array<Scalar, 2> g{Scalar(0), Scalar(0)};
    if (!normals) return g;
    const Vector3<Scalar> nc = camera_normal(i);
    Scalar along = nc.x() * cam(0, i) / z + nc.y() * cam(1, i) / z + nc.z();
    const Scalar min_along(0.25);
    if (abs(along) < min_along) along = along < Scalar(0) ? -min_along : min_along;
    g[0] = -nc.x() / along;
    g[1] = -nc.y() / along;
    return g;
  };
  // Splat every point as the disk |offset| <= surfel_radius in its tangent plane (an ellipse
  // in the image); the point's own pixel is always covered.
  for (Index i = 0; i < n; ++i) {
    const Scalar z = cam(2, i);
    if (z <= near_plane) continue;
    const Scalar u = cam(0, i) / z / pixel - u0, v = cam(1, i) / z / pixel - v0;
    const Scalar rho = options.surfel_radius / (z * pixel);
    const auto g = slope(i, z);
    const auto ux = static_cast<Index>(floor(u)), vy = static_cast<Index>(floor(v));
    const auto x_lo = static_cast<Index>(floor(u - rho)), x_hi = static_cast<Index>(floor(u + rho));
    const auto y_lo = static_cast<Index>(floor(v - rho)), y_hi = static_cast<Index>(floor(v + rho));
    for (Index y = std::max<Index>(0, y_lo); y <= std::min<Index>(H - 1, y_hi); ++y)
      for (Index x = std::max<Index>(0, x_lo); x <= std::min<Index>(W - 1, x_hi); ++x) {
        const Scalar dx = (Scalar(x) + Scalar(0.5) - u) * pixel * z, dy = (Scalar(y) + Scalar(0.5) - v) * pixel * z;
        const Scalar dz = g[0] * dx + g[1] * dy;
        if (!(x == ux && y == vy) && dx * dx + dy * dy + dz * dz > options.surfel_radius * options.surfel_radius)
          continue;
        Scalar& cell = zbuf[static_cast<std::size_t>(y * W + x)];
        if (z + dz < cell) cell = z + dz;
      }
  }
  // Visibility: facing the camera, and its own splat at its pixel's centre within the
  // tolerance of the nearest splat there.
  for (Index i = 0; i < n; ++i) {
    const Scalar z = cam(2, i);
    if (z <= near_plane) continue;
    if (options.back_face_culling && normals && !(cloud.normals.col(i).dot(camera - cloud.positions.col(i)) > Scalar(0)))
      continue;
    const Scalar u = cam(0, i) / z / pixel - u0, v = cam(1, i) / z / pixel - v0;
    const auto x = static_cast<Index>(floor(u)), y = static_cast<Index>(floor(v));
    const auto g = slope(i, z);
    const Scalar own = z + (g[0] * (Scalar(x) + Scalar(0.5) - u) + g[1] * (Scalar(y) + Scalar(0.5) - v)) * pixel * z;
    if (own <= zbuf[static_cast<std::size_t>(y * W + x)] + tolerance) visible.push_back(i);
  }

  PointCloud<Scalar> out = cloud.select(visible);
  if (options.noise_sigma > Scalar(0)) {
    Random rng(options.seed);
    for (Index k = 0; k < out.size(); ++k) {
      const Vector3<Scalar> ray = (out.positions.col(k) - camera).normalized();
      out.positions.col(k) += options.noise_sigma * rng.normal<Scalar>() * ray;
    }
  }
  if (kept) *kept = std::move(visible);
  return out;
}

}  // namespace tec
