// Surface acquisition and re-measurement on procedural single-view frames (no simulator).
#include <tec/cloud/cloud.hpp>
#include <tec/pipeline/pipeline.hpp>

#include <catch2/catch.hpp>

using namespace tec;
using Iso = Eigen::Isometry3d;

namespace {
// A frame as a camera at `eye` looking at the plate would return it: camera-frame points.
PointCloudd frame_of(const PointCloudd& world_view, const Iso& world_T_camera) {
  PointCloudd f = world_view;
  const Iso camera_T_world = world_T_camera.inverse();
  for (Index i = 0; i < f.size(); ++i) f.positions.col(i) = camera_T_world * Eigen::Vector3d(f.positions.col(i));
  f.normals.resize(3, 0);
  return f;
}
Iso look_from(const Eigen::Vector3d& eye, const Eigen::Vector3d& at) {
  const Eigen::Vector3d z = (at - eye).normalized();
  const Eigen::Vector3d x = z.unitOrthogonal();
  Iso t = Iso::Identity();
  t.linear().col(0) = x;
  t.linear().col(1) = z.cross(x);
  t.linear().col(2) = z;
  t.translation() = eye;
  return t;
}
// The plate's view plus a table ring around it (which the crop must remove).
PointCloudd plate_scene_view(const PlateParams<double>& p, const Eigen::Vector3d& eye) {
  PointCloudd plate = plate_cloud(p, 0.002);
  PartialViewOptions<double> v;
  v.noise_sigma = 0.0005;
  PointCloudd view = partial_view(plate, eye, v);
  // table points at z = 0 outside the plate
  const Index extra = 400;
  PointCloudd table;
  table.positions.resize(3, extra);
  table.colors.resize(3, extra);
  for (Index i = 0; i < extra; ++i) {
    const double a = 2 * M_PI * double(i) / extra, r = 0.15 + 0.02 * double(i % 5);
    table.positions.col(i) = Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
    table.colors.col(i) << 90, 60, 40;
  }
  PointCloudd all;
  all.positions.resize(3, view.size() + extra);
  all.colors.resize(3, view.size() + extra);
  all.positions << view.positions, table.positions;
  all.colors << view.colors, table.colors;
  return all;
}
}  // namespace

TEST_CASE("acquire_surface: crop, table removal, voxel grid, normals to the camera, target from colour") {
  PlateParams<double> p;
  const Eigen::Vector3d eye(0.25, 0.0, 0.45);
  const Iso cam = look_from(eye, Eigen::Vector3d::Zero());
  const PointCloudd frame = frame_of(plate_scene_view(p, eye), cam);
  pipeline::AcquisitionOptions<double> o;
  o.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, -0.05), Eigen::Vector3d(0.2, 0.2, 0.1));
  const auto s = pipeline::acquire_surface(frame, cam, o, rules::pure_red());
  INFO("camera " << s.camera_points << " cropped " << s.cropped_points << " filtered " << s.filtered_points << " target " << s.target_points);
  CHECK(s.cropped_points < s.camera_points - 350);  // the table ring is gone
  CHECK(s.filtered_points < s.cropped_points);      // 2 mm samples into 3 mm voxels
  REQUIRE(s.cloud.has_normals());
  // Every point is on the plate's top (z between its thickness and its rim), normals up-ish
  // towards the camera, and the target is where the dirt blob is.
  int wrong_target = 0;
  for (Index i = 0; i < s.cloud.size(); ++i) {
    const Eigen::Vector3d x = s.cloud.positions.col(i);
    CHECK(x.z() > 0.002);
    CHECK(x.z() < p.rim_height + 0.003);
    CHECK(s.cloud.normals.col(i).dot(eye - x) > 0);
    const bool in_blob = (x - p.dirt.center).norm() < p.dirt.radius - 0.004;
    const bool out_blob = (x - p.dirt.center).norm() > p.dirt.radius + 0.004;
    if ((in_blob && s.target(i) == 0) || (out_blob && s.target(i) != 0)) ++wrong_target;
  }
  CHECK(wrong_target == 0);
  CHECK(s.target_points > 100);
}

