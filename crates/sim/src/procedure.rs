//! The whole procedure of the paper on one scene: sense, localize, plan, roll under control to
//! an antipodal grasp, check the grasp (CONTRACT section 5, `run` and `demo`).
//!
//! # Phases
//!
//! 1. **Sensing** (as [`simulate`](crate::simulate), finger offsets included): the fingers
//!    roll per the scene's motion for `sensing.duration`; the sensors are read at every
//!    sample time. With [`ProcedureOptions::stop_when_certain`], each sample goes to the
//!    online localizer as it is read ([`sense_until_certain`](crate::sense_until_certain)'s),
//!    and sensing ends at the first sample after which the answer is unique and both 1-sigma
//!    uncertainties are below the tolerance; if that never happens within the scene's
//!    duration, sensing takes the whole duration and [`SensingStop::certain`] is `false` (the
//!    command line warns): a hand that is not sure yet still grasps with all it has.
//! 2. **Localization**: the object contacts at `t_0` from the readings and the shapes alone
//!    (the estimation layer; [`Strategy::for_samples`], i.e. the fused localization since the
//!    samples carry the offsets, unless the scene or the caller says otherwise).
//! 3. **Planning**: the contacts at the end of sensing, as the hand knows them, are
//!    `s_end = s0_est - (u_end - u_0)` with the readings unwrapped by the shortest step from
//!    sample to sample; the control layer's planner chooses the antipodal pair, which finger
//!    goes to which end and each contact's direction of travel.
//! 4. **Controlled rolling**: at the control rate the simulator reads the sensors from the
//!    true state (with the scene's sensor noise, from a separate stream of the scene's seed),
//!    the [`ControlLaw`] turns the [`Observation`] into finger rates, and the true state is
//!    advanced by [`Rolling::advance`] with those rates held for one period. Under
//!    `Prescribed` the object turns by the scene's `omega_object` profile, held at its mean
//!    over the period so that the object's orientation is exact at every step; under
//!    `Gripper` the kinematics decide. The law never sees the true state. The loop stops at
//!    the law's `tau`.
//! 5. **Grasp check** at the true final contacts: normals opposite within a tolerance and the
//!    chord inside both friction cones ([`check_grasp`]).
//!
//! # Errors reported
//!
//! * `grasp.error`: the larger, over the two fingers, of the distance the short way round
//!   between the true final contact and its target.
//! * `localization.error`: the distance (the larger of the two fingers', the short way round)
//!   from the estimate to the **nearest of the truth's equally good answers** (CONTRACT
//!   sections 3 and 5). Those are the truth's images under the object's rotational symmetry:
//!   if `k_beta(s + L/k) = k_beta(s)` for all `s`, moving `s0` or `s0_bar` by a multiple of
//!   `L/k`, each independently, leaves every equation unchanged. The symmetry order `k` is
//!   found from the object itself ([`symmetry_order`]), not from the localization's output,
//!   so that an answer that merely fits the noisy data as well is not mistaken for the truth.

