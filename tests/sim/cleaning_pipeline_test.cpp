// The whole pipeline on the MuJoCo Panda (short scenes): camera → target → L, M, Φ →
// contact → exploration with the line law → re-measurement, and the robustness cases of the
// closed-loop issue. Each case ends with the robot safe and the report saying what happened.
#include <tec/hw/run.hpp>
#include <tec/pipeline/pipeline.hpp>
#include <tec/robot/robot.hpp>
#include <tec/sim/reach.hpp>
#include <tec/sim/world.hpp>

#include <support/allocation_counter.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>
#include <functional>
#include <limits>
#include <sstream>

using namespace tec;
using Task = pipeline::CleaningTask<7, sim::MujocoWrenchSensor, sim::RayCastCamera<double>>;

namespace {

// A small, quick scene: a 2 cm dirt blob on the plate, a coarse model (5 mm voxels, nK = 40).
sim::CleaningWorldOptions small_plate() {
  sim::CleaningWorldOptions w;
  w.scene.object = sim::ObjectKind::plate;
  w.scene.plate.dirt = Dirt<double>::blob(Eigen::Vector3d(0.02, 0.01, 0.004), 0.02);
  w.camera.intrinsics = sim::PinholeIntrinsics<double>::from_fovy(200, 150, 58.0);
  return w;
}

pipeline::CleaningOptions<double, 7> quick_options(sim::CleaningWorld& world, const robot::SerialChain<double, 7>& chain) {
  pipeline::CleaningOptions<double, 7> o;
  const Eigen::Vector3d at = world.scene().object_pose().translation();
  o.picture_q = pipeline::picture_pose(chain, world.tool_T_camera(), at, 0.40, robot::panda_ready_pose<double>());
  o.acquisition.workspace = Eigen::AlignedBox3d(at + Eigen::Vector3d(-0.2, -0.2, -0.01), at + Eigen::Vector3d(0.2, 0.2, 0.15));
  o.acquisition.voxel = 0.005;
  o.acquisition.min_points = 100;
  o.model.n_eigen = 40;
  o.remeasure_steps = 100;
  o.time_limit = 80;
  return o;
}

// Lets the pad pass through the table (to take the surface away entirely).
void table_off(sim::CleaningWorld& world) {
  mjModel* m = world.scene().sim().model();
  m->geom_contype[world.scene().sim().id(mjOBJ_GEOM, sim::names::table_geom)] = 0;
}

struct Run {
  double max_rate = 0, max_true_force = 0;
  std::uint64_t non_finite = 0, limit_hits = 0;
  std::uint64_t explore_ticks = 0, explore_rate_limited = 0;  ///< explore ticks, and those with a joint at the 1 Nm/tick limit
  hw::RunResult result;
};

// Runs the task (with `each_tick` called after every tick) until it finishes or `max_seconds`.
Run run(sim::CleaningWorld& world, Task& task, const robot::SerialChain<double, 7>& chain, double max_seconds,
        const std::function<void(const hw::RobotState<double, 7>&)>& each_tick = {}) {
  Run r;
  Eigen::Matrix<double, 7, 1> prev = Eigen::Matrix<double, 7, 1>::Zero();
  bool have = false;
  auto law = [&](const hw::RobotState<double, 7>& s, hw::TorqueCommand<double, 7>& c) {
    task(s, c);
    if (!c.tau.allFinite()) ++r.non_finite;
    if (have) r.max_rate = std::max(r.max_rate, (c.tau - prev).cwiseAbs().maxCoeff() / 0.001);
    if (have && task.stage() == pipeline::Stage::explore) {
      ++r.explore_ticks;
      if ((c.tau - prev).cwiseAbs().maxCoeff() >= 0.999) ++r.explore_rate_limited;
    }
    prev = c.tau;
    have = true;
    for (int i = 0; i < 7; ++i)
      if (s.q(i) <= chain.limits().q_min(i) || s.q(i) >= chain.limits().q_max(i)) ++r.limit_hits;
    r.max_true_force = std::max(r.max_true_force, world.truth().normal_force);
    if (each_tick) each_tick(s);
  };
  hw::RunOptions ro;
  ro.max_ticks = static_cast<std::uint64_t>(max_seconds * 1000);
  r.result = hw::run(world.robot(), law, ro);
  return r;
}

void check_safe(const Run& r) {
  CHECK(r.non_finite == 0);
  CHECK(r.limit_hits == 0);
  CHECK(r.max_rate <= 1000.0 + 1e-6);
  CHECK(r.max_true_force < 30.0);
}

double force_rms_after(const Task& task, double settle, double desired) {
  double sum = 0;
  int n = 0;
  double since = -1;
  for (const auto& t : task.report().ticks_log) {
    if (t.stage != pipeline::Stage::explore) {
      since = -1;
      continue;
    }
    if (since < 0) since = t.time;
    if (t.time - since < settle) continue;
    sum += (t.force - desired) * (t.force - desired);
    ++n;
  }
  return n ? std::sqrt(sum / n) : std::nan("");
}

}  // namespace

TEST_CASE("The simulated Panda cleans the plate's dirt and says it is clean") {
  auto w = small_plate();
  w.scene.plate.dirt = PlateParams<double>{}.dirt;  // the demo's 45 mm blob
  sim::CleaningWorld world(w);
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.acquisition.voxel = 0.003;  // the demo's model: 3 mm voxels, nK = 100, 200 steps per measurement
  opt.model.n_eigen = 100;
  opt.remeasure_steps = 200;
  opt.time_limit = 240;
  Task task(chain, world.sensor(), world.camera(), opt);
  const Run r = run(world, task, chain, 300);
  const auto& rep = task.report();
  INFO("outcome " << pipeline::to_string(rep.outcome) << ": " << rep.message << "; dirt left " << world.dirt().remaining_fraction()
                  << ", measurements " << rep.measurements << ", steps " << rep.exploration_steps);
  CHECK(rep.outcome == pipeline::Outcome::clean);
  CHECK(r.result.reason == hw::StopReason::law_finished);
  CHECK(world.dirt().remaining_fraction() < 0.1);
  CHECK(rep.measurements >= 2);  // the first picture and at least one re-measurement
  // The goal, 10 % of W_d (tec-clean measures 0.42 N at 5 N; the paper's PI with
  // Kd = 0.1 gave 0.53 N), and the force loop off the torque-rate limit (1.6 %; was 22 %).
  const double rms = force_rms_after(task, 0.5, opt.desired_force);
  WARN("plate, 5 N: force RMS error " << rms << " N after 0.5 s, explore ticks at the torque-rate limit " << r.explore_rate_limited << " of "
                                      << r.explore_ticks);
  CHECK(rms < 0.1 * opt.desired_force);
  CHECK(r.explore_rate_limited < 0.05 * double(r.explore_ticks));
  check_safe(r);
}

TEST_CASE("Explore ticks do not allocate (exploration step, line law, logging, MuJoCo step, dirt update)") {
  sim::CleaningWorld world(small_plate());
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.remeasure_steps = 0;
  Task task(chain, world.sensor(), world.camera(), opt);
  long explore_ticks = 0, allocating = 0, before = -1;
  run(world, task, chain, 16, [&](const hw::RobotState<double, 7>&) {
    const long now = tec::test::allocation_count();
    if (task.stage() == pipeline::Stage::explore && before >= 0 && task.report().exploration_steps > 2) {
      ++explore_ticks;
      if (now != before) ++allocating;
    }
    before = now;
  });
  INFO("explore ticks observed " << explore_ticks);
  REQUIRE(explore_ticks > 2000);
  CHECK(allocating == 0);
}

