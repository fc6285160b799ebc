#pragma once
/// \file
/// CleaningTask's explore: the force ramp, the line's velocity, turn-rate, spin and friction
/// feed-forwards, one exploration step every explore_period_ticks (line normal, tilt cap, turn
/// limit, table guard, wipe prediction), contact loss, and the re-measurement points.
///
/// A layer of CleaningTask (context.hpp describes the layers and their interface).

#include <tec/pipeline/cleaning/context.hpp>

namespace tec::pipeline::cleaning {

template <class Base>
class ExploreStage : public Base {
 protected:
  using Base::Base;
  static constexpr int Dof = Base::dof;
  using typename Base::Scalar, typename Base::Line, typename Base::Motor, typename Base::Vector6;
  using Base::apply_prediction, Base::below_since_, Base::chain_, Base::data_, Base::enter, Base::event,
        Base::explorer_, Base::fail, Base::force_, Base::in_place_, Base::lift_line_, Base::lift_origin_,
        Base::limit_tilt, Base::line_, Base::line_angular_velocity_, Base::line_from_, Base::line_now_,
        Base::line_step, Base::line_velocity_, Base::model_, Base::model_centroid_, Base::next_nb_, Base::now_,
        Base::object_pose_, Base::opt_, Base::ramp_from_, Base::ramp_start_, Base::remeasure_points_,
        Base::remeasure_start_, Base::report_, Base::resume_line_, Base::spin_reference_, Base::stage_origin_,
        Base::start_line_stage, Base::start_progress, Base::start_time_, Base::steps_since_measure_, Base::target_,
        Base::ticks_since_step_, Base::wipe_max_points, Base::wipe_nb_, Base::wiped_, Base::xi_;

