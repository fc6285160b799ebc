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
/// \code
/// tec::pipeline::CleaningOptions<double, 7> opt;
/// opt.picture_q = q_picture;
/// tec::pipeline::CleaningTask<7, Sensor, Camera> task(chain, sensor, camera, opt);
/// tec::hw::run(robot, task);
/// std::cout << tec::pipeline::to_string(task.report().outcome);
/// \endcode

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
#include <tec/pipeline/surface_model.hpp>
#include <tec/robot/inverse_kinematics.hpp>
#include <tec/robot/serial_chain.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <limits>
#include <optional>
#include <string>
#include <thread>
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

enum class Preprocessing : std::uint8_t { synchronous, background };

/// Where a re-measurement takes its picture.
/// - `at_picture_pose` (the default, as before): retract, rise, joint moves back to
///   `picture_q`, picture, joint move to the hover pose, approach. 17-28 s of robot time per
///   re-measurement on the bowl.
/// - `in_place`: the tool backs off along its own axis by `view_lift` at `lift_speed`, holds
///   still, takes the picture from there (the wrist camera looks along the tool axis at the
///   agent's surroundings), and comes back down the same line, slowing to `approach_speed`
///   `approach_margin` before the surface it left. No joint move, no IK: about 2.5 s.
///   The partial view is matched to the model points by nearest neighbour within
///   `AcquisitionOptions::match_radius` (remeasure_target); model points it does not see keep
///   their value.
enum class RemeasureAt : std::uint8_t { picture_pose, in_place };

[[nodiscard]] inline const char* to_string(RemeasureAt r) noexcept {
  return r == RemeasureAt::in_place ? "in_place" : "picture_pose";
}

/// The explorer's footprint in the closed loop (Eq. 3's φ): the paper's Gaussian (Eq. 30,
/// ε = 1/r_a) or a flat disk of radius r_a (docs/exploration.md, "Real scans": the disk counts
/// what a flat pad cleans at its rim).
enum class FootprintShape : std::uint8_t { gaussian, disk };

namespace detail {
// φ(r²) of either shape, chosen at run time (one explorer type for both): the library's
// GaussianFootprint (sharpness 1) or DiskFootprint of the same radius.
template <RealScalar Scalar>
struct ShapedWeight {
  FootprintShape shape;
  GaussianFootprint<Scalar> gaussian;
  DiskFootprint<Scalar> disk;
  [[nodiscard]] Scalar operator()(Scalar r2) const noexcept {
    return shape == FootprintShape::disk ? disk.weight(r2) : gaussian.weight(r2);
  }
};
template <RealScalar Scalar>
using ShapedFootprint = FunctionFootprint<Scalar, ShapedWeight<Scalar>>;
template <RealScalar Scalar>
[[nodiscard]] ShapedFootprint<Scalar> shaped_footprint(FootprintShape shape, Scalar radius) {
  return ShapedFootprint<Scalar>(radius, ShapedWeight<Scalar>{shape, GaussianFootprint<Scalar>(radius), DiskFootprint<Scalar>(radius)});
}
}  // namespace detail