TEST_CASE("A NaN or inf joint reading fails the task safely (no throw, no terminate): first tick, and mid-exploration") {
  // Before: CleaningTask::hold and the first tick's joint move started from the NaN reading,
  // and JointImpedanceController::start threw, inside the noexcept hold (std::terminate).
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  {
    sim::CleaningWorld world(small_plate());
    const auto chain = robot::panda<double>(world.robot().flange_M_tool());
    Task task(chain, world.sensor(), world.camera(), quick_options(world, chain));
    hw::RobotState<double, 7> s;
    hw::TorqueCommand<double, 7> c;
    REQUIRE(world.robot().read(s));
    s.q(2) = nan;
    task(s, c);
    CHECK(task.stage() == pipeline::Stage::failed);
    CHECK(task.report().outcome == pipeline::Outcome::failed);
    CHECK_THAT(task.report().message, Catch::Contains("non-finite joint reading (q or dq) in stage move_to_picture"));
    CHECK(c.finished);
    CHECK(c.tau.allFinite());
    s.q(2) = 0.1;  // readings back: the task holds where the arm is, still failed
    s.dq(0) = inf;
    task(s, c);
    CHECK(c.tau.allFinite());
    s.dq(0) = 0;
    task(s, c);
    CHECK(c.tau.allFinite());
    CHECK(task.stage() == pipeline::Stage::failed);
  }
  sim::CleaningWorld world(small_plate());
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.remeasure_steps = 0;
  // The model is built on the background thread (scripts/sanitize runs this case under TSan).
  opt.preprocessing = pipeline::Preprocessing::background;
  // The hold ticks run while the worker builds the model, as many as its wall time allows
  // (nothing paces the simulation): no time limit may end the run before exploring.
  opt.time_limit = 1e5;
  Task task(chain, world.sensor(), world.camera(), opt);
  std::uint64_t explore_ticks = 0, after_fault = 0, non_finite = 0;
  auto law = [&](const hw::RobotState<double, 7>& measured, hw::TorqueCommand<double, 7>& c) {
    hw::RobotState<double, 7> s = measured;
    if (task.stage() == pipeline::Stage::explore) ++explore_ticks;
    if (explore_ticks >= 300) {  // the joint encoders fail mid-exploration
      s.q(4) = nan;
      s.dq(1) = -inf;
      ++after_fault;
    }
    task(s, c);
    if (!c.tau.allFinite()) ++non_finite;
  };
  hw::RunOptions ro;
  ro.max_ticks = 2000000;  // ends at the fault, once exploring
  const auto result = hw::run(world.robot(), law, ro);
  REQUIRE(explore_ticks >= 300);
  CHECK(result.reason == hw::StopReason::law_finished);
  CHECK(after_fault == 1);  // the task finished at the first bad reading
  CHECK(non_finite == 0);
  CHECK(task.report().outcome == pipeline::Outcome::failed);
  CHECK_THAT(task.report().message, Catch::Contains("non-finite joint reading (q or dq) in stage explore"));
  CHECK(task.explorer()->non_finite_restarts() == 0);
}

TEST_CASE("Force-sensor noise, bias and dropped samples: the force loop keeps the contact and the run reports the drops") {
  auto w = small_plate();
  w.sensor.noise.force_sigma = 0.3;
  w.sensor.noise.bias(5) = 0.4;  // the sensor reads 0.4 N too much along z
  w.sensor.noise.drop_probability = 0.05;
  sim::CleaningWorld world(w);
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.remeasure_steps = 0;
  Task task(chain, world.sensor(), world.camera(), opt);
  std::vector<double> true_force;
  const Run r = run(world, task, chain, 18, [&](const hw::RobotState<double, 7>&) {
    if (task.stage() == pipeline::Stage::explore) true_force.push_back(world.truth().normal_force);
  });
  const auto& rep = task.report();
  INFO(rep.message);
  REQUIRE(true_force.size() > 3000);
  double mean = 0;
  for (std::size_t i = 1000; i < true_force.size(); ++i) mean += true_force[i];
  mean /= double(true_force.size() - 1000);
  CHECK(rep.dropped_samples > 300);                 // ~5 % of the ticks
  CHECK(rep.contact_losses == 0);
  CHECK(mean == Approx(opt.desired_force - 0.4).margin(0.4));  // the bias is what the loop cannot see
  CHECK(rep.outcome != pipeline::Outcome::failed);
  check_safe(r);
}

TEST_CASE("A drifting F/T bias: the tare in free air before every picture removes it (no contact read in the air)") {
  // The force along the tool axis drifts up by 0.08 N/s: 1 N (the contact threshold) after
  // 12.5 s, 3.6 N at 45 s. Re-measured in place every 100 steps (10 s of exploring).
  const double drift = 0.08;
  auto w = small_plate();
  w.scene.plate.dirt = Dirt<double>::blob(Eigen::Vector3d(0.02, 0.01, 0.004), 0.06);  // not clean within the run
  w.sensor.noise.bias_drift(5) = drift;
  w.sensor.noise.force_sigma = 0.05;
  sim::CleaningWorld world(w);
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.remeasure_at = pipeline::RemeasureAt::in_place;
  opt.time_limit = 45;
  opt.tare_in_air = true;
  Task task(chain, world.sensor(), world.camera(), opt);
  int contacts = 0;
  std::vector<double> force_at_contact;           // the true pad force when the task declared contact
  std::vector<std::pair<double, double>> pressed;  // (time, true force) while exploring
  const Run r = run(world, task, chain, 50, [&](const hw::RobotState<double, 7>& s) {
    if (task.report().contacts != contacts) {
      contacts = task.report().contacts;
      force_at_contact.push_back(world.truth().normal_force);
    }
    if (task.stage() == pipeline::Stage::explore) pressed.emplace_back(s.time, world.truth().normal_force);
  });
  const auto& rep = task.report();
  INFO(pipeline::to_string(rep.outcome) << ": " << rep.message << "; tares " << rep.tares << " (refused " << rep.tares_refused
                                        << "), last f_z " << rep.tare(5));
  REQUIRE(rep.tares >= 3);  // the first picture and at least two re-measurements
  CHECK(rep.tares_refused == 0);
  // Each tare measured the bias of its moment: the last one's f_z is drift · its time.
  double last_tare_time = -1;
  for (const auto& e : rep.events)
    if (std::string(e.what) == "tare") last_tare_time = e.time;
  REQUIRE(last_tare_time > 20);
  CHECK(rep.tare(5) == Approx(drift * last_tare_time).margin(0.05));
  // Every contact was a real one: without the tare the reading passes 1 N in the air after
  // 12.5 s and the descent after a picture declares contact above the surface.
  REQUIRE(force_at_contact.size() >= 3);
  for (double f : force_at_contact) CHECK(f > 0.3);
  // After the last tare followed by exploring (the final picture's is not) the loop presses
  // W_d less only the drift since that tare.
  double explored_tare = -1;
  for (const auto& e : rep.events)
    if (std::string(e.what) == "tare" && e.time + 8 < pressed.back().first) explored_tare = e.time;
  REQUIRE(explored_tare > 20);
  double sum = 0;
  int n = 0;
  for (const auto& [t, f] : pressed)
    if (t > explored_tare + 4 && t < explored_tare + 8) sum += f, ++n;
  REQUIRE(n > 1000);
  CHECK(sum / n == Approx(opt.desired_force - drift * 6).margin(0.6));
  CHECK(sum / n > opt.desired_force - 1.2);  // without the tare: W_d − 2.2 N or less by then
  CHECK(rep.outcome != pipeline::Outcome::failed);
  check_safe(r);
}

TEST_CASE("Depth noise and missing points in the camera cloud: acquisition still finds the dirt and the loop makes contact") {
  auto w = small_plate();
  w.camera.depth_sigma = 0.0015;
  w.camera.dropout = 0.3;
  sim::CleaningWorld world(w);
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.remeasure_steps = 0;
  Task task(chain, world.sensor(), world.camera(), opt);
  const Run r = run(world, task, chain, 16);
  const auto& rep = task.report();
  INFO(rep.message);
  CHECK(rep.contacts >= 1);
  CHECK(rep.initial_target_points > 5);
  CHECK(rep.outcome != pipeline::Outcome::failed);
  CHECK(world.dirt().remaining_fraction() < 0.95);  // it wiped something
  check_safe(r);
}