use crate::data::Measurements;
use crate::error::SimError;
use crate::online::{StopOptions, feed};
use crate::scene::{Noise, Scene, Sensing};
use crate::sensing::SensorWarning;
use crate::simulate::{read_sensors, roll_scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rollgrasp_control::{
    Command, ContactEstimate, ContactTracker, ControlError, ControlKind, ControlLaw,
    ControlOptions, ControlStart, GraspCheck, GraspCheckOptions, GraspPlan, ObjectMotion,
    ObjectRateEstimator, Observation, PlanOptions, check_grasp, control_law, plan_grasp,
};
use rollgrasp_estimation::{
    Localization, LocalizationError, LocalizeOptions, Localizer, NoiseModel, Placement,
    SingleStartOptions, Strategy,
};
use rollgrasp_geometry::Hand;
use rollgrasp_geometry::{Curve, FIGURE6_POINTS, ShapeSpec, periodic_distance, wrap};
use rollgrasp_kinematics::{Initial, KinematicsError, Motion, Profile};
use rollgrasp_kinematics::{Rolling, State};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::time::Instant;

/// The optional `grasp` block of a scene: how `run` and `demo` localize, plan, control and
/// check the grasp. Every field has a default, and so does the whole block.
///
/// ```ron
/// grasp: (controller: OpenLoop, omega_max: 1.5, tau: Some(3.0), rate_hz: 100.0, mu: 0.4),
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspSettings {
    /// The control law (default `Feedback`; or `OpenLoop`, the paper's law corrected).
    pub controller: ControlKind,
    /// Largest angular speed of a finger relative to the object, rad/s (default 2): the
    /// planner's limit, which sets the time to the grasp.
    pub omega_max: f64,
    /// Time to reach the grasp, seconds; `None` (default) takes the planner's, which respects
    /// `omega_max`. Rounded up to whole control periods.
    pub tau: Option<f64>,
    /// Control rate, Hz (default 200).
    pub rate_hz: f64,
    /// Coulomb friction coefficient at the contacts (default 0.5); friction cones of
    /// half-angle `atan(mu)`.
    pub mu: f64,
    /// Largest angle, radians, by which the two inward normals may miss being opposite for
    /// the grasp to hold (default 5 degrees).
    pub normal_tolerance: f64,
    /// How the localization searches (default: [`Strategy::for_samples`], `Fused` since the
    /// simulated samples carry the finger offsets; or `Global`, `MultiStart(starts: 20,
    /// seed: 1)`, `SingleStart(guess: None, seed: 1)`, written bare as in `strategy: Global`).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "bare_strategy"
    )]
    pub strategy: Option<Strategy>,
}

/// `strategy: Global` in a scene file rather than `strategy: Some(Global)`.
mod bare_strategy {
    use rollgrasp_estimation::Strategy;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(value: &Option<Strategy>, s: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(strategy) => strategy.serialize(s),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Strategy>, D::Error> {
        Strategy::deserialize(d).map(Some)
    }
}

impl Default for GraspSettings {
    fn default() -> GraspSettings {
        let control = ControlOptions::default();
        let check = GraspCheckOptions::default();
        GraspSettings {
            controller: ControlKind::default(),
            omega_max: PlanOptions::default().omega_max,
            tau: control.tau,
            rate_hz: control.rate_hz,
            mu: check.mu,
            normal_tolerance: check.normal_tolerance,
            strategy: None,
        }
    }
}

impl GraspSettings {
    /// True when every field has its default (the block is then left out of written scenes).
    pub fn is_default(&self) -> bool {
        *self == GraspSettings::default()
    }

    /// Checks every value; errors name `origin` and the field (`grasp.mu`).
    pub fn validate(&self, origin: &str) -> Result<(), SimError> {
        let invalid = |field: &str, value: f64, what: &str| SimError::InvalidScene {
            origin: origin.to_string(),
            field: format!("grasp.{field}"),
            reason: format!("must be {what}, got {value}"),
        };
        for (field, value) in [
            ("omega_max", self.omega_max),
            ("rate_hz", self.rate_hz),
            ("mu", self.mu),
            ("normal_tolerance", self.normal_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(field, value, "a finite positive number"));
            }
        }
        if self.normal_tolerance >= PI {
            return Err(invalid(
                "normal_tolerance",
                self.normal_tolerance,
                "below pi radians",
            ));
        }
        if let Some(tau) = self.tau {
            if !(tau.is_finite() && tau > 0.0) {
                return Err(invalid("tau", tau, "a finite positive number of seconds"));
            }
        }
        // Far beyond any real hand, and a run of billions of steps would look like a hang.
        if self.rate_hz > 1e6 {
            return Err(invalid("rate_hz", self.rate_hz, "at most 1e6 Hz"));
        }
        Ok(())
    }

    /// The planner's options.
    pub fn plan_options(&self) -> PlanOptions {
        PlanOptions {
            omega_max: self.omega_max,
            ..PlanOptions::default()
        }
    }

    /// The control loop's options.
    pub fn control_options(&self) -> ControlOptions {
        ControlOptions {
            rate_hz: self.rate_hz,
            tau: self.tau,
            ..ControlOptions::default()
        }
    }