TEST_CASE("acquire_surface names the problem: no colours, nothing in the box, no target") {
  PlateParams<double> p;
  const Eigen::Vector3d eye(0.25, 0.0, 0.45);
  const Iso cam = look_from(eye, Eigen::Vector3d::Zero());
  PointCloudd frame = frame_of(plate_scene_view(p, eye), cam);
  pipeline::AcquisitionOptions<double> o;
  o.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(2, 2, 2));
  CHECK_THROWS_WITH(pipeline::acquire_surface(frame, cam, o, rules::pure_red()), Catch::Contains("inside the workspace box"));
  o = {};
  p.dirt = Dirt<double>::none();
  const PointCloudd clean = frame_of(plate_scene_view(p, eye), cam);
  CHECK_THROWS_WITH(pipeline::acquire_surface(clean, cam, o, rules::pure_red()), Catch::Contains("match the target colour rule"));
  frame.colors.resize(3, 0);
  CHECK_THROWS_WITH(pipeline::acquire_surface(frame, cam, o, rules::pure_red()), Catch::Contains("no colours"));
}

TEST_CASE("remeasure_target: cleaned points drop out, unseen points keep their value, the object may have moved") {
  PlateParams<double> p;
  const Eigen::Vector3d eye(0.25, 0.0, 0.45);
  const Iso cam = look_from(eye, Eigen::Vector3d::Zero());
  pipeline::AcquisitionOptions<double> o;
  const auto s = pipeline::acquire_surface(frame_of(plate_scene_view(p, eye), cam), cam, o, rules::pure_red());
  const KdTreed tree(s.cloud);
  // Half the blob cleaned (x > centre), and the object moved by 2 cm and 10° since the model was taken.
  PlateParams<double> later = p;
  Iso moved = Iso::Identity();
  moved.rotate(Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()));
  moved.translation() = Eigen::Vector3d(0.02, -0.01, 0);
  PointCloudd plate = plate_cloud(later, 0.002);
  for (Index i = 0; i < plate.size(); ++i)
    if (plate.positions(0, i) > p.dirt.center.x() && plate.colors(0, i) == 255 && plate.colors(1, i) == 0) plate.colors.col(i) << p.color.r, p.color.g, p.color.b;
  // Hide a quarter of the plate (y < -0.05) from the second frame: those points are unseen.
  std::vector<Index> keep;
  for (Index i = 0; i < plate.size(); ++i)
    if (plate.positions(1, i) > -0.05) keep.push_back(i);
  plate = plate.select(keep);
  for (Index i = 0; i < plate.size(); ++i) {
    plate.positions.col(i) = moved * Eigen::Vector3d(plate.positions.col(i));
    plate.normals.col(i) = moved.linear() * Eigen::Vector3d(plate.normals.col(i));
  }
  PartialViewOptions<double> v;
  v.noise_sigma = 0.0003;
  v.look_at = Eigen::Vector3d(0.02, -0.01, 0);
  const PointCloudd view = partial_view(plate, eye, v);
  const auto u = pipeline::remeasure_target(tree, s.target, moved, frame_of(view, cam), cam, o, rules::pure_red());
  INFO("observed " << u.observed << " of " << tree.size() << ", target " << s.target_points << " -> " << u.target_points);
  CHECK(u.target_points < s.target_points * 3 / 4);
  CHECK(u.target_points > s.target_points / 5);
  int kept_unseen = 0, wrong = 0;
  for (Index i = 0; i < tree.size(); ++i) {
    const Eigen::Vector3d x = s.cloud.positions.col(i);
    if (x.y() < -0.06) {  // unseen: unchanged
      if (u.target(i) == s.target(i)) ++kept_unseen;
      else ++wrong;
    } else if (x.x() > p.dirt.center.x() + 0.004) {
      if (u.target(i) != 0) ++wrong;  // cleaned half
    }
  }
  CHECK(wrong == 0);
  CHECK(kept_unseen > 0);
  Eigen::VectorXd bad(3);
  CHECK_THROWS_AS(pipeline::remeasure_target(tree, bad, moved, view, cam, o, rules::pure_red()), InvalidArgument);
}