TEST_CASE("The object moved rigidly mid-run: the basis is reused, the frame follows, cleaning goes on") {
  sim::CleaningWorld world(small_plate());
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  Task task(chain, world.sensor(), world.camera(), opt);
  const Eigen::Isometry3d start = world.scene().object_pose();
  const Eigen::Isometry3d moved = Eigen::Translation3d(0.015, -0.01, 0) * start * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ());
  const void* basis_before = nullptr;
  bool done_move = false;
  const Run r = run(world, task, chain, 120, [&](const hw::RobotState<double, 7>&) {
    if (!done_move && task.stage() == pipeline::Stage::explore && task.report().exploration_steps > 30) {
      done_move = true;
      basis_before = task.model();
      world.scene().set_object_pose(moved);
      task.set_object_pose(moved * start.inverse());  // what a tracker would report
    }
  });
  const auto& rep = task.report();
  INFO(pipeline::to_string(rep.outcome) << ": " << rep.message << ", dirt left " << world.dirt().remaining_fraction());
  REQUIRE(done_move);
  CHECK(task.model() == basis_before);  // the same model object: nothing recomputed
  CHECK(rep.outcome == pipeline::Outcome::clean);
  CHECK(world.dirt().remaining_fraction() < 0.15);
  check_safe(r);
}

TEST_CASE("The object moved by 1 cm while the arm takes a picture, no tracker: the view's registration finds it again") {
  sim::CleaningWorld world(small_plate());
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.remeasure_at = pipeline::RemeasureAt::in_place;
  opt.register_view = true;
  opt.time_limit = 40;
  // Dirt must be left at the first re-measurement for the return to contact to be tested: with
  // the look-ahead drive the small plate was clean after the first 100 steps.
  opt.remeasure_steps = 15;
  Task task(chain, world.sensor(), world.camera(), opt);
  const Eigen::Isometry3d start = world.scene().object_pose();
  const Eigen::Vector3d shift(0.01, 0.005, 0);
  bool moved = false;
  Eigen::Isometry3d pose_before_picture = Eigen::Isometry3d::Identity();
  const Run r = run(world, task, chain, 45, [&](const hw::RobotState<double, 7>&) {
    // At the second picture (the first re-measurement), before it is taken; nobody tells the task.
    if (!moved && task.stage() == pipeline::Stage::capture && task.report().measurements == 1) {
      moved = true;
      pose_before_picture = task.object_pose();
      world.scene().set_object_pose(Eigen::Translation3d(shift) * start);
    }
  });
  const auto& rep = task.report();
  const Eigen::Isometry3d found = task.object_pose();
  INFO(pipeline::to_string(rep.outcome) << ": " << rep.message << "; registrations " << rep.registrations << " (applied "
                                        << rep.registrations_applied << "), centre moved to " << (found * start.translation() - start.translation()).transpose());
  std::ostringstream figures;
  for (const auto& g : rep.registration_log)
    figures << "t " << g.time << ": ok " << g.ok << " applied " << g.applied << ", rms " << g.rms << " start " << g.rms_start << " end "
            << g.rms_end << ", normal " << g.normal_rms << " max " << g.normal_max << ", shift " << g.shift << ", turn "
            << g.turn * 180 / M_PI << " deg, weak " << g.weak_share << "\n";
  INFO(figures.str());
  REQUIRE(moved);
  CHECK(pose_before_picture.translation().norm() < 1e-12);  // nothing told the task before
  CHECK(rep.registrations >= 1);
  CHECK(rep.registrations_applied >= 1);
  // Where the found pose puts the plate's centre (a pose turned about the world origin would
  // make its translation alone misleading): without the registration 11 mm off.
  const Eigen::Vector3d centre = start.translation();
  CHECK((found * centre - (centre + shift)).norm() < 0.0025);
  CHECK(Eigen::AngleAxisd(found.linear()).angle() < 0.035);
  CHECK(rep.contacts >= 2);  // it went back down and pressed again
  CHECK(rep.outcome != pipeline::Outcome::failed);
  check_safe(r);
}

TEST_CASE("A still object with register_view on (the default): every view is registered, none is applied") {
  sim::CleaningWorld world(small_plate());
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  REQUIRE(opt.register_view);  // the default
  opt.remeasure_at = pipeline::RemeasureAt::in_place;
  opt.remeasure_steps = 15;
  opt.time_limit = 40;
  Task task(chain, world.sensor(), world.camera(), opt);
  const Run r = run(world, task, chain, 45);
  const auto& rep = task.report();
  INFO(pipeline::to_string(rep.outcome) << ": " << rep.message << "; registrations " << rep.registrations << " (applied "
                                        << rep.registrations_applied << ")");
  REQUIRE(rep.registrations >= 2);
  REQUIRE(rep.registration_log.size() == std::size_t(rep.registrations));
  for (const auto& g : rep.registration_log) {
    INFO("t " << g.time << ": rms " << g.rms << " start " << g.rms_start << " end " << g.rms_end << ", normal " << g.normal_rms << " max "
              << g.normal_max << ", shift " << g.shift << ", turn " << g.turn * 180 / M_PI << " deg, weak " << g.weak_share);
    CHECK_FALSE(g.applied);
    if (g.ok) CHECK(g.normal_rms < opt.register_min_normal);
  }
  CHECK(rep.registrations_applied == 0);
  CHECK(task.object_pose().matrix() == Eigen::Isometry3d::Identity().matrix());
  CHECK(rep.outcome != pipeline::Outcome::failed);
  check_safe(r);
}

TEST_CASE("Contact lost and regained: the plate drops 4 cm away under the tool, the task approaches again and goes on") {
  sim::CleaningWorld world(small_plate());
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.remeasure_steps = 0;
  opt.max_approach_distance = 0.08;
  table_off(world);  // so that the dropped plate leaves nothing under the pad
  Task task(chain, world.sensor(), world.camera(), opt);
  const Eigen::Isometry3d start = world.scene().object_pose();
  bool dropped = false;
  double regained_at = -1;
  std::vector<std::pair<double, double>> after;  // (time, measured force) after the drop
  const Run r = run(world, task, chain, 22, [&](const hw::RobotState<double, 7>& s) {
    if (!dropped && task.stage() == pipeline::Stage::explore && task.report().exploration_steps > 20) {
      dropped = true;
      world.scene().set_object_pose(Eigen::Translation3d(0, 0, -0.04) * start);  // 4 cm down
      task.set_object_pose(Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.04)));
    }
    if (dropped && after.size() < 400) after.emplace_back(s.time, task.line_controller().last_measured_wrench()(5));
    if (dropped && regained_at < 0 && task.report().contacts >= 2) regained_at = s.time;
  });
  std::string trace;
  for (std::size_t i = 0; i < after.size(); i += 20) trace += std::to_string(after[i].first) + ":" + std::to_string(after[i].second) + " ";
  const auto& rep = task.report();
  INFO(rep.message << " force after the drop (t:f) " << trace);
  REQUIRE(dropped);
  CHECK(rep.contact_losses >= 1);
  CHECK(rep.contacts >= 2);
  CHECK(regained_at > 0);
  CHECK(rep.outcome != pipeline::Outcome::failed);
  check_safe(r);
}