  // ---- line stages ----
  Line interpolated_line() const noexcept {
    const Scalar sfrac = std::min(Scalar(1), Scalar(ticks_since_step_) / Scalar(opt_.explore_period_ticks));
    return Motor::exp(cga::Twist<Scalar>(xi_.mv() * sfrac)).apply(line_from_);
  }
  void tick_explore(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    // Force ramp from the first contact force to W_d.
    const Scalar ramp = std::min(Scalar(1), Scalar(now_ - ramp_start_) / std::max(Scalar(1e-6), opt_.force_ramp_time));
    Vector6 wd = Vector6::Zero();
    wd(5) = ramp_from_ + (opt_.desired_force - ramp_from_) * ramp;
    line_.set_desired_wrench(wd);
    if (ticks_since_step_ >= opt_.explore_period_ticks) exploration_step();
    ++ticks_since_step_;
    line_now_ = interpolated_line();
    // D_V damps the tool's absolute twist (Eq. 46), which would make the tool lag a moving
    // line by D v / K; feeding the line's velocity forward through the same damping turns it
    // into damping of the velocity error (lateral axes only: z belongs to the force loop).
    if (opt_.velocity_feedforward) {
      const Vector3<Scalar> v_tool = line_.data().world_M_tool.rotation_matrix().transpose() * line_velocity_;
      Vector6 ff = Vector6::Zero();
      ff(3) = line_.gains().damping(3) * v_tool.x();
      ff(4) = line_.gains().damping(4) * v_tool.y();
      // Coulomb friction μ̂ f_n against the motion, fed forward along it.
      const Scalar speed = std::hypot(v_tool.x(), v_tool.y());
      if (opt_.friction_compensation > Scalar(0) && speed > Scalar(1e-4)) {
        const Scalar push = opt_.friction_compensation * std::max(Scalar(0), force_);
        ff(3) += push * v_tool.x() / speed;
        ff(4) += push * v_tool.y() / speed;
      }
      line_.set_feedforward_wrench(ff);
    }
    if (opt_.angular_feedforward) {
      // The same for the line's rotation: on a curved surface the normal turns at v / R
      // (0.37 rad/s at 3 cm/s in the 82 mm bowl), and D_ω ω / K_ω alone would hold the tool
      // axis 0.33 s behind the normal (7° there). Lateral axes only: about the tool axis the
      // line law has no stiffness.
      const Vector3<Scalar> w_tool = line_.data().world_M_tool.rotation_matrix().transpose() * line_angular_velocity_;
      Vector6 ff = line_.feedforward_wrench();
      ff(0) = line_.gains().damping(0) * w_tool.x();
      ff(1) = line_.gains().damping(1) * w_tool.y();
      line_.set_feedforward_wrench(ff);
    }
    if (opt_.spin_stiffness > Scalar(0)) {
      // Spin error about the tool axis: the reference x projected into the tool's xy plane.
      const auto r = line_.data().world_M_tool.rotation_matrix();
      const Vector3<Scalar> xr = r.transpose() * spin_reference_;
      Vector6 ff = line_.feedforward_wrench();
      ff(2) = opt_.spin_stiffness * std::atan2(xr.y(), xr.x());
      line_.set_feedforward_wrench(ff);
    }
    const auto st = line_step(s, c);
    if (st.safe_stop) return fail(std::string("explore: safe stop (") + control::to_string(st.fault) + ")");
    // Contact lost?
    if (st.wrench_issue == control::WrenchIssue::none && force_ < opt_.contact_lost_threshold) {
      if (below_since_ < 0) below_since_ = now_;
      if (now_ - below_since_ >= double(opt_.contact_lost_time)) {
        ++report_.contact_losses;
        below_since_ = -1;
        // Far off its line the line law's pull would fling the tool at the line, not along it
        // (down the outside of a bowl's rim onto the table): lift off and come back from the
        // hover over the agent instead.
        if (const Scalar off = line_.last_line_error().template tail<3>().norm();
            opt_.loss_lift_distance > Scalar(0) && off > opt_.loss_lift_distance) {
          ++report_.loss_lifts;
          event("contact_lost", double(off));  // the value: m off the line (0 for a loss approached again)
          steps_since_measure_ = 0;
          in_place_ = false;
          remeasure_start_ = -1;
          resume_line_ = line_now_;
          start_line_stage(s, c, Stage::retract);
          lift_origin_ = stage_origin_;
          lift_line_ = line_now_;
          return;
        }
        // Approach again along the current line.
        robot::update_kinematics(chain_, data_, s.q);
        line_.set_force_loop(false);
        Vector6 ff = Vector6::Zero();
        ff(5) = line_.gains().damping(5) * opt_.approach_speed;
        line_.set_feedforward_wrench(ff);
        line_.set_desired_wrench(Vector6::Zero());
        stage_origin_ = data_.world_M_tool.translation();
        line_from_ = line_now_;
        xi_ = cga::Twist<Scalar>();
        start_progress(opt_.approach_speed);
        enter(Stage::approach, "contact_lost");
        return;
      }
    } else {
      below_since_ = -1;
    }
    const bool remeasure = opt_.remeasure_steps > 0 && steps_since_measure_ >= opt_.remeasure_steps;
    const bool out_of_time = now_ - start_time_ >= opt_.time_limit;
    if (remeasure && !out_of_time && predict_only()) {
      // A re-measurement from the contact path alone: the arm goes on where it is.
      steps_since_measure_ = 0;
      ++remeasure_points_;
      apply_prediction();
      report_.target_points = (target_.array() > Scalar(0)).count();
      report_.target_history.emplace_back(now_, report_.target_points);
      ++report_.predicted_updates;
      event("predicted", double(report_.target_points));
      if (report_.target_points > 0) explorer_->set_target(target_, true, false);
      return;
    }
    if (remeasure || out_of_time) {
      if (remeasure) ++remeasure_points_;
      steps_since_measure_ = 0;
      in_place_ = remeasure && !out_of_time && opt_.remeasure_at == RemeasureAt::in_place;
      remeasure_start_ = remeasure && !out_of_time ? now_ : -1;
      resume_line_ = line_now_;
      start_line_stage(s, c, Stage::retract);
      lift_origin_ = stage_origin_;
      lift_line_ = line_now_;  // in place: the tool's own axis through where it is
    }
  }
  // This re-measurement point takes no picture: the prediction is on, it is not the n-th, and
  // the prediction does not say clean (that is always checked with a picture).
  bool predict_only() const noexcept {
    if (!(opt_.predict_wipe_radius > Scalar(0)) || opt_.pictures_every <= 1 || (remeasure_points_ + 1) % opt_.pictures_every == 0) return false;
    Index left = 0;
    for (Index i = 0; i < target_.size(); ++i) left += target_(i) > Scalar(0) && !wiped_[static_cast<std::size_t>(i)] ? 1 : 0;
    return left > Index(std::floor(opt_.clean_fraction * Scalar(report_.initial_target_points)));
  }
  void exploration_step() noexcept {
    const auto t0 = std::chrono::steady_clock::now();
    const Vector3<Scalar> tool = line_.data().world_M_tool.translation();
    // Re-seed the agent where the robot is when the robot has fallen behind (stuck on
    // friction, pushed off): the coverage then follows the sponge, not a runaway agent.
    const Scalar lag = line_.last_line_error().template tail<3>().norm();
    // (A non-finite tool position is refused by the explorer: the agent stays.)
    if (opt_.follow_robot && lag > opt_.follow_distance && explorer_->set_agent_position_world(0, tool)) ++report_.reseeds;
    const Vector3<Scalar> agent_before = object_pose_ * explorer_->agent_position(0);
    explorer_->step();
    const float us = std::chrono::duration<float, std::micro>(std::chrono::steady_clock::now() - t0).count();
    const auto& out = explorer_->output(0);
    line_from_ = line_now_;
    // The kd-tree queries below throw on a non-finite point: an agent state that overflowed
    // (restarted by the explorer's next step) gives no line update this period.
    if (out.ok && explorer_->agent_position(0).allFinite()) {
      // The step's outputs (x'_a, L_a⊥) are at the position it started from (where the robot
      // is); the robot must go where the agent went: the normal line through the agent's new
      // position (it moved ≤ v_max in the tangent plane, so the normal there is the same).
      Vector3<Scalar> after = object_pose_ * explorer_->agent_position(0);
      Vector3<Scalar> n_next = out.normal_world;
      if (opt_.normal_at_new_position && opt_.line_normal_radius == Scalar(0)) {
        // On a curved surface the normal where the agent went differs from the one where it
        // started by step / R (bowl: 2 mm / 82 mm = 1.4°, always behind): fit it there too.
        const Vector3<Scalar> a = explorer_->agent_position(0);
        model_->tree().knn(a, opt_.explorer.n_fit, next_nb_);
        const auto f = tangent_frame(model_->cloud().positions, next_nb_.indices, a, Vector3<Scalar>(object_pose_.linear().transpose() * out.normal_world));
        const Vector3<Scalar> nw = object_pose_.linear() * f.normal;
        if (f.ok && nw.allFinite() && nw.dot(out.normal_world) > Scalar(0.9)) n_next = nw;
      }
      if (opt_.line_normal_radius > Scalar(0)) {
        const Vector3<Scalar> a = explorer_->agent_position(0);
        // Oriented by the last target line (continuity), not by the step's fit: on a noisy
        // cloud the 20-point fit can point more than 90° off, which flipped the smoothed normal
        // (a 180° "turn" that max_normal_turn then refused step after step, the line frozen
        // while the agent went round the lying cup: 104 of 140 steps, 7° off, then a safe stop).
        const Vector3<Scalar> last = line_from_.direction();
        const Vector3<Scalar> hint = last.allFinite() && last.norm() > Scalar(0.5) ? Vector3<Scalar>(last.normalized()) : out.normal_world;
        const auto sn = smoothed_normal(model_->tree(), model_->cloud().normals, a, opt_.line_normal_radius, opt_.line_normal_max_points,
                                        next_nb_, Vector3<Scalar>(object_pose_.linear().transpose() * hint), opt_.line_normal_first_order);
        if (sn.ok) n_next = object_pose_.linear() * sn.normal;
      }
      if (opt_.max_line_tilt > Scalar(0)) n_next = limit_tilt(n_next, opt_.max_line_tilt);
      if (opt_.max_normal_turn > Scalar(0)) {
        const Vector3<Scalar> d = line_from_.direction().normalized();
        if (std::acos(std::clamp(n_next.normalized().dot(d), Scalar(-1), Scalar(1))) > opt_.max_normal_turn) {
          n_next = d;  // an outlier of the fit: keep the direction, move the position
          ++report_.normal_turns_rejected;
        }
      }
      // The pad kept off the table: the agent can drive past the model's lower edge (no leash),
      // and the robot must not follow it there (the upright cup: 5-6 mm past the edge, the pad
      // on the table at 44-48 N).
      // Off the model's edge the agent's normal is an extrapolation (a 10° turn in 70 ms
      // whipped the near-singular wrist past its speed limit): the raised line keeps the last
      // line's direction, as for a normal turn not followed.
      if (const Vector3<Scalar> raised = off_table(after, n_next); raised != after) {
        // (Oriented as the normal: the approach's line may point into the surface, and a
        // flipped line would make every later fit a 180° turn, refused for good.)
        const Vector3<Scalar> last = line_from_.direction();
        if (last.allFinite() && last.norm() > Scalar(0.5)) n_next = last.dot(n_next) < Scalar(0) ? Vector3<Scalar>(-last.normalized()) : Vector3<Scalar>(last.normalized());
      }
      const Vector3<Scalar> before = off_table(agent_before, n_next);
      after = off_table(after, n_next);
      const Line next(after, n_next);
      xi_ = cga::log(cga::motor_between_lines(line_from_, next));
      if (!xi_.vector6().allFinite()) xi_ = cga::Twist<Scalar>();
      // The line's lateral velocity over the coming period (for the damping feed-forward).
      Vector3<Scalar> v = (after - before) / (Scalar(opt_.explore_period_ticks) * Scalar(0.001));
      v -= v.dot(n_next) * n_next;
      line_velocity_ = v.allFinite() ? v : Vector3<Scalar>::Zero();
      // ξ's rotation part (world) is the turn of the line over the coming period.
      const Scalar period = Scalar(opt_.explore_period_ticks) * Scalar(0.001);
      const Vector3<Scalar> w = xi_.vector6().template head<3>() / period;
      const Scalar beta = period / (period + std::max(Scalar(0), opt_.angular_feedforward_time));
      if (w.allFinite()) line_angular_velocity_ += beta * (w - line_angular_velocity_);
    } else {
      line_velocity_.setZero();
    }
    if (opt_.predict_wipe_radius > Scalar(0) && force_ >= opt_.contact_threshold && tool.allFinite()) {
      model_->tree().radius(Vector3<Scalar>(object_pose_.inverse() * tool), opt_.predict_wipe_radius, wipe_max_points, wipe_nb_);
      for (const Index i : wipe_nb_.indices) wiped_[static_cast<std::size_t>(i)] = 1;
    }
    ticks_since_step_ = 0;
    ++steps_since_measure_;
    ++report_.exploration_steps;
    if (report_.steps_log.size() < report_.steps_log.capacity()) {
      StepSample<Scalar> st;
      st.time = now_;
      st.agent = out.position_world;
      st.tool = tool;
      st.metric = explorer_->metric();
      st.step_us = us;
      report_.steps_log.push_back(st);
    }
  }
  // A line point x with normal n, raised (world +z) until the pad touching there keeps
  // pad_margin · sin(tilt) above the table (the table moving with the object's pose, as the
  // re-measurement's crop does); AcquisitionOptions::pad_radius's rule.
  Vector3<Scalar> off_table(Vector3<Scalar> x, const Vector3<Scalar>& n) const noexcept {
    const Scalar r = opt_.pad_radius;
    if (!(r > Scalar(0)) || !(n.norm() > Scalar(1e-9))) return x;
    const Scalar nz = std::clamp(n.normalized().z(), Scalar(-1), Scalar(1));
    const Scalar table = opt_.acquisition.table_height + (object_pose_ * model_centroid_ - model_centroid_).z();
    const Scalar low = x.z() + r * (nz - Scalar(1)) - opt_.pad_margin * std::sqrt(Scalar(1) - nz * nz);
    if (low < table) x.z() += table - low;
    return x;
  }
};

}  // namespace tec::pipeline::cleaning
