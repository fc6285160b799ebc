#pragma once
/// \file
/// A simulated RGB-D camera on any MuJoCo model: a pinhole camera that ray-casts every pixel
/// with `mj_ray` and returns the single-view point cloud a depth camera would (§V-A1 of the
/// paper: the surface is acquired from one RealSense frame), with depth noise, missing points
/// and the colours of the geoms it hits. It models `tec::hw::PointCloudCamera`, so surface
/// acquisition runs on it exactly as on a real camera.
///
/// ## Frames and conventions
/// - **Camera (optical) frame**, as RealSense/OpenCV: +z forward along the optical axis,
///   +x to the right of the image, +y down the image. The cloud `capture()` fills is in this
///   frame; `world_T_camera` maps it to MuJoCo's world frame. Metres.
/// - **Pixels**: u = 0 … width−1 left to right, v = 0 … height−1 top to bottom; the ray of pixel
///   (u, v) goes through the camera-frame point ((u − cx)/fx, (v − cy)/fy, 1) (OpenCV's
///   convention: integer pixel coordinates are pixel centres). `PinholeIntrinsics::from_fovy`
///   puts the principal point at the image centre, cx = (width − 1)/2, cy = (height − 1)/2,
///   with square pixels fx = fy = (height/2) / tan(fovy/2).
/// - **Mounts**: fixed (`set_pose(world_T_camera)`), on a MuJoCo site (`attach_to_site`:
///   world_T_camera = world_T_site · site_T_camera, read from `d->site_xpos`/`site_xmat` at
///   capture; with site_T_camera = identity the site's z axis is the optical axis and its x
///   axis the image's right), or on a MuJoCo `<camera>` (`attach_to_mujoco_camera`: MuJoCo
///   cameras look along their −z with +y up, so the optical frame is that frame turned by π
///   about x).
///
/// ## What a pixel returns (the order of the tests)
/// 1. `mj_ray` from the camera origin along the pixel's ray, with `geom_groups`,
///    `include_static` and `exclude_body` passed through (MuJoCo's own rules apply too: a geom
///    whose rgba alpha — or its material's — is 0 is invisible to rays; planes are seen from
///    their +z side only). Geoms of a body in `exclude_subtrees` (that body and all its
///    descendants) are skipped. With `culling` (default) the casts use the per-geom functions
///    mj_ray itself calls (mju_rayGeom, mj_rayMesh, mj_rayHfield) with mj_ray's elimination
///    and tie rules, over the geoms whose bounding sphere meets each 8 × 8-pixel tile's
///    frustum (planes, meshes and height fields are never culled): the same depth and geom
///    per pixel as a plain mj_ray, which `culling = false` uses (the tests compare the two
///    pixel by pixel); that path skips excluded subtrees by continuing the ray 1 µm past
///    them. **Default: the camera
///    sees every geom** (all groups, static geoms included, nothing excluded), as a real camera
///    sees the robot; put the robot's geoms in a group you switch off, or list its base in
///    `exclude_subtrees`, to see past it.
/// 2. Range: the pixel is kept iff min_range ≤ z ≤ max_range, z the true depth (camera-frame
///    z of the hit, before noise).
/// 3. Grazing drop-out: dropped iff |cos θ| < `grazing_min_cos`, θ the angle between the ray
///    and the surface normal at the hit. Normals are analytic for planes, spheres, capsules,
///    ellipsoids, cylinders and boxes; for meshes and height fields they come from the
///    neighbouring pixels' hits on the same geom (cross product of the image-space
///    differences); a pixel without such neighbours counts as facing the camera.
/// 4. Random drop-out: dropped with probability `dropout` (one uniform draw per pixel that
///    got this far); and, with `holes` > 0, every pixel inside one of the frame's random
///    hole squares (drawn first, two uniform draws per square).
/// 5. Depth noise along the ray: the hit moves along its (unit) ray by ε ~ N(0, σ²),
///    σ = depth_sigma + depth_sigma_z2 · z² (z the true depth, metres), so the camera-frame
///    depth becomes z + ε/|(x_n, y_n, 1)|. A point pushed to z ≤ 0 is dropped.
/// 6. Colour: the hit geom's rgba (the geom's own rgba when it differs from MuJoCo's default
///    (0.5, 0.5, 0.5, 1) or the geom has no material, else its material's rgba; textures are
///    ignored), each channel round(255 · clamp(c, 0, 1)). Then the colour hook, if set, may
///    override it: it sees the noise-free world hit point, the geom id and the world normal
///    (unit, facing the camera). `tec::sim::DirtModel::color_hook()` paints live dirt red.
/// The random numbers come from one `tec::Random` seeded with `seed` at construction
/// (`reseed()` restarts it), so a capture sequence is reproducible.
///
/// Normals (`with_normals`) are off by default (acquisition estimates them from the points,
/// as it must on a real camera); when on, they are the unit normals above in the camera
/// frame, facing the camera. Fields and alphas of the output cloud are cleared.
///
/// ## Preconditions, cost, memory
/// `m` and `d` outlive the camera; the kinematics in `d` (geom_xpos/xmat, site and camera
/// poses) must be current: `mj_forward` or `mj_kinematics` after changing qpos, or the state
/// `mj_step` leaves (whose positions are those at the start of the step). Single-threaded.
/// Per capture: O(pixels · geoms in view of the pixel's tile) ray–geom tests (O(pixels ·
/// geoms) for `culling = false`: one mj_ray per pixel). Measured (callgrind instructions per
/// capture, load-independent; oblique view of a table scene):
///
/// | scene | size | culled, ideal | culled, `realsense_like()` | plain mj_ray path | bare mj_ray loop |
/// |---|---|---|---|---|---|
/// | 31 primitives | 160 × 120 | 9.0 M | 16.9 M | 92 M | 82 M |
/// | 31 primitives | 320 × 240 | 35 M | 67 M | 369 M | 329 M |
/// | Panda + sponge (18 geoms) | 160 × 120 | 12 M | 17 M | 60 M | 53 M |
/// | Panda + sponge (18 geoms) | 320 × 240 | 49 M | 66 M | 238 M | 213 M |
///
/// i.e. a few ms at 160 × 120 and 10–20 ms at 320 × 240 on one core of this machine (wall
/// medians under a load of 8 on 2 cores: 0.6–8 ms and 12–22 ms; the plain path 14–31 ms
/// and 30–85 ms). Depth noise (a Box–Muller pair per two points) and grazing normals are
/// most of the difference between the ideal and the realistic camera. All
/// per-pixel buffers are allocated at construction; `capture()` allocates nothing except when
/// the output cloud's point count (or attribute set) differs from what it already holds
/// (Eigen reallocates a matrix whose size changes): a capture of an unchanged scene, or with
/// depth noise only, into the same cloud allocates nothing. The colour hook is called without
/// allocation (a `std::function` is invoked, never copied, during capture).
///
/// \code
/// mjModel* m = mj_loadXML("scene.xml", nullptr, err, sizeof err);
/// mjData* d = mj_makeData(m);
/// mj_forward(m, d);
/// tec::sim::CameraOptions<double> opt = tec::sim::CameraOptions<double>::realsense_like();
/// opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(320, 240, 45.0);
/// tec::sim::RayCastCamera<double> camera(m, d, opt);
/// camera.attach_to_site(mj_name2id(m, mjOBJ_SITE, "wrist_camera"));
/// tec::PointCloudd cloud;
/// Eigen::Isometry3d world_T_camera;
/// camera.capture(cloud, world_T_camera);   // cloud in the camera frame
/// \endcode