TEST_CASE("Contact lost with the tool far off its line: the task lifts off, the line law does not fling the tool at the line") {
  // As on the bowl under camera noise (25 Dec 2026, docs/closed-loop.md "Robustness"): the tool
  // held off its line (there by q5's limit, here by a sideways pull on the joints, J^T f, that
  // the F/T sensor does not see), then the surface 10 mm away under the pad. Approaching again along
  // that line, the line law's lateral stiffness (750 N/m) swings the tool at it; the lift-off
  // keeps the tool on its own axis and comes back from the hover.
  struct Result {
    pipeline::CleaningReport<double> rep;
    double off_at_loss = -1, side = 0;  ///< m off the line at the loss; the most the tool moved sideways in the 1 s after
    pipeline::Stage after_loss = pipeline::Stage::explore;
    bool dropped = false;
    Run r;
  };
  auto with = [](double lift_distance) {
    Result out;
    sim::CleaningWorld world(small_plate());
    const auto chain = robot::panda<double>(world.robot().flange_M_tool());
    auto opt = quick_options(world, chain);
    opt.remeasure_steps = 0;
    opt.time_limit = 40;
    opt.loss_lift_distance = lift_distance;
    Task task(chain, world.sensor(), world.camera(), opt);
    const Eigen::Isometry3d start = world.scene().object_pose();
    sim::MujocoRobot::Jacobian j;
    double pull_from = -1, lost_at = -1;
    Eigen::Vector3d tool_at_loss = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 7, 1> prev = Eigen::Matrix<double, 7, 1>::Zero();
    bool have = false;
    auto law = [&](const hw::RobotState<double, 7>& s, hw::TorqueCommand<double, 7>& c) {
      task(s, c);
      // The task's own command (the pull below is the world's, not the task's).
      if (!c.tau.allFinite()) ++out.r.non_finite;
      if (have) out.r.max_rate = std::max(out.r.max_rate, (c.tau - prev).cwiseAbs().maxCoeff() / 0.001);
      prev = c.tau;
      have = true;
      const auto& rep = task.report();
      if (pull_from < 0 && task.stage() == pipeline::Stage::explore && rep.exploration_steps > 20) pull_from = s.time;
      // 25 N sideways (world +y) at the tool while exploring, for 1.5 s; then the table with the
      // plate sinks by 10 mm (told to the task, as tec-clean --drop-table).
      if (pull_from >= 0 && rep.contact_losses == 0 && task.stage() == pipeline::Stage::explore) {
        world.robot().site_jacobian(j);
        Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
        w(4) = 25;
        c.tau += j.transpose() * w;
        if (!out.dropped && s.time - pull_from > 1.5) {
          out.dropped = true;
          mjModel* m = world.scene().sim().model();
          m->geom_pos[3 * world.scene().sim().id(mjOBJ_GEOM, sim::names::table_geom) + 2] -= 0.01;
          world.scene().set_object_pose(Eigen::Translation3d(0, 0, -0.01) * start);
          task.set_object_pose(Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.01)));
        }
      }
      if (lost_at < 0 && rep.contact_losses > 0) {
        lost_at = s.time;
        out.after_loss = task.stage();
        out.off_at_loss = task.line_controller().last_line_error().tail<3>().norm();
        tool_at_loss = world.robot().world_T_tool().translation();
      }
      if (lost_at >= 0 && s.time - lost_at <= 1.0)
        out.side = std::max(out.side, (world.robot().world_T_tool().translation() - tool_at_loss).head<2>().norm());
      for (int i = 0; i < 7; ++i)
        if (s.q(i) <= chain.limits().q_min(i) || s.q(i) >= chain.limits().q_max(i)) ++out.r.limit_hits;
      out.r.max_true_force = std::max(out.r.max_true_force, world.truth().normal_force);
    };
    hw::RunOptions ro;
    ro.max_ticks = 40000;
    (void)hw::run(world.robot(), law, ro);
    out.rep = task.report();
    return out;
  };
  const Result on = with(pipeline::CleaningOptions<double, 7>{}.loss_lift_distance);
  const Result off = with(0);
  INFO("lift on: " << pipeline::to_string(on.rep.outcome) << " " << on.rep.message << ", " << on.off_at_loss * 1000
                   << " mm off the line at the loss, sideways in the 1 s after " << on.side * 1000 << " mm, contacts " << on.rep.contacts
                   << "; off: " << pipeline::to_string(off.rep.outcome) << " " << off.rep.message << ", " << off.off_at_loss * 1000
                   << " mm, sideways " << off.side * 1000 << " mm");
  REQUIRE(on.dropped);
  REQUIRE(off.dropped);
  CHECK(on.off_at_loss > pipeline::CleaningOptions<double, 7>{}.loss_lift_distance);
  CHECK(off.off_at_loss > pipeline::CleaningOptions<double, 7>{}.loss_lift_distance);
  // Without the lift-off: the approach along the far line, and the tool swung at it.
  CHECK(off.after_loss == pipeline::Stage::approach);
  CHECK(off.rep.loss_lifts == 0);
  CHECK(off.side > 0.5 * off.off_at_loss);
  // With it: straight to the retract, the tool never fast, contact made again from the hover.
  CHECK(on.after_loss == pipeline::Stage::retract);
  CHECK(on.rep.loss_lifts == 1);
  // Logged as a loss (tec-clean's force goal and clean-robustness read the event), its value the distance.
  const auto lost = std::find_if(on.rep.events.begin(), on.rep.events.end(), [](const auto& e) { return std::string(e.what) == "contact_lost"; });
  REQUIRE(lost != on.rep.events.end());
  CHECK(lost->value == Approx(on.off_at_loss).margin(0.002));
  CHECK(on.rep.contacts >= 2);
  CHECK(on.rep.outcome != pipeline::Outcome::failed);
  CHECK(on.side < 0.25 * off.side);
  check_safe(on.r);
}

TEST_CASE("The approach makes progress against a force along the tool axis that the line law does not model (progress_stiffness)") {
  // A pull of 2.5 N out of the surface at the tool, put on the joints (J^T f: the F/T sensor
  // does not see it, as it does not see the posture term's leak), during every approach. The
  // approach's own push is D_z * 2 cm/s = 1 N, so without the progress push the tool backs away.
  auto approach_with = [](double stiffness, std::uint64_t& progress_ticks, double& contact_after) {
    sim::CleaningWorld world(small_plate());
    const auto chain = robot::panda<double>(world.robot().flange_M_tool());
    auto opt = quick_options(world, chain);
    opt.remeasure_steps = 0;
    opt.progress_stiffness = stiffness;
    Task task(chain, world.sensor(), world.camera(), opt);
    sim::MujocoRobot::Jacobian j;
    double approach_from = -1;
    contact_after = -1;
    auto law = [&](const hw::RobotState<double, 7>& s, hw::TorqueCommand<double, 7>& c) {
      task(s, c);
      if (task.stage() == pipeline::Stage::approach) {
        if (approach_from < 0) approach_from = s.time;
        world.robot().site_jacobian(j);
        Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
        w.tail<3>() = -2.5 * world.robot().world_T_tool().linear().col(2);  // out along the tool axis
        c.tau += j.transpose() * w;
      }
      if (contact_after < 0 && task.report().contacts >= 1) contact_after = s.time - approach_from;
    };
    hw::RunOptions ro;
    ro.max_ticks = 16000;
    (void)hw::run(world.robot(), law, ro);
    progress_ticks = task.report().progress_ticks;
    return task.report();
  };
  std::uint64_t ticks_off = 0, ticks_on = 0;
  double after_off = -1, after_on = -1;
  const auto off = approach_with(0, ticks_off, after_off);
  const auto on = approach_with(pipeline::CleaningOptions<double, 7>{}.progress_stiffness, ticks_on, after_on);
  INFO("off: " << off.message << ", contact after " << after_off << " s; on: " << on.message << ", contact after " << after_on << " s, "
               << ticks_on << " progress ticks");
  CHECK(off.contacts == 0);
  CHECK(ticks_off == 0);
  CHECK(on.contacts >= 1);
  CHECK(ticks_on > 0);
  CHECK(after_on > 0);
  CHECK(after_on < 6.0);  // 4 cm of hover at 2 cm/s, and the lag to build up
}

