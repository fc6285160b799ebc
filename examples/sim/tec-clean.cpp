// tec-clean: the whole tactile pipeline on the simulated Panda (MuJoCo): the wrist camera sees
// dirt on a plate (bowl, cup), the surface is acquired and pre-processed (L, M, Φ), the arm
// presses its sponge on the surface and explores it with the line-tracking impedance law,
// re-measures the dirt about every 200 exploration steps, and stops when it is clean.
// Writes CSVs, gnuplot pictures, PLY snapshots of the dirt and view.html (the run in 3-D, in a
// browser) into the output folder, and
// prints the goals of the closed-loop issue with the measured values.
#include <bench_util.hpp>
#include <tool_cli.hpp>

#include "clean_figure.hpp"
#include "clean_view.hpp"

#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/ply.hpp>
#include <tec/pipeline/pipeline.hpp>
#include <tec/robot/robot.hpp>
#include <tec/sim/reach.hpp>
#include <tec/sim/world.hpp>
#include <tec/hw/run.hpp>

#include <algorithm>
#include <exception>
#include <optional>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace {

// Force-loop defaults are the pipeline's (CleaningOptions::line_gains).
const tec::control::ImpedanceGains<double, 7> default_gains = tec::pipeline::CleaningOptions<double, 7>{}.line_gains;
const double default_angular_ff_time = tec::pipeline::CleaningOptions<double, 7>{}.angular_feedforward_time;
const double default_limit_margin = tec::pipeline::CleaningOptions<double, 7>{}.joint_limit_margin;
const double default_limit_gain = tec::pipeline::CleaningOptions<double, 7>{}.joint_limit_gain;

// Each object's set-up, as data: the values tec-clean uses unless an option overrides them.
// Why each value (the measurement that chose it): docs/closed-loop.md, "Set-up per object".
struct ObjectSetup {
  const char* name;
  double x, y;                 // m: default centre on the table (robot base frame)
  double agent_speed;          // m/s
  double k_rot, k_null, d_null;
  double tool_tilt_deg, facet_deg, max_tilt_deg, angular_ff_time;
  bool angular_ff;
  double view_tilt_deg, view_azimuth_deg, view_distance;  // the picture: tilt from straight down, azimuth, distance
  Eigen::Vector3d look_at;     // object frame: where the camera looks
  // The picture's camera x axis (and so the tool's spin at the hover pose) turns with
  // --object-yaw; off for the round plate, whose turn changes nothing to clean.
  bool spin_with_object = false;
  // The line's normal (CleaningOptions::line_normal_radius, line_normal_first_order).
  double normal_radius = tec::pipeline::CleaningOptions<double, 7>{}.line_normal_radius;
  bool normal_first_order = false;
  double tool_extension = 0;   // m: the holder made longer (SceneOptions::tool_extension)
  double view_lift = tec::pipeline::CleaningOptions<double, 7>{}.view_lift;  // m: the in-place re-measurement's lift
};
const ObjectSetup& setup_of(const std::string& object, bool upright_cup) {
  static const ObjectSetup plate{"plate", 0.45, 0, 0.03, 30, 5, 0.5, 0, 6, 0, default_angular_ff_time, false, 0, 0, 0.42, {0.0, 0.0, 0.0}};
  // The bowl's line normal over 18 mm, corrected to first order: under camera noise the 12 mm
  // mean was 2.3° off on the 50-60° wall, beside the cloud's holes (docs/closed-loop.md, "Robustness").
  // The holder 80 mm longer than the shipped one, so that the camera body and the flange stay
  // above the rim while the pad presses on the lower wall (the tool's parts solid: the shipped
  // holder put them into the rim at 54 of 200 points); the in-place lift then needs only 0.10 m.
  static const ObjectSetup bowl{"bowl", 0.50, 0, 0.015, 60, 10, 3, 45, 3, 55, 0.1, true, 0, 0, 0.42, {0.0, 0.0, 0.0}, true, 0.018, true,
                                0.08, 0.10};
  // Lying cup (the paper's experiment): the X is on the upward wall. 0.4 m in front of the robot
  // and 7 cm high the arm is folded (q4 near its limit) and a straight tool brings the wrist
  // near q6 = pi: the bowl's 45° holder, posture and speed; 3° tiles on the 36 mm cylinder.
  static const ObjectSetup cup{"cup", 0.40, 0, 0.02, 60, 10, 3, 45, 3, 0, 0.1, true, 0, 0, 0.42,
                               {0.0, 0.0, tec::sim::lying_cup_params().height / 2}, true};
  // Upright cup, X on the side wall facing the robot: the tool lies almost horizontal, pointing
  // away from the robot, so the holder is at 90° to the flange (the flange then points down,
  // well above the table). With the 45° holder the flange or the F/T housing would hit the
  // table below 2-3 cm on the wall (check_reach: 16 of 91 points at 0.55 m). At 0.45 m the
  // 90° holder reaches every point, but the run ended at the force ceiling with the pad on the
  // table at the wall's foot (24 Dec 2026). The camera looks at the wall from the robot's side, 30° from straight
  // down (45° and 60° put it too close to the base to reach).
  static const ObjectSetup upright{"cup (upright)", 0.55, 0, 0.02, 60, 10, 3, 90, 3, 0, 0.1, true, 30, 0, 0.30, {0.0, 0.0, 0.05}, true};
  if (object == "bowl") return bowl;
  if (object == "cup") return upright_cup ? upright : cup;
  return plate;
}

// ---- Perturbations (robustness; docs/closed-loop.md, "Robustness") -------------------------
// Everything tec-clean can do to the run on purpose, in one place: the F/T sensor's noise,
// drop-outs and bias drift, the camera's depth noise, drop-outs and holes, the object moved
// between pictures (told to the task by a "tracker", or not), and the contact lost (the table
// with the object on it sinks). Defaults: none, except the camera's RealSense-like noise.
struct Perturbations {
  double sensor_noise = 0, sensor_dropout = 0, sensor_drift = 0;  // N, per sample, N/s (f_z)
  bool retare = false;                                            // CleaningOptions::tare_in_air
  bool register_view = tec::pipeline::CleaningOptions<double, 7>{}.register_view;  // CleaningOptions::register_view
  double register_min_normal = tec::pipeline::CleaningOptions<double, 7>{}.register_min_normal;  // m
  double register_min_gain = tec::pipeline::CleaningOptions<double, 7>{}.register_min_gain;
  double camera_noise = tec::sim::CleaningWorldOptions{}.camera.depth_sigma;  // m (σ0)
  double camera_dropout = tec::sim::CleaningWorldOptions{}.camera.dropout;
  double camera_holes = 0;
  int camera_hole_size = tec::sim::CleaningWorldOptions{}.camera.hole_size;  // px
  double move_at = -1, move_dx = 0.03, move_dy = -0.01, move_yaw_deg = 10;
  bool move_at_picture = false, move_untracked = false;
  double drop_at = -1, drop_mm = 10;
};

void perturbation_options(tec::tools::Cli& cli, Perturbations& p) {
  cli.group("Perturbations (robustness: docs/closed-loop.md, \"Robustness\")");
  cli.real("--sensor-noise", p.sensor_noise, "F/T force noise sigma (white, per axis and sample)", "N", 0, 100);
  cli.real("--sensor-dropout", p.sensor_dropout, "probability that an F/T sample is lost (the task keeps the last one; "
                                                 "older than 10 ms it switches the force loop off)", "", 0, 1);
  cli.real("--sensor-drift", p.sensor_drift, "the F/T force along the tool axis drifts by this per second (from 0 at t = 0)",
           "N/s", -1, 1);
  cli.flag("--retare", p.retare, "tare the F/T sensor in free air before every picture (CleaningOptions::tare_in_air)");
  cli.flag("--register", p.register_view, "register every re-measurement's view to the model (ICP) before matching its dirt, "
                                          "so an object moved without a tracker is found again; a correction is applied only "
                                          "when it is a move, not the camera's noise (CleaningOptions::register_view). Default: "
                                          "on; --no-register turns it off");
  cli.flag("--no-register", p.register_view, "no registration of the re-measurements' views (see --register)", false);
  cli.real("--register-min-normal", p.register_min_normal, "a registration is applied only if it moves the seen surface along its "
           "normals by at least this (RMS; CleaningOptions::register_min_normal)", "m", 0, 1);
  cli.real("--register-min-gain", p.register_min_gain, "... and removes at least this share of the start pose's residual "
           "(CleaningOptions::register_min_gain)", "", 0, 1);
  cli.real("--camera-noise", p.camera_noise, "depth noise sigma0 of the camera (sigma = sigma0 + 0.002 z^2)", "m", 0, 0.05);
  cli.real("--camera-dropout", p.camera_dropout, "probability that a camera pixel is lost", "", 0, 1);
  cli.custom("--camera-holes", [&p](const std::string& t) {
    const auto v = tec::tools::reals_in(t, "--camera-holes", {"FRACTION", "SIZE"}, 1, 0, 1000);
    if (v[0] > 1) throw tec::tools::BadInput("--camera-holes (FRACTION) = " + tec::tools::show(v[0]) + " is outside [0, 1]");
    if (v.size() == 2 && !(v[1] >= 1 && v[1] <= 200 && v[1] == std::floor(v[1])))
      throw tec::tools::BadInput("--camera-holes (SIZE) = " + tec::tools::show(v[1]) + " must be a whole number of pixels in [1, 200]");
    p.camera_holes = v[0];
    if (v.size() == 2) p.camera_hole_size = int(v[1]); },
             "per picture, holes of SIZE x SIZE pixels (default 8) at random places, FRACTION of the image in all", "FRACTION[,SIZE]",
             "0");
  cli.real("--move-object-at", p.move_at, "move the object rigidly by --move-object at this time (robustness)", "s", 0, 3600, true)
      ->default_str("never");
  cli.custom("--move-object", [&p](const std::string& t) {
    const auto v = tec::tools::reals_in(t, "--move-object", {"DX", "DY", "YAW"}, 3, -360, 360);
    if (std::abs(v[0]) > 0.2 || std::abs(v[1]) > 0.2) throw tec::tools::BadInput("--move-object (DX, DY) must lie in [-0.2, 0.2] m");
    p.move_dx = v[0], p.move_dy = v[1], p.move_yaw_deg = v[2]; },
             "the move of --move-object-at: DX, DY m along the table (world axes), YAW deg about the vertical through the "
             "object's centre", "DX,DY,YAW", "0.03,-0.01,10");
  cli.flag("--move-at-picture", p.move_at_picture, "the move waits for the first picture at or after --move-object-at: the "
                                                   "object moves while the arm holds still for it (between pictures)");
  cli.flag("--move-untracked", p.move_untracked, "no tracker: the task is not told of the move (default: it is, "
                                                 "CleaningTask::set_object_pose)");
  cli.custom("--drop-table", [&p](const std::string& t) {
    const auto v = tec::tools::reals_in(t, "--drop-table", {"T", "MM"}, 1, 0, 3600);
    if (v.size() == 2 && !(v[1] > 0 && v[1] <= 50)) throw tec::tools::BadInput("--drop-table (MM) = " + tec::tools::show(v[1]) + " is outside (0, 50] mm");
    p.drop_at = v[0];
    if (v.size() == 2) p.drop_mm = v[1]; },
             "contact lost on purpose: at the first explore tick at or after T s the table with the object on it sinks by MM "
             "(default 10) mm at once and stays there; the tracker reports the object's new pose", "T[,MM]", "never");
}

