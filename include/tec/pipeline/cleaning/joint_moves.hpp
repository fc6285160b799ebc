#pragma once
/// \file
/// CleaningTask's move_to_picture and move_to_hover: the joint impedance moves, their settle, the
/// tare taken while held still at the picture pose, and the return to the picture pose after a
/// retract (via its tool position).
///
/// A layer of CleaningTask (context.hpp describes the layers and their interface).

#include <tec/pipeline/cleaning/context.hpp>

namespace tec::pipeline::cleaning {

template <class Base>
class JointMoveStages : public Base {
 protected:
  using Base::Base;
  static constexpr int Dof = Base::dof;
  using typename Base::Scalar, typename Base::Isometry, typename Base::Motor;
  using Base::capture_started_, Base::chain_, Base::clamp_to_limits, Base::data_, Base::enter, Base::event,
        Base::fail, Base::holding_, Base::joint_, Base::now_, Base::opt_, Base::settled_since_, Base::stage_,
        Base::start_line_stage, Base::tare_accumulate, Base::tare_reset, Base::via_pending_;

  void tick_joint_move(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) {
    const auto st = joint_.step(s.q, s.dq, Scalar(s.period), c.tau, s.tau_offset);
    if (st.safe_stop) return fail(std::string("joint move: safe stop (") + control::to_string(st.fault) + ")");
    if (!joint_.arrived()) {
      settled_since_ = -1;
      tare_reset();
      return;
    }
    if (settled_since_ < 0) settled_since_ = now_;
    if (stage_ == Stage::move_to_picture && !via_pending_) tare_accumulate();  // held still at the picture pose
    if (now_ - settled_since_ < double(opt_.settle_time)) return;
    settled_since_ = -1;
    if (stage_ == Stage::move_to_picture && via_pending_) {
      // At the via point, high above the object: now the wrist may turn.
      via_pending_ = false;
      joint_.start(clamp_to_limits(s.q), opt_.picture_q);
      return;
    }
    if (stage_ == Stage::move_to_picture) {
      capture_started_ = false;
      enter(Stage::capture);
    } else {  // hover reached: hand over to the line law
      start_line_stage(s, c, Stage::approach);
    }
  }
  // Back to the picture pose in two joint moves: first to the picture pose's tool position with
  // the tool's orientation kept (the wrist hardly moves while the pad is near the object), then
  // the rest. A single joint move from a wound-up wrist (a bowl's far wall) swings the pad
  // round the forearm, down through the rim (measured: 30-40 N in move_to_picture).
  void start_return(const hw::RobotState<Scalar, Dof>& s, const hw::TorqueCommand<Scalar, Dof>& c) {
    joint_.reset(c.tau);
    holding_ = false;
    via_pending_ = false;
    if (opt_.return_via_picture_height) {
      robot::update_kinematics(chain_, data_, opt_.picture_q);
      const Vector3<Scalar> high = data_.world_M_tool.translation();
      robot::update_kinematics(chain_, data_, s.q);
      Isometry pose = Isometry::Identity();
      pose.linear() = data_.world_M_tool.rotation_matrix();
      pose.translation() = high;
      const auto ik = robot::inverse_kinematics(chain_, Motor::from_isometry(pose), clamp_to_limits(s.q));
      if (ik.converged) {
        via_pending_ = true;
        joint_.start(clamp_to_limits(s.q), ik.q);
        enter(Stage::move_to_picture, "via");
        return;
      }
      event("via_unreachable", double(ik.linear_error));
    }
    joint_.start(clamp_to_limits(s.q), opt_.picture_q);
    enter(Stage::move_to_picture);
  }
};

}  // namespace tec::pipeline::cleaning
