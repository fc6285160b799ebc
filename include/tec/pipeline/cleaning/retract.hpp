#pragma once
/// \file
/// CleaningTask's retract: off the surface and up (or turning vertical with retract_turn_time),
/// or for an in-place re-measurement the lift out along the tool axis to the picture.
///
/// Needs below it: JointMoveStages (start_return), ApproachStage (rising_line).
///
/// A layer of CleaningTask (context.hpp describes the layers and their interface).

#include <tec/pipeline/cleaning/context.hpp>

namespace tec::pipeline::cleaning {

template <class Base>
class RetractStage : public Base {
 protected:
  using Base::Base;
  static constexpr int Dof = Base::dof;
  using typename Base::Scalar, typename Base::Line, typename Base::Motor, typename Base::Vector6;
  using Base::capture_started_, Base::enter, Base::event, Base::fail, Base::holding_, Base::in_place_,
        Base::joint_, Base::lift_line_, Base::lifted_, Base::line_, Base::line_from_, Base::line_now_,
        Base::line_step, Base::now_, Base::opt_, Base::retract_rising_, Base::rise_origin_, Base::rise_start_,
        Base::rising_line, Base::stage_start_, Base::start_return, Base::tare_accumulate, Base::tare_reset,
        Base::travelled, Base::xi_;

  void tick_retract(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    if (in_place_) return tick_lift(s, c);
    if (opt_.retract_turn_time <= Scalar(0)) return tick_retract_up(s, c);
    const Scalar turn = std::min(Scalar(1), Scalar(now_ - stage_start_) / std::max(Scalar(1e-3), opt_.retract_turn_time));
    line_now_ = Motor::exp(cga::Twist<Scalar>(xi_.mv() * turn)).apply(line_from_);
    const auto st = line_step(s, c);
    if (st.safe_stop) return fail(std::string("retract: safe stop (") + control::to_string(st.fault) + ")");
    if (travelled() >= opt_.retract_distance) {
      start_return(s, c);
    }
  }
  // In-place picture: out along the tool axis at lift_speed (the line law has no stiffness
  // along the line; the push is fed through its damping), then coast to rest and hold.
  void tick_lift(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    line_now_ = rising_line(lift_line_);
    if (!retract_rising_ && travelled() >= opt_.view_lift - lift_brake_distance()) {
      retract_rising_ = true;  // here: the push is off, the damping brakes
      line_.set_feedforward_wrench(Vector6::Zero());
      rise_start_ = now_;
    }
    const auto st = line_step(s, c);
    if (st.safe_stop) return fail(std::string("lift: safe stop (") + control::to_string(st.fault) + ")");
    const Scalar speed = line_.last_tool_twist().template tail<3>().norm();
    // The tare's samples: coasting to rest at the top (a lift that got stuck is not tared).
    if (retract_rising_ && speed < Scalar(0.01)) tare_accumulate();
    else tare_reset();
    const bool still = retract_rising_ && speed < Scalar(0.005) && now_ - rise_start_ >= double(opt_.settle_time) * 0.5;
    const bool stuck = now_ - stage_start_ > 2.0 * double(opt_.view_lift / opt_.lift_speed) + 2.0;
    if (still || stuck) {
      if (!still) {
        event("lift_incomplete", double(travelled()));
        tare_reset();
      }
      lifted_ = travelled();
      joint_.reset(c.tau);
      holding_ = false;
      capture_started_ = false;
      enter(Stage::capture);
    }
  }
  // The coasting distance once the push is off: v · m/D with the tool's mass along its axis of
  // about 2 kg (measured: the Panda's end effector, 1.5-3 kg) and D_z.
  Scalar lift_brake_distance() const noexcept {
    return opt_.lift_speed * Scalar(2) / std::max(Scalar(1), line_.gains().damping(5));
  }
  void tick_retract_up(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    const Vector3<Scalar> tool = line_.data().world_M_tool.translation();
    if (!retract_rising_ && travelled() >= opt_.retract_clearance) {
      retract_rising_ = true;
      rise_origin_ = tool;
      rise_start_ = now_;
    }
    if (retract_rising_) {
      // The line, orientation held, moves up at retract_speed; its velocity is fed through
      // the damping on all three axes (along the line there is no stiffness to pull).
      const Scalar h = opt_.retract_speed * Scalar(now_ - rise_start_);
      line_now_ = Line(Vector3<Scalar>(rise_origin_ + h * Vector3<Scalar>::UnitZ()), line_from_.direction());
      const Vector3<Scalar> v = line_.data().world_M_tool.rotation_matrix().transpose() * (opt_.retract_speed * Vector3<Scalar>::UnitZ());
      Vector6 ff = Vector6::Zero();
      ff.template tail<3>() = line_.gains().damping.template tail<3>().cwiseProduct(v);
      line_.set_feedforward_wrench(ff);
    }
    const auto st = line_step(s, c);
    if (st.safe_stop) return fail(std::string("retract: safe stop (") + control::to_string(st.fault) + ")");
    const bool up = retract_rising_ && tool.z() - rise_origin_.z() >= opt_.retract_distance;
    // A tool that cannot rise (held, at a limit) must not hang the task.
    const bool stuck = now_ - stage_start_ > 2.0 * double((opt_.retract_clearance + opt_.retract_distance) / opt_.retract_speed) + 2.0;
    if (up || stuck) {
      if (!up) event("retract_incomplete", double(travelled()));
      start_return(s, c);
    }
  }

};

}  // namespace tec::pipeline::cleaning
