//! The two control laws that roll both contacts from the plan's start to its targets.
//!
//! # What a law sees
//!
//! Only what the hand would: at every control step an [`Observation`] (the time since the
//! control started, the two tactile readings as the sensors report them, wrapped, and the two
//! cumulative finger rotations), plus, once at the start, the [`GraspPlan`] and the contact
//! estimate from the localization ([`ControlStart`]). It never sees the simulator's state. It
//! unwraps the readings itself by the shortest step ([`ContactTracker`]) and keeps its own
//! estimate `s = s_start - (u - u_start)` of the object contacts.
//!
//! Each call returns a [`Command`] of finger angular velocities meant to be held for one
//! control period `dt = 1 / rate_hz`. Both laws add to the object's estimated rate
//! ([`ObjectRateEstimator`]) the relative rate that moves the contact: rolling without
//! slipping gives `omega - omega_object = K ds/dt` with `K = k_alpha(u) + k_beta(s)`.
//!
//! # Open loop (the paper's law, corrected)
//!
//! As printed in the paper the law moves each contact from the target `a` to the present
//! position `b`; moving it from `b` to `a` at constant speed in time `tau` needs
//!
//! `omega = omega_object + ((a - b) / tau) (k_alpha(u) + k_beta(b + (a - b) t / tau))`,
//!
//! and likewise for finger 2, then `omega = omega_object` after `tau`. [`OpenLoop`] evaluates
//! it at the start of each step with the **planned** finger position
//! `u = u_b - (a - b) t / tau` as well (the planned path is the law's only notion of where the
//! contacts are); the sensors serve only the estimate of `omega_object`. Errors in the
//! localization, in `omega_object` or from holding the rate over a step therefore accumulate.
//!
//! # Feedback (time to go)
//!
//! [`Feedback`] re-estimates the contacts from the readings at every step and asks each to
//! cover what is left, `a - s`, in the time left, `T = tau - t`, floored at one step:
//! desired speed `v = (a - s) / T`. Because a rate held over a step moves the contact by
//! `d` exactly when `(omega - omega_object) dt = Phi_beta(s, s + d) + Phi_alpha(u - d, u)`
//! (the relative curvature integrated over the step's path, i.e. `K v dt` to first order), the
//! law commands that integral for `d = v dt`. Both contacts then arrive together at `tau`
//! (rounded up to a whole number of steps), and a wrong `omega_object` or localization only
//! leaves the error of the last step, not the sum of all of them. After `tau` it keeps
//! correcting with `T = dt` for `settle` seconds, then holds (`v = 0`). The relative rate is
//! clipped at `saturation * omega_max`, so a large correction cannot spin a finger.

use crate::contact::{ContactEstimate, ContactTracker, relative_curvature};
use crate::error::{ControlError, finite, positive};
use crate::plan::GraspPlan;
use crate::rate::{ObjectMotion, ObjectRateEstimator};
use rollgrasp_geometry::Hand;
use rollgrasp_geometry::{Curve, Shape};
use serde::{Deserialize, Serialize};

/// Which control law rolls the fingers to the grasp (a scene field; default `Feedback`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ControlKind {
    /// The paper's open-loop law, corrected to move from `b` to `a` ([`OpenLoop`]).
    OpenLoop,
    /// Time-to-go feedback on the tactile readings ([`Feedback`]).
    #[default]
    Feedback,
}

/// Options of the control loop (all optional in a scene, with these defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlOptions {
    /// Control rate, Hz: the law is called and its command held every `1 / rate_hz` seconds
    /// (default 200).
    pub rate_hz: f64,
    /// Time to reach the targets, seconds; `None` (default) takes the plan's `tau`, which
    /// respects the angular-speed limit. Rounded up to a whole number of control periods.
    pub tau: Option<f64>,
    /// Window, seconds, over which the object's orientation is fitted to estimate its rate
    /// under `Prescribed` (default 0.1).
    pub rate_window: f64,
    /// The feedback law clips `|omega - omega_object|` at this multiple of the plan's
    /// `omega_max` (default 2).
    pub saturation: f64,
    /// How long, seconds, the feedback law keeps correcting after `tau` before it holds
    /// (default 0.05).
    pub settle: f64,
}

