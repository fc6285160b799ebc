#pragma once
/// \file
/// CleaningTask's capture: the picture, the first model (L, M, Φ, the explorer) or a re-
/// measurement (prediction, registration, dirt matched), the clean/time test, then the hover pose
/// (IK) or the in-place descent.
///
/// Needs below it: ApproachStage (start_descent).
///
/// A layer of CleaningTask (context.hpp describes the layers and their interface).

#include <tec/pipeline/cleaning/context.hpp>

namespace tec::pipeline::cleaning {

template <class Base>
class CaptureStage : public Base {
 protected:
  using Base::Base;
  static constexpr int Dof = Base::dof;
  using typename Base::Scalar, typename Base::Isometry, typename Base::Line, typename Base::Motor,
        typename Base::ExplorerType;
  using Base::apply_prediction, Base::camera_, Base::capture_started_, Base::chain_, Base::clamp_to_limits,
        Base::data_, Base::enter, Base::event, Base::explorer_, Base::fail, Base::frame_, Base::frame_pose_,
        Base::hold, Base::holding_, Base::in_place_, Base::joint_, Base::limit_tilt, Base::line_from_,
        Base::line_now_, Base::model_, Base::model_centroid_, Base::next_nb_, Base::now_, Base::object_pose_,
        Base::opt_, Base::process_error_, Base::processed_, Base::report_, Base::resume_line_, Base::rule_,
        Base::spin_reference_, Base::start_descent, Base::start_time_, Base::tare_apply, Base::target_,
        Base::wipe_max_points, Base::wipe_nb_, Base::wiped_, Base::worker_, Base::xi_;