    /// The grasp check's options.
    pub fn check_options(&self) -> GraspCheckOptions {
        GraspCheckOptions {
            mu: self.mu,
            normal_tolerance: self.normal_tolerance,
        }
    }
}

impl Scene {
    /// The paper's Figure 6 scene (section 5), the scene of `rollgrasp demo` and of the
    /// `figure6` fixture: the 12-point spline object
    /// ([`FIGURE6_POINTS`](rollgrasp_geometry::FIGURE6_POINTS)), two disk fingers of radius
    /// 0.4 starting at `s = 2.44`, `s_bar = 6.41`, the fingers turning at `pi/4` and
    /// `3 pi/2` rad/s and the object at `-0.4` rad/s, sampled every 1/6 s for 3 s, exact
    /// sensors, seed 1.
    pub fn figure6() -> Scene {
        Scene {
            name: "figure6".into(),
            object: ShapeSpec::ClosedSpline {
                points: FIGURE6_POINTS.to_vec(),
            },
            fingers: (
                ShapeSpec::Disk { radius: 0.4 },
                ShapeSpec::Disk { radius: 0.4 },
            ),
            initial: Initial {
                s: 2.44,
                s_bar: 6.41,
                u: 0.0,
                u_bar: 0.0,
                theta_object: 0.0,
            },
            motion: Motion::Prescribed {
                omega: Profile::Constant(PI / 4.0),
                omega_bar: Profile::Constant(3.0 * PI / 2.0),
                omega_object: Profile::Constant(-0.4),
            },
            sensing: Sensing {
                duration: 3.0,
                interval: 1.0 / 6.0,
                noise: Noise::new(0.0, 0.0),
                seed: 1,
            },
            grasp: GraspSettings::default(),
        }
    }
}

/// What the caller may override for one run (the command line's flags).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProcedureOptions {
    /// The localization strategy instead of the scene's.
    pub strategy: Option<Strategy>,
    /// The control law instead of the scene's.
    pub controller: Option<ControlKind>,
    /// Also run the other control law from the same start, for comparison.
    pub compare_control: bool,
    /// End the sensing phase as soon as the online localizer is certain to this 1-sigma
    /// tolerance (arc length); `None` senses for the scene's whole duration.
    pub stop_when_certain: Option<f64>,
}

/// A phase of the procedure, announced to the progress callback as it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Stage {
    /// The sensing phase.
    Sensing,
    /// The localization.
    Localization,
    /// The grasp planning.
    Planning,
    /// The controlled rolling with the given law.
    Control(ControlKind),
    /// The grasp check.
    Check,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stage::Sensing => f.write_str("sensing"),
            Stage::Localization => f.write_str("localization"),
            Stage::Planning => f.write_str("planning the grasp"),
            Stage::Control(k) => write!(f, "rolling to the grasp ({})", kind_name(*k)),
            Stage::Check => f.write_str("checking the grasp"),
        }
    }
}

/// The law's name as the command line and the report spell it.
pub fn kind_name(kind: ControlKind) -> &'static str {
    match kind {
        ControlKind::OpenLoop => "open-loop",
        ControlKind::Feedback => "feedback",
    }
}

/// Why the procedure could not complete. Every message names the scene (`origin`), and for a
/// motion that cannot be carried out the time and the finger.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProcedureError {
    /// The scene is invalid, or the sensing phase failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The localization failed (too few samples, a disk-shaped object, ...).
    #[error("{origin}: localization: {error}")]
    Localization {
        /// The scene.
        origin: String,
        /// The estimation layer's reason.
        error: LocalizationError,
    },
    /// No grasp could be planned, or a control law refused its input.
    #[error("{origin}: {stage}: {error}")]
    Control {
        /// The scene.
        origin: String,
        /// The phase.
        stage: String,
        /// The control layer's reason.
        error: ControlError,
    },
    /// The controlled rolling broke the contact condition or made a finger collide.
    #[error("{origin}: rolling to the grasp ({law} law): {error}")]
    Motion {
        /// The scene.
        origin: String,
        /// The law that was driving.
        law: &'static str,
        /// The kinematics layer's reason (names the time and the finger).
        error: KinematicsError,
    },
}