impl Default for ControlOptions {
    fn default() -> ControlOptions {
        ControlOptions {
            rate_hz: 200.0,
            tau: None,
            rate_window: 0.1,
            saturation: 2.0,
            settle: 0.05,
        }
    }
}

impl ControlOptions {
    /// Checks every option's range.
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("control.rate_hz", self.rate_hz)?;
        if let Some(t) = self.tau {
            positive("control.tau", t)?;
        }
        positive("control.rate_window", self.rate_window)?;
        positive("control.saturation", self.saturation)?;
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            return Err(ControlError::InvalidOption {
                field: "control.settle",
                value: self.settle,
                reason: "must be finite and not negative",
            });
        }
        Ok(())
    }

    /// The control period `1 / rate_hz`, seconds.
    pub fn period(&self) -> f64 {
        1.0 / self.rate_hz
    }
}

/// What the hand reads at one control step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Time since the control started, seconds (increasing from call to call).
    pub t: f64,
    /// Finger 1's tactile reading, as the sensor reports it (wrapped into `[0, L_finger)`).
    pub u: f64,
    /// Finger 2's tactile reading, as reported.
    pub u_bar: f64,
    /// Finger 1's cumulative rotation, radians (any fixed origin).
    pub theta: f64,
    /// Finger 2's cumulative rotation, radians.
    pub theta_bar: f64,
}

/// The finger angular velocities to hold over the next control period, with what the law
/// based them on (for reports and plots).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Finger 1's angular velocity, rad/s.
    pub omega: f64,
    /// Finger 2's angular velocity, rad/s.
    pub omega_bar: f64,
    /// The object's angular velocity the law assumed, rad/s.
    pub omega_object: f64,
    /// The law's estimate of finger 1's object contact from the readings (unwrapped).
    pub s: f64,
    /// The law's estimate of finger 2's object contact from the readings (unwrapped).
    pub s_bar: f64,
}

/// Where the control starts, as the hand knows it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControlStart {
    /// The contacts at the control start, from the localization
    /// ([`ContactEstimate::from_localization`]); `u`, `u_bar` are the readings then.
    pub contacts: ContactEstimate,
    /// The object's rate to assume until the control's own observations span half the rate
    /// window (under `Prescribed`), e.g. estimated over the sensing phase; `None` differences
    /// the first two observations instead.
    pub omega_object: Option<f64>,
}

/// A control law: one command per observation.
pub trait ControlLaw {
    /// The command for the period starting at `obs.t`.
    ///
    /// Errors: a non-finite observation, or a time not after the previous one.
    fn command(&mut self, obs: &Observation) -> Result<Command, ControlError>;

    /// Which law this is.
    fn kind(&self) -> ControlKind;

    /// The control period, seconds.
    fn period(&self) -> f64;

    /// The arrival time actually used: the requested `tau` rounded up to whole periods.
    fn tau(&self) -> f64;

    /// The unwrapped goal positions `(b + Delta, b_bar + Delta_bar)` on the object.
    fn goal(&self) -> (f64, f64);
}

/// State shared by both laws.
#[derive(Debug, Clone)]
struct Core {
    hand: Hand,
    start: ContactEstimate,
    goal: (f64, f64),
    tau: f64,
    dt: f64,
    limit: f64,
    settle: f64,
    tracker: ContactTracker,
    estimator: ObjectRateEstimator,
    last_t: Option<f64>,
}