// The sensor's and the camera's settings.
void apply_perturbations(const Perturbations& p, tec::sim::CleaningWorldOptions& w) {
  w.sensor.noise.force_sigma = p.sensor_noise;
  w.sensor.noise.drop_probability = p.sensor_dropout;
  w.sensor.noise.bias_drift(5) = p.sensor_drift;
  w.camera.depth_sigma = p.camera_noise;
  w.camera.dropout = p.camera_dropout;
  w.camera.holes = p.camera_holes;
  w.camera.hole_size = p.camera_hole_size;
}

// The object move and the table drop, after every physics step.
struct PerturbationRunner {
  const Perturbations& p;
  double moved_at = -1, dropped_at = -1;
  template <class Task>
  void step(tec::sim::CleaningWorld& world, Task& task, const Eigen::Isometry3d& initial_pose) {
    const double t = world.truth().time;
    const tec::pipeline::Stage st = task.stage();
    bool changed = false;
    if (p.move_at >= 0 && moved_at < 0 && t >= p.move_at && (!p.move_at_picture || (st == tec::pipeline::Stage::capture && task.report().measurements >= 1))) {
      moved_at = t;
      const Eigen::Isometry3d now = world.scene().object_pose();
      const Eigen::Vector3d c = now.translation();
      // Turned about the vertical through the centre, then shifted along the table.
      world.scene().set_object_pose(Eigen::Translation3d(c + Eigen::Vector3d(p.move_dx, p.move_dy, 0)) *
                                    Eigen::AngleAxisd(p.move_yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(-c) * now);
      changed = !p.move_untracked;
    }
    if (p.drop_at >= 0 && dropped_at < 0 && t >= p.drop_at && st == tec::pipeline::Stage::explore) {
      dropped_at = t;
      mjModel* m = world.scene().sim().model();
      const int table = world.scene().sim().id(mjOBJ_GEOM, tec::sim::names::table_geom);
      m->geom_pos[3 * table + 2] -= 1e-3 * p.drop_mm;
      world.scene().set_object_pose(Eigen::Translation3d(0, 0, -1e-3 * p.drop_mm) * world.scene().object_pose());
      changed = true;
    }
    // What a tracker would report: the pipeline reuses L, M, Φ and only moves the frame.
    if (changed) task.set_object_pose(world.scene().object_pose() * initial_pose.inverse());
  }
  [[nodiscard]] tec::tools::Json json() const {
    return {{"sensor_noise_n", p.sensor_noise}, {"sensor_dropout", p.sensor_dropout}, {"sensor_drift_n_s", p.sensor_drift},
            {"retare", p.retare}, {"register", p.register_view}, {"camera_noise_m", p.camera_noise}, {"camera_dropout", p.camera_dropout},
            {"camera_holes", p.camera_holes}, {"camera_hole_size_px", p.camera_hole_size},
            {"move", {{"at_s", p.move_at}, {"dx_m", p.move_dx}, {"dy_m", p.move_dy}, {"yaw_deg", p.move_yaw_deg},
                      {"at_picture", p.move_at_picture}, {"tracked", !p.move_untracked},
                      {"done_at_s", moved_at >= 0 ? tec::tools::Json(moved_at) : tec::tools::Json(nullptr)}}},
            {"drop_table", {{"at_s", p.drop_at}, {"mm", p.drop_mm},
                            {"done_at_s", dropped_at >= 0 ? tec::tools::Json(dropped_at) : tec::tools::Json(nullptr)}}}};
  }
};
// ---- end of perturbations --------------------------------------------------------------------

struct Args {
  std::string object = "plate", out = "out/clean";
  bool upright_cup = false, check_reach_only = false;
  double object_yaw_deg = 0;
  double force = 5, time_limit = 240, alpha = 10, agent_speed = std::nan(""), agent_radius = 0.015;
  int n_eigen = 100, remeasure = 200, n_fit = 20;
  double kp = default_gains.pid.kp, ki = default_gains.pid.ki, kd = default_gains.pid.kd, force_ff = default_gains.pid.desired_feedforward,
         force_filter = default_gains.pid.measurement_cutoff_hz, force_damping = default_gains.force_damping;
  double friction = 0.3, k_rot = std::nan(""), d_rot = 10, spin = 0, follow = 0, retract = 0.10;
  double loss_lift = tec::pipeline::CleaningOptions<double, 7>{}.loss_lift_distance;
  bool new_normal = false;
  double normal_radius = std::nan("");  // the object's set-up unless given
  double retract_turn = 0, view_tilt = -1, view_azimuth = 0, view_distance = 0.42;
  double progress_stiffness = tec::pipeline::CleaningOptions<double, 7>{}.progress_stiffness;
  // NaN: the object's default, set after parsing (the bowl has its own set-up).
  double k_null = std::nan(""), d_null = 0.5, object_x = std::nan(""), object_y = 0, tool_tilt_deg = std::nan(""), facet_deg = std::nan(""),
         max_tilt_deg = std::nan(""), tool_extension = std::nan(""), angular_ff_time = std::nan(""), limit_margin = default_limit_margin, limit_gain = default_limit_gain;
  int angular_ff = -1;  // -1: on for the curved objects (bowl, cup), off on the plate
  bool pad_only = false;  // --pad-only: the tool's rigid parts do not collide (every object's are solid)
  bool quiet = false, background = false, angular_ff_on = false, angular_ff_off = false, figure = false;
  std::string remeasure_at = "in-place";
  double predict_wipe = 0;
  int pictures_every = 1;
  double reach_lift_margin = 0.02;
  double view_lift = std::nan(""), lift_speed = tec::pipeline::CleaningOptions<double, 7>{}.lift_speed;
  // The explorer's settings (CleaningOptions::explorer, ::footprint; docs/closed-loop.md).
  std::string potential = tec::pipeline::CleaningOptions<double, 7>{}.explorer.potential == tec::PotentialModel::screened ? "screened" : "accumulating";
  std::string drive = tec::pipeline::CleaningOptions<double, 7>{}.explorer.limits.drive == tec::GradientDrive::unit ? "unit" : "raw";
  std::string footprint = tec::pipeline::CleaningOptions<double, 7>{}.footprint == tec::pipeline::FootprintShape::disk ? "disk" : "gaussian";
  double leash = tec::pipeline::CleaningOptions<double, 7>{}.explorer.surface_leash;
  int lookahead = static_cast<int>(tec::pipeline::CleaningOptions<double, 7>{}.explorer.lookahead);
  bool domain_diffusion = false, normal_first_order_on = false, normal_first_order_off = false, normal_first_order = false;
  double domain_margin_deg = tec::pipeline::CleaningOptions<double, 7>{}.domain_tilt_margin * 180 / M_PI;
  Perturbations perturb;
};

using tec::tools::BadInput;

/// Fills `a` from the command line (and --config). Returns -1 to go on, or the exit code.
int parse(tec::tools::Cli& cli, Args& a, int argc, char** argv) {
  auto pair = [&](const std::string& name, double& x, double& y, const char* nx, const char* ny, double lo, double hi,
                  const std::string& help, const std::string& dflt) {
    cli.custom(name, [&x, &y, name, nx, ny, lo, hi](const std::string& t) {
      const auto v = tec::tools::reals_in(t, name, {nx, ny}, 2, lo, hi);
      x = v[0], y = v[1]; }, help + " [each in [" + tec::tools::show(lo) + ", " + tec::tools::show(hi) + "]]",
               std::string(nx) + "," + ny, dflt);
  };
  cli.footer(
      "The run: the wrist camera sees the dirt, the surface is acquired and pre-processed (L, M, Phi), the arm presses\n"
      "its sponge and explores with the line-tracking impedance law, re-measures the dirt every --remeasure-steps\n"
      "exploration steps, and stops when it is clean or at --time-limit. Outputs in --out: control.csv, truth.csv,\n"
      "exploration.csv, measurements.csv, events.csv, registrations.csv (the ICP of every re-measurement), normals.csv,\n"
      "joints.csv, dirt_before/during_*/after.ply, model_final_target.ply, force/dirt/tracking/epsilon/path .png/.svg,\n"
      "summary.json (docs/cli.md).\n"
      "On SIGINT/SIGTERM the arm holds its pose for 0.3 s (simulated), the run finishes and every output is written.");
  cli.group("Task");
  cli.text("--object", a.object, "what to clean", {"plate", "bowl", "cup"}, "NAME");
  cli.text("--out", a.out, "output folder (created once the options are valid)", {}, "DIR");
  cli.real("--force", a.force, "desired contact force along the tool axis (below the 30 N ceiling)", "N", 0, 29, true);
  cli.real("--time-limit", a.time_limit, "simulated seconds before it stops", "s", 0, 3600, true);
  cli.flag("--background", a.background, "pre-process on a worker thread (as a real robot must)");
  cli.flag("--quiet", a.quiet, "no progress display");
  cli.flag("--figure", a.figure, "write figure.png: a Fig. 12-style sheet (initial, intermediate and final state: the scene, "
                                 "the measured dirt, heat and coverage on the model, the tool's path)");
  cli.group("Scene and camera");
  cli.custom("--view", [&a](const std::string& t) {
    const auto v = tec::tools::reals_in(t, "--view", {"TILT", "AZ", "D"}, 2, -360, 360);
    if (v[0] < 0 || v[0] > 90) throw BadInput("--view (TILT) = " + tec::tools::show(v[0]) + " is outside [0, 90] deg");
    if (v.size() == 3 && !(v[2] > 0 && v[2] <= 2)) throw BadInput("--view (D) = " + tec::tools::show(v[2]) + " is outside (0, 2] m");
    a.view_tilt = v[0], a.view_azimuth = v[1];
    if (v.size() == 3) a.view_distance = v[2]; },
             "picture: camera D m (default 0.42) from the object, its view tilted TILT deg from straight down towards "
             "azimuth AZ deg in the object's frame (turned with --object-yaw; upright cup: 30,0,0.3, onto the side wall from "
             "the robot's side)", "TILT,AZ[,D]", "0,0");
  pair("--object-at", a.object_x, a.object_y, "X", "Y", -2, 2, "put the object's centre at (X, Y) on the table (m, robot base frame; "
       "the plate 0.45,0, the bowl 0.5,0, the lying cup 0.4,0, the upright cup 0.55,0)", "");
  cli.real("--object-yaw", a.object_yaw_deg, "turn the object about the vertical through its centre", "deg", -360, 360);
  cli.flag("--upright-cup", a.upright_cup, "the cup standing, its X on the side wall facing the robot (default: lying on its "
                                          "side, the X on the upward wall, as in the paper's experiment)");
  cli.flag("--check-reach", a.check_reach_only, "only check that the target can be reached (IK and tool collisions over the "
                                                "dirt), print the report and exit (0 reachable, 2 not)");
  cli.real("--reach-lift-margin", a.reach_lift_margin, "the reachability check's in-place lift (with --remeasure-at in-place) "
                                                       "must keep this inside every joint limit", "rad", 0, 0.9);
  cli.real("--facet", a.facet_deg, "facet angle of the curved objects' collision tiles (bowl and cup 3)", "deg", 0, 45, true)->default_str("6");
  cli.real("--tool-tilt", a.tool_tilt_deg, "sponge holder turned about the flange y axis (bowl 45: it keeps the wrist away "
                                           "from its singularity on the bowl's far wall)", "deg", -90, 90)->default_str("0");
  cli.flag("--pad-only", a.pad_only, "only the pad collides: the tool's rigid parts (holder, F/T housing, camera body, "
                                     "flange), solid by default on every object, pass through the object (not a clean run; "
                                     "for diagnosis; SceneOptions::tool_collides)");
  cli.real("--tool-extension", a.tool_extension, "the sponge holder made this much longer: the pad and the tool point move out "
           "along it, the camera and the flange stay (SceneOptions::tool_extension; bowl 0.08: the camera body and the flange "
           "clear the rim)", "m", 0, 0.3)->default_str("0");
  cli.group("Exploration (Eqs. 19-21, Table II)");
  cli.count<int>("--n-eigen", a.n_eigen, "eigenfunctions nK", 2, 2000);
  cli.real("--alpha", a.alpha, "diffusion time step dt = alpha h^2", "", 0, 1e6, true);
  cli.count<int>("--remeasure-steps", a.remeasure, "exploration steps between re-measurements", 0, 10000000);
  cli.text("--remeasure-at", a.remeasure_at, "where a re-measurement takes its picture: back at the picture pose, or in place "
                                             "(the tool backs off --view-lift along its axis, looks, and comes back)", {"picture", "in-place"}, "WHERE");
  cli.real("--view-lift", a.view_lift, "in-place re-measurement: how far the pad backs off along the tool axis (the camera "
                                       "then sees the surface 43.5 mm + the holder's extension farther; its minimum range is 0.16 m; "
                                       "bowl 0.10)", "m", 0.05, 0.5)->default_str(tec::tools::show(double(tec::pipeline::CleaningOptions<double, 7>{}.view_lift)));
  cli.real("--predict-wipe", a.predict_wipe, "predict the dirt removed: model points this close to the tool in contact count "
                                             "as clean at the next re-measurement (0 = off; the simulated pad wipes 0.012)", "m", 0, 0.1);
  cli.count<int>("--pictures-every", a.pictures_every, "with --predict-wipe: a picture at every n-th re-measurement only, "
                                                       "the prediction alone at the others (no robot time)", 1, 1000);
  cli.real("--progress-stiffness", a.progress_stiffness, "push added along the tool axis per metre the approach (or the "
           "in-place descent) lags its reference beyond " +
           std::to_string(int(std::lround(1e3 * tec::pipeline::CleaningOptions<double, 7>{}.progress_band))) +
           " mm (CleaningOptions::progress_stiffness; 0 = off)", "N/m", 0, 1e5);
  cli.real("--lift-speed", a.lift_speed, "in-place re-measurement: speed out and back", "m/s", 0, 0.5, true);
  cli.real("--agent-speed", a.agent_speed, "agent speed on the surface (bowl 0.02)", "m/s", 0, 1, true)->default_str("0.03");
  cli.real("--agent-radius", a.agent_radius, "footprint radius r_a", "m", 0, 0.2, true);
  cli.text("--potential", a.potential, "the explorer's potential: Eq. 4's screened one (kappa = 10 dt) or the authors' "
                                       "accumulating heat (Eq. 19)", {"screened", "accumulating"}, "NAME");
  cli.text("--drive", a.drive, "the agent's drive: unit (a_max along grad u) or raw (Eq. 6: clip(grad u, a_max))", {"unit", "raw"}, "NAME");
  cli.text("--footprint", a.footprint, "the explorer's footprint: a flat disk of radius r_a or the paper's Gaussian (Eq. 30)",
           {"disk", "gaussian"}, "NAME");
  cli.real("--leash", a.leash, "surface leash: the agent is pulled back to this distance from its nearest model point (0 = off)",
           "m", 0, 0.1);
  cli.count<int>("--lookahead", a.lookahead, "look-ahead drive: tangent directions tried per step (0 = off)", 0, 64);
  cli.real("--domain-margin", a.domain_margin_deg, "with --max-tilt: the agent stays on the model points whose line normal tilts "
           "at most the cap plus this (negative = anywhere)", "deg", -1, 90);
  cli.flag("--normal-first-order", a.normal_first_order_on, "the line's smoothed normal corrected to first order for a one-sided disc "
           "(CleaningOptions::line_normal_first_order; the bowl's default)");
  cli.flag("--no-normal-first-order", a.normal_first_order_off, "the line's smoothed normal the plain mean over the disc (the plate's "
           "and the cup's default)");
  cli.flag("--domain-diffusion", a.domain_diffusion, "with the domain: the potential diffuses over the domain's points only, not "
           "the whole model (CleaningOptions::domain_diffusion)");
  cli.count<int>("--fit-neighbours", a.n_fit, "neighbours of the explorer's tangent fit nN (the paper: 20)", 3, 64);
  cli.real("--follow-distance", a.follow, "re-seed the agent at the tool when it is this far off the line (0 = never: on a "
                                          "slope the re-seeded line follows a sliding pad, a runaway to the force ceiling)", "m", 0, 1);
  cli.real("--loss-lift-distance", a.loss_lift, "a contact lost with the tool this far off its line lifts off and comes back from the "
           "hover instead of approaching along that line (CleaningOptions::loss_lift_distance; 0 = off)", "m", 0, 1);
  cli.flag("--new-normal", a.new_normal, "fit the line's normal again where the agent went (with --normal-radius 0)");
  cli.real("--normal-radius", a.normal_radius, "the line's normal: the cloud's normals averaged over this radius about the "
                                               "agent (0 = the step's own tangent fit, as the paper; default: the object's set-up, bowl 0.018, "
                                               "others 0.012)", "m", 0, 0.2);
  cli.group("Force loop (docs/closed-loop.md)");
  cli.custom("--force-pid", [&a](const std::string& t) {
    const auto v = tec::tools::reals_in(t, "--force-pid", {"KP", "KI", "KD"}, 3, 0, 1e4);
    a.kp = v[0], a.ki = v[1], a.kd = v[2]; },
             "wrench PID gains on f_z (the paper's 0.5,5,0.5, see docs/closed-loop.md) [each in [0, 10000]]", "KP,KI,KD",
             tec::tools::show(a.kp) + "," + tec::tools::show(a.ki) + "," + tec::tools::show(a.kd));
  cli.real("--force-ff", a.force_ff, "fraction of the desired force fed forward (0 = the paper's pure PID)", "", 0, 2);
  cli.real("--force-filter", a.force_filter, "low-pass on the measured force before the PID (0 = off)", "Hz", 0, 500);
  cli.real("--force-damping", a.force_damping, "damping of the tool-axis velocity while the force loop is on (0 = off)", "Ns/m", 0, 1e5);
  cli.real("--friction-comp", a.friction, "friction feed-forward coefficient (0 = off)", "", 0, 2);
  cli.group("Orientation, posture and limits");
  pair("--rot-gains", a.k_rot, a.d_rot, "K", "D", 0, 1e4, "rotational line stiffness (Nm/rad) and damping (Nms/rad) (the "
       "paper's 30,10; bowl 60,10)", "30,10");
  cli.real("--spin-stiffness", a.spin, "holding the tool's spin about its axis (0 = free, as the paper)", "Nm/rad", 0, 1000);
  cli.flag("--angular-ff", a.angular_ff_on, "feed the target line's smoothed turn rate through the rotational damping "
                                            "(default: on for the bowl and the cup, off on the plate)");
  cli.flag("--no-angular-ff", a.angular_ff_off, "no angular feed-forward");
  cli.real("--angular-ff-time", a.angular_ff_time, "low-pass on the line's turn rate for the angular feed-forward (bowl 0.1)", "s",
           0, 10)->default_str(tec::tools::show(default_angular_ff_time));
  cli.real("--max-tilt", a.max_tilt_deg, "the target line tilts at most this from vertical (0 = no limit; bowl 55)", "deg", 0, 90)
      ->default_str("0");
  pair("--limit-zone", a.limit_margin, a.limit_gain, "M", "G", 0, 10, "joint-limit zone of the line law: margin M rad, "
       "repulsion G x tau_max at the limit", tec::tools::show(a.limit_margin) + "," + tec::tools::show(a.limit_gain));
  pair("--posture", a.k_null, a.d_null, "K", "D", 0, 1000, "null-space posture stiffness (Nm/rad) and damping (Nms/rad) "
       "(bowl 10,3)", "5,0.5");
  cli.group("Retract");
  cli.real("--retract-distance", a.retract, "straight up before the move to the picture pose (clears a bowl's rim, so the "
                                            "joint move does not drag the pad through it)", "m", 0, 1);
  cli.real("--retract-turn", a.retract_turn, "time to turn the tool vertical in the retract (0: keep its orientation)", "s", 0, 60);
  perturbation_options(cli, a.perturb);
  if (const int code = cli.parse(argc, argv); code >= 0) return code;
  if (a.angular_ff_on && a.angular_ff_off) return cli.bad_input("--angular-ff and --no-angular-ff exclude each other");
  a.angular_ff = a.angular_ff_on ? 1 : a.angular_ff_off ? 0 : -1;
  if (a.limit_margin > 1) return cli.bad_input("--limit-zone (M) = " + tec::tools::show(a.limit_margin) + " is outside [0, 1] rad");
  if (a.upright_cup && a.object != "cup") return cli.bad_input("--upright-cup needs --object cup");
  if (a.normal_first_order_on && a.normal_first_order_off) return cli.bad_input("--normal-first-order and --no-normal-first-order exclude each other");
  // The object's set-up (setup_of, docs/closed-loop.md): every value an option did not set.
  const ObjectSetup& o = setup_of(a.object, a.upright_cup);
  if (std::isnan(a.agent_speed)) a.agent_speed = o.agent_speed;
  if (std::isnan(a.k_rot)) a.k_rot = o.k_rot;  // damping 10 either way
  if (std::isnan(a.k_null)) a.k_null = o.k_null, a.d_null = o.d_null;
  if (std::isnan(a.tool_tilt_deg)) a.tool_tilt_deg = o.tool_tilt_deg;
  if (std::isnan(a.tool_extension)) a.tool_extension = o.tool_extension;
  if (std::isnan(a.view_lift)) a.view_lift = o.view_lift;
  if (std::isnan(a.facet_deg)) a.facet_deg = o.facet_deg;
  if (std::isnan(a.max_tilt_deg)) a.max_tilt_deg = o.max_tilt_deg;
  if (std::isnan(a.angular_ff_time)) a.angular_ff_time = o.angular_ff_time;
  if (std::isnan(a.normal_radius)) a.normal_radius = o.normal_radius;
  a.normal_first_order = a.normal_first_order_on || (!a.normal_first_order_off && o.normal_first_order);
  if (std::isnan(a.object_x)) a.object_x = o.x, a.object_y = o.y;
  if (a.view_tilt < 0) a.view_tilt = o.view_tilt_deg, a.view_azimuth = o.view_azimuth_deg, a.view_distance = o.view_distance;
  return -1;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(double(v.size() - 1), q * double(v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) try {
  tec::tools::Cli cli("tec-clean", "tec-clean: the whole tactile cleaning pipeline on the simulated Panda (MuJoCo)");
  Args parsed;
  if (const int code = parse(cli, parsed, argc, argv); code >= 0) return code;
  const Args& args = parsed;
  namespace fs = std::filesystem;
  // Every option is valid: make the output folder (checked writable) before any heavy work.
  tec::tools::OutputDir out_folder(args.out);
  const fs::path out = out_folder.path();
  tec::tools::install_stop_handler();
  tec::tools::Summary record(cli, argc, argv);
  // Until the task exists, a rejection (the library's checks of the set-up) leaves no empty
  // folder behind.
  struct AbandonOnThrow {
    tec::tools::OutputDir& dir;
    bool armed = true;
    ~AbandonOnThrow() {
      if (armed && std::uncaught_exceptions() > 0) dir.abandon();
    }
  } abandon_on_throw{out_folder};

  tec::sim::ReachReport reach_summary;
  tec::sim::CleaningWorldOptions wopt;
  wopt.scene.object = args.object == "plate" ? tec::sim::ObjectKind::plate : args.object == "bowl" ? tec::sim::ObjectKind::bowl : tec::sim::ObjectKind::cup;
  const ObjectSetup& setup = setup_of(args.object, args.upright_cup);
  const double yaw = args.object_yaw_deg * M_PI / 180;
  // The dirt of the paper's experiment: the plate's drawn shapes, the bowl's "RLI", the cup's X.
  if (args.object == "plate") wopt.scene.plate = tec::sim::drawn_plate_params();
  if (args.object == "bowl") wopt.scene.bowl = tec::sim::lettered_bowl_params();
  if (args.object == "cup" && !args.upright_cup) {
    wopt.scene.cup = tec::sim::lying_cup_params();
    wopt.scene.world_T_object = tec::sim::lying_cup_pose(wopt.scene.cup, args.object_x, args.object_y, yaw);
  } else {
    if (args.object == "cup") wopt.scene.cup = tec::sim::upright_cup_params();
    wopt.scene.world_T_object = Eigen::Translation3d(args.object_x, args.object_y, 0) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  }
  apply_perturbations(args.perturb, wopt);
  wopt.scene.tool_mount_angle = args.tool_tilt_deg * 3.14159265358979323846 / 180.0;
  wopt.scene.tool_collides = !args.pad_only;
  wopt.scene.tool_extension = args.tool_extension;
  wopt.scene.facet_angle = args.facet_deg * 3.14159265358979323846 / 180.0;
  tec::sim::CleaningWorld world(wopt);
  auto& robot = world.robot();
  const auto chain = tec::robot::panda<double>(robot.flange_M_tool());
  const Eigen::Isometry3d object_pose = world.scene().object_pose();

  // Picture pose: tool pointing down, the wrist camera 0.42 m above the object's centre.
  tec::pipeline::CleaningOptions<double, 7> opt;
  // The picture: the object's set-up gives the view (straight down for the plate, the bowl and
  // the lying cup; the upright cup's side wall from the robot's side).
  // The azimuth is in the object's frame: it turns with --object-yaw.
  const double tilt = args.view_tilt * M_PI / 180, az = (args.view_azimuth + args.object_yaw_deg) * M_PI / 180;
  const Eigen::Vector3d view(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), -std::cos(tilt));
  const Eigen::Vector3d look_at = object_pose * setup.look_at;
  try {
    const Eigen::Vector3d camera_x = setup.spin_with_object ? Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0) : Eigen::Vector3d::UnitX();
    opt.picture_q = tec::pipeline::picture_pose(chain, world.tool_T_camera(), look_at, view, args.view_distance,
                                                tec::robot::panda_ready_pose<double>(), camera_x);
  } catch (const tec::RuntimeError& e) {
    throw BadInput(std::string("the picture pose for this placement is out of reach: ") + e.what());
  }
  // Reachability before the arm moves: the tool on the normal line at the dirt's points (the
  // scene's own dirt: the simulator knows it), inside the joint limits and without a tool part
  // in the object. An unreachable placement is refused (exit 2), naming where.
  {
    const tec::PointCloudd dirt_cloud = world.object_frame_cloud(0.003);
    const auto* target_field = dirt_cloud.field("target");
    std::vector<tec::Index> on;
    for (tec::Index i = 0; i < dirt_cloud.size(); ++i)
      if (target_field && target_field->values(i) > 0.5) on.push_back(i);
    Eigen::Matrix3Xd pts(3, tec::Index(on.size())), nrm(3, tec::Index(on.size()));
    for (std::size_t k = 0; k < on.size(); ++k) {
      pts.col(tec::Index(k)) = object_pose * Eigen::Vector3d(dirt_cloud.positions.col(on[k]));
      nrm.col(tec::Index(k)) = object_pose.linear() * Eigen::Vector3d(dirt_cloud.normals.col(on[k]));
    }
    tec::sim::ReachOptions reach_opt;
    reach_opt.max_tilt = args.max_tilt_deg * M_PI / 180;
    reach_opt.force = args.force;  // the sponge compressed as while cleaning; the pad clear of the table
    // In place, the re-measurement's lift must be reachable too (else its picture sees nothing).
    if (args.remeasure_at == "in-place") {
      reach_opt.lift = args.view_lift;
      reach_opt.lift_rise = tec::pipeline::CleaningOptions<double, 7>{}.lift_min_rise;
      reach_opt.lift_limit_margin = args.reach_lift_margin;
    }
    reach_summary = tec::sim::check_reach(world.scene(), chain, pts, nrm, opt.picture_q, reach_opt);
    // A refusal prints the summary once, in its error message.
    if (!reach_summary.ok()) throw BadInput("this placement cannot be cleaned: " + reach_summary.summary());
    std::printf("tec-clean: %s\n", reach_summary.summary().c_str());
    if (args.check_reach_only) {
      out_folder.abandon();
      return tec::tools::exit_success;
    }
  }
  opt.desired_force = args.force;
  opt.line_gains.pid.kp = args.kp;
  opt.line_gains.pid.ki = args.ki;
  opt.line_gains.pid.kd = args.kd;
  opt.line_gains.pid.desired_feedforward = args.force_ff;
  opt.line_gains.pid.measurement_cutoff_hz = args.force_filter;
  opt.line_gains.force_damping = args.force_damping;
  opt.friction_compensation = args.friction;
  opt.angular_feedforward = args.angular_ff < 0 ? setup.angular_ff : args.angular_ff == 1;
  opt.spin_stiffness = args.spin;
  opt.line_gains.nullspace_stiffness = args.k_null;
  opt.line_gains.nullspace_damping = args.d_null;
  opt.retract_distance = args.retract;
  opt.retract_turn_time = args.retract_turn;
  opt.normal_at_new_position = args.new_normal;
  opt.line_normal_radius = args.normal_radius;
  opt.angular_feedforward_time = args.angular_ff_time;
  opt.max_line_tilt = args.max_tilt_deg * M_PI / 180;
  opt.joint_limit_margin = args.limit_margin;
  opt.progress_stiffness = args.progress_stiffness;
  opt.joint_limit_gain = args.limit_gain;
  opt.follow_robot = args.follow > 0;
  if (args.follow > 0) opt.follow_distance = args.follow;
  opt.loss_lift_distance = args.loss_lift;
  opt.explorer.n_fit = args.n_fit;
  opt.domain_tilt_margin = args.domain_margin_deg * M_PI / 180;
  opt.domain_diffusion = args.domain_diffusion;
  opt.line_normal_first_order = args.normal_first_order;
  opt.explorer.potential = args.potential == "screened" ? tec::PotentialModel::screened : tec::PotentialModel::accumulating;
  opt.explorer.limits.drive = args.drive == "unit" ? tec::GradientDrive::unit : tec::GradientDrive::raw;
  opt.explorer.surface_leash = args.leash;
  opt.explorer.lookahead = static_cast<tec::Index>(args.lookahead);
  opt.footprint = args.footprint == "disk" ? tec::pipeline::FootprintShape::disk : tec::pipeline::FootprintShape::gaussian;
  opt.line_gains.stiffness.head<3>().setConstant(args.k_rot);
  opt.line_gains.damping.head<3>().setConstant(args.d_rot);
  opt.time_limit = args.time_limit;
  opt.remeasure_steps = args.remeasure;
  opt.remeasure_at = args.remeasure_at == "in-place" ? tec::pipeline::RemeasureAt::in_place : tec::pipeline::RemeasureAt::picture_pose;
  opt.view_lift = args.view_lift;
  opt.lift_speed = args.lift_speed;
  opt.predict_wipe_radius = args.predict_wipe;
  opt.pictures_every = args.pictures_every;
  opt.tare_in_air = args.perturb.retare;
  opt.register_view = args.perturb.register_view;
  opt.register_min_normal = args.perturb.register_min_normal;
  opt.register_min_gain = args.perturb.register_min_gain;
  opt.agent_speed = args.agent_speed;
  opt.agent_radius = args.agent_radius;
  opt.model.n_eigen = args.n_eigen;
  opt.model.alpha = args.alpha;
  opt.preprocessing = args.background ? tec::pipeline::Preprocessing::background : tec::pipeline::Preprocessing::synchronous;
  // The line keeps the round pad off the table (a wall's foot); the model is not cropped for it
  // (AcquisitionOptions::pad_radius: the agent then met the nearer edge and left the surface).
  if (const int pad = mj_name2id(world.scene().model(), mjOBJ_GEOM, tec::sim::names::pad_geom); pad >= 0)
    opt.pad_radius = world.scene().model()->geom_size[3 * pad];
  opt.acquisition.workspace = Eigen::AlignedBox3d(object_pose.translation() + Eigen::Vector3d(-0.2, -0.2, -0.01),
                                                  object_pose.translation() + Eigen::Vector3d(0.2, 0.2, 0.15));
  tec::pipeline::CleaningTask<7, tec::sim::MujocoWrenchSensor, tec::sim::RayCastCamera<double>> task(chain, world.sensor(), world.camera(), opt);
  // The safe stop on SIGINT/SIGTERM: hold the joints where they are, then finish the run.
  tec::control::JointImpedanceController<double, 7> stopper(chain, opt.joint_gains);
  abandon_on_throw.armed = false;

  // PLY of the dirt before.
  tec::write_ply(out / "dirt_before.ply", world.dirt().world_cloud(world.scene().data()));

  // Ground-truth log (every physics step, decimated), torque-rate and limit checks.
  tec::bench::Csv truth_csv(out / "truth.csv", {"time", "stage", "dirt_remaining", "true_normal_force", "true_angle_deg", "measured_force"});
  std::vector<double> true_angle_explore, true_force_explore;
  double max_true_force = 0, last_print = -1, max_rate = 0, contact_since = -1;
  std::uint64_t nan_commands = 0, limit_hits = 0, ticks = 0, explore_ticks = 0, rate_limited_ticks = 0;
  Eigen::Matrix<double, 7, 1> tau_prev = Eigen::Matrix<double, 7, 1>::Zero();
  bool have_prev = false;
  PerturbationRunner perturbation{args.perturb};
  int snapshot = 0;
  int last_measurements = 0;
  Eigen::Matrix<double, 7, 1> last_q = Eigen::Matrix<double, 7, 1>::Zero();
  // Diagnostics against the exact surface (the procedural cloud's analytic normals at 1 mm):
  // the collision model is tiled, the contact normal MuJoCo reports is a tile's, and the
  // target line is the explorer's fit on the camera cloud; each is compared with the exact one.
  const tec::PointCloudd exact = world.object_frame_cloud(0.001);
  const tec::KdTree<double> exact_tree(exact);
  tec::Neighbors<double> exact_nb;
  exact_nb.reserve(1);
  auto exact_normal = [&](const Eigen::Vector3d& world_point) -> Eigen::Vector3d {
    const Eigen::Isometry3d pose = world.scene().object_pose();
    exact_tree.knn(pose.inverse() * world_point, 1, exact_nb);
    return pose.linear() * Eigen::Vector3d(exact.normals.col(exact_nb.indices[0]));
  };
  auto angle_deg = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
  };
  tec::bench::Csv normals_csv(out / "normals.csv", {"time", "stage", "tool_vs_exact_deg", "contact_normal_vs_exact_deg", "line_vs_exact_deg",
                                                    "contact_off_exact_mm", "min_limit_margin_rad", "joint", "exact_tilt_deg",
                                                    "line_vs_capped_exact_deg"});
  std::vector<double> tool_exact_explore, contact_exact_explore, line_exact_explore;
  tec::bench::Csv joints_csv(out / "joints.csv", {"time", "stage", "q1", "q2", "q3", "q4", "q5", "q6", "q7"});
  tec::tools::Progress progress("simulating", args.time_limit, "s (simulated)", !args.quiet);
  tec::examples::CleanViewRecorder view_log;  // view.html: the tool, the line, the forces every 20 ms
  // --figure: a snapshot at the first contact and at the end of every explore cycle.
  std::optional<tec::examples::CleanFigure> figure;
  if (args.figure) figure.emplace(world, look_at);
  std::vector<tec::examples::FigureState> figure_rows, figure_cycles;
  tec::pipeline::Stage figure_stage = tec::pipeline::Stage::move_to_picture;
  double figure_picture_time = 0;  // the last capture: the explorer's coverage starts there
  int figure_predictions = 0;
  std::uint64_t figure_steps = 0;
  auto figure_snapshot = [&](const std::string& label) {
    tec::examples::FigureState f;
    f.label = label;
    f.time = world.scene().data()->time;
    f.dirt_left = world.dirt().remaining_fraction();
    f.cycle_start = figure_picture_time;
    f.rgb = figure->photo();
    if (task.model() && task.explorer()) {
      const auto& P = task.model()->cloud().positions;
      f.points = task.object_pose() * P;
      f.target = task.target();
      f.heat.resize(P.cols());
      task.explorer()->potential_field(f.heat);
      f.coverage = task.explorer()->coverage().values();
    }
    return f;
  };
  world.set_observer([&] {
    const auto& t = world.truth();
    const tec::pipeline::Stage st = task.stage();
    view_log.observe(t.time, robot.world_T_tool(), st == tec::pipeline::Stage::explore, task.target_line().closest_point_to_origin(),
                 task.target_line().direction(), t.normal_force,
                 task.report().ticks_log.empty() ? std::nan("") : task.report().ticks_log.back().force,
                 world.dirt().remaining_fraction());
    max_true_force = std::max(max_true_force, t.normal_force);
    double angle = std::nan("");
    if (t.contact) {
      const Eigen::Vector3d z = robot.world_T_tool().linear().col(2);
      angle = std::acos(std::clamp(-z.dot(t.normal), -1.0, 1.0)) * 180.0 / M_PI;
    }
    const bool exploring = st == tec::pipeline::Stage::explore;
    if (figure && task.report().predicted_updates != figure_predictions) {
      figure_predictions = task.report().predicted_updates;
      figure_picture_time = t.time;  // a re-measurement from the contact path: the coverage restarts here too
    }
    // The end of a cycle: the step before a re-measurement, its coverage complete.
    if (figure && args.remeasure > 0 && task.report().exploration_steps != figure_steps) {
      figure_steps = task.report().exploration_steps;
      if (figure_steps % std::uint64_t(args.remeasure) == std::uint64_t(args.remeasure - 1))
        figure_cycles.push_back(figure_snapshot("after cycle " + std::to_string(figure_cycles.size() + 1)));
    }
    if (figure && st != figure_stage) {
      if (exploring && figure_rows.empty()) figure_rows.push_back(figure_snapshot("initial"));
      if (st == tec::pipeline::Stage::capture) figure_picture_time = t.time;
      figure_stage = st;
    }
    if (exploring && contact_since < 0) contact_since = t.time;
    if (!exploring) contact_since = -1;
    double tool_exact = std::nan(""), contact_exact = std::nan(""), line_exact = std::nan(""), contact_off = std::nan("");
    double exact_tilt = std::nan(""), line_capped = std::nan("");
    if (exploring && exact.normals.cols() == exact.size()) {
      const Eigen::Vector3d z = robot.world_T_tool().linear().col(2);
      if (t.contact) {
        const Eigen::Vector3d ne = exact_normal(t.point);
        tool_exact = angle_deg(-z, ne);
        contact_exact = angle_deg(t.normal, ne);
        contact_off = 1e3 * ne.dot(t.point - world.scene().object_pose() * Eigen::Vector3d(exact.positions.col(exact_nb.indices[0])));
      }
      const Eigen::Vector3d ne = exact_normal(robot.world_T_tool().translation());
      line_exact = angle_deg(task.target_line().direction(), ne);
      // The exact normal's tilt from vertical, and the line against the exact normal capped as
      // the line is (max_line_tilt): what is left is the line normal's own error.
      exact_tilt = angle_deg(ne, Eigen::Vector3d::UnitZ());
      Eigen::Vector3d nc = ne;
      const Eigen::Vector3d h(ne.x(), ne.y(), 0);
      if (opt.max_line_tilt > 0 && exact_tilt * M_PI / 180 > opt.max_line_tilt && h.norm() > 1e-9)
        nc = std::cos(opt.max_line_tilt) * Eigen::Vector3d::UnitZ() + std::sin(opt.max_line_tilt) * h.normalized();
      line_capped = angle_deg(task.target_line().direction(), nc);
    }
    if (exploring && t.time - contact_since >= 0.5) {
      true_force_explore.push_back(t.normal_force);
      if (t.contact) true_angle_explore.push_back(angle);
      if (std::isfinite(tool_exact)) tool_exact_explore.push_back(tool_exact);
      if (std::isfinite(contact_exact)) contact_exact_explore.push_back(contact_exact);
      if (std::isfinite(line_exact)) line_exact_explore.push_back(line_exact);
    }
    if (exploring && robot.steps() % 10 == 0) {
      const Eigen::Matrix<double, 7, 1>& q = last_q;
      double margin = 1e9;
      int joint = -1;
      for (int i = 0; i < 7; ++i) {
        const double m = std::min(q(i) - chain.limits().q_min(i), chain.limits().q_max(i) - q(i));
        if (m < margin) margin = m, joint = i + 1;
      }
      normals_csv.row(t.time, int(st), tool_exact, contact_exact, line_exact, contact_off, margin, joint, exact_tilt, line_capped);
    }
    if (robot.steps() % 50 == 0)
      joints_csv.row(t.time, int(st), last_q(0), last_q(1), last_q(2), last_q(3), last_q(4), last_q(5), last_q(6));
    if (robot.steps() % 10 == 0)
      truth_csv.row(t.time, int(st), world.dirt().remaining_fraction(), t.normal_force, angle, task.report().ticks_log.empty() ? 0.0 : task.report().ticks_log.back().force);
    perturbation.step(world, task, object_pose);
    if (t.time - last_print >= 0.2) {
      last_print = t.time;
      char detail[128];
      std::snprintf(detail, sizeof detail, "%s, dirt left %.1f %%, force %.2f N, %d measurements", tec::pipeline::to_string(st),
                    100 * world.dirt().remaining_fraction(), t.normal_force, task.report().measurements);
      progress.update(t.time, detail);
    }
    if (task.report().measurements != last_measurements) {
      last_measurements = task.report().measurements;
      tec::write_ply(out / ("dirt_during_" + std::to_string(snapshot++) + ".ply"), world.dirt().world_cloud(world.scene().data()));
    }
  });
  // After SIGINT/SIGTERM: hold the joints where they are (rate-limited from the last command)
  // for 0.3 s, then finish; the outputs are written as after any run.
  double stop_time = -1;
  auto law = [&](const tec::hw::RobotState<double, 7>& s, tec::hw::TorqueCommand<double, 7>& c) {
    if (tec::tools::stop_requested()) {
      if (stop_time < 0) {
        stop_time = s.time;
        stopper.reset(tau_prev);
        try {
          stopper.hold(s.q.cwiseMax(chain.limits().q_min).cwiseMin(chain.limits().q_max));
        } catch (const tec::InvalidArgument&) {
          // A non-finite joint reading: the controller's own safe stop (damping) takes over in step().
        }
      }
      stopper.step(s.q, s.dq, s.period, c.tau, s.tau_offset);
      c.finished = s.time - stop_time >= 0.3;
    } else {
      task(s, c);
    }
    last_q = s.q;
    ++ticks;
    if (!c.tau.allFinite()) ++nan_commands;
    if (have_prev) max_rate = std::max(max_rate, (c.tau - tau_prev).cwiseAbs().maxCoeff() / 0.001);
    // Ticks at the torque-rate limit while exploring: a chattering force loop lives there.
    if (have_prev && task.stage() == tec::pipeline::Stage::explore) {
      ++explore_ticks;
      if ((c.tau - tau_prev).cwiseAbs().maxCoeff() >= 0.999) ++rate_limited_ticks;
    }
    tau_prev = c.tau;
    have_prev = true;
    for (int i = 0; i < 7; ++i)
      if (s.q(i) <= chain.limits().q_min(i) || s.q(i) >= chain.limits().q_max(i)) ++limit_hits;
  };
  const auto wall0 = std::chrono::steady_clock::now();
  tec::hw::RunOptions ro;
  ro.max_ticks = static_cast<std::uint64_t>((args.time_limit + 60) * 1000);
  const auto result = tec::hw::run(robot, law, ro);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const bool interrupted = stop_time >= 0;
  progress.finish(interrupted ? std::string("interrupted (") + tec::tools::stop_signal_name() + "), holding and finishing" : "");
  tec::write_ply(out / "dirt_after.ply", world.dirt().world_cloud(world.scene().data()));

