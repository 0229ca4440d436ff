//! The figures of one run of the procedure, from its [`Outcome`].

use super::backend::draw;
use super::scene::wrap_words;
use super::{
    Cone, Configuration, ContactHistory, CostMap, Drawn, Figure6, FigureError, FingerHistory,
    GraspPicture, P2, Phase, ResidualPlot, ScenePanel, Series,
};
use crate::strategy::describe;
use nalgebra::{Isometry2, Point2};
use rollgrasp_estimation::{
    LeastSquaresProblem, Localization, LocalizationProblem, NoiseModel, Strategy,
};
use rollgrasp_geometry::{Curve, Hand, Shape, periodic_distance, wrap};
use rollgrasp_kinematics::{Motion, Profile, Rolling, State, finger_pose_in_object};
use rollgrasp_sim::{MeasurementSample, Outcome, kind_name};
use std::path::Path;

/// Points per outline: smooth at the figures' sizes, cheap to draw.
pub(crate) const OBJECT_POINTS: usize = 240;
pub(crate) const FINGER_POINTS: usize = 96;
/// Cells per axis of the cost map.
const COST_GRID: usize = 120;

/// The file stems of the figures, in the order [`draw_run_figures`] draws them.
pub const FIGURE_STEMS: [&str; 5] = ["overview", "grasp", "contacts", "cost", "residuals"];

/// Draws every figure of the run, for `dir` (SVG and PNG each), in memory: the command writes
/// them with its other files, all or nothing. In the order of [`FIGURE_STEMS`].
pub fn draw_run_figures(outcome: &Outcome, dir: &Path) -> Result<Vec<Drawn>, FigureError> {
    let data = |message: String| FigureError::Data {
        figure: "run".into(),
        message,
    };
    let samples = outcome.sensing.measurements.estimation_samples();
    let hand = outcome.rolling.hand();
    let problem = LocalizationProblem::new(hand, &samples).map_err(|e| data(e.to_string()))?;
    Ok(vec![
        draw(&overview(outcome), dir, FIGURE_STEMS[0])?,
        draw(&grasp(outcome), dir, FIGURE_STEMS[1])?,
        draw(&history(outcome), dir, FIGURE_STEMS[2])?,
        draw(&cost_map(outcome, &problem), dir, FIGURE_STEMS[3])?,
        draw(&residuals(outcome, problem), dir, FIGURE_STEMS[4])?,
    ])
}

/// The animation of the whole run (`animation.svg`): every body in its own frame, moved
/// through the true states of sensing and then of the controlled rolling.
pub fn run_animation(outcome: &Outcome) -> super::animation::Animation {
    use super::animation::{Animation, Frame, MAX_FRAMES, Pose, Stage, spread_indices};
    let hand = outcome.rolling.hand();
    let own = |shape: &Shape, n: usize| outline(shape, &Isometry2::identity(), n);
    let states: Vec<(Stage, &State)> = outcome
        .sensing
        .states
        .iter()
        .map(|s| (Stage::Sensing, s))
        .chain(
            outcome
                .control
                .steps
                .iter()
                .map(|step| (Stage::Control, &step.state)),
        )
        .collect();
    let boundary = outcome.sensing.states.len();
    let chosen = spread_indices(
        states.len(),
        MAX_FRAMES,
        &[boundary.saturating_sub(1), boundary],
    );
    let pose = |iso: &Isometry2<f64>| Pose {
        origin: [iso.translation.vector.x, iso.translation.vector.y],
        angle: iso.rotation.angle(),
    };
    let frames = chosen
        .into_iter()
        .map(|i| {
            let (stage, state) = states[i];
            let poses = outcome.rolling.poses(state);
            Frame {
                t: state.t,
                stage,
                poses: [
                    pose(&poses.object),
                    pose(&poses.finger),
                    pose(&poses.finger_bar),
                ],
                contacts: [state.s, state.s_bar].map(|s| p2(poses.object * hand.object.point(s))),
            }
        })
        .collect();
    let (a, a_bar) = outcome.grasp_target;
    Animation {
        title: format!(
            "Scene \"{}\": sensing, then the {} law rolls to the grasp",
            outcome.scene.name,
            kind_name(outcome.control.kind)
        ),
        outlines: [
            own(&hand.object, OBJECT_POINTS),
            own(&hand.finger, FINGER_POINTS),
            own(&hand.finger_bar, FINGER_POINTS),
        ],
        targets: [a, a_bar].map(|s| p2(hand.object.point(s))),
        frames,
    }
}

pub(crate) fn wrapped(lines: Vec<String>, width: usize) -> Vec<String> {
    lines.iter().flat_map(|l| wrap_words(l, width)).collect()
}