impl Core {
    fn new(
        hand: &Hand,
        plan: &GraspPlan,
        start: &ControlStart,
        model: ObjectMotion,
        options: &ControlOptions,
    ) -> Result<Core, ControlError> {
        options.validate()?;
        start.contacts.validate(0.0)?;
        positive("plan.tau", plan.tau)?;
        positive("plan.omega_max", plan.omega_max)?;
        let dt = options.period();
        let requested = options.tau.unwrap_or(plan.tau);
        // A hair below a whole number of periods counts as that number.
        let steps = ((requested / dt) - 1e-9).ceil().max(1.0);
        let tau = steps * dt;
        let (g, g_bar) = (
            start.contacts.s + plan.delta.0,
            start.contacts.s_bar + plan.delta.1,
        );
        // Keep the plan's targets even if the start was re-estimated since planning: the goal
        // is the plan's target in the lift nearest the planned displacement.
        let goal = (
            g + rollgrasp_geometry::shortest_step(g, plan.goal().0, hand.object.perimeter()),
            g_bar
                + rollgrasp_geometry::shortest_step(g_bar, plan.goal().1, hand.object.perimeter()),
        );
        let limit = options.saturation * plan.omega_max * (plan.tau / tau).max(1.0);
        Ok(Core {
            hand: hand.clone(),
            start: start.contacts,
            goal,
            tau,
            dt,
            limit,
            settle: options.settle,
            tracker: ContactTracker::new(
                start.contacts,
                hand.finger.perimeter(),
                hand.finger_bar.perimeter(),
            ),
            estimator: ObjectRateEstimator::new(model, options.rate_window, start.omega_object)?,
            last_t: None,
        })
    }

    /// Takes the readings in: unwraps them and feeds the rate estimator.
    fn sense(&mut self, obs: &Observation) -> Result<ContactEstimate, ControlError> {
        let t = finite("observation t", obs.t, obs.t)?;
        finite("observation u", obs.u, t)?;
        finite("observation u_bar", obs.u_bar, t)?;
        finite("observation theta", obs.theta, t)?;
        finite("observation theta_bar", obs.theta_bar, t)?;
        if let Some(previous) = self.last_t {
            if t <= previous {
                return Err(ControlError::TimeNotIncreasing { previous, t });
            }
        }
        self.last_t = Some(t);
        let c = self.tracker.update(obs.u, obs.u_bar);
        self.estimator
            .observe(&self.hand, t, &c, obs.theta, obs.theta_bar)?;
        Ok(c)
    }

    fn command(&self, c: &ContactEstimate, at: &ContactEstimate, w: (f64, f64)) -> Command {
        let oo = self.estimator.estimate(&self.hand, at, w);
        Command {
            omega: oo + w.0,
            omega_bar: oo + w.1,
            omega_object: oo,
            s: c.s,
            s_bar: c.s_bar,
        }
    }
}

/// The relative rate that, held for `dt`, moves the contact from `(u, s)` by `d` along the
/// object: `(Phi_beta(s, s + d) + Phi_alpha(u - d, u)) / dt`.
fn step_rate(object: &Shape, finger: &Shape, u: f64, s: f64, d: f64, dt: f64) -> f64 {
    (object.total_curvature(s, s + d) + finger.total_curvature(u - d, u)) / dt
}

/// The paper's open-loop law, corrected (module docs).
#[derive(Debug, Clone)]
pub struct OpenLoop {
    core: Core,
}

impl OpenLoop {
    /// The law for `plan`, starting from `start`, under the motion model `model`.
    ///
    /// Errors: bad options, a non-finite start, a plan with a non-positive `tau`.
    pub fn new(
        hand: &Hand,
        plan: &GraspPlan,
        start: &ControlStart,
        model: ObjectMotion,
        options: &ControlOptions,
    ) -> Result<OpenLoop, ControlError> {
        Ok(OpenLoop {
            core: Core::new(hand, plan, start, model, options)?,
        })
    }
}

