#pragma once
/// \file
/// CleaningTask's approach: along the normal line until contact, and the in-place descent back
/// down the line the explore stage left (fast, then at approach_speed for the last
/// approach_margin).
///
/// A layer of CleaningTask (context.hpp describes the layers and their interface).

#include <tec/pipeline/cleaning/context.hpp>

namespace tec::pipeline::cleaning {

template <class Base>
class ApproachStage : public Base {
 protected:
  using Base::Base;
  static constexpr int Dof = Base::dof;
  using typename Base::Scalar, typename Base::Line, typename Base::Vector6;
  using Base::descending_, Base::descent_touch_since_, Base::enter, Base::fail, Base::force_, Base::in_place_,
        Base::lift_origin_, Base::lifted_, Base::line_, Base::line_angular_velocity_, Base::line_from_,
        Base::line_now_, Base::line_step, Base::line_velocity_, Base::now_, Base::opt_, Base::progress_now, Base::progress_push, Base::ramp_from_,
        Base::ramp_start_, Base::remeasure_start_, Base::report_, Base::resume_line_, Base::stage_start_,
        Base::start_line_stage, Base::start_progress, Base::ticks_since_step_, Base::travelled, Base::xi_;

  void tick_approach(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    if (in_place_) line_now_ = rising_line(resume_line_);  // the in-place descent: down the lift's path
    {
      Vector6 ff = Vector6::Zero();
      ff(5) = line_.gains().damping(5) * (descending_ ? opt_.lift_speed : opt_.approach_speed) + progress_push();
      line_.set_feedforward_wrench(ff);
    }
    const auto st = line_step(s, c);
    if (st.safe_stop) return fail(std::string("approach: safe stop (") + control::to_string(st.fault) + ")");
    if (descending_ && travelled() >= lifted_ - opt_.approach_margin) {
      descending_ = false;  // near the surface it left: the ordinary approach speed
      Vector6 ff = Vector6::Zero();
      ff(5) = line_.gains().damping(5) * opt_.approach_speed;
      line_.set_feedforward_wrench(ff);
      start_progress(opt_.approach_speed, progress_now());
    }
    const bool touching = st.wrench_issue == control::WrenchIssue::none && force_ >= opt_.contact_threshold;
    if (!touching || !descending_) descent_touch_since_ = -1;
    else if (descent_touch_since_ < 0) descent_touch_since_ = now_;
    if (touching && (!descending_ || now_ - descent_touch_since_ >= opt_.descent_contact_time)) {
      ++report_.contacts;
      descent_touch_since_ = -1;
      if (remeasure_start_ >= 0 && report_.remeasure_seconds.size() < report_.remeasure_seconds.capacity())
        report_.remeasure_seconds.push_back(now_ - remeasure_start_);
      remeasure_start_ = -1;
      descending_ = false;
      in_place_ = false;
      line_.set_force_loop(true);  // bumpless: the PID integral takes over the approach push
      line_.set_feedforward_wrench(Vector6::Zero());
      ramp_from_ = std::max(Scalar(0), force_);
      ramp_start_ = now_;
      ticks_since_step_ = 0;
      line_velocity_.setZero();  // the line stands still until the first step
      line_angular_velocity_.setZero();
      enter(Stage::explore, "contact");
      return;
    }
    // A tool held back (a joint at its limit) neither touches nor travels: do not wait forever.
    if (now_ - stage_start_ > 2.0 * double(opt_.max_approach_distance / opt_.approach_speed) + 2.0)
      return fail("approach: no contact and no progress along the normal line after " + std::to_string(now_ - stage_start_) +
                  " s (travelled " + std::to_string(double(travelled())) + " m)");
    if (travelled() > opt_.max_approach_distance + (in_place_ ? opt_.view_lift : Scalar(0)))
      fail("approach: no contact after " + std::to_string(double(opt_.max_approach_distance)) +
           " m along the normal line (is the surface where the camera saw it?)");
  }
  // The in-place lift's (or descent's) line at the tool's distance out along it from where the
  // lift left: `base`, shifted up (perpendicular to it) so the path rises at lift_min_rise;
  // `base` itself where it already rises that steeply.
  Line rising_line(const Line& base) const noexcept {
    if (!(opt_.lift_min_rise > Scalar(0))) return base;
    const Vector3<Scalar> dir = base.direction();  // its sign kept: the line law reads it
    if (!(dir.norm() > Scalar(1e-9))) return base;
    Vector3<Scalar> d = dir.normalized();
    const Vector3<Scalar> tool = line_.data().world_M_tool.translation();
    if (d.dot(line_.data().world_M_tool.apply_direction(Vector3<Scalar>::UnitZ())) > Scalar(0)) d = -d;  // out of the surface
    const Scalar deficit = std::sin(opt_.lift_min_rise) - d.z();
    if (!(deficit > Scalar(0))) return base;
    Vector3<Scalar> w = Vector3<Scalar>::UnitZ() - d.z() * d;  // up, across the line
    const Scalar wn = w.norm();
    if (!(wn > Scalar(1e-6))) return base;
    const Scalar out = std::max(Scalar(0), (tool - lift_origin_).dot(d));
    // A shift of a · w / |w| raises the line by a · |w|: a = out · deficit / |w|.
    const Vector3<Scalar> shift = (out * deficit / (wn * wn)) * w;
    return Line(Vector3<Scalar>(base.closest_point_to_origin() + shift), dir);
  }
  // Back down the line the explore stage left, fast, then at approach_speed for the last
  // approach_margin; the approach stage makes the contact.
  void start_descent(const hw::RobotState<Scalar, Dof>& s, const hw::TorqueCommand<Scalar, Dof>& c) {
    start_line_stage(s, c, Stage::approach);
    line_from_ = line_now_ = rising_line(resume_line_);
    xi_ = cga::Twist<Scalar>();
    Vector6 ff = Vector6::Zero();
    ff(5) = line_.gains().damping(5) * opt_.lift_speed;
    line_.set_feedforward_wrench(ff);
    start_progress(opt_.lift_speed);
    descending_ = true;
    descent_touch_since_ = -1;
  }
};

}  // namespace tec::pipeline::cleaning