pub(crate) fn p2(p: Point2<f64>) -> P2 {
    [p.x, p.y]
}

pub(crate) fn outline(shape: &Shape, pose: &Isometry2<f64>, n: usize) -> Vec<P2> {
    let l = shape.perimeter();
    (0..n)
        .map(|i| p2(pose * shape.point(l * i as f64 / n as f64)))
        .collect()
}

fn spoke(shape: &Shape, pose: &Isometry2<f64>) -> Option<[P2; 2]> {
    Some([p2(pose * Point2::origin()), p2(pose * shape.point(0.0))])
}

/// The configuration of `hand` with the object at `object_pose` and the fingers at contacts
/// `(u, s)`, `(u_bar, s_bar)`.
pub(crate) fn configuration(
    hand: &Hand,
    object_pose: &Isometry2<f64>,
    contacts: [(f64, f64); 2],
) -> Configuration {
    let fingers = [&hand.finger, &hand.finger_bar];
    let poses = [0, 1].map(|i| {
        object_pose * finger_pose_in_object(&hand.object, fingers[i], contacts[i].0, contacts[i].1)
    });
    Configuration {
        object: outline(&hand.object, object_pose, OBJECT_POINTS),
        object_mark: spoke(&hand.object, object_pose),
        fingers: [0, 1].map(|i| outline(fingers[i], &poses[i], FINGER_POINTS)),
        finger_marks: [0, 1].map(|i| spoke(fingers[i], &poses[i])),
        contacts: [0, 1].map(|i| p2(object_pose * hand.object.point(contacts[i].1))),
    }
}

fn true_configuration(outcome: &Outcome, state: &State) -> Configuration {
    state_configuration(&outcome.rolling, state)
}

/// The configuration of `rolling`'s hand in `state`, every shape at its pose.
pub(crate) fn state_configuration(rolling: &Rolling, state: &State) -> Configuration {
    let pose = rolling.poses(state).object;
    configuration(
        rolling.hand(),
        &pose,
        [(state.u, state.s), (state.u_bar, state.s_bar)],
    )
}

fn rate_words(p: &Profile) -> String {
    match p {
        Profile::Constant(w) => format!("{w:.4} rad/s"),
        Profile::Sine {
            mean,
            amplitude,
            frequency,
            phase,
        } => format!("{mean} + {amplitude} sin(2 pi {frequency} t + {phase}) rad/s"),
        Profile::Steps(steps) => format!("{} steps of constant rate", steps.len()),
    }
}

fn motion_words(outcome: &Outcome) -> String {
    match &outcome.scene.motion {
        Motion::Prescribed {
            omega,
            omega_bar,
            omega_object,
        } => format!(
            "Prescribed motion: F1 turns at {}, F2 at {}, the object at {}.",
            rate_words(omega),
            rate_words(omega_bar),
            rate_words(omega_object)
        ),
        Motion::Gripper { omega, omega_bar } => format!(
            "Parallel gripper (F1 pinned, F2 sliding on the x-axis): F1 turns at {}, F2 at {}; the object's rotation follows.",
            rate_words(omega),
            rate_words(omega_bar)
        ),
    }
}

