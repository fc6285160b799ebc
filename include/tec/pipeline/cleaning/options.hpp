#pragma once
/// \file
/// CleaningTask's options (CleaningOptions, every default with the measurement that chose it:
/// docs/closed-loop.md, "Every option") and the small enums they use.

#include <tec/control/impedance.hpp>
#include <tec/control/joint_impedance.hpp>
#include <tec/core/types.hpp>
#include <tec/ergodic/explorer.hpp>
#include <tec/ergodic/footprint.hpp>
#include <tec/pipeline/acquisition.hpp>
#include <tec/pipeline/surface_model.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace tec::pipeline {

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
  /// A contact lost with the tool this far (m) off its line is not approached again along that
  /// line: the task lifts off (retract, picture) and comes back down from the hover over the
  /// agent. The line law pulls the tool to its line with the lateral stiffness: from 5 cm off a
  /// line tilted 55° (the bowl under camera noise, 25 Dec 2026, the wrist held at q5's limit and
  /// the pad on the rim's outer edge) that pull points mostly down, and once the pad slipped off
  /// the rim it drove the pad down the outside of the bowl onto the table at 36 N within 0.3 s.
  /// 0: off (always approach again along the line).
  Scalar loss_lift_distance{0.02};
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
  /// That average corrected to first order (smoothed_normal's `first_order`): the normal at the
  /// agent, not at the disc points' centroid, where a hole or the cloud's edge makes the disc
  /// one-sided. Off by default; tec-clean's bowl set-up turns it on with an 18 mm disc (the bowl
  /// under camera noise: the time limit → clean within every goal; docs/closed-loop.md,
  /// "Robustness").
  bool line_normal_first_order = false;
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
  /// the coverage keep every point (the potential's heat too, unless `domain_diffusion`), so
  /// dirt just beyond is still covered by the footprint.
  /// Tilts are taken at the first picture's object pose (a turn about the vertical keeps them).
  Scalar domain_tilt_margin{0.0873};
  Scalar domain_leash{0.003};              ///< m: how far past the nearest domain point the agent may go
  /// With the domain on (above): the potential's heat diffuses over the domain's points only
  /// (SurfaceModel's domain: L, M and Φ built on them), so ∇u leads round the steep band
  /// outside it instead of through it. Off by default: on the bowl under camera noise it
  /// turns the time limit (94.8 %, the agent held at a hole by the band, 751 pull-backs) into a
  /// clean run, but on the bowl's default placements the agent then rides the domain's edge:
  /// the 30° placement ends at the force ceiling, 180° hits joint limits (docs/closed-loop.md,
  /// "Robustness").
  bool domain_diffusion = false;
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
  /// tracker is found again. The in-place descent's line moves with an applied correction.
  /// A correction is applied only when it is a move, not the noise of a partial view
  /// (`registration_is_move`): residual at most `register_max_rms`; the seen surface moved
  /// along its normals by at least `register_min_normal` (RMS over the pairs); at least
  /// `register_min_gain` of the start pose's residual removed. Measured on 63 registrations of
  /// still objects (docs/closed-loop.md, "Robustness", 25 Dec 2026): the ICP turns the bowl and
  /// the plate by up to 4° about their axes, yet moves the seen surface by 0.02-0.21 mm; the
  /// upright cup's either move it by at most 0.82 mm (explaining up to 44 % of the residual) or
  /// by 1.2-2.3 mm explaining at most 4 %. A 1 cm move: bowl 4.43 mm and 85 %, plate 1.73 mm
  /// and 55 %.
  /// On by default: no correction is applied on the still default runs (bit for bit as without).
  bool register_view = true;
  RegistrationOptions<Scalar> registration{};
  Scalar register_max_rms{0.003};          ///< m
  Scalar register_min_normal{0.0012};      ///< m: RMS move of the seen surface along its normals
  Scalar register_min_gain{0.25};          ///< share of the start pose's residual removed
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

}  // namespace tec::pipeline
