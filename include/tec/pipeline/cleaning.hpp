#pragma once
/// \file
/// The closed loop of §V-A and Fig. 3 as one control law: a state machine that takes a
/// torque-controlled arm with a wrist camera and a wrist force/torque sensor from its picture
/// pose to a clean surface. It is a `hw::run()` law (`task(state, command)` once per tick), so
/// the same object drives the MuJoCo robot, libfranka's callback loop or any other adapter.
///
/// ## Stages (Fig. 3; the paper's three robot states plus the outer loop)
/// | stage | robot | leaves when |
/// |---|---|---|
/// | `move_to_picture` | joint impedance move to `picture_q` | arrived (settled) |
/// | `capture` | holds the pose; camera frame → surface → (first time) L, M, Φ, explorer; (later) target re-measured | processed; clean or time up → `done` |
/// | `move_to_hover` | joint move to the IK solution `hover_height` above the agent, tool +z = −n | arrived |
/// | `approach` | line law on the normal line, force PID off, feed-forward f_z = D_z · v_approach | measured f_z ≥ `contact_threshold` → `explore`; `max_approach_distance` travelled → `failed` |
/// | `explore` | line law + force PID, W_d ramped to `desired_force`; one exploration step every `explore_period_ticks` | `remeasure_steps` steps → `retract`; contact lost (f_z < `contact_lost_threshold` for `contact_lost_time`) → `approach` |
/// | `retract` | force PID off; out along the tool axis by `retract_clearance`, then the line (orientation held) moved straight up at `retract_speed` | `retract_distance` risen (or a timeout) → `move_to_picture`, first via the picture pose's tool position with the orientation kept |
/// | `done` / `failed` | holds (joint impedance) and finishes the run | — |
/// Any latched controller fault (safe stop: NaN, force ceiling, joint speed) ends in `failed`
/// with the fault named; so does an acquisition or pre-processing error (its message kept).
///
/// ## Exploration inside the robot loop
/// One exploration step (Explorer::step: tangent fit, coverage, source, diffusion, gradient,
/// agent) runs every `explore_period_ticks` ticks (default 100 at 1 kHz: 10 Hz). The agent's
/// limits are Table II's read per exploration step: v_max = `agent_speed` · period, so the
/// default 0.03 m/s moves the agent ≤ 3 mm per step, one voxel, as in the kinematic study, and
/// δt = α h² per step keeps the study's diffusion per agent displacement. The robot tracks the
/// normal line through the agent's *new* position, its normal the camera cloud's normals
/// averaged over `line_normal_radius` there (`smoothed_normal`: the 20-point fit of the step is
/// 2.7-3.8° off on camera clouds, the 12 mm average 0.6-0.9°). With `follow_robot` (off by default) the agent is
/// re-seeded at the tool point when the tool is more than `follow_distance` off the line
/// ("the actual agent position from the robot control node", §V-A2), so the exploration never
/// runs away from a robot that is stuck or pushed off. `velocity_feedforward` adds D_V ⊙ v_line
/// (lateral) to the law, so Eq. 46's damping of the absolute tool twist does not make the tool
/// trail the moving line by D v / K (a tracking error, not part of the method), and
/// `friction_compensation` μ̂ adds μ̂ · f_z along the motion, so Coulomb friction μ f_z does not
/// hold the tool (μ − μ̂) f_z / K behind the line (0.4 · 5 N / 750 N/m = 2.7 mm uncompensated;
/// μ̂ = 0.3 is deliberately below the simulated 0.4: a real μ is never known exactly). Between two
/// steps the target line moves from L_k to L_{k+1} by the screw
/// motion X = motor_between_lines(L_k, L_{k+1}) (Eq. 36): L(s) = exp(s log X) L_k, s = 0…1,
/// which keeps the line law's error small and smooth.
///
/// ## Outer loop (Fig. 3)
/// After `remeasure_steps` steps (≈ 200 as the paper) the tool retracts, the arm returns to the
/// picture pose and a new frame re-measures the dirt on the model's points
/// (acquisition.hpp's `remeasure_target`); the explorer gets the new target (coverage reset)
/// without recomputing L, M or Φ. Clean when the target points fall to `clean_fraction` of the
/// first measurement.
///
/// ## Pre-processing: synchronous or in the background
/// `Preprocessing::synchronous` (default; simulators, whose time stands still between ticks)
/// runs acquisition and the model build inside the capture tick. `background` runs them on a
/// worker thread while the tick keeps holding the pose, as a real 1 kHz loop must; the camera
/// frame itself is taken in the tick.
///
/// ## Per-tick cost and allocation
/// Outside stage changes a tick does FK, Jacobians, the line law, at most one exploration step
/// and a log append into preallocated storage: no allocation (tests/pipeline checks it on the
/// explore stage). Stage changes (IK, capture, model build) allocate; they are not periodic.
///
/// ## Where the code is
/// This header is the tick: it reads the joints and the wrench, applies the checks that hold in
/// every stage and hands the tick to the current stage. The rest is in `tec/pipeline/cleaning/`:
/// `options.hpp` (CleaningOptions; docs/closed-loop.md, "Every option", gives each default and
/// what chose it), `report.hpp`, `picture_pose.hpp`, and the stages, one layer each over a shared
/// context (`context.hpp` describes the layers and their interface).
///
/// \code
/// tec::pipeline::CleaningOptions<double, 7> opt;
/// opt.picture_q = q_picture;
/// tec::pipeline::CleaningTask<7, Sensor, Camera> task(chain, sensor, camera, opt);
/// tec::hw::run(robot, task);
/// std::cout << tec::pipeline::to_string(task.report().outcome);
/// \endcode

