#pragma once
/// \file
/// The state CleaningTask's stages share, and the helpers they all use.
///
/// CleaningTask (cleaning.hpp) is this context with one layer per stage on top:
///
///     CleaningContext        the robot model, the two control laws, the sensor and camera,
///                            the surface model, the explorer, the target, the report, the
///                            stage; enter/event/fail, the wrench read and tare, the hold,
///                            the start of a line stage, the line law's tick
///     JointMoveStages        move_to_picture, move_to_hover (joint_moves.hpp)
///     ApproachStage          approach, and the in-place descent (approach.hpp)
///     CaptureStage           capture: first model or re-measurement, then the hover (capture.hpp)
///     ExploreStage           explore: force ramp, feed-forwards, exploration step (explore.hpp)
///     RetractStage           retract, and the in-place lift (retract.hpp)
///     CleaningTask           the tick: reads, safety checks, dispatch by stage, logs
///
/// Each layer is `template <class Base> class XStage : public Base`; its interface to the rest
/// is one `tick_x(state, command)` per stage it runs plus the functions that enter it
/// (`start_line_stage`, `plan_hover`, `start_descent`, `start_return`). The `using Base::...`
/// lines at the top of a layer list every piece of shared state and every function of another
/// layer that it touches. A stage leaves by `enter(next)` (or `fail`); the next tick dispatches
/// to the new stage.

#include <tec/cga/motor.hpp>
#include <tec/cga/motor_between_lines.hpp>
#include <tec/cga/primitives.hpp>
#include <tec/cloud/surface_normal.hpp>
#include <tec/cloud/target.hpp>
#include <tec/control/impedance.hpp>
#include <tec/control/joint_impedance.hpp>
#include <tec/ergodic/explorer.hpp>
#include <tec/ergodic/footprint.hpp>
#include <tec/hw/concepts.hpp>
#include <tec/pipeline/acquisition.hpp>
#include <tec/pipeline/cleaning/options.hpp>
#include <tec/pipeline/cleaning/report.hpp>
#include <tec/pipeline/surface_model.hpp>
#include <tec/robot/inverse_kinematics.hpp>
#include <tec/robot/serial_chain.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace tec::pipeline::cleaning {

/// The shared state of CleaningTask's stages (see the file's comment). Not for direct use.
template <int Dof, hw::WrenchSensor Sensor, hw::PointCloudCamera Camera, ColorRule Rule>
  requires std::same_as<typename Sensor::Scalar, typename Camera::Scalar>
class CleaningContext {
 public:
  static constexpr int dof = Dof;
  using Scalar = typename Sensor::Scalar;
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  using Options = CleaningOptions<Scalar, Dof>;
  using Chain = robot::SerialChain<Scalar, Dof>;
  using Isometry = Eigen::Transform<Scalar, 3, Eigen::Isometry>;
  using Line = cga::Line<Scalar>;
  using Motor = cga::Motor<Scalar>;
  using Vector6 = cga::Vector6<Scalar>;
  using ExplorerType = Explorer<Scalar, detail::ShapedFootprint<Scalar>>;