  const auto& rep = task.report();
  // CSVs from the pipeline's own log.
  {
    tec::bench::Csv c(out / "control.csv", {"time", "stage", "force", "desired_force", "angle_error_deg", "line_distance_mm", "compute_us"});
    for (const auto& t : rep.ticks_log)
      c.row(t.time, int(t.stage), t.force, t.desired_force, t.angle_error * 180 / M_PI, t.line_distance * 1000, t.compute_us);
    tec::bench::Csv e(out / "exploration.csv", {"time", "agent_x", "agent_y", "agent_z", "tool_x", "tool_y", "tool_z", "epsilon", "step_us"});
    for (const auto& s : rep.steps_log)
      e.row(s.time, s.agent.x(), s.agent.y(), s.agent.z(), s.tool.x(), s.tool.y(), s.tool.z(), s.metric, s.step_us);
    tec::bench::Csv m(out / "measurements.csv", {"time", "target_points"});
    for (const auto& [t, n] : rep.target_history) m.row(t, n);
    tec::bench::Csv ev(out / "events.csv", {"time", "stage", "event"});
    for (const auto& x : rep.events) ev.row(x.time, tec::pipeline::to_string(x.stage), x.what);
    if (!rep.registration_log.empty()) {
      tec::bench::Csv rg(out / "registrations.csv", {"time", "ok", "applied", "pairs", "rms_start_mm", "rms_end_mm", "rms_mm", "normal_rms_mm",
                                                     "normal_max_mm", "shift_mm", "turn_deg", "condition", "weak_share"});
      for (const auto& x : rep.registration_log)
        rg.row(x.time, int(x.ok), int(x.applied), x.pairs, 1e3 * x.rms_start, 1e3 * x.rms_end, 1e3 * x.rms, 1e3 * x.normal_rms,
               1e3 * x.normal_max, 1e3 * x.shift, x.turn * 180 / M_PI, x.condition, x.weak_share);
    }
  }
  if (task.model()) {
    tec::PointCloudd model = task.model()->cloud();
    tec::paint_target(model, task.target());
    tec::write_ply(out / "model_final_target.ply", model);
  }
  // Goals.
  std::vector<double> ferr, fabs_explore, angle_cmd, dist, tick_us, step_tick_us;
  // The force goal measures regulation in contact. Left out, besides the first 0.5 s of every
  // explore stage: the ticks of each detected contact loss, from the first tick below
  // contact_lost_threshold (contact_lost_time before the task declared the loss) to the loss;
  // the approach that follows is another stage, and after the contact regained its 0.5 s are left
  // out as the first contact's are. rms_all counts the loss ticks too (the figure before 25 Dec).
  std::vector<double> loss_times;
  for (const auto& x : rep.events)
    if (std::string_view(x.what) == "contact_lost") loss_times.push_back(x.time);
  const double lost_time = double(task.options().contact_lost_time);
  std::vector<double> ferr_all;
  // "After 0.5 s": of contact in the explore stage. A gap in the contact (the sensor below the
  // contact-lost threshold), detected as a loss or too short for that (a table that sinks under
  // a tilted tool: 40-90 ms), starts the 0.5 s again, so a regained contact's settling counts
  // alike whether the task saw the loss or not. rms_all keeps only the stage's first 0.5 s out.
  const double lost_threshold = double(task.options().contact_lost_threshold);
  double settle_from = -1, contact_from = -1;
  int contact_gaps = 0;  // gaps regained within the explore stage (a declared loss leaves it)
  bool in_gap = false;
  for (std::size_t i = 0; i < rep.ticks_log.size(); ++i) {
    const auto& t = rep.ticks_log[i];
    if (t.stage != tec::pipeline::Stage::explore) {
      settle_from = contact_from = -1;
      in_gap = false;
      continue;
    }
    if (settle_from < 0) settle_from = contact_from = t.time;
    const bool gap = t.force < lost_threshold;
    if (gap) contact_from = t.time;
    if (!gap && in_gap && t.time - settle_from >= 0.5) ++contact_gaps;
    in_gap = gap;
    if (t.time - settle_from < 0.5) continue;
    ferr_all.push_back(t.force - t.desired_force);
    bool in_loss = t.time - contact_from < 0.5;
    for (double tl : loss_times) in_loss = in_loss || (t.time >= tl - lost_time - 1e-9 && t.time < tl);
    if (!in_loss) ferr.push_back(t.force - t.desired_force);
    fabs_explore.push_back(t.force);
    angle_cmd.push_back(t.angle_error * 180 / M_PI);
    dist.push_back(t.line_distance * 1000);
  }
  double rms = 0;
  for (double e : ferr) rms += e * e;
  rms = ferr.empty() ? std::nan("") : std::sqrt(rms / double(ferr.size()));
  double rms_all = 0;
  for (double e : ferr_all) rms_all += e * e;
  rms_all = ferr_all.empty() ? std::nan("") : std::sqrt(rms_all / double(ferr_all.size()));
  double true_rms = 0;
  for (double f : true_force_explore) true_rms += (f - args.force) * (f - args.force);
  true_rms = true_force_explore.empty() ? std::nan("") : std::sqrt(true_rms / double(true_force_explore.size()));
  for (float u : rep.explore_tick_us) tick_us.push_back(u);
  for (const auto& s : rep.steps_log) step_tick_us.push_back(s.step_us);
  // Time at which 95 % of the dirt was gone.
  std::vector<double> times = world.dirt().removal_times();
  std::sort(times.begin(), times.end());
  const std::size_t n95 = static_cast<std::size_t>(std::ceil(0.95 * double(times.size())));
  const double t95 = n95 > 0 && n95 <= times.size() && std::isfinite(times[n95 - 1]) && times[n95 - 1] >= 0 ? times[n95 - 1] : std::nan("");
  const double removed = 100.0 * (1.0 - world.dirt().remaining_fraction());
  // Re-measurement cost: robot time from leaving the explore stage to the next contact.
  std::vector<double> remeasure_costs(rep.remeasure_seconds.begin(), rep.remeasure_seconds.end());
  const double remeasure_median = percentile(remeasure_costs, 0.5);
  const double remeasure_max = remeasure_costs.empty() ? std::nan("") : *std::max_element(remeasure_costs.begin(), remeasure_costs.end());
  // The issue's goal: 30 % below the time to 95 % of the 18 Dec default runs (5 N,
  // docs/closed-loop.md "Results": plate 88.4 s, bowl 86.1 s); no baseline for the cup.
  const double t95_baseline = args.force == 5 ? (args.object == "plate" ? 88.4 : args.object == "bowl" ? 86.1 : 0) : 0;
  const double t95_target = 0.7 * t95_baseline;

