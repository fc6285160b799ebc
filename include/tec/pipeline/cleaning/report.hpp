#pragma once
/// \file
/// What a CleaningTask reports: its stage and outcome, the tick and exploration-step logs,
/// the events and the run's counters (CleaningReport).

#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace tec::pipeline {

enum class Stage : std::uint8_t { move_to_picture, capture, move_to_hover, approach, explore, retract, done, failed };

[[nodiscard]] inline const char* to_string(Stage s) noexcept {
  switch (s) {
    case Stage::move_to_picture: return "move_to_picture";
    case Stage::capture: return "capture";
    case Stage::move_to_hover: return "move_to_hover";
    case Stage::approach: return "approach";
    case Stage::explore: return "explore";
    case Stage::retract: return "retract";
    case Stage::done: return "done";
    case Stage::failed: return "failed";
  }
  return "?";
}

enum class Outcome : std::uint8_t { running, clean, time_limit, failed };

[[nodiscard]] inline const char* to_string(Outcome o) noexcept {
  switch (o) {
    case Outcome::running: return "running";
    case Outcome::clean: return "clean";
    case Outcome::time_limit: return "time_limit";
    case Outcome::failed: return "failed";
  }
  return "?";
}

/// One log sample (every `log_every` ticks).
template <RealScalar Scalar>
struct TickSample {
  double time = 0;
  Stage stage = Stage::move_to_picture;
  Scalar force{0};          ///< measured f_z, tool frame (N)
  Scalar desired_force{0};  ///< W_d,z (N)
  Scalar angle_error{0};    ///< |ω| of the line error (rad): tool axis vs target line
  Scalar line_distance{0};  ///< |v| of the line error (m): tool point off the line
  float compute_us = 0;     ///< this tick's law time
};

/// One exploration step.
template <RealScalar Scalar>
struct StepSample {
  double time = 0;
  Vector3<Scalar> agent = Vector3<Scalar>::Zero();  ///< x'_a, world
  Vector3<Scalar> tool = Vector3<Scalar>::Zero();   ///< tool point, world
  Scalar metric{1};     ///< ε (Eq. 48 as method §4) against the current target
  float step_us = 0;    ///< Explorer::step time
};

/// A stage change or another event worth a line in a report.
struct Event {
  double time = 0;
  Stage stage = Stage::move_to_picture;  ///< the stage entered (or current)
  const char* what = "";                 ///< static text
  double value = 0;
};

/// What the run did.
/// One `register_view` of a re-measurement: its figures and whether it was applied.
struct RegistrationRecord {
  double time = 0;
  long pairs = 0;
  double rms_start = 0, rms_end = 0, rms = 0;  ///< m (Registration's)
  double normal_rms = 0, normal_max = 0;       ///< m
  double shift = 0, turn = 0;                  ///< m, rad
  double condition = 0, weak_share = 0;
  bool ok = false, applied = false;
};

template <RealScalar Scalar>
struct CleaningReport {
  Outcome outcome = Outcome::running;
  std::string message;                 ///< why it failed, or a summary
  Index initial_target_points = 0, target_points = 0;
  int measurements = 0, contacts = 0, contact_losses = 0, reseeds = 0, normal_turns_rejected = 0;
  int loss_lifts = 0;                  ///< contact losses far off the line that lifted off (loss_lift_distance)
  std::uint64_t ticks = 0, wrench_issue_ticks = 0, dropped_samples = 0, exploration_steps = 0;
  double acquisition_seconds = 0, laplacian_seconds = 0, eigen_seconds = 0;
  Index model_points = 0;
  std::vector<TickSample<Scalar>> ticks_log;
  std::vector<StepSample<Scalar>> steps_log;
  std::vector<Event> events;
  std::vector<float> explore_tick_us;   ///< law time of every explore-stage tick
  std::vector<std::pair<double, Index>> target_history;  ///< (time, target points) per measurement
  /// Robot time of each re-measurement that returned to the surface: from the end of the
  /// explore stage it interrupted to the next contact (s).
  std::vector<double> remeasure_seconds;
  int predicted_updates = 0;  ///< re-measurements taken from the contact path alone (no picture)
  int tares = 0, tares_refused = 0;  ///< `tare_in_air`: tares taken and refused
  int registrations = 0, registrations_applied = 0;  ///< `register_view`: views registered, corrections applied
  std::vector<RegistrationRecord> registration_log;  ///< every registration (`register_view`)
  std::uint64_t progress_ticks = 0;   ///< ticks in which the progress push acted (`progress_stiffness`)
  double registered_shift = 0;        ///< m: the model centroid's total move by the applied corrections
  Eigen::Matrix<Scalar, 6, 1> tare = Eigen::Matrix<Scalar, 6, 1>::Zero();  ///< the wrench subtracted now ([τ; f], tool frame)
};

}  // namespace tec::pipeline