/// Wall-clock time each phase took, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// The sensing phase's simulation.
    pub sensing: f64,
    /// The localization (the chosen strategy only).
    pub localization: f64,
    /// The grasp planning.
    pub planning: f64,
    /// The controlled rolling with the chosen law.
    pub control: f64,
    /// The controlled rolling with the other law, when compared.
    pub comparison: f64,
    /// The grasp check.
    pub check: f64,
}

/// The sensing phase as it happened.
#[derive(Debug, Clone)]
pub struct SensingRun {
    /// The true state at every sample time.
    pub states: Vec<State>,
    /// What the sensors read.
    pub measurements: Measurements,
    /// Readings that moved too far between samples to be unwrapped.
    pub warnings: Vec<SensorWarning>,
    /// When sensing was to stop as soon as the online localizer was certain: how it went.
    pub stop: Option<SensingStop>,
}

/// How a sensing phase that was to stop when certain went
/// ([`ProcedureOptions::stop_when_certain`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingStop {
    /// The requested 1-sigma tolerance.
    pub tolerance: f64,
    /// Whether the online localizer became certain before the scene's duration ran out (if
    /// not, sensing took the whole duration).
    pub certain: bool,
    /// Samples taken.
    pub samples: usize,
    /// Seconds of rolling: the time of the last sample taken.
    pub seconds: f64,
    /// The scene's full sensing duration, seconds.
    pub duration: f64,
    /// Samples of the full duration.
    pub full_samples: usize,
    /// Total time of the online updates, seconds.
    pub update_total: f64,
    /// The longest online update, seconds.
    pub update_max: f64,
}

/// One control step: the command computed at the step's start and the true state at its end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlStep {
    /// The command held over the step (with the law's own contact estimate).
    pub command: Command,
    /// The true state at the end of the step.
    pub state: State,
}

/// One controlled rolling from the end of sensing to `tau`.
#[derive(Debug, Clone)]
pub struct ControlRun {
    /// Which law drove.
    pub kind: ControlKind,
    /// The control period, seconds.
    pub period: f64,
    /// The arrival time used (whole periods), seconds after the control started.
    pub tau: f64,
    /// The law's unwrapped goal positions (in the estimate's lift).
    pub goal: (f64, f64),
    /// Every step, in order.
    pub steps: Vec<ControlStep>,
    /// The true state at the end.
    pub final_state: State,
    /// The true final contacts on the object, in `[0, L)`.
    pub final_contacts: (f64, f64),
    /// Largest distance, the short way round, between a true final contact and its target
    /// ([`Outcome::grasp_target`]).
    pub error: f64,
}

/// One seeded random initial guess and where a single Levenberg-Marquardt start from it ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomGuess {
    /// The guess `(s0, s0_bar)`, uniform on `[0, L)^2` from the scene's seed.
    pub guess: (f64, f64),
    /// Where the single start ended, with its cost; `None` if that run failed.
    pub result: Option<Placement>,
}

