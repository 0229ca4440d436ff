//! `trajectory.csv`: the whole motion of a `run`, sensing then controlled rolling, one true
//! state per row, for plotting elsewhere.
//!
//! Columns: `t` (seconds), `phase` (`sensing` or `control`), `s`, `s_bar` (the contacts on
//! the object, in `[0, L)`), `u`, `u_bar` (the contacts on the fingers, each in `[0, L_finger)`),
//! `theta`, `theta_bar` (each finger's rotation since `t = 0`, radians, not wrapped),
//! `theta_object` (the object's world orientation, radians). Sensing rows are the sample
//! times; control rows the end of every control step. Numbers are written as the shortest
//! text that reads back as the same `f64`.

use rollgrasp_geometry::{Curve, wrap};
use rollgrasp_kinematics::State;
use rollgrasp_sim::Outcome;

/// The header row.
pub const HEADER: &str = "t,phase,s,s_bar,u,u_bar,theta,theta_bar,theta_object";

/// The file's text for `outcome`.
pub fn trajectory_csv(outcome: &Outcome) -> String {
    let l = outcome.perimeter;
    let hand = outcome.rolling.hand();
    let (lf, lf_bar) = (hand.finger.perimeter(), hand.finger_bar.perimeter());
    let mut text = String::from(HEADER);
    text.push('\n');
    let mut row = |phase: &str, s: &State| {
        text += &format!(
            "{:?},{phase},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            s.t,
            wrap(s.s, l),
            wrap(s.s_bar, l),
            wrap(s.u, lf),
            wrap(s.u_bar, lf_bar),
            s.theta,
            s.theta_bar,
            s.theta_object
        );
    };
    for s in &outcome.sensing.states {
        row("sensing", s);
    }
    for step in &outcome.control.steps {
        row("control", &step.state);
    }
    text
}