  tec::bench::gnuplot(out, "force",
                      "set xlabel 'time (s)'\nset ylabel 'force along the tool axis (N)'\nset key top left\n"
                      "plot 'control.csv' u 1:($2==4?$3:1/0) w l lw 1 t 'measured (F/T sensor, explore stage)', '' u 1:4 w l lw 2 t 'desired',"
                      " 'truth.csv' u 1:($2==4?$4:1/0) w l lw 1 lc rgb '#888888' t 'true pad-object normal force'\n");
  tec::bench::gnuplot(out, "dirt",
                      "set xlabel 'time (s)'\nset ylabel 'dirt left (%)'\nset y2label 'target points seen'\nset ytics nomirror\nset y2tics\n"
                      "plot 'truth.csv' u 1:(100*$3) w l lw 2 t 'dirt left (ground truth)', 'measurements.csv' u 1:2 axes x1y2 w lp pt 7 t 're-measured target points'\n");
  // Without an explore stage (a run that failed before contact) the explore plots have no
  // data: say so instead of letting gnuplot fail on them.
  if (rep.exploration_steps == 0)
    std::printf("no exploration steps: tracking, epsilon and path plots skipped\n");
  else {
  tec::bench::gnuplot(out, "tracking",
                      "set multiplot layout 2,1\nset xlabel 'time (s)'\nset ylabel 'angle (deg)'\n"
                      "plot 'truth.csv' u 1:($2==4?$5:1/0) w l t 'tool axis vs true surface normal', 'control.csv' u 1:($2==4?$5:1/0) w l t 'tool axis vs target line'\n"
                      "set ylabel 'distance (mm)'\nplot 'control.csv' u 1:($2==4?$6:1/0) w l t 'tool point off the target line'\nunset multiplot\n");
  tec::bench::gnuplot(out, "epsilon",
                      "set xlabel 'time (s)'\nset ylabel 'epsilon (Eq. 48, against the current target)'\nplot 'exploration.csv' u 1:8 w l lw 2 t 'epsilon'\n");
  tec::bench::gnuplot(out, "path",
                      "set size ratio -1\nset xlabel 'x (m)'\nset ylabel 'y (m)'\n"
                      "plot 'exploration.csv' u 5:6 w l t 'tool path', 'exploration.csv' u 2:3 w p pt 7 ps 0.3 t 'agent'\n");
  }