#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/cloud/target.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/hw/concepts.hpp>

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace tec::sim {

/// Pinhole intrinsics (pixels). See the file documentation for the pixel convention.
template <RealScalar Scalar>
struct PinholeIntrinsics {
  Index width = 160;
  Index height = 120;
  Scalar fx = Scalar(144.85);  ///< focal lengths (pixels)
  Scalar fy = Scalar(144.85);
  Scalar cx = Scalar(79.5);    ///< principal point (pixels)
  Scalar cy = Scalar(59.5);

  /// Square pixels, principal point at the image centre, vertical field of view `fovy_deg`.
  /// \throws InvalidArgument for a non-positive size or a fov outside (0, 180).
  [[nodiscard]] static PinholeIntrinsics from_fovy(Index w, Index h, Scalar fovy_deg) {
    using std::tan;
    if (w < 1 || h < 1)
      throw InvalidArgument("PinholeIntrinsics::from_fovy: image size " + std::to_string(w) + " x " +
                            std::to_string(h) + " must be at least 1 x 1");
    if (!(fovy_deg > Scalar(0) && fovy_deg < Scalar(180)))
      throw InvalidArgument("PinholeIntrinsics::from_fovy: fovy = " + std::to_string(static_cast<double>(fovy_deg)) +
                            " degrees must lie in (0, 180)");
    PinholeIntrinsics k;
    k.width = w;
    k.height = h;
    const Scalar half = fovy_deg * Scalar(3.14159265358979323846) / Scalar(360);
    k.fy = Scalar(h) / Scalar(2) / tan(half);
    k.fx = k.fy;
    k.cx = Scalar(w - 1) / Scalar(2);
    k.cy = Scalar(h - 1) / Scalar(2);
    return k;
  }
};

/// What the colour hook sees of a hit (MuJoCo's world frame, double like MuJoCo).
struct RayHit {
  int geom = -1;                                       ///< hit geom id
  Eigen::Vector3d point = Eigen::Vector3d::Zero();     ///< noise-free hit point (world)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit surface normal facing the camera (world)
  double depth = 0;                                    ///< true camera-frame depth z (m)
};

/// Colour override: return true and set `color` to replace the geom colour of this hit.
/// Must not allocate or throw; called once per kept pixel.
using ColorHook = std::function<bool(const mjModel*, const mjData*, const RayHit&, Rgb&)>;

/// Options of a `RayCastCamera`. Defaults: an ideal camera (no noise, no drop-out) that sees
/// every geom, 160 × 120, 45° vertical field of view, 0.1–3 m.
template <RealScalar Scalar>
struct CameraOptions {
  PinholeIntrinsics<Scalar> intrinsics = PinholeIntrinsics<Scalar>::from_fovy(160, 120, Scalar(45));
  Scalar min_range = Scalar(0.1);   ///< m, on the true depth z
  Scalar max_range = Scalar(3.0);   ///< m
  Scalar depth_sigma = Scalar(0);     ///< σ0 (m) of the noise along the ray
  Scalar depth_sigma_z2 = Scalar(0);  ///< σ2 (1/m): σ = σ0 + σ2 · z²
  Scalar dropout = Scalar(0);         ///< probability a pixel is lost, in [0, 1]
  /// Holes: per frame, round(holes · pixels / hole_size²) squares of hole_size × hole_size
  /// pixels at uniformly random places lose every pixel (a stereo camera's patches without
  /// texture or with glare). Squares may overlap, so the area lost is at most `holes`.
  Scalar holes = Scalar(0);           ///< fraction of the image, in [0, 1]
  int hole_size = 8;                  ///< pixels, >= 1
  Scalar grazing_min_cos = Scalar(0); ///< drop when |cos(incidence)| is below this, in [0, 1)
  std::uint64_t seed = 1;             ///< of the noise and drop-out draws
  bool with_colors = true;            ///< fill cloud.colors
  bool with_normals = false;          ///< fill cloud.normals (camera frame)
  std::array<bool, mjNGROUP> geom_groups{true, true, true, true, true, true};  ///< visible geom groups
  bool include_static = true;         ///< mj_ray's flg_static. In MuJoCo 2.2.2, false hides the world
                                      ///< body's own geoms (a table, the floor); later versions also hide
                                      ///< bodies welded to the world.
  int exclude_body = -1;              ///< mj_ray's bodyexclude: this body's own geoms are invisible
  std::vector<int> exclude_subtrees;  ///< these bodies and all their descendants are invisible
  bool culling = true;                ///< cast against the geoms in view of each 8 × 8 tile (same result, faster);
                                      ///< false: one plain mj_ray per pixel

  /// Plausible RealSense-D415-like figures (order of magnitude, not a calibration):
  /// σ = 0.5 mm + 2e-3 · z² (1 mm at 0.5 m), 1% random drop-out, drop beyond 80° incidence,
  /// range 0.16–3 m.
  [[nodiscard]] static CameraOptions realsense_like() {
    CameraOptions o;
    o.min_range = Scalar(0.16);
    o.depth_sigma = Scalar(0.0005);
    o.depth_sigma_z2 = Scalar(0.002);
    o.dropout = Scalar(0.01);
    o.grazing_min_cos = Scalar(0.1736);  // cos 80°
    return o;
  }
};

/// Counts of the last capture.
struct CaptureStats {
  Index pixels = 0;          ///< width · height
  Index hits = 0;            ///< rays that hit a visible geom
  Index out_of_range = 0;    ///< hits outside [min_range, max_range]
  Index grazing = 0;         ///< dropped for the incidence angle
  Index dropped = 0;         ///< dropped at random
  Index in_holes = 0;        ///< lost in a hole square (CameraOptions::holes)
  Index noise_rejected = 0;  ///< pushed to z ≤ 0 by noise
  Index points = 0;          ///< points returned
};

/// Ray-casting RGB-D camera on a MuJoCo model; see the file documentation.
template <RealScalar Scalar_>
class RayCastCamera {
 public:
  using Scalar = Scalar_;
  using Isometry = Eigen::Transform<Scalar, 3, Eigen::Isometry>;

  enum class Mount { fixed, site, mujoco_camera };

  /// \throws InvalidArgument for null m/d, bad intrinsics or ranges, σ < 0, dropout outside
  ///         [0, 1], grazing_min_cos outside [0, 1), exclude_body or an exclude_subtrees entry
  ///         not a body id of m.
  RayCastCamera(const mjModel* m, const mjData* d, CameraOptions<Scalar> options,
                const Isometry& world_T_camera = Isometry::Identity())
      : m_(m), d_(d), opt_(std::move(options)), rng_(opt_.seed) {
    check_options();
    set_pose(world_T_camera);
    const Index w = opt_.intrinsics.width, h = opt_.intrinsics.height, n = w * h;
    dirs_.resize(3, n);
    for (Index v = 0; v < h; ++v)
      for (Index u = 0; u < w; ++u) {
        const Index p = v * w + u;
        dirs_(0, p) = static_cast<double>((Scalar(u) - opt_.intrinsics.cx) / opt_.intrinsics.fx);
        dirs_(1, p) = static_cast<double>((Scalar(v) - opt_.intrinsics.cy) / opt_.intrinsics.fy);
        dirs_(2, p) = 1.0;
      }
    depth_.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::quiet_NaN());
    hit_geom_.assign(static_cast<std::size_t>(n), -1);
    out_points_.resize(3, n);
    out_normals_.resize(3, n);
    out_colors_.resize(3, n);
    out_pixels_.assign(static_cast<std::size_t>(n), 0);
    out_geoms_.assign(static_cast<std::size_t>(n), -1);
    if (opt_.holes > Scalar(0)) hole_mask_.assign(static_cast<std::size_t>(n), 0);
    geom_colors_.assign(static_cast<std::size_t>(m_->ngeom), Rgb{});
    candidates_.assign(static_cast<std::size_t>(m_->ngeom), -1);
    tile_geoms_.assign(static_cast<std::size_t>(m_->ngeom), -1);
    cand_radius_.assign(static_cast<std::size_t>(m_->ngeom), 0.0);
    cand_centre_.resize(3, m_->ngeom);
    excluded_.assign(static_cast<std::size_t>(m_->ngeom), 0);
    for (int g = 0; g < m_->ngeom; ++g)
      for (int b = m_->geom_bodyid[g];; b = m_->body_parentid[b]) {
        if (std::find(opt_.exclude_subtrees.begin(), opt_.exclude_subtrees.end(), b) != opt_.exclude_subtrees.end()) {
          excluded_[static_cast<std::size_t>(g)] = 1;
          break;
        }
        if (b == 0) break;
      }
    for (int i = 0; i < mjNGROUP; ++i) groups_[static_cast<std::size_t>(i)] = opt_.geom_groups[static_cast<std::size_t>(i)] ? 1 : 0;
  }

  /// Fixed mount at `world_T_camera` (optical frame, see the file documentation).
  void set_pose(const Isometry& world_T_camera) {
    mount_ = Mount::fixed;
    fixed_R_ = world_T_camera.linear().template cast<double>();
    fixed_t_ = world_T_camera.translation().template cast<double>();
  }

  /// Mount on site `site`: world_T_camera = world_T_site · site_T_camera, read at capture.
  /// \throws InvalidArgument if `site` is not a site id of the model.
  void attach_to_site(int site, const Isometry& site_T_camera = Isometry::Identity()) {
    if (site < 0 || site >= m_->nsite)
      throw InvalidArgument("RayCastCamera::attach_to_site: site id " + std::to_string(site) + " is not in [0, " +
                            std::to_string(m_->nsite) + ")");
    mount_ = Mount::site;
    mount_id_ = site;
    offset_R_ = site_T_camera.linear().template cast<double>();
    offset_t_ = site_T_camera.translation().template cast<double>();
  }

  /// Mount on the MuJoCo camera `cam` (pose only; take the intrinsics from
  /// `PinholeIntrinsics::from_fovy(w, h, m->cam_fovy[cam])` if they should match).
  /// \throws InvalidArgument if `cam` is not a camera id of the model.
  void attach_to_mujoco_camera(int cam) {
    if (cam < 0 || cam >= m_->ncam)
      throw InvalidArgument("RayCastCamera::attach_to_mujoco_camera: camera id " + std::to_string(cam) +
                            " is not in [0, " + std::to_string(m_->ncam) + ")");
    mount_ = Mount::mujoco_camera;
    mount_id_ = cam;
    offset_R_ = Eigen::Vector3d(1, -1, -1).asDiagonal();
    offset_t_.setZero();
  }

  [[nodiscard]] Mount mount() const noexcept { return mount_; }

  /// The current world_T_camera (for site and camera mounts, from the poses in `d` now).
  [[nodiscard]] Isometry pose() const noexcept {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    current_pose(R, t);
    Isometry out = Isometry::Identity();
    out.linear() = R.template cast<Scalar>();
    out.translation() = t.template cast<Scalar>();
    return out;
  }

  /// Replaces the colour hook (empty: none). Set it outside capture.
  void set_color_hook(ColorHook hook) { hook_ = std::move(hook); }

  /// Restarts the random sequence of noise and drop-out.
  void reseed(std::uint64_t seed) noexcept { rng_ = Random(seed); }

  /// One frame: `cloud` in the camera frame (positions, colours if `with_colors`, normals if
  /// `with_normals`; fields and alphas cleared) and the camera pose it was taken from.
  /// Always returns true (a simulator always has a frame; an empty cloud is a valid frame).
  bool capture(PointCloud<Scalar>& cloud, Isometry& world_T_camera) {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    current_pose(R, t);
    world_T_camera = Isometry::Identity();
    world_T_camera.linear() = R.template cast<Scalar>();
    world_T_camera.translation() = t.template cast<Scalar>();

    const Index w = opt_.intrinsics.width, h = opt_.intrinsics.height, n = w * h;
    stats_ = CaptureStats{};
    stats_.pixels = n;
    refresh_geom_colors();

    // Pass 1: ray casts (depth_, hit_geom_).
    if (opt_.culling)
      cast_culled(R, t);
    else
      cast_mj_ray(R, t);
    for (Index p = 0; p < n; ++p) stats_.hits += hit_geom_[static_cast<std::size_t>(p)] >= 0;

    // Holes: squares of lost pixels, drawn before pass 2 (no draw at all when off, so the
    // sequence of noise and drop-outs is as without them).
    const bool any_holes = opt_.holes > Scalar(0);
    if (any_holes) {
      std::fill(hole_mask_.begin(), hole_mask_.end(), std::uint8_t(0));
      const Index side = opt_.hole_size;
      const Index count_holes = static_cast<Index>(std::lround(static_cast<double>(opt_.holes) * double(n) / double(side * side)));
      for (Index k = 0; k < count_holes; ++k) {
        const Index u0 = std::min<Index>(w - 1, static_cast<Index>(rng_.uniform<double>() * double(w))) - side / 2;
        const Index v0 = std::min<Index>(h - 1, static_cast<Index>(rng_.uniform<double>() * double(h))) - side / 2;
        for (Index v = std::max<Index>(0, v0); v < std::min<Index>(h, v0 + side); ++v)
          for (Index u = std::max<Index>(0, u0); u < std::min<Index>(w, u0 + side); ++u) hole_mask_[static_cast<std::size_t>(v * w + u)] = 1;
      }
    }
    // Pass 2: range, drop-outs, noise, colour.
    const double zmin = static_cast<double>(opt_.min_range), zmax = static_cast<double>(opt_.max_range);
    const double s0 = static_cast<double>(opt_.depth_sigma), s2 = static_cast<double>(opt_.depth_sigma_z2);
    const double pdrop = static_cast<double>(opt_.dropout), cmin = static_cast<double>(opt_.grazing_min_cos);
    const bool need_normal = cmin > 0 || opt_.with_normals || static_cast<bool>(hook_);
    Index count = 0;
    for (Index v = 0; v < h; ++v)
      for (Index u = 0; u < w; ++u) {
        const Index p = v * w + u;
        const int geom = hit_geom_[static_cast<std::size_t>(p)];
        if (geom < 0) continue;
        const double z = depth_[static_cast<std::size_t>(p)];
        if (z < zmin || z > zmax) {
          ++stats_.out_of_range;
          continue;
        }
        const Eigen::Vector3d dcam = dirs_.col(p);
        const double dnorm = dcam.norm();
        const Eigen::Vector3d ray_world = R * (dcam / dnorm);
        const Eigen::Vector3d hit = t + z * (R * dcam);
        Eigen::Vector3d normal = -ray_world;
        if (need_normal) {
          if (!analytic_normal(geom, hit, normal) && !image_normal(R, t, u, v, geom, normal)) normal = -ray_world;
          if (normal.dot(ray_world) > 0) normal = -normal;
        }
        if (cmin > 0 && std::abs(normal.dot(ray_world)) < cmin) {
          ++stats_.grazing;
          continue;
        }
        if (pdrop > 0 && rng_.uniform<double>() < pdrop) {
          ++stats_.dropped;
          continue;
        }
        if (any_holes && hole_mask_[static_cast<std::size_t>(p)]) {
          ++stats_.in_holes;
          continue;
        }
        double zn = z;
        const double sigma = s0 + s2 * z * z;
        if (sigma > 0) zn = z + sigma * rng_.normal<double>() / dnorm;
        if (!(zn > 0)) {
          ++stats_.noise_rejected;
          continue;
        }
        out_points_.col(count) = zn * dcam;
        if (opt_.with_normals) out_normals_.col(count) = R.transpose() * normal;
        if (opt_.with_colors) {
          Rgb c = geom_colors_[static_cast<std::size_t>(geom)];
          if (hook_) {
            RayHit info;
            info.geom = geom;
            info.point = hit;
            info.normal = normal;
            info.depth = z;
            Rgb over = c;
            if (hook_(m_, d_, info, over)) c = over;
          }
          out_colors_(0, count) = c.r;
          out_colors_(1, count) = c.g;
          out_colors_(2, count) = c.b;
        }
        out_pixels_[static_cast<std::size_t>(count)] = p;
        out_geoms_[static_cast<std::size_t>(count)] = geom;
        ++count;
      }
    stats_.points = count;

    if (cloud.positions.cols() != count) cloud.positions.resize(3, count);
    for (Index i = 0; i < count; ++i)
      for (Index r = 0; r < 3; ++r) cloud.positions(r, i) = Scalar(out_points_(r, i));
    if (opt_.with_colors) {
      if (cloud.colors.cols() != count) cloud.colors.resize(3, count);
      cloud.colors = out_colors_.leftCols(count);
    } else if (cloud.colors.size() != 0) {
      cloud.colors.resize(3, 0);
    }
    if (opt_.with_normals) {
      if (cloud.normals.cols() != count) cloud.normals.resize(3, count);
      for (Index i = 0; i < count; ++i)
        for (Index r = 0; r < 3; ++r) cloud.normals(r, i) = Scalar(out_normals_(r, i));
    } else if (cloud.normals.size() != 0) {
      cloud.normals.resize(3, 0);
    }
    if (cloud.alphas.size() != 0) cloud.alphas.resize(1, 0);
    cloud.fields.clear();
    return true;
  }

  /// Counts of the last capture.
  [[nodiscard]] const CaptureStats& stats() const noexcept { return stats_; }
  /// Pixel index v · width + u of each point of the last capture (first stats().points entries).
  [[nodiscard]] const std::vector<Index>& point_pixels() const noexcept { return out_pixels_; }
  /// Hit geom id of each point of the last capture (first stats().points entries).
  [[nodiscard]] const std::vector<int>& point_geoms() const noexcept { return out_geoms_; }
  /// True depth z (m, before range test and noise) per pixel of the last capture, row-major
  /// (v · width + u); NaN where the ray hit nothing visible.
  [[nodiscard]] const std::vector<double>& depth_image() const noexcept { return depth_; }
  /// Hit geom per pixel of the last capture (−1: none).
  [[nodiscard]] const std::vector<int>& geom_image() const noexcept { return hit_geom_; }
  [[nodiscard]] const CameraOptions<Scalar>& options() const noexcept { return opt_; }
  [[nodiscard]] const PinholeIntrinsics<Scalar>& intrinsics() const noexcept { return opt_.intrinsics; }

  /// The camera-frame ray (x_n, y_n, 1) of pixel (u, v).
  [[nodiscard]] Eigen::Vector3d pixel_ray(Index u, Index v) const { return dirs_.col(v * opt_.intrinsics.width + u); }

 private:
  /// Pass 1 with one mj_ray per pixel (plus re-casts past excluded subtrees).
  void cast_mj_ray(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) noexcept {
    const Index n = opt_.intrinsics.width * opt_.intrinsics.height;
    const mjtByte* groups = groups_.data();
    const mjtByte flg_static = opt_.include_static ? 1 : 0;
    const bool any_excluded = !opt_.exclude_subtrees.empty();
    for (Index p = 0; p < n; ++p) {
      const Eigen::Vector3d dir = R * dirs_.col(p);
      int geom = -1;
      double x = mj_ray(m_, d_, t.data(), dir.data(), groups, flg_static, opt_.exclude_body, &geom);
      if (any_excluded) {
        // Continue past excluded geoms: x stays relative to the current start point.
        double travelled = 0;
        for (int k = 0; k < 64 && x >= 0 && geom >= 0 && excluded_[static_cast<std::size_t>(geom)]; ++k) {
          travelled += x + 1e-6;
          const Eigen::Vector3d from = t + travelled * dir;
          geom = -1;
          x = mj_ray(m_, d_, from.data(), dir.data(), groups, flg_static, opt_.exclude_body, &geom);
        }
        if (x >= 0 && geom >= 0 && excluded_[static_cast<std::size_t>(geom)]) x = -1;
        if (x >= 0) x += travelled;
      }
      store_hit(p, x, geom);
    }
  }

  void store_hit(Index p, double x, int geom) noexcept {
    if (x >= 0 && geom >= 0) {
      depth_[static_cast<std::size_t>(p)] = x;  // the ray has camera-frame z = 1: x is the depth
      hit_geom_[static_cast<std::size_t>(p)] = geom;
    } else {
      depth_[static_cast<std::size_t>(p)] = std::numeric_limits<double>::quiet_NaN();
      hit_geom_[static_cast<std::size_t>(p)] = -1;
    }
  }

  /// mj_ray's geom elimination in MuJoCo 2.2.2 (checked against mj_ray by the tests), plus
  /// the excluded subtrees.
  [[nodiscard]] bool eliminated(int g) const noexcept {
    const int body = m_->geom_bodyid[g];
    if (body == opt_.exclude_body) return true;
    const int mat = m_->geom_matid[g];
    if (mat < 0 && m_->geom_rgba[4 * g + 3] == 0) return true;
    if (mat >= 0 && m_->mat_rgba[4 * mat + 3] == 0) return true;
    if (!opt_.include_static && body == 0) return true;
    const int group = std::clamp(m_->geom_group[g], 0, mjNGROUP - 1);
    if (!groups_[static_cast<std::size_t>(group)]) return true;
    return excluded_[static_cast<std::size_t>(g)] != 0;
  }

  /// Radius of a sphere around geom_xpos that bounds the geom; < 0: unbounded or unknown
  /// (planes, meshes, height fields are never culled).
  [[nodiscard]] double bound_radius(int g) const noexcept {
    const mjtNum* s = m_->geom_size + 3 * g;
    switch (m_->geom_type[g]) {
      case mjGEOM_SPHERE: return s[0];
      case mjGEOM_CAPSULE: return s[0] + s[1];
      case mjGEOM_ELLIPSOID: return std::max({s[0], s[1], s[2]});
      case mjGEOM_CYLINDER: return std::sqrt(s[0] * s[0] + s[1] * s[1]);
      case mjGEOM_BOX: return std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
      default: return -1;
    }
  }

  /// Pass 1 with the same per-geom ray functions mj_ray uses (mju_rayGeom, mj_rayMesh,
  /// mj_rayHfield), nearest hit with mj_ray's tie rule (lowest geom id), over the geoms that
  /// survive mj_ray's elimination and whose bounding sphere meets the 8 × 8-pixel tile's
  /// frustum. Same result as cast_mj_ray (the tests compare them pixel by pixel).
  void cast_culled(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) noexcept {
    const Index w = opt_.intrinsics.width, h = opt_.intrinsics.height;
    Index nc = 0;
    for (int g = 0; g < m_->ngeom; ++g) {
      if (eliminated(g)) continue;
      const double r = bound_radius(g);
      const Eigen::Vector3d c(d_->geom_xpos[3 * g], d_->geom_xpos[3 * g + 1], d_->geom_xpos[3 * g + 2]);
      const Eigen::Vector3d cc = R.transpose() * (c - t);
      if (r >= 0 && cc.z() < -r) continue;  // wholly behind the camera
      candidates_[static_cast<std::size_t>(nc)] = g;
      cand_radius_[static_cast<std::size_t>(nc)] = r;
      cand_centre_.col(nc) = cc;
      ++nc;
    }
    constexpr Index tile = 8;
    for (Index v0 = 0; v0 < h; v0 += tile)
      for (Index u0 = 0; u0 < w; u0 += tile) {
        const Index u1 = std::min(w, u0 + tile) - 1, v1 = std::min(h, v0 + tile) - 1;
        // Inward normals of the four side planes through the corner rays (camera frame).
        const Eigen::Vector3d a = dirs_.col(v0 * w + u0), b = dirs_.col(v0 * w + u1), c = dirs_.col(v1 * w + u1),
                              e = dirs_.col(v1 * w + u0);
        Eigen::Vector3d planes[4] = {a.cross(b), b.cross(c), c.cross(e), e.cross(a)};
        const Eigen::Vector3d inside = a + b + c + e;
        for (auto& pl : planes) {
          const double len = pl.norm();
          pl = len > 0 ? Eigen::Vector3d(pl / len) : Eigen::Vector3d::Zero();
          if (pl.dot(inside) < 0) pl = -pl;
        }
        Index nt = 0;
        for (Index k = 0; k < nc; ++k) {
          const double r = cand_radius_[static_cast<std::size_t>(k)];
          bool keep = true;
          if (r >= 0)
            for (const auto& pl : planes)
              if (pl.dot(cand_centre_.col(k)) < -r - 1e-9) {
                keep = false;
                break;
              }
          if (keep) tile_geoms_[static_cast<std::size_t>(nt++)] = candidates_[static_cast<std::size_t>(k)];
        }
        for (Index v = v0; v <= v1; ++v)
          for (Index u = u0; u <= u1; ++u) {
            const Index p = v * w + u;
            const Eigen::Vector3d dir = R * dirs_.col(p);
            double best = -1;
            int geom = -1;
            for (Index k = 0; k < nt; ++k) {
              const int g = tile_geoms_[static_cast<std::size_t>(k)];
              double x;
              switch (m_->geom_type[g]) {
                case mjGEOM_MESH: x = mj_rayMesh(m_, d_, g, t.data(), dir.data()); break;
                case mjGEOM_HFIELD: x = mj_rayHfield(m_, d_, g, t.data(), dir.data()); break;
                default:
                  x = mju_rayGeom(d_->geom_xpos + 3 * g, d_->geom_xmat + 9 * g, m_->geom_size + 3 * g, t.data(),
                                  dir.data(), m_->geom_type[g]);
              }
              if (x >= 0 && (best < 0 || x < best)) {
                best = x;
                geom = g;
              }
            }
            store_hit(p, best, geom);
          }
      }
  }

  void check_options() const {
    if (m_ == nullptr || d_ == nullptr) throw InvalidArgument("RayCastCamera: mjModel and mjData must not be null");
    const auto& k = opt_.intrinsics;
    auto finite = [](Scalar x) { return std::isfinite(static_cast<double>(x)); };
    if (k.width < 1 || k.height < 1)
      throw InvalidArgument("RayCastCamera: image size " + std::to_string(k.width) + " x " + std::to_string(k.height) +
                            " must be at least 1 x 1");
    if (!(k.fx > Scalar(0)) || !(k.fy > Scalar(0)) || !finite(k.fx) || !finite(k.fy) || !finite(k.cx) || !finite(k.cy))
      throw InvalidArgument("RayCastCamera: intrinsics fx, fy must be finite and > 0, cx, cy finite");
    if (!(opt_.min_range >= Scalar(0)) || !(opt_.max_range > opt_.min_range))
      throw InvalidArgument("RayCastCamera: range [" + std::to_string(static_cast<double>(opt_.min_range)) + ", " +
                            std::to_string(static_cast<double>(opt_.max_range)) + "] needs 0 <= min_range < max_range");
    if (!(opt_.depth_sigma >= Scalar(0)) || !(opt_.depth_sigma_z2 >= Scalar(0)) || !finite(opt_.depth_sigma) ||
        !finite(opt_.depth_sigma_z2))
      throw InvalidArgument("RayCastCamera: depth_sigma and depth_sigma_z2 must be finite and >= 0");
    if (!(opt_.dropout >= Scalar(0) && opt_.dropout <= Scalar(1)))
      throw InvalidArgument("RayCastCamera: dropout = " + std::to_string(static_cast<double>(opt_.dropout)) +
                            " must lie in [0, 1]");
    if (!(opt_.holes >= Scalar(0) && opt_.holes <= Scalar(1)) || opt_.hole_size < 1)
      throw InvalidArgument("RayCastCamera: holes = " + std::to_string(static_cast<double>(opt_.holes)) + " must lie in [0, 1] and hole_size = " +
                            std::to_string(opt_.hole_size) + " be >= 1 pixel");
    if (!(opt_.grazing_min_cos >= Scalar(0) && opt_.grazing_min_cos < Scalar(1)))
      throw InvalidArgument("RayCastCamera: grazing_min_cos = " + std::to_string(static_cast<double>(opt_.grazing_min_cos)) +
                            " must lie in [0, 1)");
    if (opt_.exclude_body < -1 || opt_.exclude_body >= m_->nbody)
      throw InvalidArgument("RayCastCamera: exclude_body = " + std::to_string(opt_.exclude_body) +
                            " is neither -1 nor a body id");
    for (int b : opt_.exclude_subtrees)
      if (b < 0 || b >= m_->nbody)
        throw InvalidArgument("RayCastCamera: exclude_subtrees entry " + std::to_string(b) + " is not a body id");
  }

  void current_pose(Eigen::Matrix3d& R, Eigen::Vector3d& t) const noexcept {
    if (mount_ == Mount::fixed) {
      R = fixed_R_;
      t = fixed_t_;
      return;
    }
    const mjtNum* pos = mount_ == Mount::site ? d_->site_xpos + 3 * mount_id_ : d_->cam_xpos + 3 * mount_id_;
    const mjtNum* mat = mount_ == Mount::site ? d_->site_xmat + 9 * mount_id_ : d_->cam_xmat + 9 * mount_id_;
    Eigen::Matrix3d Rw;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rw(r, c) = mat[3 * r + c];  // MuJoCo matrices are row-major
    const Eigen::Vector3d tw(pos[0], pos[1], pos[2]);
    R = Rw * offset_R_;
    t = tw + Rw * offset_t_;
  }

  void refresh_geom_colors() noexcept {
    for (int g = 0; g < m_->ngeom; ++g) {
      const float* rgba = m_->geom_rgba + 4 * g;
      const int mat = m_->geom_matid[g];
      const bool is_default = rgba[0] == 0.5f && rgba[1] == 0.5f && rgba[2] == 0.5f && rgba[3] == 1.0f;
      const float* c = (mat >= 0 && is_default) ? m_->mat_rgba + 4 * mat : rgba;
      auto to8 = [](float x) {
        const float y = std::clamp(x, 0.0f, 1.0f);
        return static_cast<std::uint8_t>(std::lround(255.0f * y));
      };
      geom_colors_[static_cast<std::size_t>(g)] = Rgb{to8(c[0]), to8(c[1]), to8(c[2])};
    }
  }

  /// Outward unit normal of a primitive geom at (near) surface point `x` (world).
  bool analytic_normal(int g, const Eigen::Vector3d& x, Eigen::Vector3d& n) const noexcept {
    const mjtNum* pos = d_->geom_xpos + 3 * g;
    const mjtNum* mat = d_->geom_xmat + 9 * g;
    const mjtNum* s = m_->geom_size + 3 * g;
    const Eigen::Vector3d rel(x[0] - pos[0], x[1] - pos[1], x[2] - pos[2]);
    Eigen::Matrix3d Rg;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rg(r, c) = mat[3 * r + c];
    const Eigen::Vector3d l = Rg.transpose() * rel;
    Eigen::Vector3d nl;
    switch (m_->geom_type[g]) {
      case mjGEOM_PLANE: nl = Eigen::Vector3d::UnitZ(); break;
      case mjGEOM_SPHERE: nl = l; break;
      case mjGEOM_ELLIPSOID: nl = Eigen::Vector3d(l[0] / (s[0] * s[0]), l[1] / (s[1] * s[1]), l[2] / (s[2] * s[2])); break;
      case mjGEOM_CAPSULE: nl = l - Eigen::Vector3d(0, 0, std::clamp(l[2], -s[1], s[1])); break;
      case mjGEOM_CYLINDER: {
        const double r = std::hypot(l[0], l[1]);
        if (std::abs(s[1] - std::abs(l[2])) < std::abs(s[0] - r))
          nl = Eigen::Vector3d(0, 0, l[2] >= 0 ? 1.0 : -1.0);
        else
          nl = Eigen::Vector3d(l[0], l[1], 0);
        break;
      }
      case mjGEOM_BOX: {
        int best = 0;
        double gap = std::abs(s[0] - std::abs(l[0]));
        for (int i = 1; i < 3; ++i) {
          const double gi = std::abs(s[i] - std::abs(l[i]));
          if (gi < gap) {
            gap = gi;
            best = i;
          }
        }
        nl.setZero();
        nl[best] = l[best] >= 0 ? 1.0 : -1.0;
        break;
      }
      default: return false;  // mesh, height field: image-space fallback
    }
    const double len = nl.norm();
    if (!(len > 1e-12)) return false;
    n = Rg * (nl / len);
    return true;
  }

  /// Normal from the neighbouring pixels' hits on the same geom (central or one-sided
  /// differences along u and v); false if a direction has no such neighbour.
  bool image_normal(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, Index u, Index v, int g,
                    Eigen::Vector3d& n) const noexcept {
    const Index w = opt_.intrinsics.width, h = opt_.intrinsics.height;
    auto point = [&](Index uu, Index vv, Eigen::Vector3d& out) {
      if (uu < 0 || uu >= w || vv < 0 || vv >= h) return false;
      const Index q = vv * w + uu;
      if (hit_geom_[static_cast<std::size_t>(q)] != g) return false;
      out = t + depth_[static_cast<std::size_t>(q)] * (R * dirs_.col(q));
      return true;
    };
    Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = a, du = a, dv = a, c = a;
    const bool l = point(u - 1, v, a), r = point(u + 1, v, b);
    point(u, v, c);
    if (l && r) du = b - a;
    else if (r) du = b - c;
    else if (l) du = c - a;
    else return false;
    const bool up = point(u, v - 1, a), down = point(u, v + 1, b);
    if (up && down) dv = b - a;
    else if (down) dv = b - c;
    else if (up) dv = c - a;
    else return false;
    const Eigen::Vector3d cr = du.cross(dv);
    const double len = cr.norm();
    if (!(len > 0)) return false;
    n = cr / len;
    return true;
  }

  const mjModel* m_;
  const mjData* d_;
  CameraOptions<Scalar> opt_;
  Random rng_;
  std::vector<std::uint8_t> hole_mask_;  ///< per pixel: inside a hole square of this frame
  Mount mount_ = Mount::fixed;
  int mount_id_ = -1;
  Eigen::Matrix3d fixed_R_ = Eigen::Matrix3d::Identity(), offset_R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d fixed_t_ = Eigen::Vector3d::Zero(), offset_t_ = Eigen::Vector3d::Zero();
  ColorHook hook_;
  std::array<mjtByte, mjNGROUP> groups_{};
  Eigen::Matrix<double, 3, Eigen::Dynamic> dirs_;
  std::vector<double> depth_;
  std::vector<int> hit_geom_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> out_points_, out_normals_;
  Eigen::Matrix<std::uint8_t, 3, Eigen::Dynamic> out_colors_;
  std::vector<Index> out_pixels_;
  std::vector<int> out_geoms_;
  std::vector<Rgb> geom_colors_;
  std::vector<char> excluded_;
  std::vector<int> candidates_, tile_geoms_;
  std::vector<double> cand_radius_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> cand_centre_;
  CaptureStats stats_;
};

using RayCastCamerad = RayCastCamera<double>;
using RayCastCameraf = RayCastCamera<float>;

static_assert(hw::PointCloudCamera<RayCastCamera<double>>, "RayCastCamera must model tec::hw::PointCloudCamera");
static_assert(hw::PointCloudCamera<RayCastCamera<float>>, "RayCastCamera must model tec::hw::PointCloudCamera");

}  // namespace tec::sim