template <RealScalar Scalar, int Dof>
struct CleaningOptions {
  [[nodiscard]] static ExplorerOptions<Scalar> closed_loop_explorer_options() {
    ExplorerOptions<Scalar> o;
    o.potential = PotentialModel::accumulating;
    o.limits.drive = GradientDrive::raw;
    o.surface_leash = Scalar(0);
    // The look-ahead drive (16 directions, as tec-explore): with depth noise of σ0 = 1 mm the
    // model's potential of the plate's dirt peaks inside the hole the pad has cleaned, ∇u
    // points inwards at 93-97 % of the hole's points, and the ∇u drive stayed within 1 cm of
    // its start (17 % removed in 240 s); the look-ahead scores the demand under the footprint
    // itself and cleans it (99.9 %). It also cleaned the plate, the bowl and the cup faster.
    o.lookahead = 16;
    return o;
  }
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  Vector picture_q;                        ///< joint pose where the camera sees the object (required)
  Scalar hover_height{0.04};               ///< m above the start point, along the normal
  Scalar desired_force{5};                 ///< N along the tool axis
  Scalar force_ramp_time{0.3};             ///< s from first contact to the full force
  Scalar approach_speed{0.02};             ///< m/s along the tool axis
  Scalar max_approach_distance{0.12};      ///< m without contact → failed
  /// Progress along the tool axis in the approach (from the hover, after a contact loss, and the
  /// in-place descent), where the force loop is off. The line law has no stiffness along its line:
  /// the stage's push goes through the damping (f_z = D_z · v), and a force the law does not
  /// model holds the tool. The posture torque leaks into that free direction through the static
  /// null-space projector when the wrist is far from its rest pose: on the bowl under camera
  /// noise (25 Dec 2026) it stopped an in-place descent 2 cm short and let it creep at 2 mm/s
  /// instead of 20 ("no contact and no progress after 14 s"; it also pulled the lifted tool 3 cm
  /// back down before the picture, which this does not act on); with the posture stiffness off
  /// the same descent made contact. So the approach also follows a reference that moves at its
  /// speed: when the tool lags it by more than `progress_band`, `progress_stiffness` times the
  /// excess is added to the push (at most `progress_max_push`; only forwards). The band is above the lag of a free push
  /// (v · m / D_z: 8 mm at the descent's 0.2 m/s), so where nothing holds the tool it never acts.
  /// 0 stiffness: off.
  Scalar progress_band{0.012};             ///< m
  Scalar progress_stiffness{300};          ///< N/m
  Scalar progress_max_push{6};             ///< N
  Scalar contact_threshold{1.0};           ///< N: contact made
  Scalar contact_lost_threshold{0.3};      ///< N ...
  Scalar contact_lost_time{0.05};          ///< ... for this long (s): contact lost
  Scalar retract_distance{0.10};           ///< m straight up (world +z) before the move to the picture pose
  Scalar retract_speed{0.03};              ///< m/s
  /// s to turn the tool vertical while retracting; 0: keep the tool's orientation (the default:
  /// on a bowl's far wall the turn to vertical swings the wrist through its singularity,
  /// q6 = π, and the joint-speed guard stops the arm)
  Scalar retract_turn_time{0};
  /// The line's normal from a second tangent fit at the agent's new position instead of the
  /// step's own (where it started, step / R behind on a curved surface: 1.4° on the bowl). Off
  /// by default: measured, the fitted normal's median error against the exact one went from
  /// 2.44° to 2.32° on the bowl and from 3.04° to 3.18° on the plate (fit noise dominates).
  /// Superseded by `line_normal_radius` (when that is > 0, its normal is the one used).
  bool normal_at_new_position = false;
  /// m: the line's normal is the camera cloud's normals averaged over this radius about the
  /// agent's new position (`smoothed_normal`, biweight), instead of the step's fit with nN = 20
  /// neighbours (0 = the step's fit, as the paper). Measured on the simulated camera's clouds,
  /// median angle to the exact normal: bowl 2.7° → 0.63°, plate 3.8° → 0.85° at 12 mm. The
  /// explorer keeps its own fit for the gradient (Eqs. 23-33); only the robot's line changes.
  /// Also the hover line's normal.
  Scalar line_normal_radius{0.012};
  Index line_normal_max_points = 256;      ///< cap on the points of that average (reserved)
  bool return_via_picture_height = true;  ///< return from a retract via the picture pose's tool position, orientation kept
  Scalar retract_clearance{0.02};          ///< m out along the tool axis before going up (retract_turn_time = 0)
  Scalar settle_time{0.2};                 ///< s of holding after a joint move, before capture
  int explore_period_ticks = 100;          ///< ticks per exploration step
  int remeasure_steps = 200;               ///< exploration steps between re-measurements (0: never)
  Scalar agent_speed{0.03};                ///< m/s
  Scalar agent_acceleration{0.3};          ///< m/s²
  Scalar agent_radius{0.015};              ///< footprint radius r_a (m)
  /// The explorer's φ. The disk (as tec-explore): with the look-ahead drive and the Gaussian
  /// the agent stopped dead for up to 1397 steps (staying still kept the most demand under the
  /// smooth footprint; the default bowl: 248 s instead of 98.6 s); with the disk every object
  /// and bowl placement measured met every goal (docs/closed-loop.md, "The explorer's settings").
  FootprintShape footprint = FootprintShape::disk;
  bool follow_robot = false;               ///< re-seed the agent at the tool when it lags ... (off: on a
                                           ///< slope the re-seeded line follows a sliding pad)
  Scalar follow_distance{0.005};           ///< ... farther than this from the target line (m)
  bool velocity_feedforward = true;        ///< feed the line's lateral velocity through D_V
  bool angular_feedforward = false;         ///< feed the line's (smoothed) turn rate through D_V's rotational entries
  /// s: time constant of the low-pass on that turn rate. The 20-point fit's normal jitters by
  /// ~3° per step (plate: median 3.1° against the exact normal), i.e. ~0.5 rad/s of noise at
  /// 10 Hz; fed raw through D_ω = 10 it is ~5 Nm of torque noise (plate: force RMS 0.6 → 2 N),
  /// hence 0.5 s. The smoothed line normal (`line_normal_radius`) is ~1° off and does not
  /// jitter, so a short filter works with it: tec-clean's bowl uses 0.1 s (tool to line
  /// 1.2° → 0.6-0.9°). The feed-forward is off by default (the plate does not need it).
  Scalar angular_feedforward_time{0.5};
  /// Nm/rad about the tool axis, holding the tool's x axis at the hover pose's (0 = off). The
  /// line law leaves this spin free (damping only) and the posture term cannot act on it (it
  /// is one of the 6 task directions), so on a curved surface it drifts and winds the wrist
  /// into a joint limit (seen on the bowl: joint 5). Off by default: on the bowl 5 Nm/rad
  /// changed nothing measurable (the wrist limit comes from the orientation itself).
  Scalar spin_stiffness{0};
  Scalar friction_compensation{0.3};       ///< μ̂: feed μ̂ · f_z forward along the motion (0 = off)
  /// rad (default 30°): a fitted normal that turns more than this from the last target line
  /// in one exploration step is not followed (the line keeps its direction, the position
  /// moves; 0 = off). One step (≤ 3 mm) turns the normal of the smooth parts of the shipped
  /// kitchenware by ≤ 2.1° (bowl, R_i ≈ 82 mm); the sharpest kink is the plate's rim foot,
  /// 22°, which must pass. The tangent fit on the camera cloud has outliers of 20-80° (plate,
  /// seen after the fifth re-measurement), and a 79° turn in 0.1 s whipped the wrist past its
  /// joint-speed limit (tec-clean --force 10, safe stop).
  Scalar max_normal_turn{0.52};
  /// rad: the target line never tilts more than this from world +z (0 = off). Beyond it the
  /// line keeps the tilt limit, turned towards +z in the plane of the normal: the tool is then
  /// not normal to a steep wall, but the wrist stays off its joint limits. The spherical pad
  /// still touches at its side (its contact normal is the surface's whatever the tool's tilt).
  Scalar max_line_tilt{0};
  /// rad (≥ 0; negative = off); acts only with `max_line_tilt` > 0. The explorer's domain
  /// (`Explorer::set_domain`) is then the model points whose line normal (the cloud's normals
  /// smoothed as the line's, `line_normal_radius`) tilts at most max_line_tilt + this from
  /// world +z: the agent is kept where the capped line stays within this of the normal, off the
  /// steeper surface where the capped line leaves the pad on an edge (the bowl's rim: the agent
  /// climbed there, a joint-speed safe stop or the force ceiling). The target, the potential and
  /// the coverage keep every point, so dirt just beyond is still covered by the footprint.
  /// Tilts are taken at the first picture's object pose (a turn about the vertical keeps them).
  Scalar domain_tilt_margin{0.0873};
  Scalar domain_leash{0.003};              ///< m: how far past the nearest domain point the agent may go
  /// The line law's joint-limit zone (SafetyParams::limit_margin, rad) and its repulsion at
  /// the limit as a fraction of τ_max (limit_gain = this · τ_max). The library's own defaults,
  /// 0.1 rad and 0.3, were too weak for the bowl: the orientation task held q6 at its upper
  /// limit for ~2 s in 2 of 9 bowl positions. With 0.3 rad and 1.0 none of the nine touches a
  /// limit and the plate's runs are unchanged (docs/closed-loop.md).
  Scalar joint_limit_margin{0.3};
  Scalar joint_limit_gain{1.0};
  Scalar clean_fraction{0.03};             ///< clean when target points ≤ this × the first count
  /// Where re-measurements are taken (the first picture is always at `picture_q`).
  RemeasureAt remeasure_at = RemeasureAt::picture_pose;
  /// m the pad backs off along the tool axis for an in-place picture. The camera then sees the
  /// surface at this plus its own offset behind the pad (sim: 43.5 mm), which must exceed the
  /// camera's minimum range (RealSense-like: 0.16 m). 0.14 m: depth 0.18 m, a view of about
  /// 0.20 × 0.27 m round the agent.
  Scalar view_lift{0.14};
  /// m/s out and back for an in-place picture. Measured (tec-clean, 5 N): 0.15 costs 3.1 s per
  /// re-measurement on the plate; 0.25 costs 2.4 s, but on the bowl its run took the agent onto the rim (force RMS
  /// 0.55 N, 31 N peak); 0.2 met every goal on both (2.4 s median, 2.9 s max).
  Scalar lift_speed{0.2};
  Scalar approach_margin{0.015};           ///< m before the surface left where the descent slows to approach_speed
  /// rad (0 = off): the in-place lift and its descent rise at least this steeply. Where the
  /// tool's axis is nearer horizontal (a standing wall), the line is shifted up in proportion
  /// to the distance out along it (orientation unchanged), and back down on the way in, so the
  /// pad ends `view_lift` · sin(this) above where it left, not level with it. Without it, the
  /// upright cup at 0.50 m: the lift towards the robot folded the arm into its joint-limit
  /// zone (q4, q6 0.25 rad from their limits), the tool sagged 7 mm, and the pad, 5 mm above
  /// the table low on the wall, hit it (34.5 N, force ceiling; 24 Dec 2026). A line whose
  /// back-off already rises this steeply (the plate, the bowl within its 55° tilt cap) is
  /// not touched.
  Scalar lift_min_rise{0.26};
  /// m (0 = off): the radius of the tool's round pad. The explore stage's line is raised
  /// (world +z) where the pad, touching along the line's normal n, would come within
  /// `pad_margin` · sin(tilt) of the table (`acquisition.table_height`, moving with the object's
  /// pose): the agent can drive past the model's lower edge (no leash) and the robot must not
  /// follow it onto the table (the upright cup: 5-6 mm past the edge, the pad on the table at
  /// 44-48 N). The raised line keeps the last line's direction: off the edge the agent's normal is
  /// an extrapolation. Acts nowhere on the plate, the bowl or the lying cup (their surfaces are
  /// far from the table for their normals). tec-clean: the scene's pad, 15 mm.
  Scalar pad_radius{0};
  Scalar pad_margin{0.006};  ///< m along a wall: what the pad may trail its line by, below it
  /// s: in the fast part of an in-place descent, contact counts only when f_z stays at or above
  /// `contact_threshold` this long. The descent's push starts as a step (D_z · lift_speed, 10 N),
  /// and accelerating the tool reads on the F/T sensor as a push on the tool: on the bowl at
  /// (0.46, −0.02), −60°, it passed 1 N 6 ms into a descent 0.14 m above the wall, the task took
  /// it for contact, lost it 55 ms later and failed the approach from there (24 Dec 2026). A
  /// real contact at lift_speed is held by the sponge at that push (< 30 N) until confirmed.
  double descent_contact_time{0.05};
  /// m (0 = off): predict the dirt removed from the contact path. At every exploration step in
  /// contact (measured f_z ≥ contact_threshold) the model points within this radius of the
  /// tool point are marked wiped; before a re-measurement's picture is matched, the marked
  /// points are set clean (the picture then overrides what it sees). Model points a partial
  /// in-place view does not see are thus not left dirty after the pad has passed over them.
  /// The simulated pad removes dirt within 12 mm (sim::CleaningWorldOptions::wipe_radius).
  Scalar predict_wipe_radius{0};
  /// With the prediction on: a picture at every n-th re-measurement only; at the others the
  /// predicted target replaces the old one where the arm is, without stopping (no robot time).
  /// A prediction that says clean is always checked with a picture.
  int pictures_every = 1;
  /// Re-tare the F/T sensor in free air before every picture (off by default: the runs in
  /// docs/closed-loop.md are without it). While the arm holds still before a picture (the
  /// settle at the picture pose, or the coast to rest at the top of an in-place lift) the task
  /// averages the fresh tool-frame wrench samples, and from the picture on subtracts that mean
  /// from every sample: a bias that drifts (temperature, cable) is then only the drift since
  /// the last picture. Without it a reading that drifts up by more than `contact_threshold`
  /// reads as contact in the air, and the force loop presses by the drift too little.
  /// A tare needs `tare_min_samples` fresh samples; one whose force part differs from the
  /// previous tare by more than `tare_max_change` is refused (the tool may be touching
  /// something: the old tare stays, event "tare_refused"). World-frame samples are not tared.
  bool tare_in_air = false;
  int tare_min_samples = 20;
  Scalar tare_max_change{2};               ///< N
  /// Register every re-measurement's view to the model (`register_view`, point-to-plane ICP
  /// from the current object pose) before its dirt is matched, so an object moved without a
  /// tracker is found again (off by default: the runs in docs/closed-loop.md are without it).
  /// A registration is applied when its RMS residual is at most `register_max_rms` and it
  /// moves the model's centroid by at least `register_min_shift` or turns it by at least
  /// `register_min_turn` (smaller corrections are the camera's noise: the pose stays). The
  /// in-place descent's line moves with it.
  bool register_view = false;
  RegistrationOptions<Scalar> registration{};
  Scalar register_max_rms{0.003};          ///< m
  Scalar register_min_shift{0.002};        ///< m
  Scalar register_min_turn{0.0175};        ///< rad (1°)
  double time_limit = 300;                 ///< s of robot time; then retract, re-measure, done
  Preprocessing preprocessing = Preprocessing::synchronous;
  AcquisitionOptions<Scalar> acquisition{};
  SurfaceModelOptions<Scalar> model{};
  /// Limits are overwritten from agent_speed/acceleration. The loop's settings, measured in
  /// the closed loop (docs/closed-loop.md, "The explorer's settings"): the authors'
  /// accumulating potential, Eq. 6's raw drive, no surface leash, and the look-ahead drive (16),
  /// with the disk `footprint`. ExplorerOptions' own potential, drive and leash on top failed
  /// the bowl (force ceiling, 703 joint-limit hits) and alone did not cure the noisy plate.
  ExplorerOptions<Scalar> explorer = closed_loop_explorer_options();
  /// The paper's line gains; the force loop is restructured (docs/closed-loop.md, "Force
  /// loop"): W_C = W_d + Kp e + Ki ∫e − D_f v_z with e from the F/T force low-passed at 20 Hz,
  /// Kp = 6, Ki = 40 /s, Kd = 0, D_f = 400 Ns/m. Why, measured on the plate (tec-clean, 5 N):
  /// with the paper's PI (0.5, 5) the integral must hold all of W_d plus a speed-dependent
  /// 0.6-1.6 N the arm loses along the tool axis while sliding, and it tracks that at ~1 Hz:
  /// 0.42 N RMS below 20 Hz. A higher Kp rejects it; the derivative of the measured force is
  /// replaced by the same damping taken from J q̇ (Kd ḟ ≈ Kd k v_z on a k = 2000 N/m sponge),
  /// because ḟ carries the pad's ~40 Hz ringing and the sensor noise: Kd = 0.1 kept the
  /// torque-rate limiter active in 22 % of the explore ticks (81 % with 0.3 N sensor noise),
  /// the paper's 0.5 in 91 %; the filter keeps Kp from feeding that ringing to the torques.
  control::ImpedanceGains<Scalar, Dof> line_gains = [] {
    control::ImpedanceGains<Scalar, Dof> g;
    g.pid.kp = Scalar(6);
    g.pid.ki = Scalar(40);
    g.pid.kd = Scalar(0);
    g.pid.desired_feedforward = Scalar(1);
    g.pid.measurement_cutoff_hz = Scalar(20);
    g.force_damping = Scalar(400);
    return g;
  }();
  control::JointImpedanceGains<Scalar, Dof> joint_gains{};
  int log_every = 10;                      ///< ticks per log sample
  std::size_t log_capacity = 0;            ///< samples preallocated; 0: time_limit · 1000 / log_every + 1000
};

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
template <RealScalar Scalar>
struct CleaningReport {
  Outcome outcome = Outcome::running;
  std::string message;                 ///< why it failed, or a summary
  Index initial_target_points = 0, target_points = 0;
  int measurements = 0, contacts = 0, contact_losses = 0, reseeds = 0, normal_turns_rejected = 0;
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
  std::uint64_t progress_ticks = 0;   ///< ticks in which the progress push acted (`progress_stiffness`)
  double registered_shift = 0;        ///< m: the model centroid's total move by the applied corrections
  Eigen::Matrix<Scalar, 6, 1> tare = Eigen::Matrix<Scalar, 6, 1>::Zero();  ///< the wrench subtracted now ([τ; f], tool frame)
};