fn overview(outcome: &Outcome) -> Figure6 {
    let l = outcome.perimeter;
    let states = &outcome.sensing.states;
    let (first, last) = (states[0], states[states.len() - 1]);
    let scene = &outcome.scene;
    let loc = &outcome.localization;
    let u0 = (first.u, first.u_bar);
    let object0 = outcome.rolling.poses(&first).object;
    let object_end = outcome.rolling.poses(&last).object;
    let hand = outcome.rolling.hand();
    let traces = [
        states
            .iter()
            .map(|s| p2(object_end * hand.object.point(s.s)))
            .collect(),
        states
            .iter()
            .map(|s| p2(object_end * hand.object.point(s.s_bar)))
            .collect(),
    ];
    let guess = outcome.random_guess;
    let guess_words = match guess.result {
        Some(p) => format!(
            "guess s0 = {:.3}, s0_bar = {:.3}\none Levenberg-Marquardt start from it ends at ({:.3}, {:.3}), cost {:.2e}",
            guess.guess.0, guess.guess.1, p.s0, p.s0_bar, p.cost
        ),
        None => format!(
            "guess s0 = {:.3}, s0_bar = {:.3}",
            guess.guess.0, guess.guess.1
        ),
    };
    let n = states.len();
    Figure6 {
        title: format!(
            "Scene \"{}\": finger localization by rolling (after the paper's Figure 6)",
            scene.name
        ),
        panels: [
            ScenePanel {
                title: "(a) initial configuration, t = 0".into(),
                subtitle: format!(
                    "true contacts s0 = {:.3}, s0_bar = {:.3}\nobject perimeter L = {l:.4}",
                    first.s, first.s_bar
                ),
                config: true_configuration(outcome, &first),
                ..Default::default()
            },
            ScenePanel {
                title: format!("(b) after sensing, t = {:.2} s", last.t),
                subtitle: format!(
                    "{n} pairs of contacts recorded, every {:.4} s\ndots: where on the object they were",
                    scene.sensing.interval
                ),
                config: true_configuration(outcome, &last),
                traces,
                ..Default::default()
            },
            ScenePanel {
                title: "(c) one random initial guess of the placement at t = 0".into(),
                subtitle: guess_words,
                config: configuration(
                    hand,
                    &object0,
                    [(u0.0, guess.guess.0), (u0.1, guess.guess.1)],
                ),
                ..Default::default()
            },
            ScenePanel {
                title: "(d) the estimate at t = 0 over the truth (dashed)".into(),
                subtitle: format!(
                    "estimate s0 = {:.4}, s0_bar = {:.4}\nerror {:.2e} ({:.1e} L) to the nearest equally good answer",
                    loc.s0,
                    loc.s0_bar,
                    outcome.localization_error,
                    outcome.localization_error / l
                ),
                config: configuration(hand, &object0, [(u0.0, loc.s0), (u0.1, loc.s0_bar)]),
                reference: Some(true_configuration(outcome, &first)),
                ..Default::default()
            },
        ],
        caption: wrapped(
            vec![
                motion_words(outcome),
                format!(
                    "Localization ({}) from the readings and the shapes alone: {} local minima found, {} as good as the best (object symmetry order {}).",
                    describe(&outcome.strategy),
                    loc.solutions.len(),
                    loc.equivalent,
                    outcome.symmetry
                ),
            ],
            150,
        ),
    }
}

fn cones(outcome: &Outcome, state: &State) -> [Cone; 2] {
    let hand = outcome.rolling.hand();
    let pose = outcome.rolling.poses(state).object;
    let half = outcome.check.friction_limit;
    let (a, b) = (hand.object.eval(state.s), hand.object.eval(state.s_bar));
    let axis = |n: nalgebra::Vector2<f64>| {
        let v = pose.rotation * n;
        [v.x, v.y]
    };
    let (angle_a, angle_b) = outcome.check.cone_angles;
    [
        Cone {
            apex: p2(pose * a.point),
            axis: axis(a.normal()),
            half_angle: half,
            contains_chord: angle_a <= half,
        },
        Cone {
            apex: p2(pose * b.point),
            axis: axis(b.normal()),
            half_angle: half,
            contains_chord: angle_b <= half,
        },
    ]
}

fn grasp(outcome: &Outcome) -> GraspPicture {
    let run = &outcome.control;
    let last = run.final_state;
    let l = outcome.perimeter;
    let pose = outcome.rolling.poses(&last).object;
    let (ta, tb) = outcome.grasp_target;
    // The fingers at the targets, each reached by rolling the rest of the way from the final
    // contact (the short way round).
    let da = rollgrasp_geometry::shortest_step(wrap(last.s, l), ta, l);
    let db = rollgrasp_geometry::shortest_step(wrap(last.s_bar, l), tb, l);
    let target = configuration(
        outcome.rolling.hand(),
        &pose,
        [
            (last.u - da, last.s + da),
            (last.u_bar - db, last.s_bar + db),
        ],
    );
    let check = &outcome.check;
    GraspPicture {
        title: format!(
            "Scene \"{}\": the grasp at t = {:.3} s ({} law) {}",
            outcome.scene.name,
            last.t,
            kind_name(run.kind),
            if check.holds { "HOLDS" } else { "FAILS" }
        ),
        panel: ScenePanel {
            title: "true configuration at the end of the controlled rolling".into(),
            subtitle: format!(
                "final s = {:.4}, s_bar = {:.4}; targets {ta:.4}, {tb:.4} (dashed fingers)\nerror {:.2e} ({:.1e} L)",
                run.final_contacts.0,
                run.final_contacts.1,
                run.error,
                run.error / l
            ),
            config: true_configuration(outcome, &last),
            reference: Some(target),
            reference_label: "fingers at the targets (dashed)".into(),
            cones: Some(cones(outcome, &last)),
            ..Default::default()
        },
        caption: [
            format!(
                "Friction cones of half-angle atan(mu) = {:.1} deg (mu = {}): green when the chord lies inside, red when not.",
                check.friction_limit.to_degrees(),
                check.mu
            ),
            format!("Grasp check: {}.", check.reason),
            format!("Plan: {}.", outcome.plan.reason),
        ]
        .iter()
        .flat_map(|l| wrap_words(l, 130))
        .collect(),
    }
}