 protected:
  /// `chain` with the tool offset (flange → tool point); `sensor` and `camera` are referenced
  /// and must outlive the task. Throws InvalidArgument for a missing/invalid picture pose or
  /// bad timing options.
  CleaningContext(const Chain& chain, Sensor& sensor, Camera& camera, Options options, Rule rule = Rule{})
      : chain_(chain), data_(chain_), sensor_(&sensor), camera_(&camera), opt_(std::move(options)), rule_(rule),
        line_(chain_, with_outward_lines(opt_.line_gains), line_safety(chain_, opt_)), joint_(chain_, opt_.joint_gains) {
    const Index n = chain_.dof();
    if (opt_.picture_q.size() != n || !opt_.picture_q.allFinite())
      throw InvalidArgument("CleaningTask: picture_q needs " + std::to_string(n) + " finite joint values");
    if (opt_.explore_period_ticks < 1 || opt_.remeasure_steps < 0 || opt_.log_every < 1)
      throw InvalidArgument("CleaningTask: explore_period_ticks and log_every must be >= 1, remeasure_steps >= 0");
    if (!(opt_.desired_force > Scalar(0)) || !(opt_.approach_speed > Scalar(0)) || !(opt_.retract_speed > Scalar(0)) ||
        !(opt_.agent_speed > Scalar(0)) || !(opt_.agent_acceleration > Scalar(0)) || !(opt_.agent_radius > Scalar(0)))
      throw InvalidArgument("CleaningTask: forces, speeds and the agent radius must be > 0");
    if (!(opt_.progress_band >= Scalar(0)) || !(opt_.progress_stiffness >= Scalar(0)) || !(opt_.progress_max_push >= Scalar(0)) ||
        !std::isfinite(double(opt_.progress_band)) || !std::isfinite(double(opt_.progress_stiffness)) || !std::isfinite(double(opt_.progress_max_push)))
      throw InvalidArgument("CleaningTask: progress_band = " + std::to_string(double(opt_.progress_band)) + " m, progress_stiffness = " +
                            std::to_string(double(opt_.progress_stiffness)) + " N/m and progress_max_push = " +
                            std::to_string(double(opt_.progress_max_push)) + " N must be finite and >= 0");
    if (!(opt_.line_normal_radius >= Scalar(0)) || !std::isfinite(double(opt_.line_normal_radius)) || opt_.line_normal_max_points < 1)
      throw InvalidArgument("CleaningTask: line_normal_radius = " + std::to_string(double(opt_.line_normal_radius)) +
                            " must be finite and >= 0, line_normal_max_points = " + std::to_string(opt_.line_normal_max_points) + " >= 1");
    if (!(opt_.max_line_tilt >= Scalar(0)) || !(opt_.max_line_tilt <= Scalar(1.5707963267948966)))
      throw InvalidArgument("CleaningTask: max_line_tilt = " + std::to_string(double(opt_.max_line_tilt)) + " rad must be in [0, pi/2]");
    if (!std::isfinite(double(opt_.domain_tilt_margin)))
      throw InvalidArgument("CleaningTask: domain_tilt_margin = " + std::to_string(double(opt_.domain_tilt_margin)) + " rad must be finite (negative = off)");
    if (!(opt_.domain_leash > Scalar(0)) || !std::isfinite(double(opt_.domain_leash)))
      throw InvalidArgument("CleaningTask: domain_leash = " + std::to_string(double(opt_.domain_leash)) + " m must be positive and finite");
    const std::size_t cap =
        opt_.log_capacity ? opt_.log_capacity : static_cast<std::size_t>(opt_.time_limit * 1000.0 / opt_.log_every) + 1000;
    report_.ticks_log.reserve(cap);
    report_.steps_log.reserve(static_cast<std::size_t>(opt_.time_limit * 1000.0 / opt_.explore_period_ticks) + 100);
    report_.explore_tick_us.reserve(static_cast<std::size_t>(opt_.time_limit * 1000.0) + 1000);
    report_.events.reserve(4096);
    report_.target_history.reserve(1024);
    report_.remeasure_seconds.reserve(1024);
    if (!(opt_.predict_wipe_radius >= Scalar(0)) || !std::isfinite(double(opt_.predict_wipe_radius)) || opt_.pictures_every < 1)
      throw InvalidArgument("CleaningTask: predict_wipe_radius = " + std::to_string(double(opt_.predict_wipe_radius)) +
                            " m must be finite and >= 0, pictures_every = " + std::to_string(opt_.pictures_every) + " >= 1");
    if (!(opt_.view_lift > Scalar(0)) || !(opt_.lift_speed > Scalar(0)) || !(opt_.approach_margin >= Scalar(0)) ||
        !(opt_.approach_margin < opt_.view_lift) || !std::isfinite(double(opt_.view_lift)) || !std::isfinite(double(opt_.lift_speed)) ||
        !(opt_.lift_min_rise >= Scalar(0) && opt_.lift_min_rise < Scalar(1.5)) || !(opt_.pad_radius >= Scalar(0) && opt_.pad_radius < Scalar(1)) ||
        !(opt_.pad_margin >= Scalar(0) && opt_.pad_margin < Scalar(1)))
      throw InvalidArgument("CleaningTask: view_lift = " + std::to_string(double(opt_.view_lift)) + " m and lift_speed = " +
                            std::to_string(double(opt_.lift_speed)) + " m/s must be finite and > 0, approach_margin = " +
                            std::to_string(double(opt_.approach_margin)) + " m in [0, view_lift), lift_min_rise = " +
                            std::to_string(double(opt_.lift_min_rise)) + " rad in [0, 1.5), pad_radius and pad_margin in [0, 1) m");
    if (!(opt_.loss_lift_distance >= Scalar(0)) || !std::isfinite(double(opt_.loss_lift_distance)))
      throw InvalidArgument("CleaningTask: loss_lift_distance = " + std::to_string(double(opt_.loss_lift_distance)) + " m must be finite and >= 0");
    if (!(opt_.descent_contact_time >= 0) || !std::isfinite(opt_.descent_contact_time))
      throw InvalidArgument("CleaningTask: descent_contact_time = " + std::to_string(opt_.descent_contact_time) + " s must be finite and >= 0");
    if (opt_.tare_min_samples < 1 || !(opt_.tare_max_change > Scalar(0)))
      throw InvalidArgument("CleaningTask: tare_min_samples = " + std::to_string(opt_.tare_min_samples) + " must be >= 1 and tare_max_change = " +
                            std::to_string(double(opt_.tare_max_change)) + " N > 0");
    tau_last_ = Vector::Zero(n);
    zero_ = Vector::Zero(n);
  }
  CleaningContext(const CleaningContext&) = delete;
  CleaningContext& operator=(const CleaningContext&) = delete;
  ~CleaningContext() = default;