TEST_CASE("remeasure_target: an empty view, or one with nothing in the crop, keeps every value") {
  PlateParams<double> p;
  const Eigen::Vector3d eye(0.25, 0.0, 0.45);
  const Iso cam = look_from(eye, Eigen::Vector3d::Zero());
  pipeline::AcquisitionOptions<double> o;
  o.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, -0.05), Eigen::Vector3d(0.2, 0.2, 0.1));
  const auto s = pipeline::acquire_surface(frame_of(plate_scene_view(p, eye), cam), cam, o, rules::pure_red());
  REQUIRE(s.target_points > 0);  // else "keeps every value" would hold for an all-zero target too
  const KdTreed tree(s.cloud);
  const auto empty = pipeline::remeasure_target(tree, s.target, Iso::Identity(), PointCloudd{}, cam, o, rules::pure_red());
  CHECK(empty.camera_points == 0);
  CHECK(empty.observed == 0);
  CHECK(empty.target_points == s.target_points);
  CHECK(empty.target == s.target);
  // Every point outside the crop box: nothing seen either (this failed with "no colours").
  pipeline::AcquisitionOptions<double> far = o;
  far.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(2, 2, 2));
  const auto outside = pipeline::remeasure_target(tree, s.target, Iso::Identity(), frame_of(plate_scene_view(p, eye), cam), cam, far,
                                                  rules::pure_red());
  CHECK(outside.camera_points == 0);
  CHECK(outside.target == s.target);
  // A frame without colours at all is still an error.
  PointCloudd grey = frame_of(plate_scene_view(p, eye), cam);
  grey.colors.resize(3, 0);
  CHECK_THROWS_WITH(pipeline::remeasure_target(tree, s.target, Iso::Identity(), grey, cam, o, rules::pure_red()), Catch::Contains("no colours"));
}

TEST_CASE("register_view: a view of the plate moved by 1 cm finds the move, and the unobservable turn stays put") {
  PlateParams<double> p;
  const Eigen::Vector3d eye(0.25, 0.0, 0.45);
  const Iso cam = look_from(eye, Eigen::Vector3d::Zero());
  pipeline::AcquisitionOptions<double> o;
  o.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-0.25, -0.25, -0.05), Eigen::Vector3d(0.25, 0.25, 0.1));
  const auto s = pipeline::acquire_surface(frame_of(plate_scene_view(p, eye), cam), cam, o, rules::pure_red());
  const KdTreed tree(s.cloud);
  const Iso moved(Eigen::Translation3d(0.01, 0.005, 0));
  PointCloudd plate = plate_cloud(p, 0.002);
  for (Index i = 0; i < plate.size(); ++i) {
    plate.positions.col(i) = moved * Eigen::Vector3d(plate.positions.col(i));
    plate.normals.col(i) = moved.linear() * Eigen::Vector3d(plate.normals.col(i));
  }
  PartialViewOptions<double> v;
  v.noise_sigma = 0.0005;
  const PointCloudd view = partial_view(plate, eye, v);
  const auto r = pipeline::register_view(tree, s.cloud.normals, Iso::Identity(), frame_of(view, cam), cam, o);
  INFO("pairs " << r.pairs << ", rms " << r.rms << ", centre moved by " << (r.world_T_object * Eigen::Vector3d::Zero()).transpose());
  REQUIRE(r.ok);
  CHECK(r.rms < 0.0015);
  CHECK((r.world_T_object * Eigen::Vector3d::Zero() - Eigen::Vector3d(0.01, 0.005, 0)).norm() < 0.0015);
  CHECK(Eigen::AngleAxisd(r.world_T_object.linear()).angle() < 0.0175);
  // Nothing moved: the pose stays within the noise.
  const auto still = pipeline::register_view(tree, s.cloud.normals, Iso::Identity(), frame_of(plate_scene_view(p, eye), cam), cam, o);
  REQUIRE(still.ok);
  CHECK(still.world_T_object.translation().norm() < 0.001);
  // Bad input by name.
  CHECK_THROWS_WITH(pipeline::register_view(tree, Eigen::Matrix3Xd(3, 2), Iso::Identity(), view, cam, o), Catch::Contains("normals"));
  pipeline::RegistrationOptions<double> bad;
  bad.min_constraint = 0;
  CHECK_THROWS_WITH(pipeline::register_view(tree, s.cloud.normals, Iso::Identity(), view, cam, o, bad), Catch::Contains("min_constraint"));
}