TEST_CASE("No surface where the camera saw one: the approach gives up with a clear message and the arm holds") {
  sim::CleaningWorld world(small_plate());
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.max_approach_distance = 0.06;
  table_off(world);
  Task task(chain, world.sensor(), world.camera(), opt);
  const Eigen::Isometry3d start = world.scene().object_pose();
  bool removed = false;
  const Run r = run(world, task, chain, 20, [&](const hw::RobotState<double, 7>&) {
    if (!removed && task.stage() == pipeline::Stage::move_to_hover) {
      removed = true;  // the plate is taken away after the picture
      world.scene().set_object_pose(Eigen::Translation3d(0, 0.6, 0) * start);
    }
  });
  const auto& rep = task.report();
  CHECK(rep.outcome == pipeline::Outcome::failed);
  CHECK_THAT(rep.message, Catch::Contains("no contact"));
  CHECK(r.result.reason == hw::StopReason::law_finished);
  check_safe(r);
}

TEST_CASE("The bowl: the tool follows the curved wall, retracts over the rim, returns and re-measures without a safe stop") {
  sim::CleaningWorldOptions w;
  w.scene.object = sim::ObjectKind::bowl;  // the demo's bowl, dirt band (on the 31-57° wall) and camera
  // The demo's bowl set-up (tec-clean, docs/closed-loop.md): the sponge holder at 45° to the
  // flange, 4° collision tiles.
  w.scene.tool_mount_angle = 45 * M_PI / 180;
  w.scene.facet_angle = 4 * M_PI / 180;
  sim::CleaningWorld world(w);
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  // The demo's picture (0.42 m above) and model. The bowl is sensitive to the set-up: from the
  // quick scenes' 0.40 m picture the run hits the force ceiling on the wall after 51 steps.
  opt.picture_q = pipeline::picture_pose(chain, world.tool_T_camera(), Eigen::Vector3d(world.scene().object_pose().translation()), 0.42,
                                         robot::panda_ready_pose<double>());
  opt.acquisition.voxel = 0.003;
  opt.model.n_eigen = 100;
  opt.agent_speed = 0.02;
  opt.angular_feedforward = true;
  opt.angular_feedforward_time = 0.1;
  opt.line_gains.stiffness.head<3>().setConstant(60);
  opt.line_gains.nullspace_stiffness = 10;
  opt.line_gains.nullspace_damping = 3;
  opt.max_line_tilt = 55 * M_PI / 180;
  opt.remeasure_steps = 200;  // the demo's first 200 steps, its retract, return and re-measurement
  opt.time_limit = 36;
  Task task(chain, world.sensor(), world.camera(), opt);
  const Run r = run(world, task, chain, 60);
  const auto& rep = task.report();
  std::vector<double> angle;
  for (const auto& t : rep.ticks_log)
    if (t.stage == pipeline::Stage::explore) angle.push_back(t.angle_error * 180 / M_PI);
  std::sort(angle.begin(), angle.end());
  const double median = angle.empty() ? 180.0 : angle[angle.size() / 2];
  INFO("outcome " << pipeline::to_string(rep.outcome) << ": " << rep.message << "; dirt left " << world.dirt().remaining_fraction()
                  << ", measurements " << rep.measurements << ", steps " << rep.exploration_steps << ", median angle " << median);
  CHECK(rep.outcome != pipeline::Outcome::failed);
  CHECK(rep.measurements >= 2);  // retract, the return over the rim and a re-measurement
  CHECK(rep.exploration_steps >= 200);
  CHECK(world.dirt().remaining_fraction() < 0.8);
  CHECK(median < 2.0);  // tool axis vs target line (the demo: 0.9°; before this set-up 2-4°; the paper's gains alone: 9°)
  check_safe(r);
  // The 55° cap keeps the agent on the points the capped line serves (tilt ≤ 60°): not all of
  // the model (the rim is steeper), and every step's agent within the leash of them.
  REQUIRE(task.explorer());
  const auto* ex = task.explorer();
  CHECK(ex->domain_size() > ex->size() / 2);
  CHECK(ex->domain_size() < ex->size());
  const auto& cloud = task.model()->cloud();
  double worst = 0;
  Neighbors<double> nb;
  for (const auto& st : rep.steps_log) {
    task.model()->tree().radius(Eigen::Vector3d(st.agent), 0.006, 64, nb);
    double best = 180;  // the least-tilted model normal within 6 mm of the agent
    for (const Index i : nb.indices) best = std::min(best, std::acos(std::clamp(cloud.normals(2, i), -1.0, 1.0)) * 180 / M_PI);
    worst = std::max(worst, best);
  }
  INFO("steepest surface under the agent: " << worst << " deg");
  CHECK(worst < 66.0);
}

TEST_CASE("The explorer's domain (the points the line can serve) keeps the agent on it, while the target and coverage keep every point") {
  // A 120 × 60 mm sheet at 3 mm: dirt on x < 24 mm and on x ≥ 66 mm; the agent may only use
  // x ≤ 60 mm.
  PointCloud<double> cloud;
  const int nx = 41, ny = 21;
  cloud.positions.resize(3, nx * ny);
  cloud.normals.resize(3, nx * ny);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(nx * ny);
  std::vector<std::uint8_t> allowed(static_cast<std::size_t>(nx * ny), 0);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const int k = i * ny + j;
      cloud.positions.col(k) = Eigen::Vector3d(0.003 * i, 0.003 * j, 0);
      cloud.normals.col(k) = Eigen::Vector3d::UnitZ();
      if (i < 8 || i >= 22) p[k] = 1;
      if (i <= nx / 2) allowed[static_cast<std::size_t>(k)] = 1;
    }
  pipeline::SurfaceModelOptions<double> mo;
  mo.n_eigen = 30;
  pipeline::SurfaceModel<double> model(cloud, mo);
  // The closed loop's explorer (its options and footprint), on a 0.1 s step of 3 mm.
  ExplorerOptions<double> eo = pipeline::CleaningOptions<double, 7>::closed_loop_explorer_options();
  eo.limits.dt = 1, eo.limits.v_max = 0.003, eo.limits.a_max = 0.003;
  const std::vector<Eigen::Vector3d> start{Eigen::Vector3d(0.03, 0.03, 0)};
  const double half = 0.003 * (nx / 2), leash = 0.003;
  auto farthest_x = [&](bool restrict, Index* pulls, double* untouched) {
    Explorer<double, DiskFootprint<double>> ex(model.tree(), model.heat(), p, DiskFootprint<double>(0.015), eo, start, &model.cloud().normals);
    if (restrict) ex.set_domain(allowed, leash);
    CHECK(ex.domain_size() == (restrict ? Index(ny * (nx / 2 + 1)) : Index(0)));
    double far = 0;
    for (int t = 0; t < 600; ++t) {
      ex.step();
      far = std::max(far, ex.output(0).position.x());
    }
    *pulls = ex.domain_pulls();
    *untouched = ex.untouched();
    return far;
  };
  Index pulls = 0;
  double untouched_free = 0, untouched_held = 0;
  const double free_far = farthest_x(false, &pulls, &untouched_free);
  CHECK(pulls == 0);
  CHECK(free_far > half + 0.02);  // unrestricted, it goes for the dirt on the right (and, with no surface leash, off the sheet)
  const double held_far = farthest_x(true, &pulls, &untouched_held);
  INFO("farthest x: free " << free_far << " m, held " << held_far << " m (domain up to " << half << " m); pulls " << pulls);
  CHECK(held_far <= half + leash + 1e-9);  // held: never past the domain by more than the leash
  CHECK(pulls > 0);
  // The right-hand dirt stays in the target: within the footprint's reach from the domain's
  // edge it is covered, beyond it not. The footprint goes where the tick's fit put the agent,
  // before the pull, so it reaches 60 + 3 (leash) + 3 (one step) + 15 mm = 81 mm. Untouched:
  // 19 of 27 dirt columns lie right of the domain (0.70 if nothing there were covered, as with a
  // cropped target), 13 beyond that reach (0.48).
  INFO("untouched: free " << untouched_free << ", held " << untouched_held);
  CHECK(untouched_free < 0.2);
  CHECK(untouched_held > 0.45);
  CHECK(untouched_held < 0.69);
  CHECK(untouched_free < untouched_held);
  // Bad input is refused by name; an empty mask lifts the restriction.
  Explorer<double, DiskFootprint<double>> ex(model.tree(), model.heat(), p, DiskFootprint<double>(0.015), eo, start, &model.cloud().normals);
  CHECK_THROWS_WITH(ex.set_domain(std::vector<std::uint8_t>(3, 1), leash), Catch::Contains("set_domain") && Catch::Contains("3 flags"));
  CHECK_THROWS_WITH(ex.set_domain(allowed, 0.0), Catch::Contains("leash"));
  ex.set_domain(allowed, leash);
  ex.set_domain({}, leash);
  CHECK(ex.domain_size() == 0);
}