  // The line law's safety: the chain's limits, with the joint-limit zone of the options.
  static control::SafetyParams<Scalar, Dof> line_safety(const Chain& chain, const Options& o) {
    auto p = control::SafetyParams<Scalar, Dof>::from_limits(chain.limits());
    if (!(o.joint_limit_margin > Scalar(0)) || !(o.joint_limit_gain >= Scalar(0)) || !std::isfinite(double(o.joint_limit_margin)) ||
        !std::isfinite(double(o.joint_limit_gain)))
      throw InvalidArgument("CleaningTask: joint_limit_margin = " + std::to_string(double(o.joint_limit_margin)) +
                            " must be > 0 and joint_limit_gain = " + std::to_string(double(o.joint_limit_gain)) + " >= 0");
    p.limit_margin = o.joint_limit_margin;
    for (Index i = 0; i < p.limit_gain.size(); ++i)
      if (std::isfinite(double(p.tau_max(i)))) p.limit_gain(i) = o.joint_limit_gain * p.tau_max(i);
    return p;
  }
  static control::ImpedanceGains<Scalar, Dof> with_outward_lines(control::ImpedanceGains<Scalar, Dof> g) {
    g.target_orientation = control::LineTarget::outward_normal;
    g.desired_wrench.setZero();
    return g;
  }
  Vector clamp_to_limits(const Vector& q) const {
    Vector r = q;
    for (Index i = 0; i < r.size(); ++i) r(i) = std::clamp(r(i), chain_.limits().q_min(i), chain_.limits().q_max(i));
    return r;
  }
  void enter(Stage st, const char* what = "stage") noexcept {
    stage_ = st;
    stage_start_ = now_;
    event(what, 0);
  }
  void event(const char* what, double value) noexcept {
    if (report_.events.size() < report_.events.capacity()) report_.events.push_back(Event{now_, stage_, what, value});
  }
  void fail(std::string why) {
    report_.outcome = Outcome::failed;
    report_.message = std::move(why);
    enter(Stage::failed, "failed");
  }
  // A dropped sample leaves the last one in place: its age grows, and the controller's
  // staleness check (max_wrench_age) switches the force loop off only if the gap is long.
  void read_wrench(double time) noexcept {
    hw::WrenchSample<Scalar> w;
    fresh_sample_ = sensor_->read(w);
    if (fresh_sample_) last_sample_ = w;
    else ++report_.dropped_samples;
    wrench_ = control::measured_wrench(last_sample_, time);
    if (opt_.tare_in_air && last_sample_.frame == WrenchFrame::tool) wrench_.wrench -= report_.tare;
  }
  // tare_in_air: one tick of holding still in free air before a picture.
  void tare_accumulate() noexcept {
    if (!opt_.tare_in_air || !fresh_sample_ || !last_sample_.valid || last_sample_.frame != WrenchFrame::tool ||
        !last_sample_.wrench.allFinite())
      return;
    tare_sum_ += last_sample_.wrench;
    ++tare_count_;
  }
  void tare_reset() noexcept {
    tare_sum_.setZero();
    tare_count_ = 0;
  }
  // At the picture: the mean of the still samples becomes the tare (or is refused).
  void tare_apply() noexcept {
    if (!opt_.tare_in_air) return;
    if (tare_count_ >= opt_.tare_min_samples) {
      const Vector6 mean = tare_sum_ / Scalar(tare_count_);
      // The first tare is taken whatever it is (a static bias, an uncompensated tool weight).
      if (report_.tares == 0 || (mean.template tail<3>() - report_.tare.template tail<3>()).norm() <= opt_.tare_max_change) {
        report_.tare = mean;
        ++report_.tares;
        event("tare", double(mean(5)));
      } else {
        ++report_.tares_refused;
        event("tare_refused", double(mean(5)));
      }
    }
    tare_reset();
  }
  // ---- joint-space stages ----
  // With a non-finite q no hold starts (JointImpedanceController::hold throws on it): the
  // joint controller's step then latches non_finite_state and commands its safe stop, and
  // the hold starts at the first finite reading.
  void hold(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) noexcept {
    if (!holding_ && s.q.allFinite()) {
      joint_.reset(tau_last_);
      joint_.hold(clamp_to_limits(s.q));
      holding_ = true;
    }
    joint_.step(s.q, s.dq, Scalar(s.period), c.tau, s.tau_offset);
  }
  // progress_stiffness: the approach's reference distance moves from `from` at `speed` from now
  // on, measured from stage_origin_ along the tool axis as it is now (signed: a tool pushed back
  // out lags); speed 0: no reference.
  void start_progress(Scalar speed, Scalar from = Scalar(0)) noexcept {
    progress_speed_ = speed;
    progress_from_ = from;
    progress_since_ = now_;
    progress_started_ = false;
    progress_axis_ = data_.world_M_tool.apply_direction(Vector3<Scalar>::UnitZ());
  }
  Scalar progress_now() const noexcept { return (line_.data().world_M_tool.translation() - stage_origin_).dot(progress_axis_); }
  // The extra push (N, >= 0, along the tool axis) when the tool lags the reference by more than
  // progress_band.
  Scalar progress_push() noexcept {
    // (Not on the reference's first tick: the line law's kinematics may be from an earlier stage.)
    const bool started = progress_started_;
    progress_started_ = true;
    if (!(opt_.progress_stiffness > Scalar(0)) || !(progress_speed_ > Scalar(0)) || !started) return Scalar(0);
    const Scalar ref = progress_from_ + progress_speed_ * Scalar(now_ - progress_since_);
    const Scalar excess = ref - progress_now() - opt_.progress_band;
    if (!(excess > Scalar(0))) return Scalar(0);
    ++report_.progress_ticks;
    return std::min(opt_.progress_max_push, opt_.progress_stiffness * excess);
  }
  void start_line_stage(const hw::RobotState<Scalar, Dof>& s, const hw::TorqueCommand<Scalar, Dof>& c, Stage st) {
    robot::update_kinematics(chain_, data_, s.q);
    line_.reset(c.tau);
    line_.set_force_loop(false);
    Vector6 ff = Vector6::Zero();
    ff(5) = line_.gains().damping(5) * (st == Stage::retract ? -(in_place_ ? opt_.lift_speed : opt_.retract_speed) : opt_.approach_speed);
    line_.set_feedforward_wrench(ff);
    line_.set_desired_wrench(Vector6::Zero());
    stage_origin_ = data_.world_M_tool.translation();
    below_since_ = -1;
    holding_ = false;
    start_progress(st == Stage::approach ? opt_.approach_speed : Scalar(0));
    if (st == Stage::retract && (opt_.retract_turn_time <= Scalar(0) || in_place_)) {
      // Out along the tool axis (off the surface), then straight up with the orientation
      // held: the pad ends `retract_distance` above where it left, over a bowl's rim, and the
      // wrist does not move.
      const Vector3<Scalar> axis = -data_.world_M_tool.apply_direction(Vector3<Scalar>::UnitZ());
      line_from_ = line_now_ = Line(stage_origin_, axis);
      xi_ = cga::Twist<Scalar>();
      retract_rising_ = false;
    } else if (st == Stage::retract) {
      // Retract straight up (world +z), the tool turning vertical about its tip on the way:
      // a retract along a tilted tool axis inside a bowl leaves the pad below the rim, and the
      // joint move back to the picture pose would then drag it through the wall.
      // The turn to vertical is spread over `retract_turn_time` (the screw motion from the
      // tool's line to the vertical one, Eq. 36), or the wrist would whip round.
      const Vector3<Scalar> axis = -data_.world_M_tool.apply_direction(Vector3<Scalar>::UnitZ());
      line_from_ = line_now_ = Line(stage_origin_, axis);
      xi_ = cga::log(cga::motor_between_lines(line_from_, Line(stage_origin_, Vector3<Scalar>::UnitZ())));
      if (!xi_.vector6().allFinite()) xi_ = cga::Twist<Scalar>();
    }
    enter(st);
  }
  control::ControlStatus line_step(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) noexcept {
    const auto st = line_.step(s.q, s.dq, line_now_, wrench_, Scalar(s.period), c.tau, s.tau_offset);
    if (st.wrench_issue != control::WrenchIssue::none) ++report_.wrench_issue_ticks;
    else force_ = line_.last_measured_wrench()(5);
    return st;
  }
  Scalar travelled() const noexcept { return (line_.data().world_M_tool.translation() - stage_origin_).norm(); }
  void apply_prediction() noexcept {
    if (wiped_.size() != static_cast<std::size_t>(target_.size())) return;
    for (Index i = 0; i < target_.size(); ++i)
      if (wiped_[static_cast<std::size_t>(i)]) target_(i) = Scalar(0);
  }
  // n turned towards world +z until it is at most `limit` from it (unit result).
  static Vector3<Scalar> limit_tilt(const Vector3<Scalar>& n_in, Scalar limit) noexcept {
    const Vector3<Scalar> n = n_in.normalized();
    const Scalar tilt = std::acos(std::clamp(n.z(), Scalar(-1), Scalar(1)));
    if (tilt <= limit) return n;
    const Scalar h = std::hypot(n.x(), n.y());
    if (h < Scalar(1e-9)) return n;
    return Vector3<Scalar>(std::sin(limit) * n.x() / h, std::sin(limit) * n.y() / h, std::cos(limit));
  }