TEST_CASE("acquire_surface with pad_radius: a standing wall loses its foot where the pad would touch the table, a flat top nothing") {
  // A cup standing on the table (z = 0), seen from the side and above: its outer wall goes
  // down to the table. A 15 mm pad touching the wall along its (horizontal) normal reaches the
  // table below z = 15 mm, and with the 6 mm margin below 21 mm.
  CupParams<double> cup;
  cup.diameter = 0.072;
  cup.outer_surface = true;
  cup.dirt_outside = true;
  cup.dirt = Dirt<double>::blob(Eigen::Vector3d(-0.036, 0, 0.04), 0.02);
  const Eigen::Vector3d eye(-0.30, 0.0, 0.17);
  PartialViewOptions<double> v;
  v.noise_sigma = 0.0003;
  v.look_at = Eigen::Vector3d(0, 0, 0.04);
  const PointCloudd view = partial_view(cup_cloud(cup, 0.002), eye, v);
  const Iso cam = look_from(eye, Eigen::Vector3d(0, 0, 0.04));
  const PointCloudd frame = frame_of(view, cam);
  pipeline::AcquisitionOptions<double> o;
  o.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, -0.05), Eigen::Vector3d(0.2, 0.2, 0.2));
  const auto without = pipeline::acquire_surface(frame, cam, o, rules::pure_red());
  o.pad_radius = 0.015;
  o.pad_margin = 0;
  const auto with = pipeline::acquire_surface(frame, cam, o, rules::pure_red());
  auto lowest_wall = [](const PointCloudd& c) {
    double z = 1;
    for (Index i = 0; i < c.size(); ++i)
      if (std::abs(c.normals(2, i)) < 0.3) z = std::min(z, c.positions(2, i));
    return z;
  };
  INFO("points " << without.cloud.size() << " -> " << with.cloud.size() << ", lowest wall point " << lowest_wall(without.cloud) << " -> "
                 << lowest_wall(with.cloud));
  CHECK(without.pad_dropped_points == 0);
  CHECK(lowest_wall(without.cloud) < 0.006);  // the wall down to the table crop
  CHECK(with.pad_dropped_points > 20);
  CHECK(with.cloud.size() == without.cloud.size() - with.pad_dropped_points);
  CHECK(lowest_wall(with.cloud) > 0.013);
  CHECK(lowest_wall(with.cloud) < 0.019);
  for (Index i = 0; i < with.cloud.size(); ++i)  // no kept point puts the pad's lowest point below the table
    CHECK(with.cloud.positions(2, i) + 0.015 * (with.cloud.normals(2, i) - 1) >= -1e-12);
  CHECK(with.target_points == without.target_points);  // the dirt (z 20-60 mm) is all kept
  // The margin for a pad that trails its line or an agent past the edge: 6 mm more on a wall.
  o.pad_margin = 0.006;
  const auto margin = pipeline::acquire_surface(frame, cam, o, rules::pure_red());
  INFO("with the 6 mm margin: lowest wall point " << lowest_wall(margin.cloud));
  CHECK(margin.pad_dropped_points > with.pad_dropped_points);
  CHECK(lowest_wall(margin.cloud) > 0.019);
  CHECK(lowest_wall(margin.cloud) < 0.025);
  // On a flat plate, and at its rim's foot (22°: the pad 2.9 mm above the table, the margin's
  // part 2.2 mm), nothing goes.
  PlateParams<double> p;
  const Eigen::Vector3d top(0.25, 0.0, 0.45);
  const Iso plate_cam = look_from(top, Eigen::Vector3d::Zero());
  const PointCloudd plate_frame = frame_of(plate_scene_view(p, top), plate_cam);
  pipeline::AcquisitionOptions<double> po;
  po.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, -0.05), Eigen::Vector3d(0.2, 0.2, 0.1));
  const auto plate0 = pipeline::acquire_surface(plate_frame, plate_cam, po, rules::pure_red());
  po.pad_radius = 0.015;  // with the default 6 mm margin: on a flat top its vertical part is 0
  const auto plate1 = pipeline::acquire_surface(plate_frame, plate_cam, po, rules::pure_red());
  CHECK(plate1.pad_dropped_points == 0);
  CHECK(plate1.cloud.size() == plate0.cloud.size());
  po.pad_radius = -0.01;
  CHECK_THROWS_WITH(pipeline::acquire_surface(plate_frame, plate_cam, po, rules::pure_red()), Catch::Contains("pad_radius"));
}