/// Everything the procedure did and found.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The scene that was run.
    pub scene: Scene,
    /// The simulator (shapes, motion model, poses of any state).
    pub rolling: Rolling,
    /// The object's perimeter `L`.
    pub perimeter: f64,
    /// The sensing phase.
    pub sensing: SensingRun,
    /// The localization result.
    pub localization: Localization,
    /// The localization options used (noise model from the scene).
    pub localize_options: LocalizeOptions,
    /// The strategy used.
    pub strategy: Strategy,
    /// The distance from the estimate to the nearest of the truth's equally good answers.
    pub localization_error: f64,
    /// The object's rotational symmetry order `k` (1 when it has none).
    pub symmetry: usize,
    /// The truth's equally good answers `(s0, s0_bar)`, in `[0, L)` (the truth first).
    pub truth_equivalents: Vec<(f64, f64)>,
    /// The symmetry shift `(i L/k, j L/k)` from the truth to the image the estimate is
    /// nearest to (`(0, 0)` for an object without symmetry).
    pub symmetry_shift: (f64, f64),
    /// The grasp targets for the true contacts, in `[0, L)`: the plan's targets moved back by
    /// [`symmetry_shift`](Self::symmetry_shift) (the plan's own when there is no symmetry).
    pub grasp_target: (f64, f64),
    /// The paper's Figure 6 (c): one random initial guess and where a single start from it
    /// goes.
    pub random_guess: RandomGuess,
    /// The contacts at the end of sensing as the hand knows them.
    pub contacts_at_plan: ContactEstimate,
    /// The object's rate estimated over the sensing phase (`Prescribed`), rad/s.
    pub omega_object_estimate: Option<f64>,
    /// The grasp plan.
    pub plan: GraspPlan,
    /// The controlled rolling with the chosen law.
    pub control: ControlRun,
    /// The other law from the same start, when compared.
    pub comparison: Option<ControlRun>,
    /// The grasp check at the true final contacts of the chosen law.
    pub check: GraspCheck,
    /// Wall-clock time per phase.
    pub timings: Timings,
}

// The procedure scores against the same symmetry order the online localizer uses to tell
// its equally good answers apart, so it is that one, not a copy.
pub use rollgrasp_estimation::symmetry_order;

/// The truth's images under a `k`-fold symmetry, each coordinate independently, in `[0, L)`;
/// the truth itself first.
pub fn equivalents(s0: f64, s0_bar: f64, k: usize, l: f64) -> Vec<(f64, f64)> {
    let k = k.max(1);
    let step = l / k as f64;
    let mut v = Vec::with_capacity(k * k);
    for i in 0..k {
        for j in 0..k {
            v.push((
                wrap(s0 + i as f64 * step, l),
                wrap(s0_bar + j as f64 * step, l),
            ));
        }
    }
    v
}

/// The larger of the two coordinates' distances, the short way round.
pub fn pair_distance(a: (f64, f64), b: (f64, f64), l: f64) -> f64 {
    periodic_distance(a.0, b.0, l).max(periodic_distance(a.1, b.1, l))
}