TEST_CASE("Heat diffused over the explorer's domain only leads the agent round a band it may not use, past a hole at the band's face") {
  // A 120 × 60 mm sheet at 3 mm. The domain is the sheet but a wall at x = 54-66 mm for
  // y ≥ 18 mm (the bowl's steep band outside the domain), with a passage below it; a 9 mm hole
  // in the cloud lies just before the wall's face (the bowl's hole in the first picture). The
  // dirt is beyond the wall (x ≥ 72 mm), the agent starts before it at (36, 45) mm.
  PointCloud<double> cloud;
  const int nx = 41, ny = 21;
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::uint8_t> allowed;
  std::vector<double> dirt;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const double x = 0.003 * i, y = 0.003 * j;
      if (i >= 15 && i <= 17 && j >= 12 && j <= 14) continue;  // the hole: x 45-51 mm, y 36-42 mm
      pts.emplace_back(x, y, 0);
      allowed.push_back(i >= 18 && i <= 22 && j >= 6 ? 0 : 1);
      dirt.push_back(i >= 24 ? 1.0 : 0.0);
    }
  const Index n = Index(pts.size());
  cloud.positions.resize(3, n);
  cloud.normals.resize(3, n);
  Eigen::VectorXd p(n);
  for (Index k = 0; k < n; ++k) {
    cloud.positions.col(k) = pts[static_cast<std::size_t>(k)];
    cloud.normals.col(k) = Eigen::Vector3d::UnitZ();
    p[k] = dirt[static_cast<std::size_t>(k)];
  }
  pipeline::SurfaceModelOptions<double> mo;
  mo.n_eigen = 30;
  ExplorerOptions<double> eo = pipeline::CleaningOptions<double, 7>::closed_loop_explorer_options();
  eo.limits.dt = 1, eo.limits.v_max = 0.003, eo.limits.a_max = 0.003;
  const std::vector<Eigen::Vector3d> start{Eigen::Vector3d(0.036, 0.045, 0)};
  const double leash = 0.003;
  struct Run {
    double untouched = 1;
    Index pulls = 0;
  };
  auto run = [&](bool on_domain) {
    pipeline::SurfaceModel<double> model(cloud, mo, on_domain ? std::span<const std::uint8_t>(allowed) : std::span<const std::uint8_t>{});
    CHECK(model.domain_points() == (on_domain ? Index(std::count(allowed.begin(), allowed.end(), std::uint8_t(1))) : n));
    Explorer<double, DiskFootprint<double>> ex(model.tree(), model.heat(), p, DiskFootprint<double>(0.015), eo, start, &model.cloud().normals);
    Run r;
    // The agent, kept on the domain as the closed loop keeps it.
    ex.set_domain(allowed, leash);
    for (int t = 0; t < 600; ++t) ex.step();
    r.untouched = ex.untouched();
    r.pulls = ex.domain_pulls();
    return r;
  };
  const Run whole = run(false), domain = run(true);
  INFO("whole model: untouched " << whole.untouched << ", pulls " << whole.pulls);
  INFO("domain only: untouched " << domain.untouched << ", pulls " << domain.pulls);
  // Heat through the wall: ∇u leads into it, the leash holds the agent at its face, and the
  // dirt is never reached (measured 25 Dec 2026: 98 % untouched after 600 steps, 200 pulls).
  CHECK(whole.untouched > 0.9);
  // Heat round it: ∇u leads through the passage, and all the dirt is covered (0 %, 29 pulls).
  CHECK(domain.untouched < 0.05);
  CHECK(domain.pulls < whole.pulls);
  // Bad masks are refused by name.
  CHECK_THROWS_WITH(pipeline::SurfaceModel<double>(cloud, mo, std::vector<std::uint8_t>(3, 1)), Catch::Contains("domain") && Catch::Contains("3 flags"));
  std::vector<std::uint8_t> few(static_cast<std::size_t>(n), 0);
  std::fill(few.begin(), few.begin() + 20, std::uint8_t(1));
  CHECK_THROWS_WITH(pipeline::SurfaceModel<double>(cloud, mo, few), Catch::Contains("domain holds 20 points"));
}

TEST_CASE("Cleaning options out of range are refused by name") {
  sim::CleaningWorld world(sim::CleaningWorldOptions{});
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  auto opt = quick_options(world, chain);
  opt.line_normal_radius = -0.01;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("line_normal_radius"));
  opt.line_normal_radius = 0.012;
  opt.line_normal_max_points = 0;
  CHECK_THROWS_AS(Task(chain, world.sensor(), world.camera(), opt), InvalidArgument);
  opt.line_normal_max_points = 256;
  opt.max_line_tilt = 2.0;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("max_line_tilt"));
  opt.max_line_tilt = std::nan("");
  CHECK_THROWS_AS(Task(chain, world.sensor(), world.camera(), opt), InvalidArgument);
  opt.max_line_tilt = 0;
  opt.joint_limit_margin = 0;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("joint_limit_margin"));
  opt.joint_limit_margin = 0.3;
  opt.joint_limit_gain = -1;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("joint_limit_gain"));
  opt.joint_limit_gain = 1;
  opt.tare_min_samples = 0;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("tare_min_samples"));
  opt.tare_min_samples = 20;
  opt.tare_max_change = 0;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("tare_max_change"));
  opt.descent_contact_time = -0.01;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("descent_contact_time"));
  opt.descent_contact_time = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("descent_contact_time"));
  opt.descent_contact_time = 0.05;
  opt.progress_stiffness = -1;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("progress_stiffness"));
  opt.progress_stiffness = 300;
  opt.progress_band = std::nan("");
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("progress_band"));
  opt.progress_band = 0.012;
  opt.domain_leash = 0;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("domain_leash"));
  opt.domain_leash = 0.003;
  opt.domain_tilt_margin = std::nan("");
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("domain_tilt_margin"));
  opt.domain_tilt_margin = -1;
  opt.loss_lift_distance = -0.01;
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("loss_lift_distance"));
  opt.loss_lift_distance = std::nan("");
  CHECK_THROWS_WITH(Task(chain, world.sensor(), world.camera(), opt), Catch::Contains("loss_lift_distance"));
}