TEST_CASE("registration_is_move: a bowl seen twice through noise is refused, the bowl moved by 1 cm is applied with its shift") {
  // The bowl is rotationally symmetric: a turn about its axis slides the surface along itself,
  // which the camera cannot see, so the ICP's turn about it is set by the noise. The old test
  // (centroid shift >= 2 mm or turn >= 1°) applied such turns on the still bowl.
  BowlParams<double> p;
  const PointCloudd bowl = bowl_cloud(p, 0.002);
  const Eigen::Vector3d eye(0.12, 0.02, 0.40);
  const Iso cam = look_from(eye, Eigen::Vector3d(0, 0, 0.03));
  pipeline::AcquisitionOptions<double> o;
  o.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-0.25, -0.25, -0.05), Eigen::Vector3d(0.25, 0.25, 0.15));
  const auto view_of = [&](const Iso& pose, std::uint64_t seed, const Eigen::Vector3d& from) {
    PointCloudd b = bowl;
    for (Index i = 0; i < b.size(); ++i) {
      b.positions.col(i) = pose * Eigen::Vector3d(b.positions.col(i));
      b.normals.col(i) = pose.linear() * Eigen::Vector3d(b.normals.col(i));
    }
    PartialViewOptions<double> v;
    v.noise_sigma = 0.001;
    v.seed = seed;
    return partial_view(b, from, v);
  };
  const auto s = pipeline::acquire_surface(frame_of(view_of(Iso::Identity(), 1, eye), cam), cam, o, rules::pure_red());
  const KdTreed tree(s.cloud);
  const double max_rms = 0.003, min_normal = 0.0012, min_gain = 0.25;  // CleaningOptions' defaults
  // Still, seen again through other noise from 3 cm aside (an in-place picture's other eye).
  for (const auto& [seed, from] : {std::pair{2ULL, eye}, std::pair{3ULL, Eigen::Vector3d(eye + Eigen::Vector3d(-0.03, 0.02, 0.01))}}) {
    const Iso c2 = look_from(from, Eigen::Vector3d(0, 0, 0.03));
    const auto r = pipeline::register_view(tree, s.cloud.normals, Iso::Identity(), frame_of(view_of(Iso::Identity(), seed, from), c2), c2, o);
    INFO("still seed " << seed << ": ok " << r.ok << " pairs " << r.pairs << " rms " << r.rms << " start " << r.rms_start << " end "
         << r.rms_end << " normal " << r.normal_rms << " max " << r.normal_max << " shift " << r.shift << " turn "
         << r.turn * 180 / M_PI << " cond " << r.condition << " weak " << r.weak_share);
    REQUIRE(r.ok);
    CHECK(r.rms < max_rms);
    CHECK(r.turn > 1.0 * M_PI / 180);  // the old test applied this (a turn >= 1°) ...
    CHECK(r.normal_rms < 0.0003);        // ... which moves the seen surface by a fraction of a millimetre
    CHECK(r.weak_share > 0.9);           // and lies along what the view hardly constrains
    CHECK_FALSE(pipeline::registration_is_move(r, max_rms, min_normal, min_gain));
  }
  // Moved by 1 cm along x and turned by 5° about its axis (the turn is not seen, the slide is).
  Iso moved = Iso::Identity();
  moved.translate(Eigen::Vector3d(0.01, 0, 0));
  moved.rotate(Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitZ()));
  const auto r = pipeline::register_view(tree, s.cloud.normals, Iso::Identity(), frame_of(view_of(moved, 4, eye), cam), cam, o);
  INFO("moved: ok " << r.ok << " pairs " << r.pairs << " rms " << r.rms << " start " << r.rms_start << " end " << r.rms_end << " normal "
       << r.normal_rms << " max " << r.normal_max << " shift " << r.shift << " turn " << r.turn * 180 / M_PI << " cond " << r.condition
       << " weak " << r.weak_share << " axis at " << (r.world_T_object * Eigen::Vector3d::Zero()).transpose());
  REQUIRE(r.ok);
  CHECK(pipeline::registration_is_move(r, max_rms, min_normal, min_gain));
  CHECK(r.normal_rms > 0.003);
  CHECK(r.rms_end < 0.5 * r.rms_start);
  // The bowl's axis found within 1.5 mm of where it went (its turn about it is free).
  const Eigen::Vector3d axis_at = r.world_T_object * Eigen::Vector3d(0, 0, 0.03);
  CHECK((axis_at - moved * Eigen::Vector3d(0, 0, 0.03)).norm() < 0.0015);
  CHECK((r.world_T_object.linear() * Eigen::Vector3d::UnitZ()).dot(Eigen::Vector3d::UnitZ()) > std::cos(1.0 * M_PI / 180));
}