#include <tec/pipeline/cleaning/approach.hpp>
#include <tec/pipeline/cleaning/capture.hpp>
#include <tec/pipeline/cleaning/context.hpp>
#include <tec/pipeline/cleaning/explore.hpp>
#include <tec/pipeline/cleaning/joint_moves.hpp>
#include <tec/pipeline/cleaning/options.hpp>
#include <tec/pipeline/cleaning/picture_pose.hpp>
#include <tec/pipeline/cleaning/report.hpp>
#include <tec/pipeline/cleaning/retract.hpp>

#include <chrono>
#include <cstdint>
#include <string>

namespace tec::pipeline {

namespace cleaning {
/// The stages stacked on their shared context (context.hpp), the order of their dependencies.
template <int Dof, hw::WrenchSensor Sensor, hw::PointCloudCamera Camera, ColorRule Rule>
using Stages = RetractStage<ExploreStage<CaptureStage<ApproachStage<JointMoveStages<CleaningContext<Dof, Sensor, Camera, Rule>>>>>>;
}  // namespace cleaning

template <int Dof, hw::WrenchSensor Sensor, hw::PointCloudCamera Camera, ColorRule Rule = rules::PureRed>
  requires std::same_as<typename Sensor::Scalar, typename Camera::Scalar>
class CleaningTask : public cleaning::Stages<Dof, Sensor, Camera, Rule> {
  using Stages = cleaning::Stages<Dof, Sensor, Camera, Rule>;
  using Stages::clamp_to_limits, Stages::enter, Stages::explorer_, Stages::fail, Stages::first_tick_, Stages::force_,
        Stages::hold, Stages::holding_, Stages::joint_, Stages::line_, Stages::line_now_, Stages::model_, Stages::now_,
        Stages::object_pose_, Stages::opt_, Stages::read_wrench, Stages::report_, Stages::stage_, Stages::start_time_,
        Stages::target_, Stages::tau_last_, Stages::tick_approach, Stages::tick_capture, Stages::tick_explore,
        Stages::tick_joint_move, Stages::tick_retract, Stages::worker_, Stages::wrench_, Stages::zero_;

 public:
  // The context's types (context.hpp), named here because a dependent base's names are not found unqualified.
  using typename Stages::Scalar, typename Stages::Vector, typename Stages::Options, typename Stages::Chain,
        typename Stages::Isometry, typename Stages::Line, typename Stages::Motor, typename Stages::Vector6,
        typename Stages::ExplorerType;

  /// `chain` with the tool offset (flange → tool point); `sensor` and `camera` are referenced
  /// and must outlive the task. Throws InvalidArgument for a missing/invalid picture pose or
  /// bad timing options.
  CleaningTask(const Chain& chain, Sensor& sensor, Camera& camera, Options options, Rule rule = Rule{})
      : Stages(chain, sensor, camera, std::move(options), rule) {}
  CleaningTask(const CleaningTask&) = delete;
  CleaningTask& operator=(const CleaningTask&) = delete;
  ~CleaningTask() {
    if (worker_.joinable()) worker_.join();
  }

