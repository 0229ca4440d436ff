//! The picture `check` draws of a scene: the object with arc-length ticks, both fingers at
//! `t = 0`, and where the sensing motion takes the contacts on the object.

use super::run::{p2, state_configuration, wrapped};
use super::{GraspPicture, P2, ScenePanel, Tick};
use rollgrasp_geometry::Curve;
use rollgrasp_kinematics::{Rolling, State};

/// The file stem of the picture (`check.svg`, `check.png`).
pub const CHECK_STEM: &str = "check";

/// How many ticks go round the boundary: one every `L / TICKS`.
pub const TICKS: usize = 12;

/// The picture of `rolling`'s hand at `states[0]` (`t = 0`), with a tick every `L / 12` along
/// the object's boundary labelled with its arc length, and the contacts of every state in
/// `states` drawn on the object in its pose at `t = 0` (the paths the sensing motion takes).
/// `title` and `caption` are the picture's words.
pub fn check_picture(
    rolling: &Rolling,
    states: &[State],
    title: String,
    subtitle: String,
    caption: Vec<String>,
) -> GraspPicture {
    let hand = rolling.hand();
    let object = &hand.object;
    let l = object.perimeter();
    let start = states
        .first()
        .copied()
        .unwrap_or_else(|| rolling.initial_state());
    let pose = rolling.poses(&start).object;
    let config = state_configuration(rolling, &start);
    // Tick length: a fortieth of the object's size.
    let (lo, hi) = config.object.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        },
    );
    let size = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let ticks = (0..TICKS)
        .map(|k| {
            let s = l * k as f64 / TICKS as f64;
            let e = object.eval(s);
            // `normal()` points into the object: ticks go outwards.
            let out = pose.rotation * -e.normal();
            let at = pose * e.point;
            let along = |d: f64| -> P2 { [at.x + d * size * out.x, at.y + d * size * out.y] };
            Tick {
                at: p2(at),
                end: along(0.025),
                label_at: along(0.06),
                label: if k == 0 {
                    "s = 0".into()
                } else {
                    format!("{s:.2}")
                },
            }
        })
        .collect();
    let traces = [0, 1].map(|i| {
        states
            .iter()
            .map(|st| p2(pose * object.point(if i == 0 { st.s } else { st.s_bar })))
            .collect()
    });
    GraspPicture {
        title,
        panel: ScenePanel {
            title: format!(
                "t = 0: F1 at s = {:.4}, F2 at s_bar = {:.4}",
                start.s, start.s_bar
            ),
            subtitle,
            config,
            traces,
            ticks,
            ..Default::default()
        },
        caption: wrapped(caption, 130),
    }
}