fn history(outcome: &Outcome) -> ContactHistory {
    let l = outcome.perimeter;
    let states = &outcome.sensing.states;
    let run = &outcome.control;
    let loc = &outcome.localization;
    let first = states[0];
    let shift = outcome.symmetry_shift;
    // The hand's estimates live in the estimate's lift; move them (by the symmetry and by whole
    // laps) onto the truth's so that the curves compare.
    let lift = |est0: f64, true0: f64, g: f64| {
        let e = est0 - g;
        l * ((true0 - e) / l).round() - g
    };
    let lifts = [
        lift(loc.s0, first.s, shift.0),
        lift(loc.s0_bar, first.s_bar, shift.1),
    ];
    let true_s = |st: &State, i: usize| if i == 0 { st.s } else { st.s_bar };
    let est0 = [loc.s0, loc.s0_bar];
    let truth_path = |i: usize| -> Vec<P2> {
        states
            .iter()
            .chain(run.steps.iter().map(|s| &s.state))
            .map(|st| [st.t, true_s(st, i)])
            .collect()
    };
    let sensing_estimate = |i: usize| -> Vec<P2> {
        states
            .iter()
            .map(|st| {
                let du = if i == 0 {
                    st.u - first.u
                } else {
                    st.u_bar - first.u_bar
                };
                [st.t, est0[i] - du + lifts[i]]
            })
            .collect()
    };
    let t0 = states[states.len() - 1].t;
    let control_estimate = |i: usize| -> Vec<P2> {
        run.steps
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let v = if i == 0 { s.command.s } else { s.command.s_bar };
                [t0 + k as f64 * run.period, v + lifts[i]]
            })
            .collect()
    };
    let goal = [run.goal.0 + lifts[0], run.goal.1 + lifts[1]];
    let names = ["F1: contact s", "F2: contact s_bar"];
    let finger = |i: usize| FingerHistory {
        title: format!("finger {} on the object", names[i]),
        y_label: "arc length along the object (unwrapped)".into(),
        series: vec![
            Series {
                label: "true contact".into(),
                points: truth_path(i),
                dashed: false,
            },
            Series {
                label: "hand's estimate (from the localization and the readings)".into(),
                points: sensing_estimate(i)
                    .into_iter()
                    .chain(control_estimate(i))
                    .collect(),
                dashed: true,
            },
        ],
        target: Some((target_label(goal[i], l), goal[i])),
    };
    let mut caption = vec![format!(
        "The {} law rolls both contacts to the targets in tau = {:.3} s at {:.0} Hz; final error {:.2e} ({:.1e} L).",
        kind_name(run.kind),
        run.tau,
        1.0 / run.period,
        run.error,
        run.error / l
    )];
    if let Some(other) = &outcome.comparison {
        caption.push(format!(
            "For comparison, the {} law from the same start ends {:.2e} ({:.1e} L) from the targets.",
            kind_name(other.kind),
            other.error,
            other.error / l
        ));
    }
    ContactHistory {
        title: format!(
            "Scene \"{}\": contact positions along the object's boundary over time",
            outcome.scene.name
        ),
        perimeter: l,
        fingers: [finger(0), finger(1)],
        phases: vec![
            Phase {
                name: "sensing".into(),
                start: 0.0,
                end: t0,
            },
            Phase {
                name: format!("controlled rolling ({} law)", kind_name(run.kind)),
                start: t0,
                end: run.final_state.t,
            },
        ],
        caption: wrapped(caption, 140),
    }
}

/// The legend of a target line drawn at the unwrapped position `goal`: its position on the
/// object, and where the line is when that differs (`0.1013, drawn at 10.0290 = 0.1013 + 1 L`).
fn target_label(goal: f64, l: f64) -> String {
    let wrapped = wrap(goal, l);
    let turns = ((goal - wrapped) / l).round();
    if turns == 0.0 {
        format!("antipodal target {wrapped:.4}")
    } else {
        format!(
            "antipodal target {wrapped:.4}, drawn at {goal:.4} = {wrapped:.4} {} {} L (unwrapped)",
            if turns > 0.0 { "+" } else { "-" },
            turns.abs()
        )
    }
}

fn cost_map(outcome: &Outcome, problem: &LocalizationProblem<'_>) -> CostMap {
    cost_map_of(
        &outcome.scene.name,
        problem,
        &outcome.localization,
        &outcome.strategy,
        &outcome.truth_equivalents,
    )
}