  // A run in which a rigid part of the tool (holder, sensor, camera, flange) touched the object,
  // or the pad or a rigid part touched anything but the object (the table), is not a clean run,
  // whatever the dirt says.
  const tec::sim::ToolCollisions& hits = world.tool_collisions();
  const bool clean_run = !interrupted && rep.outcome == tec::pipeline::Outcome::clean && hits.object_steps == 0 && hits.off_object_steps == 0;
  std::printf("tec-clean: %s, desired force %.1f N, outcome %s (%s)%s%s\n", args.object.c_str(), args.force,
              interrupted ? "interrupted" : tec::pipeline::to_string(rep.outcome),
              interrupted ? tec::tools::stop_signal_name() : rep.message.c_str(),
              hits.object_steps > 0 ? " -- NOT a clean run: the tool hit the object" : "",
              hits.off_object_steps > 0 ? " -- NOT a clean run: the tool touched the table" : "");
  std::printf("  model: %ld points, Laplacian %.1f ms, eigenbasis (nK = %d) %.1f ms, acquisition %.1f ms\n", long(rep.model_points),
              1e3 * rep.laplacian_seconds, args.n_eigen, 1e3 * rep.eigen_seconds, 1e3 * rep.acquisition_seconds);
  std::printf("  simulated %.1f s in %.1f s wall (%.1fx real time), %lu ticks, %d measurements, %d contacts, %d contact losses, %lu exploration steps\n",
              world.scene().data()->time, wall, world.scene().data()->time / wall, (unsigned long)result.ticks, rep.measurements,
              rep.contacts, rep.contact_losses, (unsigned long)rep.exploration_steps);
  std::printf("  re-measurements: %zu with a picture that returned to the surface, %d from the contact path alone\n",
              rep.remeasure_seconds.size(), rep.predicted_updates);
  std::printf("  agent re-seeded at the tool %d times, fitted-normal turns not followed %d, contact losses off the line lifted off %d\n",
              rep.reseeds, rep.normal_turns_rejected, rep.loss_lifts);
  std::printf("  goal                                   measured        target\n");
  const std::string gaps_note = contact_gaps == 0 && loss_times.empty() ? std::string()
      : ", left out: " + std::to_string(loss_times.size()) + " declared contact losses and " + std::to_string(contact_gaps) +
        " shorter contact gaps, with 0.5 s after each";
  std::printf("  force RMS error after 0.5 s (sensor)   %6.3f N        <= %.2f N (10 %%)%s\n", rms, 0.1 * args.force, gaps_note.c_str());
  std::printf("  force RMS error (true contact force)   %6.3f N\n", true_rms);
  if (!loss_times.empty())
    std::printf("  force RMS error, loss ticks counted    %6.3f N        (diagnostic: the %zu contact losses' %.0f ms below %.1f N in the sensor RMS)\n",
                rms_all, loss_times.size(), 1e3 * lost_time, double(task.options().contact_lost_threshold));
  std::printf("  max true contact force                 %6.2f N        < %.0f N ceiling\n", max_true_force, 30.0);
  std::printf("  median angle tool axis / true normal   %6.2f deg      <= 3 deg\n", percentile(true_angle_explore, 0.5));
  std::printf("  median angle tool axis / target line   %6.2f deg\n", percentile(angle_cmd, 0.5));
  std::printf("  median angle tool axis / exact normal  %6.2f deg      (diagnostic: analytic normal at the contact point)\n",
              percentile(tool_exact_explore, 0.5));
  std::printf("  median angle contact / exact normal    %6.2f deg      (diagnostic: the tiled collision model's normal)\n",
              percentile(contact_exact_explore, 0.5));
  std::printf("  median angle target line / exact normal%6.2f deg      (diagnostic: the explorer's fitted normal)\n",
              percentile(line_exact_explore, 0.5));
  std::printf("  median distance off the line           %6.3f mm       <= 2 mm\n", percentile(dist, 0.5));
  std::printf("  dirt removed                           %6.1f %%        >= 95 %% (95 %% reached at t = %.1f s)\n", removed, t95);
  if (remeasure_costs.empty())
    std::printf("  re-measurement cost (median / max)       none    <= 3 s of robot time (no re-measurement: the run ended before one, %s)\n",
                args.remeasure_at.c_str());
  else
    std::printf("  re-measurement cost (median / max)     %6.2f / %.2f s <= 3 s of robot time, explore left to next contact (%zu, %s)\n",
                remeasure_median, remeasure_max, rep.remeasure_seconds.size(), args.remeasure_at.c_str());
  if (t95_target > 0)
    std::printf("  time to 95 %% of the dirt removed       %6.1f s        <= %.1f s (30 %% below the 18 Dec %.1f s)\n", t95, t95_target, t95_baseline);
  else
    std::printf("  time to 95 %% of the dirt removed       %6.1f s\n", t95);
  if (!args.pad_only && hits.object_steps == 0)
    std::printf("  tool (not pad) contacts with the object %5lu steps   0 (none; table %lu steps)\n", 0ul,
                (unsigned long)hits.table_steps);
  else if (!args.pad_only)
    std::printf("  tool (not pad) contacts with the object %5lu steps   0 (max %.2f N, first at %.2f s: %s at (%.3f, %.3f, %.3f) m; "
                "table %lu steps)\n", (unsigned long)hits.object_steps, hits.max_object_force, hits.first_time, hits.first_geom.c_str(),
                hits.first_point.x(), hits.first_point.y(), hits.first_point.z(), (unsigned long)hits.table_steps);
  else
    std::printf("  tool (not pad) contacts with the object   not simulated (only the pad collides on the %s: docs/closed-loop.md)\n",
                setup.name);
  if (hits.pad_off_object_steps > 0)
    std::printf("  tool contacts off the object           %6lu steps   0 (the pad %lu steps, max %.2f N, first at %.2f s on %s; rigid parts on the table %lu)\n",
                (unsigned long)hits.off_object_steps, (unsigned long)hits.pad_off_object_steps, hits.max_pad_off_object_force,
                hits.pad_first_time, hits.pad_first_geom.c_str(), (unsigned long)hits.table_steps);
  else
    std::printf("  tool contacts off the object           %6lu steps   0 (the pad none; rigid parts on the table %lu)\n",
                (unsigned long)hits.off_object_steps, (unsigned long)hits.table_steps);
  std::printf("  max torque rate                        %6.0f Nm/s     <= 1000 Nm/s\n", max_rate);
  std::printf("  explore ticks at the torque-rate limit %6.1f %%        (diagnostic: chatter of the force loop)\n",
              explore_ticks ? 100.0 * double(rate_limited_ticks) / double(explore_ticks) : 0.0);
  std::printf("  non-finite commands / joint-limit hits %lu / %lu         0 / 0\n", (unsigned long)nan_commands, (unsigned long)limit_hits);
  std::printf("  law per tick in explore (median, p99)  %6.1f / %.1f us  <= 1000 us\n", percentile(tick_us, 0.5), percentile(tick_us, 0.99));
  std::printf("  exploration step (median)              %6.1f us\n", percentile(step_tick_us, 0.5));
  std::printf("  wrench samples dropped / not usable    %lu / %lu ticks\n", (unsigned long)rep.dropped_samples, (unsigned long)rep.wrench_issue_ticks);
  std::printf("  progress push acting (approach)        %lu ticks\n", (unsigned long)rep.progress_ticks);
  if (args.perturb.retare)
    std::printf("  F/T tares in free air                  %d (%d refused), last f_z %.3f N\n", rep.tares, rep.tares_refused, double(rep.tare(5)));
  if (args.perturb.register_view)
    std::printf("  views registered to the model          %d (%d applied, the model moved %.1f mm in all)\n", rep.registrations,
                rep.registrations_applied, 1e3 * rep.registered_shift);
  if (task.explorer() && task.explorer()->domain_size() > 0)
    std::printf("  agent held on servable points          %ld of %ld model points, pulled back %ld times\n", long(task.explorer()->domain_size()),
                long(task.explorer()->size()), long(task.explorer()->domain_pulls()));
  if (task.model() && task.model()->domain_points() < task.model()->cloud().size())
    std::printf("  heat diffused over the domain only     %ld of %ld model points\n", long(task.model()->domain_points()),
                long(task.model()->cloud().size()));
  (void)tec::examples::write_clean_view(
      out, world, object_pose, view_log, "tec-clean: " + args.object + ", " + tec::pipeline::to_string(rep.outcome),
      {{"object", args.object}, {"desired force", std::to_string(args.force) + " N"}, {"nK", std::to_string(args.n_eigen)},
       {"alpha", std::to_string(args.alpha)}, {"r_a", std::to_string(args.agent_radius) + " m"},
       {"simulated", std::to_string(world.scene().data()->time) + " s"}, {"measurements", std::to_string(rep.measurements)}},
      {{"force RMS error after 0.5 s (sensor)", "<= " + std::to_string(0.1 * args.force) + " N", std::to_string(rms) + " N", rms <= 0.1 * args.force},
       {"max true contact force", "< 30 N", std::to_string(max_true_force) + " N", max_true_force < 30},
       {"median angle tool axis / true normal", "<= 3 deg", std::to_string(percentile(true_angle_explore, 0.5)) + " deg",
        percentile(true_angle_explore, 0.5) <= 3},
       {"median distance off the line", "<= 2 mm", std::to_string(percentile(dist, 0.5)) + " mm", percentile(dist, 0.5) <= 2},
       {"dirt removed", ">= 95 %", std::to_string(removed) + " %", removed >= 95},
       {"re-measurement cost (max)", "<= 3 s", std::to_string(remeasure_max) + " s", !(remeasure_max > 3)},
       {"tool (holder, sensor, camera, flange) contacts with the object", "0 steps",
        !args.pad_only ? std::to_string(hits.object_steps) + " steps" : std::string("not simulated (pad-only)"), hits.object_steps == 0},
       {"tool contacts off the object (the pad, or a rigid part, on the table)", "0 steps", std::to_string(hits.off_object_steps) + " steps",
        hits.off_object_steps == 0},
       {"max torque rate", "<= 1000 Nm/s", std::to_string(max_rate) + " Nm/s", max_rate <= 1000 * (1 + 1e-9)},
       {"non-finite commands / joint-limit hits", "0 / 0", std::to_string(nan_commands) + " / " + std::to_string(limit_hits),
        nan_commands == 0 && limit_hits == 0}});
  if (figure && !figure_rows.empty()) {
    // Rows: the first contact, the cycle in the middle, and the end (the photo and the dirt
    // as measured now; heat and coverage as the last cycle left them: a re-measurement resets
    // the coverage).
    if (figure_cycles.size() >= 2) figure_rows.push_back(figure_cycles[(figure_cycles.size() - 1) / 2]);
    tec::examples::FigureState last = figure_snapshot("final");
    if (!figure_cycles.empty()) {
      last.heat = figure_cycles.back().heat;
      last.coverage = figure_cycles.back().coverage;
      last.cycle_start = figure_cycles.back().cycle_start;
    }
    figure_rows.push_back(std::move(last));
    std::string err;
    if (!tec::examples::CleanFigure::write(out, "figure", "tec-clean: " + args.object + ", " + tec::pipeline::to_string(rep.outcome) +
                                                            " (re-measured " + args.remeasure_at + ")", figure_rows, &err))
      std::fprintf(stderr, "warning: no %s: %s\n", (out / "figure.png").string().c_str(), err.c_str());
  }
  std::printf("  outputs in %s\n", out.string().c_str());