  /// One tick (a hw::run() law).
  void operator()(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    const auto t0 = std::chrono::steady_clock::now();
    now_ = s.time;
    // A non-finite joint reading is a sensor fault: the task fails (outcome failed, the
    // message names the stage) and holds in the joint controller's safe stop (damping on the
    // finite velocities plus the offset) until the readings are finite again. No joint move
    // starts from a NaN (JointImpedanceController::start would throw).
    if (!s.q.allFinite() || !s.dq.allFinite()) {
      if (stage_ != Stage::failed) {
        fail(std::string("non-finite joint reading (q or dq) in stage ") + to_string(stage_));
        holding_ = false;
      }
      first_tick_ = false;
    }
    if (first_tick_) {
      first_tick_ = false;
      start_time_ = s.time;
      joint_.reset(zero_);
      joint_.start(clamp_to_limits(s.q), opt_.picture_q);
      enter(Stage::move_to_picture);
    }
    read_wrench(s.time);
    // The force ceiling holds in every stage, not only under the line law (a joint move that
    // drags the tool through an object must stop too).
    if (stage_ != Stage::failed && wrench_.valid && wrench_.age <= line_.safety().max_wrench_age &&
        wrench_.wrench.template tail<3>().norm() > line_.safety().max_contact_force) {
      fail(std::string("contact force ") + std::to_string(double(wrench_.wrench.template tail<3>().norm())) + " N above the ceiling of " +
           std::to_string(double(line_.safety().max_contact_force)) + " N in stage " + to_string(stage_));
    }
    switch (stage_) {
      case Stage::move_to_picture:
      case Stage::move_to_hover: tick_joint_move(s, c); break;
      case Stage::capture: tick_capture(s, c); break;
      case Stage::approach: tick_approach(s, c); break;
      case Stage::explore: tick_explore(s, c); break;
      case Stage::retract: tick_retract(s, c); break;
      case Stage::done:
      case Stage::failed:
        hold(s, c);
        c.finished = true;
        break;
    }
    tau_last_ = c.tau;
    ++report_.ticks;
    const float us = std::chrono::duration<float, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (stage_ == Stage::explore && report_.explore_tick_us.size() < report_.explore_tick_us.capacity()) report_.explore_tick_us.push_back(us);
    if (report_.ticks % static_cast<std::uint64_t>(opt_.log_every) == 0 && report_.ticks_log.size() < report_.ticks_log.capacity()) {
      TickSample<Scalar> t;
      t.time = s.time;
      t.stage = stage_;
      t.force = force_;
      t.desired_force = line_.gains().desired_wrench(5);
      const Vector6& e = line_.last_line_error();
      t.angle_error = e.template head<3>().norm();
      t.line_distance = e.template tail<3>().norm();
      t.compute_us = us;
      report_.ticks_log.push_back(t);
    }
  }

  [[nodiscard]] Stage stage() const noexcept { return stage_; }
  [[nodiscard]] const CleaningReport<Scalar>& report() const noexcept { return report_; }
  [[nodiscard]] const Options& options() const noexcept { return opt_; }
  /// The pre-processed model and the explorer (null before the first capture).
  [[nodiscard]] const SurfaceModel<Scalar>* model() const noexcept { return model_.get(); }
  [[nodiscard]] const ExplorerType* explorer() const noexcept { return explorer_.get(); }
  [[nodiscard]] const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& target() const noexcept { return target_; }
  [[nodiscard]] const Line& target_line() const noexcept { return line_now_; }
  [[nodiscard]] const control::LineImpedanceController<Scalar, Dof>& line_controller() const noexcept { return line_; }
  /// The object's pose for the explorer (world_T_object; identity: the frame of the first
  /// capture). A tracker (registration, a motion-capture system) calls this when the object
  /// moves rigidly; nothing is recomputed (§VI-A: rigid motions keep L, M and Φ).
  /// A pose with a non-finite entry is refused (returns false; the previous pose stays).
  bool set_object_pose(const Isometry& world_T_object) noexcept {
    if (!world_T_object.matrix().allFinite()) return false;
    object_pose_ = world_T_object;
    if (explorer_) explorer_->set_object_pose(world_T_object);
    return true;
  }
  [[nodiscard]] const Isometry& object_pose() const noexcept { return object_pose_; }

};

}  // namespace tec::pipeline