/// The joint pose of a picture: a wrist camera (`tool_T_camera`, optical axis +z) at
/// `distance` from `look_at`, looking along `view` (unit: from the camera to `look_at`), the
/// camera's x axis as close to `camera_x` (default world +x) as the view allows (world +y when
/// the view is along it). The hover pose keeps the tool's spin about its axis from here, so
/// `camera_x` also chooses the spin the tool cleans with. An oblique view sees what a camera
/// straight above cannot, e.g. a cup's vertical inner wall over the near rim. Throws Error when
/// the arm cannot reach it (the message gives the IK residual).
template <RealScalar Scalar, int Dof>
[[nodiscard]] Eigen::Matrix<Scalar, Dof, 1> picture_pose(const robot::SerialChain<Scalar, Dof>& chain,
                                                         const Eigen::Transform<Scalar, 3, Eigen::Isometry>& tool_T_camera,
                                                         const Vector3<Scalar>& look_at, const Vector3<Scalar>& view, Scalar distance,
                                                         const Eigen::Matrix<Scalar, Dof, 1>& seed,
                                                         const Vector3<Scalar>& camera_x = Vector3<Scalar>::UnitX()) {
  if (!(view.norm() > Scalar(0)) || !view.allFinite() || !(distance > Scalar(0)) || !(camera_x.norm() > Scalar(0)) || !camera_x.allFinite())
    throw InvalidArgument("picture_pose: the view direction and camera_x must be finite and non-zero, the distance > 0");
  Eigen::Transform<Scalar, 3, Eigen::Isometry> tool = Eigen::Transform<Scalar, 3, Eigen::Isometry>::Identity();
  // The camera is rotated with the tool, so aim the camera's axis: solve for the tool rotation
  // that puts camera z along the view, then place the tool so that the camera sits at
  // look_at − distance · view.
  const Eigen::Matrix<Scalar, 3, 3> r_tc = tool_T_camera.linear();
  Eigen::Matrix<Scalar, 3, 3> r_wc;
  r_wc.col(2) = view.normalized();
  const Vector3<Scalar> cx = camera_x.normalized();
  Vector3<Scalar> x = cx - r_wc.col(2).dot(cx) * r_wc.col(2);
  if (x.norm() < Scalar(1e-3)) {
    const Vector3<Scalar> cy = Vector3<Scalar>::UnitZ().cross(cx).norm() > Scalar(1e-3) ? Vector3<Scalar>(Vector3<Scalar>::UnitZ().cross(cx))
                                                                                         : Vector3<Scalar>(Vector3<Scalar>::UnitY());
    x = cy - r_wc.col(2).dot(cy) * r_wc.col(2);
  }
  r_wc.col(0) = x.normalized();
  r_wc.col(1) = r_wc.col(2).cross(r_wc.col(0));
  tool.linear() = r_wc * r_tc.transpose();
  const Vector3<Scalar> camera = look_at - distance * r_wc.col(2);
  tool.translation() = camera - tool.linear() * tool_T_camera.translation();
  const auto ik = robot::inverse_kinematics(chain, cga::Motor<Scalar>::from_isometry(tool), seed);
  if (!ik.converged)
    throw RuntimeError("picture_pose: the arm cannot put the camera at (" + std::to_string(double(camera.x())) + ", " +
                std::to_string(double(camera.y())) + ", " + std::to_string(double(camera.z())) + ") looking at (" +
                std::to_string(double(look_at.x())) + ", " + std::to_string(double(look_at.y())) + ", " +
                std::to_string(double(look_at.z())) + ") (IK residual " + std::to_string(double(ik.linear_error)) + " m)");
  return ik.q;
}