TEST_CASE("check_reach names a tool part that would sit on the table: the upright cup with the 45° holder, not with the 90° one") {
  // The upright cup's X runs down to 2 cm on the side wall facing the robot. With the tool on
  // the wall's normal (almost flat) and the holder at 45°, the flange or the F/T housing is on
  // the table there; at 90° the flange points down, clear of it (tec-clean's set-up row).
  auto reach_with = [](double holder_deg) {
    sim::CleaningWorldOptions wo;
    wo.scene.object = sim::ObjectKind::cup;
    wo.scene.cup = sim::upright_cup_params();
    wo.scene.world_T_object = Eigen::Isometry3d(Eigen::Translation3d(0.55, 0, 0));
    wo.scene.tool_collides = true;
    wo.scene.tool_mount_angle = holder_deg * M_PI / 180;
    sim::CleaningWorld world(wo);
    const auto chain = robot::panda<double>(world.robot().flange_M_tool());
    const Eigen::Vector3d view(std::sin(M_PI / 6), 0, -std::cos(M_PI / 6));
    const auto q_picture = pipeline::picture_pose(chain, world.tool_T_camera(), Eigen::Vector3d(0.55, 0, 0.05), view, 0.30,
                                                  robot::panda_ready_pose<double>());
    const PointCloudd dirt = world.object_frame_cloud(0.003);
    const auto* target = dirt.field("target");
    REQUIRE(target != nullptr);
    std::vector<Index> on;
    for (Index i = 0; i < dirt.size(); ++i)
      if (target->values(i) > 0.5) on.push_back(i);
    REQUIRE(on.size() > 20);
    const Eigen::Isometry3d pose = world.scene().object_pose();
    Eigen::Matrix3Xd pts(3, Index(on.size())), nrm(3, Index(on.size()));
    for (std::size_t k = 0; k < on.size(); ++k) {
      pts.col(Index(k)) = pose * Eigen::Vector3d(dirt.positions.col(on[k]));
      nrm.col(Index(k)) = pose.linear() * Eigen::Vector3d(dirt.normals.col(on[k]));
    }
    return sim::check_reach(world.scene(), chain, pts, nrm, q_picture);
  };
  const sim::ReachReport at45 = reach_with(45);
  INFO(at45.summary());
  CHECK_FALSE(at45.ok());
  CHECK(at45.collisions > 0);
  bool on_table = false;
  for (const auto& u : at45.failures) {
    on_table = on_table || u.on_table;
    if (u.on_table) CHECK(u.point.z() < 0.035);  // only the low part of the X
  }
  CHECK(on_table);
  CHECK_THAT(at45.summary(), Catch::Contains("on the table"));
  const sim::ReachReport at90 = reach_with(90);
  INFO(at90.summary());
  CHECK(at90.ok());
}

TEST_CASE("CleaningWorld counts the pad pressed on the table as a tool contact off the object, not as cleaning") {
  sim::CleaningWorld world(small_plate());  // the plate at (0.45, 0): the pad goes down beside it
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();  // tool +z down
  pose.translation() = Eigen::Vector3d(0.45, 0.25, 0.004);  // 4 mm above the table: free
  const auto above = robot::inverse_kinematics(chain, cga::Motor<double>::from_isometry(pose), robot::panda_ready_pose<double>());
  pose.translation().z() = -0.004;  // 4 mm into it: the sponge presses ~8 N
  const auto into = robot::inverse_kinematics(chain, cga::Motor<double>::from_isometry(pose), above.q);
  REQUIRE(above.converged);
  REQUIRE(into.converged);
  world.robot().set_state(above.q);
  control::JointImpedanceController<double, 7> hold(chain, pipeline::CleaningOptions<double, 7>{}.joint_gains);
  hold.reset(Eigen::Matrix<double, 7, 1>::Zero());
  hold.start(above.q, into.q);
  auto law = [&](const hw::RobotState<double, 7>& s, hw::TorqueCommand<double, 7>& c) {
    hold.step(s.q, s.dq, s.period, c.tau, s.tau_offset);
    c.finished = s.time >= 4.0;
  };
  (void)hw::run(world.robot(), law);
  const sim::ToolCollisions& hits = world.tool_collisions();
  INFO("pad on the table " << hits.pad_off_object_steps << " steps, max " << hits.max_pad_off_object_force << " N, first at "
                           << hits.pad_first_time << " s on " << hits.pad_first_geom);
  CHECK(hits.pad_off_object_steps > 500);
  CHECK(hits.off_object_steps >= hits.pad_off_object_steps);
  CHECK(hits.max_pad_off_object_force > 1.0);
  CHECK(std::string(hits.pad_first_geom) == sim::names::table_geom);
  CHECK(hits.object_steps == 0);
  CHECK(world.truth().normal_force == 0);  // the pad–object ground truth stays the object's
  CHECK(world.truth().pad_off_object_force > 1.0);
  world.clear_tool_collisions();
  CHECK(world.tool_collisions().pad_off_object_steps == 0);
}

TEST_CASE("check_reach tests the pad against the table: low on the upright cup's wall it names the pad, higher up it passes") {
  // The 90° holder (tec-clean's upright cup): the rigid parts clear the table everywhere on the
  // X, but the 15 mm pad on the wall's normal reaches the table below 15 mm (+ the clearance).
  sim::CleaningWorldOptions wo;
  wo.scene.object = sim::ObjectKind::cup;
  wo.scene.cup = sim::upright_cup_params();
  wo.scene.world_T_object = Eigen::Isometry3d(Eigen::Translation3d(0.55, 0, 0));
  wo.scene.tool_collides = true;
  wo.scene.tool_mount_angle = M_PI / 2;
  sim::CleaningWorld world(wo);
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  const Eigen::Vector3d view(std::sin(M_PI / 6), 0, -std::cos(M_PI / 6));
  const auto q_picture = pipeline::picture_pose(chain, world.tool_T_camera(), Eigen::Vector3d(0.55, 0, 0.05), view, 0.30,
                                                robot::panda_ready_pose<double>());
  // The outer wall facing the robot (normal within 18° of world −x), in two height bands.
  const PointCloudd cup = world.object_frame_cloud(0.003);
  const Eigen::Isometry3d pose = world.scene().object_pose();
  auto band = [&](double z0, double z1) {
    std::vector<Index> on;
    for (Index i = 0; i < cup.size(); ++i) {
      const Eigen::Vector3d x = pose * Eigen::Vector3d(cup.positions.col(i));
      const Eigen::Vector3d n = pose.linear() * Eigen::Vector3d(cup.normals.col(i));
      if (n.x() < -0.95 && x.z() >= z0 && x.z() <= z1 && (x - pose.translation()).head<2>().norm() > 0.035) on.push_back(i);
    }
    Eigen::Matrix3Xd pts(3, Index(on.size())), nrm(3, Index(on.size()));
    for (std::size_t k = 0; k < on.size(); ++k) {
      pts.col(Index(k)) = pose * Eigen::Vector3d(cup.positions.col(on[k]));
      nrm.col(Index(k)) = pose.linear() * Eigen::Vector3d(cup.normals.col(on[k]));
    }
    return std::pair{pts, nrm};
  };
  sim::ReachOptions ro;
  ro.force = 5;  // the sponge at 2.5 mm: the rigid parts where they are while cleaning
  // The points 19 mm up (the cloud's rows are 3 mm apart): the pad's bottom 4 mm above the
  // table, inside a 6 mm clearance; the rigid parts clear it there (from 13 mm down the flange
  // hits the table too, with the sponge compressed by 5 N).
  ro.pad_clearance = 0.006;
  const auto [low_p, low_n] = band(0.0175, 0.0205);
  const auto [high_p, high_n] = band(0.030, 0.040);
  REQUIRE(low_p.cols() >= 5);
  REQUIRE(high_p.cols() >= 5);
  const sim::ReachReport low = sim::check_reach(world.scene(), chain, low_p, low_n, q_picture, ro);
  INFO(low.summary());
  CHECK_FALSE(low.ok());
  CHECK(low.collisions == low.checked);
  Index pad_hits = 0;
  for (const auto& u : low.failures) {
    CHECK(u.on_table);
    if (std::string(u.collider) == sim::names::pad_geom) ++pad_hits;
  }
  CHECK(pad_hits == low.checked);
  CHECK_THAT(low.summary(), Catch::Contains("pad on the table (" + std::to_string(low.checked) + ")"));
  const sim::ReachReport high = sim::check_reach(world.scene(), chain, high_p, high_n, q_picture, ro);
  INFO(high.summary());
  CHECK(high.ok());
  // Without the pad test the same points pass: only the pad was in the way.
  ro.pad_clearance = -1;
  const sim::ReachReport rigid_only = sim::check_reach(world.scene(), chain, low_p, low_n, q_picture, ro);
  INFO(rigid_only.summary());
  CHECK(rigid_only.ok());
  ro.force = -1;
  CHECK_THROWS_WITH(sim::check_reach(world.scene(), chain, low_p, low_n, q_picture, ro), Catch::Contains("force"));
}