  // ---- capture: first acquisition or re-measurement ----
  void tick_capture(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    hold(s, c);
    if (!capture_started_) {
      capture_started_ = true;
      processed_ = false;
      tare_apply();
      if (!camera_->capture(frame_, frame_pose_)) return fail("capture: the camera returned no frame");
      ++report_.measurements;
      event("frame", double(frame_.size()));
      if (opt_.preprocessing == Preprocessing::background) {
        worker_ = std::thread([this] { process_frame(); processed_.store(true, std::memory_order_release); });
        return;
      }
      process_frame();
      processed_.store(true, std::memory_order_release);
    }
    if (!processed_.load(std::memory_order_acquire)) return;
    if (worker_.joinable()) worker_.join();
    if (!process_error_.empty()) return fail(process_error_);
    report_.target_history.emplace_back(now_, report_.target_points);
    const bool clean = report_.target_points <= Index(std::floor(opt_.clean_fraction * Scalar(report_.initial_target_points)));
    if (clean || now_ - start_time_ >= opt_.time_limit) {
      report_.outcome = clean ? Outcome::clean : Outcome::time_limit;
      report_.message = std::string(clean ? "clean: " : "time limit: ") + std::to_string(report_.target_points) + " of " +
                        std::to_string(report_.initial_target_points) + " target points left";
      enter(Stage::done, clean ? "clean" : "time_limit");
      return;
    }
    if (in_place_) return start_descent(s, c);
    plan_hover(s, c);
  }
  // Runs in the tick (synchronous) or on the worker (background): touches no robot state.
  void process_frame() {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      if (!model_) {
        AcquiredSurface<Scalar> surface = acquire_surface(frame_, frame_pose_, opt_.acquisition, rule_);
        report_.acquisition_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        target_ = surface.target;
        report_.initial_target_points = report_.target_points = surface.target_points;
        // The explorer's domain (with a tilt cap), and with domain_diffusion the heat's too.
        std::vector<std::uint8_t> domain;
        if (domain_on()) domain = servable_points(KdTree<Scalar>(surface.cloud), surface.cloud);
        model_ = std::make_unique<SurfaceModel<Scalar>>(std::move(surface.cloud), opt_.model,
                                                        opt_.domain_diffusion ? std::span<const std::uint8_t>(domain) : std::span<const std::uint8_t>{});
        model_centroid_ = model_->cloud().positions.rowwise().mean();
        report_.laplacian_seconds = model_->laplacian_seconds();
        report_.eigen_seconds = model_->eigen_seconds();
        report_.model_points = model_->cloud().size();
        make_explorer(domain);
      } else {
        apply_prediction();
        if (opt_.register_view) register_frame();
        const TargetUpdate<Scalar> u = remeasure_target(model_->tree(), target_, object_pose_, frame_, frame_pose_, following_crop(), rule_);
        if (u.camera_points == 0) event("empty_view", 0);  // nothing seen: every point keeps its value
        std::fill(wiped_.begin(), wiped_.end(), std::uint8_t(0));  // the picture is the new truth
        target_ = u.target;
        report_.target_points = u.target_points;
        if (u.target_points > 0) explorer_->set_target(target_, true, false);
      }
      process_error_.clear();
    } catch (const std::exception& e) {
      process_error_ = std::string("capture/pre-processing: ") + e.what();
    }
  }
  // The crop of a re-measurement follows the object: the workspace box and the table plane
  // move with the model's centroid since the first picture (an object a tracker or the
  // registration saw sink by 10 mm took the plate's 4 mm top below the configured table
  // plane, and every later picture saw nothing of it).
  AcquisitionOptions<Scalar> following_crop() const {
    AcquisitionOptions<Scalar> a = opt_.acquisition;
    const Vector3<Scalar> c = model_->cloud().positions.rowwise().mean();
    const Vector3<Scalar> d = object_pose_ * c - c;
    if (!d.allFinite()) return a;
    a.workspace.translate(d);
    a.table_height += d.z();
    return a;
  }
  // register_view: the object found again in the new view (see the option's docs).
  void register_frame() {
    const auto reg = register_view(model_->tree(), model_->cloud().normals, object_pose_, frame_, frame_pose_, following_crop(), opt_.registration);
    ++report_.registrations;
    RegistrationRecord rec;
    rec.time = now_, rec.pairs = long(reg.pairs), rec.rms_start = double(reg.rms_start), rec.rms_end = double(reg.rms_end),
    rec.rms = double(reg.rms), rec.normal_rms = double(reg.normal_rms), rec.normal_max = double(reg.normal_max),
    rec.shift = double(reg.shift), rec.turn = double(reg.turn), rec.condition = double(reg.condition),
    rec.weak_share = double(reg.weak_share), rec.ok = reg.ok;
    const bool fits = reg.ok && reg.rms <= opt_.register_max_rms;
    rec.applied = registration_is_move(reg, opt_.register_max_rms, opt_.register_min_normal, opt_.register_min_gain);
    report_.registration_log.push_back(rec);
    if (!fits) {
      event("registration_refused", double(reg.rms));
      return;
    }
    if (!rec.applied) return;
    const Isometry correction = reg.world_T_object * object_pose_.inverse();  // world frame
    const Vector3<Scalar> c = object_pose_ * Vector3<Scalar>(model_->cloud().positions.rowwise().mean());
    const Scalar shift = (correction * c - c).norm();  // of the whole model's centroid
    object_pose_ = reg.world_T_object;
    explorer_->set_object_pose(object_pose_);
    resume_line_ = Motor::from_isometry(correction).apply(resume_line_);
    ++report_.registrations_applied;
    report_.registered_shift += double(shift);
    event("registered", double(shift));
  }
  bool domain_on() const noexcept { return opt_.max_line_tilt > Scalar(0) && opt_.domain_tilt_margin >= Scalar(0); }
  void make_explorer(const std::vector<std::uint8_t>& domain) {
    ExplorerOptions<Scalar> eo = opt_.explorer;
    const Scalar period = Scalar(opt_.explore_period_ticks) * Scalar(0.001);
    eo.limits.dt = Scalar(1);
    eo.limits.v_max = opt_.agent_speed * period;
    eo.limits.a_max = opt_.agent_acceleration * period * period;
    // Start where the dirt is: the target point nearest to the target's centroid.
    const auto& P = model_->cloud().positions;
    Vector3<Scalar> centroid = Vector3<Scalar>::Zero();
    Scalar w = 0;
    for (Index i = 0; i < P.cols(); ++i) {
      centroid += target_(i) * P.col(i);
      w += target_(i);
    }
    centroid /= w;
    Index best = 0;
    Scalar best_d = std::numeric_limits<Scalar>::infinity();
    for (Index i = 0; i < P.cols(); ++i)
      if (target_(i) > Scalar(0) && (P.col(i) - centroid).squaredNorm() < best_d) {
        best_d = (P.col(i) - centroid).squaredNorm();
        best = i;
      }
    const std::vector<Vector3<Scalar>> starts{Vector3<Scalar>(P.col(best))};
    explorer_ = std::make_unique<ExplorerType>(model_->tree(), model_->heat(), target_, detail::shaped_footprint(opt_.footprint, opt_.agent_radius), eo,
                                               std::span<const Vector3<Scalar>>(starts), &model_->cloud().normals);
    explorer_->set_object_pose(object_pose_);
    next_nb_.reserve(std::max(opt_.explorer.n_fit, opt_.line_normal_max_points));
    if (domain_on()) explorer_->set_domain(domain, opt_.domain_leash);
    if (opt_.predict_wipe_radius > Scalar(0)) {
      wiped_.assign(static_cast<std::size_t>(model_->cloud().size()), std::uint8_t(0));
      wipe_nb_.reserve(wipe_max_points);
    }
  }
  // The explorer's domain: the points whose (smoothed) normal the capped line can follow
  // within domain_tilt_margin (CleaningOptions::domain_tilt_margin). `tree` is over `cloud`.
  std::vector<std::uint8_t> servable_points(const KdTree<Scalar>& tree, const PointCloud<Scalar>& cloud) const {
    std::vector<std::uint8_t> allowed(static_cast<std::size_t>(cloud.size()), std::uint8_t(0));
    const Scalar cos_max = std::cos(std::min(Scalar(std::numbers::pi), opt_.max_line_tilt + opt_.domain_tilt_margin));
    Neighbors<Scalar> nb;
    nb.reserve(opt_.line_normal_max_points);
    for (Index i = 0; i < cloud.size(); ++i) {
      Vector3<Scalar> n = cloud.normals.col(i);
      if (opt_.line_normal_radius > Scalar(0)) {
        const auto sn = smoothed_normal(tree, cloud.normals, Vector3<Scalar>(cloud.positions.col(i)), opt_.line_normal_radius,
                                        opt_.line_normal_max_points, nb, n, opt_.line_normal_first_order);
        if (sn.ok) n = sn.normal;
      }
      const Vector3<Scalar> nw = (object_pose_.linear() * n).normalized();
      allowed[static_cast<std::size_t>(i)] = nw.allFinite() && nw.z() >= cos_max ? 1 : 0;
    }
    return allowed;
  }
  // Hover above the agent, tool +z into the surface, keeping the tool's x axis as it is.
  void plan_hover(const hw::RobotState<Scalar, Dof>& s, const hw::TorqueCommand<Scalar, Dof>& c) {
    const auto& out = explorer_->output(0);
    Vector3<Scalar> x0 = out.ok ? out.position_world : Vector3<Scalar>(object_pose_ * explorer_->agent_position(0));
    Vector3<Scalar> n = out.ok ? out.normal_world : Vector3<Scalar>::UnitZ();
    if (!out.ok) {
      // Before the first step there is no fit yet: use the nearest model point's normal.
      Neighbors<Scalar> nb;
      model_->tree().knn(object_pose_.inverse() * x0, 1, nb);
      n = object_pose_.linear() * Vector3<Scalar>(model_->cloud().normals.col(nb.indices[0]));
      x0 = object_pose_ * Vector3<Scalar>(model_->cloud().positions.col(nb.indices[0]));
    }
    if (opt_.line_normal_radius > Scalar(0)) {
      const auto sn = smoothed_normal(model_->tree(), model_->cloud().normals, Vector3<Scalar>(object_pose_.inverse() * x0), opt_.line_normal_radius,
                                      opt_.line_normal_max_points, next_nb_, Vector3<Scalar>(object_pose_.linear().transpose() * n), opt_.line_normal_first_order);
      if (sn.ok) n = object_pose_.linear() * sn.normal;
    }
    if (opt_.max_line_tilt > Scalar(0)) n = limit_tilt(n, opt_.max_line_tilt);
    robot::update_kinematics(chain_, data_, s.q);
    const Vector3<Scalar> z = -n.normalized();
    Vector3<Scalar> x = data_.world_M_tool.apply_direction(Vector3<Scalar>::UnitX());
    x = (x - x.dot(z) * z);
    if (x.norm() < Scalar(1e-6)) x = z.unitOrthogonal();
    x.normalize();
    Eigen::Matrix<Scalar, 3, 3> r;
    r.col(0) = x;
    r.col(1) = z.cross(x);
    r.col(2) = z;
    Isometry pose = Isometry::Identity();
    pose.linear() = r;
    pose.translation() = x0 + opt_.hover_height * n;
    auto ik = robot::inverse_kinematics(chain_, Motor::from_isometry(pose), clamp_to_limits(s.q));
    // The spin about the tool axis is free (the line law leaves it to damping): when the
    // arm's present spin has no solution, try others, 0, +1, −1, +2, … eighths of a turn from it
    // (as sim::check_reach does). The upright cup's side wall, seen 30° from straight down,
    // needs this: its picture pose's spin has none (IK error 0.12 m, 24 Dec 2026).
    for (int k = 1; k < 8 && !ik.converged; ++k) {
      const int step = (k + 1) / 2 * (k % 2 == 1 ? 1 : -1);
      const Vector3<Scalar> xs = Eigen::AngleAxis<Scalar>(Scalar(2 * std::numbers::pi * step / 8.0), z) * x;
      Isometry spun = pose;
      spun.linear().col(0) = xs;
      spun.linear().col(1) = z.cross(xs);
      const auto alt = robot::inverse_kinematics(chain_, Motor::from_isometry(spun), clamp_to_limits(s.q));
      if (alt.converged) {
        ik = alt;
        x = xs;
      }
    }
    if (!ik.converged)
      return fail("hover: no joint solution " + std::to_string(double(opt_.hover_height)) + " m above the start point (IK error " +
                  std::to_string(double(ik.linear_error)) + " m, " + std::to_string(double(ik.angular_error)) + " rad, 8 spins tried)");
    line_from_ = line_now_ = Line(x0, n);
    spin_reference_ = x;
    xi_ = cga::Twist<Scalar>();
    joint_.reset(c.tau);  // this tick's command: the rate limit continues from it
    joint_.start(clamp_to_limits(s.q), ik.q);
    holding_ = false;
    enter(Stage::move_to_hover);
  }
};

}  // namespace tec::pipeline::cleaning