/// The joint pose of a picture straight above `look_at` at `height`, looking down (world −z),
/// the camera's x axis along world +x.
template <RealScalar Scalar, int Dof>
[[nodiscard]] Eigen::Matrix<Scalar, Dof, 1> picture_pose(const robot::SerialChain<Scalar, Dof>& chain,
                                                         const Eigen::Transform<Scalar, 3, Eigen::Isometry>& tool_T_camera,
                                                         const Vector3<Scalar>& look_at, Scalar height,
                                                         const Eigen::Matrix<Scalar, Dof, 1>& seed) {
  return picture_pose(chain, tool_T_camera, look_at, Vector3<Scalar>(-Vector3<Scalar>::UnitZ()), height, seed);
}

template <int Dof, hw::WrenchSensor Sensor, hw::PointCloudCamera Camera, ColorRule Rule = rules::PureRed>
  requires std::same_as<typename Sensor::Scalar, typename Camera::Scalar>
class CleaningTask {
 public:
  using Scalar = typename Sensor::Scalar;
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  using Options = CleaningOptions<Scalar, Dof>;
  using Chain = robot::SerialChain<Scalar, Dof>;
  using Isometry = Eigen::Transform<Scalar, 3, Eigen::Isometry>;
  using Line = cga::Line<Scalar>;
  using Motor = cga::Motor<Scalar>;
  using Vector6 = cga::Vector6<Scalar>;
  using ExplorerType = Explorer<Scalar, detail::ShapedFootprint<Scalar>>;