TEST_CASE("The in-place lift from a standing wall rises (lift_min_rise): the upright cup at 0.50 m, the pad stays off the table") {
  // tec-clean's upright cup (docs/closed-loop.md, "The upright cup") at 0.50 m: the agent works
  // 2 cm above the table and the tool lies flat. Backing off 0.14 m level with the wall towards
  // the robot folded the arm into its joint-limit zone, the tool sagged 7 mm and the pad hit
  // the table (34.5 N, force ceiling, 24 Dec 2026). With the rising lift the pad ends
  // 0.14 m · sin 15° higher than it left, and comes back down the same path.
  sim::CleaningWorldOptions wo;
  wo.scene.object = sim::ObjectKind::cup;
  wo.scene.cup = sim::upright_cup_params();
  wo.scene.world_T_object = Eigen::Isometry3d(Eigen::Translation3d(0.50, 0, 0));
  wo.scene.tool_collides = true;
  wo.scene.tool_mount_angle = M_PI / 2;
  wo.scene.facet_angle = 3 * M_PI / 180;
  sim::CleaningWorld world(wo);
  const auto chain = robot::panda<double>(world.robot().flange_M_tool());
  pipeline::CleaningOptions<double, 7> opt;
  const Eigen::Vector3d view(std::sin(M_PI / 6), 0, -std::cos(M_PI / 6));
  opt.picture_q = pipeline::picture_pose(chain, world.tool_T_camera(), Eigen::Vector3d(0.50, 0, 0.05), view, 0.30,
                                         robot::panda_ready_pose<double>());
  const Eigen::Vector3d at = world.scene().object_pose().translation();
  opt.acquisition.workspace = Eigen::AlignedBox3d(at + Eigen::Vector3d(-0.2, -0.2, -0.01), at + Eigen::Vector3d(0.2, 0.2, 0.15));
  opt.pad_radius = 0.015;
  opt.model.n_eigen = 100;
  opt.agent_speed = 0.02;
  opt.angular_feedforward = true;
  opt.angular_feedforward_time = 0.1;
  opt.line_gains.stiffness.head<3>().setConstant(60);
  opt.line_gains.nullspace_stiffness = 10;
  opt.line_gains.nullspace_damping = 3;
  opt.remeasure_at = pipeline::RemeasureAt::in_place;
  opt.remeasure_steps = 200;
  opt.time_limit = 60;
  REQUIRE(opt.lift_min_rise > 0.2);  // the default: 15°
  Task task(chain, world.sensor(), world.camera(), opt);
  // The tool point's height where the lift leaves, its lowest and highest during the lift.
  double z_left = std::nan(""), z_low = 1, z_high = -1;
  pipeline::Stage last = pipeline::Stage::move_to_picture;
  int lifts = 0;
  const Run r = run(world, task, chain, 75, [&](const hw::RobotState<double, 7>&) {
    const double z = world.robot().world_T_tool().translation().z();
    const pipeline::Stage st = task.stage();
    if (st == pipeline::Stage::retract && last == pipeline::Stage::explore && lifts == 0) {
      ++lifts;
      z_left = z_low = z_high = z;
    }
    if (st == pipeline::Stage::retract && lifts == 1) z_low = std::min(z_low, z), z_high = std::max(z_high, z);
    last = st;
  });
  const auto& rep = task.report();
  const sim::ToolCollisions& hits = world.tool_collisions();
  INFO("outcome " << pipeline::to_string(rep.outcome) << ": " << rep.message << "; measurements " << rep.measurements << "; lift from z "
                  << z_left << " m, lowest " << z_low << ", highest " << z_high << "; pad off the object " << hits.pad_off_object_steps
                  << " steps (max " << hits.max_pad_off_object_force << " N), rigid parts on the table " << hits.table_steps);
  REQUIRE(lifts == 1);
  CHECK(z_left < 0.04);                   // low on the wall, where the pad is near the table
  CHECK(z_low > z_left - 0.002);          // the lift never goes down (it sagged 7 mm)
  CHECK(z_high > z_left + 0.025);         // 0.14 m · sin 15° = 36 mm, less the braking
  CHECK(hits.off_object_steps == 0);      // neither the pad nor the tool on the table
  CHECK(hits.object_steps == 0);
  CHECK(rep.outcome != pipeline::Outcome::failed);
  CHECK(rep.measurements >= 2);           // the in-place picture was taken and the task went on
  check_safe(r);
}

TEST_CASE("check_reach with the in-place lift: the upright cup at 0.45 m is refused for it, at 0.55 m not") {
  // At 0.45 m the arm cannot back off 0.14 m towards its base from the top of the X: every
  // in-place lift of that run stopped early and its picture saw nothing (25 Dec 2026).
  auto reach_at = [](double x, double lift) {
    sim::CleaningWorldOptions wo;
    wo.scene.object = sim::ObjectKind::cup;
    wo.scene.cup = sim::upright_cup_params();
    wo.scene.world_T_object = Eigen::Isometry3d(Eigen::Translation3d(x, 0, 0));
    wo.scene.tool_collides = true;
    wo.scene.tool_mount_angle = M_PI / 2;
    sim::CleaningWorld world(wo);
    const auto chain = robot::panda<double>(world.robot().flange_M_tool());
    const Eigen::Vector3d view(std::sin(M_PI / 6), 0, -std::cos(M_PI / 6));
    const auto q_picture = pipeline::picture_pose(chain, world.tool_T_camera(), Eigen::Vector3d(x, 0, 0.05), view, 0.30,
                                                  robot::panda_ready_pose<double>());
    const PointCloudd dirt = world.object_frame_cloud(0.003);
    const auto* target = dirt.field("target");
    std::vector<Index> on;
    for (Index i = 0; i < dirt.size(); ++i)
      if (target && target->values(i) > 0.5) on.push_back(i);
    const Eigen::Isometry3d pose = world.scene().object_pose();
    Eigen::Matrix3Xd pts(3, Index(on.size())), nrm(3, Index(on.size()));
    for (std::size_t k = 0; k < on.size(); ++k) {
      pts.col(Index(k)) = pose * Eigen::Vector3d(dirt.positions.col(on[k]));
      nrm.col(Index(k)) = pose.linear() * Eigen::Vector3d(dirt.normals.col(on[k]));
    }
    sim::ReachOptions ro;
    ro.force = 5;
    ro.lift = lift;
    ro.lift_rise = pipeline::CleaningOptions<double, 7>{}.lift_min_rise;
    return sim::check_reach(world.scene(), chain, pts, nrm, q_picture, ro);
  };
  const sim::ReachReport near = reach_at(0.45, 0.14);
  INFO(near.summary());
  CHECK_FALSE(near.ok());
  CHECK(near.lift_failures > near.lift_allowed);
  CHECK(near.ik_failures == 0);
  CHECK(near.collisions == 0);
  CHECK_THAT(near.summary(), Catch::Contains("in-place picture's lift"));
  CHECK(reach_at(0.45, 0).ok());  // without the lift every point is reachable
  const sim::ReachReport def = reach_at(0.55, 0.14);
  INFO(def.summary());
  CHECK(def.ok());
}