impl ControlLaw for OpenLoop {
    fn command(&mut self, obs: &Observation) -> Result<Command, ControlError> {
        let c = self.core.sense(obs)?;
        let k = &self.core;
        let (b, b_bar) = (k.start.s, k.start.s_bar);
        let (da, da_bar) = (k.goal.0 - b, k.goal.1 - b_bar);
        let f = (obs.t / k.tau).clamp(0.0, 1.0);
        let planned = ContactEstimate {
            s: b + da * f,
            u: k.start.u - da * f,
            s_bar: b_bar + da_bar * f,
            u_bar: k.start.u_bar - da_bar * f,
        };
        let w = if obs.t < k.tau {
            let o = &k.hand.object;
            (
                da / k.tau * relative_curvature(o, &k.hand.finger, planned.u, planned.s),
                da_bar / k.tau
                    * relative_curvature(o, &k.hand.finger_bar, planned.u_bar, planned.s_bar),
            )
        } else {
            (0.0, 0.0)
        };
        Ok(k.command(&c, &planned, w))
    }

    fn kind(&self) -> ControlKind {
        ControlKind::OpenLoop
    }

    fn period(&self) -> f64 {
        self.core.dt
    }

    fn tau(&self) -> f64 {
        self.core.tau
    }

    fn goal(&self) -> (f64, f64) {
        self.core.goal
    }
}

/// Time-to-go feedback on the tactile readings (module docs).
#[derive(Debug, Clone)]
pub struct Feedback {
    core: Core,
}

impl Feedback {
    /// The law for `plan`, starting from `start`, under the motion model `model`.
    ///
    /// Errors: bad options, a non-finite start, a plan with a non-positive `tau`.
    pub fn new(
        hand: &Hand,
        plan: &GraspPlan,
        start: &ControlStart,
        model: ObjectMotion,
        options: &ControlOptions,
    ) -> Result<Feedback, ControlError> {
        Ok(Feedback {
            core: Core::new(hand, plan, start, model, options)?,
        })
    }
}

impl ControlLaw for Feedback {
    fn command(&mut self, obs: &Observation) -> Result<Command, ControlError> {
        let c = self.core.sense(obs)?;
        let k = &self.core;
        let dt = k.dt;
        // Half a period of slack so that the step starting at tau + settle already holds.
        let (d, d_bar) = if obs.t < k.tau + k.settle - 0.5 * dt {
            let togo = (k.tau - obs.t).max(dt);
            (
                (k.goal.0 - c.s) * dt / togo,
                (k.goal.1 - c.s_bar) * dt / togo,
            )
        } else {
            (0.0, 0.0)
        };
        let o = &k.hand.object;
        let w = (
            step_rate(o, &k.hand.finger, c.u, c.s, d, dt).clamp(-k.limit, k.limit),
            step_rate(o, &k.hand.finger_bar, c.u_bar, c.s_bar, d_bar, dt).clamp(-k.limit, k.limit),
        );
        Ok(k.command(&c, &c, w))
    }

    fn kind(&self) -> ControlKind {
        ControlKind::Feedback
    }

    fn period(&self) -> f64 {
        self.core.dt
    }

    fn tau(&self) -> f64 {
        self.core.tau
    }

    fn goal(&self) -> (f64, f64) {
        self.core.goal
    }
}