  /// `chain` with the tool offset (flange → tool point); `sensor` and `camera` are referenced
  /// and must outlive the task. Throws InvalidArgument for a missing/invalid picture pose or
  /// bad timing options.
  CleaningTask(const Chain& chain, Sensor& sensor, Camera& camera, Options options, Rule rule = Rule{})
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
    if (!(opt_.descent_contact_time >= 0) || !std::isfinite(opt_.descent_contact_time))
      throw InvalidArgument("CleaningTask: descent_contact_time = " + std::to_string(opt_.descent_contact_time) + " s must be finite and >= 0");
    if (opt_.tare_min_samples < 1 || !(opt_.tare_max_change > Scalar(0)))
      throw InvalidArgument("CleaningTask: tare_min_samples = " + std::to_string(opt_.tare_min_samples) + " must be >= 1 and tare_max_change = " +
                            std::to_string(double(opt_.tare_max_change)) + " N > 0");
    tau_last_ = Vector::Zero(n);
    zero_ = Vector::Zero(n);
  }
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

 private:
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
        model_ = std::make_unique<SurfaceModel<Scalar>>(std::move(surface.cloud), opt_.model);
        model_centroid_ = model_->cloud().positions.rowwise().mean();
        report_.laplacian_seconds = model_->laplacian_seconds();
        report_.eigen_seconds = model_->eigen_seconds();
        report_.model_points = model_->cloud().size();
        make_explorer();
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
    if (!reg.ok || !(reg.rms <= opt_.register_max_rms)) {
      event("registration_refused", double(reg.rms));
      return;
    }
    const Isometry correction = reg.world_T_object * object_pose_.inverse();  // world frame
    const Vector3<Scalar> c = object_pose_ * Vector3<Scalar>(model_->cloud().positions.rowwise().mean());
    const Scalar shift = (correction * c - c).norm();
    const Scalar turn = Eigen::AngleAxis<Scalar>(correction.linear()).angle();
    if (shift < opt_.register_min_shift && turn < opt_.register_min_turn) return;
    object_pose_ = reg.world_T_object;
    explorer_->set_object_pose(object_pose_);
    resume_line_ = Motor::from_isometry(correction).apply(resume_line_);
    ++report_.registrations_applied;
    report_.registered_shift += double(shift);
    event("registered", double(shift));
  }
  void make_explorer() {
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
    if (opt_.max_line_tilt > Scalar(0) && opt_.domain_tilt_margin >= Scalar(0)) set_servable_domain();
    if (opt_.predict_wipe_radius > Scalar(0)) {
      wiped_.assign(static_cast<std::size_t>(model_->cloud().size()), std::uint8_t(0));
      wipe_nb_.reserve(wipe_max_points);
    }
  }
  // The explorer's domain: the points whose (smoothed) normal the capped line can follow
  // within domain_tilt_margin (CleaningOptions::domain_tilt_margin).
  void set_servable_domain() {
    const auto& cloud = model_->cloud();
    std::vector<std::uint8_t> allowed(static_cast<std::size_t>(cloud.size()), std::uint8_t(0));
    const Scalar cos_max = std::cos(std::min(Scalar(std::numbers::pi), opt_.max_line_tilt + opt_.domain_tilt_margin));
    for (Index i = 0; i < cloud.size(); ++i) {
      Vector3<Scalar> n = cloud.normals.col(i);
      if (opt_.line_normal_radius > Scalar(0)) {
        const auto sn = smoothed_normal(model_->tree(), cloud.normals, Vector3<Scalar>(cloud.positions.col(i)), opt_.line_normal_radius,
                                        opt_.line_normal_max_points, next_nb_, n);
        if (sn.ok) n = sn.normal;
      }
      const Vector3<Scalar> nw = (object_pose_.linear() * n).normalized();
      allowed[static_cast<std::size_t>(i)] = nw.allFinite() && nw.z() >= cos_max ? 1 : 0;
    }
    explorer_->set_domain(allowed, opt_.domain_leash);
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
                                      opt_.line_normal_max_points, next_nb_, Vector3<Scalar>(object_pose_.linear().transpose() * n));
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
  // ---- line stages ----
  Line interpolated_line() const noexcept {
    const Scalar sfrac = std::min(Scalar(1), Scalar(ticks_since_step_) / Scalar(opt_.explore_period_ticks));
    return Motor::exp(cga::Twist<Scalar>(xi_.mv() * sfrac)).apply(line_from_);
  }
  control::ControlStatus line_step(const hw::RobotState<Scalar, Dof>& s, hw::TorqueCommand<Scalar, Dof>& c) noexcept {
    const auto st = line_.step(s.q, s.dq, line_now_, wrench_, Scalar(s.period), c.tau, s.tau_offset);
    if (st.wrench_issue != control::WrenchIssue::none) ++report_.wrench_issue_ticks;
    else force_ = line_.last_measured_wrench()(5);
    return st;
  }
  Scalar travelled() const noexcept { return (line_.data().world_M_tool.translation() - stage_origin_).norm(); }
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
                                        next_nb_, Vector3<Scalar>(object_pose_.linear().transpose() * hint));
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
  // The coasting distance once the push is off: v · m/D with the tool's mass along its axis of
  // about 2 kg (measured: the Panda's end effector, 1.5-3 kg) and D_z.
  Scalar lift_brake_distance() const noexcept {
    return opt_.lift_speed * Scalar(2) / std::max(Scalar(1), line_.gains().damping(5));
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

}  // namespace tec::pipeline