/// The cost (12) of `problem` over all placements, with every minimum of `found`, the
/// estimate, and the `truth`'s equally good answers when known (none for measured data).
pub(crate) fn cost_map_of(
    name: &str,
    problem: &LocalizationProblem<'_>,
    found: &Localization,
    strategy: &Strategy,
    truth: &[(f64, f64)],
) -> CostMap {
    let l = found.perimeter;
    let n = COST_GRID;
    let h = l / n as f64;
    let mut cost = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            cost.push(problem.cost((i as f64 + 0.5) * h, (j as f64 + 0.5) * h));
        }
    }
    let loc = found;
    let minima_words = format!(
        "{} local minima found (white circles), {} as good as the best; the estimate (triangle)",
        loc.solutions.len(),
        loc.equivalent,
    );
    let first_line = if truth.is_empty() {
        format!("{minima_words} (no truth is known for these readings).")
    } else {
        let nearest_truth = truth
            .iter()
            .map(|t| periodic_distance(t.0, loc.s0, l).max(periodic_distance(t.1, loc.s0_bar, l)))
            .fold(f64::INFINITY, f64::min);
        format!("{minima_words} is {nearest_truth:.2e} from the truth (cross).")
    };
    CostMap {
        title: format!("Scene \"{name}\": localization cost (equation 12) over all placements"),
        perimeter: l,
        n,
        cost,
        minima: loc.solutions.iter().map(|p| [p.s0, p.s0_bar]).collect(),
        truth: truth.iter().map(|t| [t.0, t.1]).collect(),
        estimate: [loc.s0, loc.s0_bar],
        caption: wrapped(
            vec![
                first_line,
                format!(
                    "Best cost {:.2e}; the search: {}.{}",
                    loc.cost,
                    describe(strategy),
                    if matches!(strategy, Strategy::Fused(_)) {
                        " The map shows equation (12)'s cost alone; the fused search also weighed the finger offsets."
                    } else {
                        ""
                    }
                ),
            ],
            125,
        ),
    }
}

fn residuals(outcome: &Outcome, problem: LocalizationProblem<'_>) -> ResidualPlot {
    residuals_of(
        &outcome.scene.name,
        problem,
        &outcome.localization,
        &outcome.sensing.measurements.samples,
        &outcome.localize_options.noise,
    )
}

/// Equation (11)'s fit at `found`'s estimate over the `samples` `problem` was built from, with
/// each residual's 1-sigma under `noise`.
pub(crate) fn residuals_of(
    name: &str,
    mut problem: LocalizationProblem<'_>,
    found: &Localization,
    samples: &[MeasurementSample],
    noise: &NoiseModel,
) -> ResidualPlot {
    let loc = found;
    let n = problem.num_equations();
    let mut r = vec![0.0; n];
    problem.residuals(&[loc.s0, loc.s0_bar], &mut r);
    let measured = problem.measured().to_vec();
    let predicted: Vec<f64> = r.iter().zip(&measured).map(|(r, d)| r + d).collect();
    let t: Vec<f64> = samples.iter().skip(1).map(|m| m.t).collect();
    let rms = (r.iter().map(|x| x * x).sum::<f64>() / n.max(1) as f64).sqrt();
    let mut sigma = problem.residual_std(loc.s0, loc.s0_bar, noise);
    // A noise model too large to compute with (1e308) gives no band rather than no figure.
    let band = if sigma.iter().all(|v| v.is_finite()) {
        "grey: each residual's 1-sigma"
    } else {
        sigma.clear();
        "no 1-sigma band: the noise model is too large to compute with"
    };
    ResidualPlot {
        title: format!("Scene \"{name}\": the fit of equation (11) at the estimate"),
        t,
        measured,
        predicted,
        residual: r,
        sigma,
        caption: wrap_words(
            &format!(
                "{n} equations; residual RMS {rms:.2e} rad, cost {:.2e} (noise model: u {}, theta {}; {band}).",
                loc.cost, noise.u, noise.theta
            ),
            125,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::target_label;

    #[test]
    fn a_target_line_says_where_it_is_drawn() {
        let l = 9.927934;
        assert_eq!(target_label(4.9763, l), "antipodal target 4.9763");
        let label = target_label(0.1013 + l, l);
        assert!(
            label.starts_with("antipodal target 0.1013, drawn at 10.0292"),
            "{label}"
        );
        assert!(label.ends_with("+ 1 L (unwrapped)"), "{label}");
        assert!(target_label(0.5 - 2.0 * l, l).contains("- 2 L"));
    }
}