/// Runs the whole procedure on `scene`; `origin` names it in messages (usually its path).
///
/// `progress` is called as each phase starts.
pub fn run_procedure(
    scene: &Scene,
    origin: &str,
    options: &ProcedureOptions,
    progress: &mut dyn FnMut(Stage),
) -> Result<Outcome, ProcedureError> {
    let hand = scene.hand(origin)?;
    scene.grasp.validate(origin)?;
    let settings = &scene.grasp;
    let mut timings = Timings::default();
    let motion_err = |error| {
        ProcedureError::Sim(SimError::Motion {
            origin: origin.to_string(),
            error,
        })
    };

    // 1. Sensing.
    progress(Stage::Sensing);
    let clock = Instant::now();
    let perimeters = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let l = hand.object.perimeter();
    let (rolling, mut states) = roll_scene(scene, hand.clone()).map_err(motion_err)?;
    let (mut measurements, mut warnings) = read_sensors(scene, &rolling, &states);
    let loc_err = |error| ProcedureError::Localization {
        origin: origin.to_string(),
        error,
    };
    let stop = match options.stop_when_certain {
        None => None,
        Some(tolerance) => {
            // The states do not depend on when sensing stops: simulate the whole phase, then
            // keep the samples the hand would have taken.
            let full_samples = states.len();
            let stop_options = StopOptions {
                tolerance,
                ..StopOptions::default()
            };
            let fed = feed(&hand, &measurements, scene, &stop_options).map_err(loc_err)?;
            let taken = fed.updates.len().max(1);
            states.truncate(taken);
            measurements.samples.truncate(taken);
            warnings.retain(|w| w.sample < taken);
            Some(SensingStop {
                tolerance,
                certain: fed.certain,
                samples: taken,
                seconds: measurements.samples.last().map_or(0.0, |m| m.t),
                duration: scene.sensing.duration,
                full_samples,
                update_total: fed.updates.iter().map(|u| u.elapsed.as_secs_f64()).sum(),
                update_max: fed
                    .updates
                    .iter()
                    .map(|u| u.elapsed.as_secs_f64())
                    .fold(0.0, f64::max),
            })
        }
    };
    let end = *states.last().ok_or_else(|| {
        ProcedureError::Sim(SimError::InvalidScene {
            origin: origin.to_string(),
            field: "sensing".into(),
            reason: "no sample times".into(),
        })
    })?;
    timings.sensing = clock.elapsed().as_secs_f64();

    // 2. Localization.
    progress(Stage::Localization);
    let clock = Instant::now();
    let samples = measurements.estimation_samples();
    let mut strategy = options
        .strategy
        .or(settings.strategy)
        .unwrap_or_else(|| Strategy::for_samples(&samples));
    if let Strategy::Fused(fused) = &mut strategy {
        fused.offset_noise = scene.sensing.noise.offset;
    }
    let localize_options = LocalizeOptions::new(strategy).with_noise(NoiseModel::new(
        scene.sensing.noise.u,
        scene.sensing.noise.theta,
    ));
    let localization = Localizer::new(localize_options)
        .and_then(|mut localizer| localizer.localize(&hand, &samples))
        .map_err(loc_err)?;
    timings.localization = clock.elapsed().as_secs_f64();

    let symmetry = symmetry_order(&hand.object);
    let truth_equivalents = equivalents(scene.initial.s, scene.initial.s_bar, symmetry, l);
    let estimate = (localization.s0, localization.s0_bar);
    let (nearest, localization_error) = truth_equivalents
        .iter()
        .enumerate()
        .map(|(i, t)| (i, pair_distance(estimate, *t, l)))
        .fold(
            (0, f64::INFINITY),
            |best, x| if x.1 < best.1 { x } else { best },
        );
    // The symmetry that maps the truth to the image the estimate found: the hand's targets
    // are in the estimate's frame, so the truth's contacts go to the targets moved back by it.
    let step = l / symmetry as f64;
    let symmetry_shift = (
        (nearest / symmetry) as f64 * step,
        (nearest % symmetry) as f64 * step,
    );

    // The paper's Figure 6 (c): one random guess and where a single start from it goes.
    let mut rng = ChaCha8Rng::seed_from_u64(scene.sensing.seed);
    let guess = (rng.random::<f64>() * l, rng.random::<f64>() * l);
    let from_guess = Localizer::new(localize_options.with_strategy(Strategy::SingleStart(
        SingleStartOptions::new(Some(guess), scene.sensing.seed),
    )))
    .and_then(|mut localizer| localizer.localize(&hand, &samples))
    .ok()
    .map(|r| Placement {
        s0: r.s0,
        s0_bar: r.s0_bar,
        cost: r.cost,
    });

    // 3. Planning, from the contacts at the end of sensing as the hand knows them.
    progress(Stage::Planning);
    let clock = Instant::now();
    let first = &measurements.samples[0];
    let mut tracker = ContactTracker::new(
        ContactEstimate::from_localization(
            localization.s0,
            localization.s0_bar,
            first.u,
            first.u_bar,
            first.u,
            first.u_bar,
        ),
        perimeters.0,
        perimeters.1,
    );
    let geometry = &hand;
    let model = ObjectMotion::from(&scene.motion);
    let control_options = settings.control_options();
    // The whole sensing phase as the window, however long it was.
    let window = if end.t > 0.0 {
        end.t
    } else {
        scene.sensing.duration
    };
    let mut rate =
        ObjectRateEstimator::new(model, window, None).map_err(|e| ProcedureError::Control {
            origin: origin.to_string(),
            stage: "estimating the object's rate".into(),
            error: e,
        })?;
    for m in &measurements.samples {
        let c = tracker.update(m.u, m.u_bar);
        // Sample times increase strictly (the scene was validated), so this cannot fail; if it
        // did, the control law would estimate the rate from its own observations instead.
        let _ = rate.observe(geometry, m.t, &c, m.theta, m.theta_bar);
    }
    let contacts_at_plan = tracker.current();
    let omega_object_estimate = match model {
        ObjectMotion::Prescribed => Some(rate.measured_rate()),
        ObjectMotion::Gripper => None,
    };
    let ctl_err = |stage: &str, error| ProcedureError::Control {
        origin: origin.to_string(),
        stage: stage.to_string(),
        error,
    };
    let plan = plan_grasp(geometry, &contacts_at_plan, &settings.plan_options())
        .map_err(|e| ctl_err("planning the grasp", e))?;
    timings.planning = clock.elapsed().as_secs_f64();

    // 4. Controlled rolling.
    let kind = options.controller.unwrap_or(settings.controller);
    let start = ControlStart {
        contacts: contacts_at_plan,
        omega_object: omega_object_estimate,
    };
    let grasp_target = (
        wrap(plan.target.0 - symmetry_shift.0, l),
        wrap(plan.target.1 - symmetry_shift.1, l),
    );
    let setup = ControlSetup {
        target: grasp_target,
        rolling: &rolling,
        geometry,
        plan: &plan,
        start: &start,
        model,
        options: &control_options,
        from: end,
        noise: &scene.sensing.noise,
        seed: scene.sensing.seed,
        perimeters,
        origin,
    };
    progress(Stage::Control(kind));
    let clock = Instant::now();
    let control = setup.run(kind)?;
    timings.control = clock.elapsed().as_secs_f64();
    let comparison = if options.compare_control {
        let other = match kind {
            ControlKind::Feedback => ControlKind::OpenLoop,
            ControlKind::OpenLoop => ControlKind::Feedback,
        };
        progress(Stage::Control(other));
        let clock = Instant::now();
        let run = setup.run(other)?;
        timings.comparison = clock.elapsed().as_secs_f64();
        Some(run)
    } else {
        None
    };

    // 5. Grasp check at the true final contacts.
    progress(Stage::Check);
    let clock = Instant::now();
    let check = check_grasp(
        &hand.object,
        control.final_state.s,
        control.final_state.s_bar,
        &settings.check_options(),
    )
    .map_err(|e| ctl_err("checking the grasp", e))?;
    timings.check = clock.elapsed().as_secs_f64();

    Ok(Outcome {
        scene: scene.clone(),
        rolling,
        perimeter: l,
        sensing: SensingRun {
            states,
            measurements,
            warnings,
            stop,
        },
        localization,
        localize_options,
        strategy,
        localization_error,
        symmetry,
        truth_equivalents,
        symmetry_shift,
        grasp_target,
        random_guess: RandomGuess {
            guess,
            result: from_guess,
        },
        contacts_at_plan,
        omega_object_estimate,
        plan,
        control,
        comparison,
        check,
        timings,
    })
}