  Chain chain_;
  robot::ChainData<Scalar, Dof> data_;
  Sensor* sensor_;
  Camera* camera_;
  Options opt_;
  Rule rule_;
  control::LineImpedanceController<Scalar, Dof> line_;
  control::JointImpedanceController<Scalar, Dof> joint_;
  std::unique_ptr<SurfaceModel<Scalar>> model_;
  std::unique_ptr<ExplorerType> explorer_;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> target_;
  Isometry object_pose_ = Isometry::Identity();
  PointCloud<Scalar> frame_;
  Isometry frame_pose_ = Isometry::Identity();
  std::thread worker_;
  std::atomic<bool> processed_{false};
  std::string process_error_;
  bool capture_started_ = false;
  control::MeasuredWrench<Scalar> wrench_{};
  hw::WrenchSample<Scalar> last_sample_{};
  bool fresh_sample_ = false;                   ///< this tick's read delivered a sample
  Vector6 tare_sum_ = Vector6::Zero();          ///< tare_in_air: the still samples so far
  int tare_count_ = 0;
  Scalar force_{0};
  Stage stage_ = Stage::move_to_picture;
  bool first_tick_ = true, holding_ = false;
  double now_ = 0, start_time_ = 0, stage_start_ = 0, settled_since_ = -1, below_since_ = -1, ramp_start_ = 0;
  Scalar ramp_from_{0};
  Vector3<Scalar> stage_origin_ = Vector3<Scalar>::Zero(), rise_origin_ = Vector3<Scalar>::Zero();
  bool retract_rising_ = false, via_pending_ = false;
  bool in_place_ = false, descending_ = false;  ///< an in-place re-measurement is under way; its fast descent
  double remeasure_start_ = -1;                 ///< robot time the current re-measurement left the explore stage
  double descent_touch_since_ = -1;             ///< robot time f_z reached the contact threshold in the fast descent
  Line resume_line_;                            ///< the target line the explore stage left
  Vector3<Scalar> lift_origin_ = Vector3<Scalar>::Zero();  ///< world: the tool point where the in-place lift left
  Line lift_line_;                                         ///< the in-place lift's own line (the tool axis there)
  Vector3<Scalar> model_centroid_ = Vector3<Scalar>::Zero();  ///< of the model's points (world at the first picture)
  static constexpr Index wipe_max_points = 512;
  std::vector<std::uint8_t> wiped_;             ///< per model point: under the pad in contact since the last picture
  Neighbors<Scalar> wipe_nb_;
  Scalar lifted_{0};                            ///< m the last in-place lift went out
  Scalar progress_speed_{0}, progress_from_{0};  ///< progress_push's reference (m/s, m)
  Vector3<Scalar> progress_axis_ = Vector3<Scalar>::UnitZ();  ///< world: the tool axis when the reference started
  double progress_since_ = 0;                   ///< robot time the reference left progress_from_
  bool progress_started_ = false;               ///< progress_push has run since start_progress
  int remeasure_points_ = 0;                    ///< re-measurement points reached (pictures or predictions)
  Neighbors<Scalar> next_nb_;
  double rise_start_ = 0;
  Line line_from_, line_now_;
  cga::Twist<Scalar> xi_{};
  Vector3<Scalar> line_velocity_ = Vector3<Scalar>::Zero();
  Vector3<Scalar> line_angular_velocity_ = Vector3<Scalar>::Zero();
  Vector3<Scalar> spin_reference_ = Vector3<Scalar>::UnitX();  ///< world: the tool x axis at the hover pose
  int ticks_since_step_ = 0, steps_since_measure_ = 0;
  Vector tau_last_, zero_;
  CleaningReport<Scalar> report_;
};

}  // namespace tec::pipeline::cleaning