/// Builds the law of the given kind, boxed, for a procedure that chooses it at run time.
pub fn control_law(
    kind: ControlKind,
    hand: &Hand,
    plan: &GraspPlan,
    start: &ControlStart,
    model: ObjectMotion,
    options: &ControlOptions,
) -> Result<Box<dyn ControlLaw + Send>, ControlError> {
    Ok(match kind {
        ControlKind::OpenLoop => Box::new(OpenLoop::new(hand, plan, start, model, options)?),
        ControlKind::Feedback => Box::new(Feedback::new(hand, plan, start, model, options)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{GraspPlanner, PlanOptions};
    use crate::test_support::{FIGURE6_CONTACTS, figure6};
    use rollgrasp_geometry::{periodic_distance, wrap};

    /// The exact effect of holding the relative rate `w` for `dt` on one contact under
    /// `Prescribed`: the displacement `d` with `Phi_beta(s, s + d) + Phi_alpha(u - d, u) = w dt`,
    /// found by Newton (the left side grows with `d` at rate `K > 0`). A stand-in for the
    /// kinematics layer's integrator that is independent of the law's own formulas only in
    /// that it solves for `d` rather than evaluating the rate.
    fn roll(hand: &Hand, finger: &Shape, u: f64, s: f64, w: f64, dt: f64) -> f64 {
        let o = &hand.object;
        let mut d = w * dt / relative_curvature(o, finger, u, s);
        for _ in 0..50 {
            let f = o.total_curvature(s, s + d) + finger.total_curvature(u - d, u) - w * dt;
            let k = relative_curvature(o, finger, u - d, s + d);
            let step = f / k;
            d -= step;
            if step.abs() < 1e-15 {
                break;
            }
        }
        d
    }

    struct Truth {
        u: f64,
        u_bar: f64,
        s: f64,
        s_bar: f64,
        theta: f64,
        theta_bar: f64,
    }

    /// Runs `law` from `truth` against a constant object rate; returns the true final contacts.
    fn run(hand: &Hand, law: &mut dyn ControlLaw, mut x: Truth, omega_object: f64) -> Truth {
        let dt = law.period();
        let steps = ((law.tau() + 0.1) / dt).round() as usize;
        let lf = hand.finger.perimeter();
        for k in 0..steps {
            let obs = Observation {
                t: k as f64 * dt,
                u: wrap(x.u, lf),
                u_bar: wrap(x.u_bar, lf),
                theta: x.theta,
                theta_bar: x.theta_bar,
            };
            let cmd = law.command(&obs).unwrap_or_else(|e| panic!("{e}"));
            let d = roll(hand, &hand.finger, x.u, x.s, cmd.omega - omega_object, dt);
            let db = roll(
                hand,
                &hand.finger_bar,
                x.u_bar,
                x.s_bar,
                cmd.omega_bar - omega_object,
                dt,
            );
            x.u -= d;
            x.s += d;
            x.u_bar -= db;
            x.s_bar += db;
            x.theta += cmd.omega * dt;
            x.theta_bar += cmd.omega_bar * dt;
        }
        x
    }

    fn error(hand: &Hand, plan: &GraspPlan, x: &Truth) -> f64 {
        let l = hand.object.perimeter();
        periodic_distance(x.s, plan.target.0, l).max(periodic_distance(x.s_bar, plan.target.1, l))
    }

    fn setup(offset: f64) -> (Hand, GraspPlan, ControlStart, Truth) {
        let hand = figure6();
        let truth = Truth {
            u: FIGURE6_CONTACTS.u,
            u_bar: FIGURE6_CONTACTS.u_bar,
            s: FIGURE6_CONTACTS.s,
            s_bar: FIGURE6_CONTACTS.s_bar,
            theta: 5.0,
            theta_bar: -2.0,
        };
        let estimate = ContactEstimate {
            u: truth.u,
            u_bar: truth.u_bar,
            s: truth.s + offset,
            s_bar: truth.s_bar - offset,
        };
        let planner =
            GraspPlanner::new(&hand, PlanOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let plan = planner.plan(&estimate).unwrap_or_else(|e| panic!("{e}"));
        let start = ControlStart {
            contacts: estimate,
            omega_object: None,
        };
        (hand, plan, start, truth)
    }

    #[test]
    fn feedback_lands_exactly_and_open_loop_close_with_exact_localization() {
        let (hand, plan, start, truth) = setup(0.0);
        let opts = ControlOptions::default();
        let model = ObjectMotion::Prescribed;
        let mut fb =
            Feedback::new(&hand, &plan, &start, model, &opts).unwrap_or_else(|e| panic!("{e}"));
        let x = run(&hand, &mut fb, truth, -0.4);
        let e_fb = error(&hand, &plan, &x);
        let (_, _, _, truth) = setup(0.0);
        let mut ol =
            OpenLoop::new(&hand, &plan, &start, model, &opts).unwrap_or_else(|e| panic!("{e}"));
        let x = run(&hand, &mut ol, truth, -0.4);
        let e_ol = error(&hand, &plan, &x);
        eprintln!("exact localization: feedback error {e_fb:.3e}, open loop {e_ol:.3e}");
        assert!(e_fb < 1e-9, "feedback error {e_fb}");
        // Sampling K at the start of each step makes the open loop's contacts drift.
        assert!(e_ol > e_fb && e_ol < 0.05, "open-loop error {e_ol}");
    }

    #[test]
    fn feedback_keeps_a_localization_error_from_growing() {
        let delta = 1e-3;
        let (hand, plan, start, truth) = setup(delta);
        let opts = ControlOptions::default();
        let model = ObjectMotion::Prescribed;
        let mut fb =
            Feedback::new(&hand, &plan, &start, model, &opts).unwrap_or_else(|e| panic!("{e}"));
        let x = run(&hand, &mut fb, truth, -0.4);
        let e_fb = error(&hand, &plan, &x);
        eprintln!("localization off by {delta}: feedback error {e_fb:.3e}");
        // The hand cannot see its own localization error, but it must not add to it.
        assert!(
            e_fb < 1.01 * delta && e_fb > 0.99 * delta,
            "feedback error {e_fb}"
        );
    }

    #[test]
    fn a_wrong_object_rate_prior_is_corrected_by_the_estimator_and_the_feedback() {
        let (hand, plan, mut start, truth) = setup(0.0);
        start.omega_object = Some(0.3);
        let opts = ControlOptions::default();
        let mut fb = Feedback::new(&hand, &plan, &start, ObjectMotion::Prescribed, &opts)
            .unwrap_or_else(|e| panic!("{e}"));
        let x = run(&hand, &mut fb, truth, -0.4);
        assert!(error(&hand, &plan, &x) < 1e-9);
    }

    #[test]
    fn observations_must_be_finite_and_in_time_order() {
        let (hand, plan, start, _) = setup(0.0);
        let mut fb = Feedback::new(
            &hand,
            &plan,
            &start,
            ObjectMotion::Prescribed,
            &ControlOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let obs = Observation {
            t: 0.0,
            u: FIGURE6_CONTACTS.u,
            u_bar: FIGURE6_CONTACTS.u_bar,
            theta: 0.0,
            theta_bar: 0.0,
        };
        assert!(fb.command(&obs).is_ok());
        assert!(matches!(
            fb.command(&obs),
            Err(ControlError::TimeNotIncreasing { .. })
        ));
        let bad = Observation {
            t: 1.0,
            u: f64::NAN,
            ..obs
        };
        assert!(matches!(
            fb.command(&bad),
            Err(ControlError::NonFinite { .. })
        ));
        let opts = ControlOptions {
            rate_hz: 0.0,
            ..ControlOptions::default()
        };
        assert!(OpenLoop::new(&hand, &plan, &start, ObjectMotion::Prescribed, &opts).is_err());
    }

    #[test]
    fn tau_is_rounded_up_to_whole_periods() {
        let (hand, plan, start, _) = setup(0.0);
        let opts = ControlOptions {
            tau: Some(1.0012),
            ..ControlOptions::default()
        };
        let law = control_law(
            ControlKind::OpenLoop,
            &hand,
            &plan,
            &start,
            ObjectMotion::Prescribed,
            &opts,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!((law.tau() - 1.005).abs() < 1e-12, "tau {}", law.tau());
        assert_eq!(law.kind(), ControlKind::OpenLoop);
        assert_eq!(ControlKind::default(), ControlKind::Feedback);
    }
}