/// Everything a control run needs, shared by the chosen law and the compared one.
struct ControlSetup<'a> {
    target: (f64, f64),
    rolling: &'a Rolling,
    geometry: &'a Hand,
    plan: &'a GraspPlan,
    start: &'a ControlStart,
    model: ObjectMotion,
    options: &'a ControlOptions,
    from: State,
    noise: &'a Noise,
    seed: u64,
    perimeters: (f64, f64),
    origin: &'a str,
}

/// The noise stream of the control phase: a separate ChaCha8 stream of the scene's seed, so
/// that the sensing data are the same with or without a control phase, and both laws see the
/// same noise.
const CONTROL_NOISE_STREAM: u64 = 1;

impl ControlSetup<'_> {
    fn run(&self, kind: ControlKind) -> Result<ControlRun, ProcedureError> {
        let law_name = kind_name(kind);
        let ctl_err = |error| ProcedureError::Control {
            origin: self.origin.to_string(),
            stage: format!("rolling to the grasp ({law_name} law)"),
            error,
        };
        let mut law: Box<dyn ControlLaw + Send> = control_law(
            kind,
            self.geometry,
            self.plan,
            self.start,
            self.model,
            self.options,
        )
        .map_err(ctl_err)?;
        let dt = law.period();
        let tau = law.tau();
        let n = (tau / dt).round().max(1.0) as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(CONTROL_NOISE_STREAM);
        let mut normal = move || -> f64 { rng.sample(StandardNormal) };
        let t0 = self.from.t;
        let mut state = self.from;
        let mut steps = Vec::with_capacity(n);
        for k in 0..n {
            let obs = Observation {
                t: k as f64 * dt,
                u: wrap(state.u + self.noise.u * normal(), self.perimeters.0),
                u_bar: wrap(state.u_bar + self.noise.u * normal(), self.perimeters.1),
                theta: state.theta + self.noise.theta * normal(),
                theta_bar: state.theta_bar + self.noise.theta * normal(),
            };
            let command = law.command(&obs).map_err(ctl_err)?;
            // The object's true rate: the profile's mean over the step (its angle is then
            // exact at every step end); the gripper model ignores it.
            let (a, b) = (t0 + k as f64 * dt, t0 + (k + 1) as f64 * dt);
            let omega_object = match self.rolling.motion() {
                Motion::Prescribed { omega_object, .. } => {
                    (omega_object.angle(b) - omega_object.angle(a)) / dt
                }
                Motion::Gripper { .. } => 0.0,
            };
            state = self
                .rolling
                .advance(
                    &state,
                    b - state.t,
                    command.omega,
                    command.omega_bar,
                    omega_object,
                )
                .map_err(|error| ProcedureError::Motion {
                    origin: self.origin.to_string(),
                    law: law_name,
                    error,
                })?;
            steps.push(ControlStep { command, state });
        }
        let l = self.geometry.object.perimeter();
        let final_contacts = (wrap(state.s, l), wrap(state.s_bar, l));
        let error = pair_distance(final_contacts, self.target, l);
        Ok(ControlRun {
            kind,
            period: dt,
            tau,
            goal: law.goal(),
            steps,
            final_state: state,
            final_contacts,
            error,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rollgrasp_geometry::Shape;

    fn shape(spec: ShapeSpec) -> Shape {
        spec.build().unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn symmetry_orders_of_known_shapes() {
        assert_eq!(
            symmetry_order(&shape(ShapeSpec::Ellipse { a: 2.0, b: 1.0 })),
            2
        );
        let fig6 = shape(ShapeSpec::ClosedSpline {
            points: FIGURE6_POINTS.to_vec(),
        });
        assert_eq!(symmetry_order(&fig6), 1);
        // A spline through the vertices of a rounded triangle: 3-fold.
        let tri: Vec<(f64, f64)> = (0..9)
            .map(|i| {
                let a = 2.0 * PI * i as f64 / 9.0;
                let r = if i % 3 == 0 { 2.0 } else { 1.5 };
                (r * a.cos(), r * a.sin())
            })
            .collect();
        assert_eq!(
            symmetry_order(&shape(ShapeSpec::ClosedSpline { points: tri })),
            3
        );
    }

    #[test]
    fn equivalents_cover_each_coordinate_independently() {
        let v = equivalents(1.0, 9.0, 2, 10.0);
        assert_eq!(v.len(), 4);
        assert_eq!(v[0], (1.0, 9.0));
        assert!(v.contains(&(6.0, 4.0)) && v.contains(&(1.0, 4.0)) && v.contains(&(6.0, 9.0)));
        assert_eq!(equivalents(1.0, 2.0, 1, 10.0), vec![(1.0, 2.0)]);
        // Distances are taken the short way round, the larger coordinate counting.
        assert!((pair_distance((0.1, 5.0), (9.9, 5.5), 10.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn settings_default_and_validate() {
        let s = GraspSettings::default();
        assert!(s.is_default());
        assert!(s.validate("x").is_ok());
        let bad = GraspSettings {
            mu: -1.0,
            ..s.clone()
        };
        let e = bad.validate("scene.ron").expect_err("negative mu");
        assert!(
            e.to_string().contains("scene.ron") && e.to_string().contains("grasp.mu"),
            "{e}"
        );
        let bad = GraspSettings {
            tau: Some(f64::NAN),
            ..s
        };
        assert!(
            bad.validate("x")
                .expect_err("NaN tau")
                .to_string()
                .contains("grasp.tau")
        );
    }
}