  // summary.json: the goal table above, the set-up and the timings.
  const double sim_time = world.scene().data()->time;
  record["inputs"] = {{"object", args.object},
                      {"upright_cup", args.upright_cup},
                      {"object_x_m", args.object_x},
                      {"object_y_m", args.object_y},
                      {"object_yaw_deg", args.object_yaw_deg},
                      {"model_points", static_cast<long>(rep.model_points)},
                      {"agent_speed_m_s", args.agent_speed},
                      {"tool_tilt_deg", args.tool_tilt_deg},
                      {"facet_deg", args.facet_deg},
                      {"max_tilt_deg", args.max_tilt_deg},
                      {"tool_extension", args.tool_extension},
                      {"angular_feedforward", opt.angular_feedforward},
                      {"remeasure_at", args.remeasure_at},
                      {"view_lift_m", args.view_lift},
                      {"predict_wipe_m", args.predict_wipe},
                      {"pictures_every", args.pictures_every}};
  record["timings_s"]["laplacian"] = rep.laplacian_seconds;
  record["timings_s"]["eigenbasis"] = rep.eigen_seconds;
  record["timings_s"]["acquisition"] = rep.acquisition_seconds;
  record["timings_s"]["simulated"] = sim_time;
  record["timings_s"]["simulation_wall"] = wall;
  record["run"] = {{"outcome", tec::pipeline::to_string(rep.outcome)},
                   {"message", rep.message},
                   {"interrupted_at_s", interrupted ? tec::tools::Json(stop_time) : tec::tools::Json(nullptr)},
                   {"ticks", result.ticks},
                   {"measurements", rep.measurements},
                   {"predicted_updates", rep.predicted_updates},
                   {"contacts", rep.contacts},
                   {"contact_losses", rep.contact_losses},
                   {"loss_lifts", rep.loss_lifts},
                   {"exploration_steps", rep.exploration_steps},
                   {"reseeds", rep.reseeds},
                   {"normal_turns_rejected", rep.normal_turns_rejected},
                   {"clean_run", clean_run},
                   {"reach", reach_summary.summary()},
                   {"log_truncated", rep.ticks_log.size() == rep.ticks_log.capacity()},
                   {"tares", rep.tares},
                   {"tares_refused", rep.tares_refused},
                   {"registrations", rep.registrations},
                   {"registrations_applied", rep.registrations_applied},
                   {"registered_shift_m", rep.registered_shift},
                   {"progress_ticks", rep.progress_ticks}};
  record["perturbations"] = perturbation.json();
  const double f = args.force;
  record.goal("force RMS error after 0.5 s (sensor)", rms, "N",
              "<= " + tec::tools::show(0.1 * f) + " N (10 %)" + gaps_note,
              rms <= 0.1 * f);
  record.goal("force RMS error (true contact force)", true_rms, "N");
  record.goal("force RMS error after 0.5 s, contact-loss ticks counted (sensor)", rms_all, "N");
  record.goal("max true contact force", max_true_force, "N", "< 30 N ceiling", max_true_force < 30);
  const double angle_true = percentile(true_angle_explore, 0.5);
  record.goal("median angle tool axis / true normal", angle_true, "deg", "<= 3 deg", angle_true <= 3);
  record.goal("median angle tool axis / target line", percentile(angle_cmd, 0.5), "deg");
  record.goal("median angle tool axis / exact normal", percentile(tool_exact_explore, 0.5), "deg");
  record.goal("median angle contact / exact normal", percentile(contact_exact_explore, 0.5), "deg");
  record.goal("median angle target line / exact normal", percentile(line_exact_explore, 0.5), "deg");
  const double dist_median = percentile(dist, 0.5);
  record.goal("median distance off the line", dist_median, "mm", "<= 2 mm", dist_median <= 2);
  record.goal("dirt removed", removed, "%", ">= 95 %", removed >= 95);
  if (t95_target > 0)
    record.goal("time to 95 % of the dirt removed", t95, "s", "<= " + tec::tools::show(t95_target) + " s (30 % below " +
                tec::tools::show(t95_baseline) + " s)", t95 <= t95_target);
  else
    record.goal("time to 95 % of the dirt removed", t95, "s");
  record.goal("re-measurement cost (median)", remeasure_median, "s");
  record.goal("re-measurement cost (max)", remeasure_max, "s", "<= 3 s of robot time", !(remeasure_max > 3));
  record.goal("tool contacts with the object (holder, sensor, camera, flange)", double(hits.object_steps), "steps", "0",
              hits.object_steps == 0);
  record.goal("tool contacts off the object (the pad, or a rigid part, on the table)", double(hits.off_object_steps), "steps", "0",
              hits.off_object_steps == 0);
  record.goal("pad contacts off the object", double(hits.pad_off_object_steps), "steps");
  record.goal("max pad force off the object", hits.max_pad_off_object_force, "N");
  record.goal("tool contacts with the table", double(hits.table_steps), "steps");
  record.goal("max torque rate", max_rate, "Nm/s", "<= 1000 Nm/s", max_rate <= 1000 * (1 + 1e-9));
  record.goal("explore ticks at the torque-rate limit",
              explore_ticks ? 100.0 * double(rate_limited_ticks) / double(explore_ticks) : 0.0, "%");
  record.goal("non-finite commands", double(nan_commands), "", "0", nan_commands == 0);
  record.goal("joint-limit hits", double(limit_hits), "", "0", limit_hits == 0);
  const double tick_median = percentile(tick_us, 0.5), tick_p99 = percentile(tick_us, 0.99);
  record.goal("law per tick in explore (median)", tick_median, "us", "<= 1000 us", tick_median <= 1000);
  record.goal("law per tick in explore (p99)", tick_p99, "us", "<= 1000 us", tick_p99 <= 1000);
  record.goal("exploration step (median)", percentile(step_tick_us, 0.5), "us");
  record.goal("wrench samples dropped", double(rep.dropped_samples), "ticks");
  record.goal("wrench samples not usable", double(rep.wrench_issue_ticks), "ticks");
  for (const auto& entry : fs::directory_iterator(out))
    if (entry.is_regular_file() && entry.path().filename() != "summary.json") record.output(entry.path().string());

  const bool failed = rep.outcome == tec::pipeline::Outcome::failed;
  const int code = interrupted ? tec::tools::interrupted_exit_code() : failed ? tec::tools::exit_failed_run : tec::tools::exit_success;
  const std::string status = interrupted ? "interrupted" : failed ? "failed" : "completed";
  std::printf("  wrote %s (%s)\n", record.write(out, status, code).string().c_str(), status.c_str());
  std::fflush(stdout);
  if (interrupted)
    std::fprintf(stderr, "tec-clean: interrupted by %s at t = %.2f s: the arm held its pose and every output is written\n",
                 tec::tools::stop_signal_name(), stop_time);
  return code;
} catch (const BadInput& e) {
  std::fprintf(stderr, "tec-clean: %s\n(run tec-clean --help for the options)\n", e.what());
  return tec::tools::exit_bad_input;
} catch (const tec::InvalidArgument& e) {
  std::fprintf(stderr, "tec-clean: %s\n", e.what());
  return tec::tools::exit_bad_input;
} catch (const std::exception& e) {
  std::fprintf(stderr, "tec-clean: internal error: %s\n", e.what());
  return tec::tools::exit_internal;
}
