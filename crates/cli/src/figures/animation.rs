//! `animation.svg`: the whole procedure as a self-contained animated SVG, sensing and then the
//! controlled rolling to the grasp, in the world frame.
//!
//! The file needs no script and no external resource: each body (the object, finger 1,
//! finger 2) is drawn once in its own frame and moved by SMIL `animateTransform` elements
//! (a translation, then a rotation), and the contact points by `animate` on their centres.
//! Every browser that shows SVG plays it, and it keeps working as an `<img>` or inline in
//! `report.html`. The frames are the states of the run at their simulated times (`keyTimes`),
//! at most [`MAX_FRAMES`] of them, so the file stays small for long runs; the animation plays
//! in [`play_seconds`] and holds the last frame for [`HOLD_SECONDS`] before it repeats.

use super::P2;
use std::fmt::Write as _;

/// The most frames written: enough for smooth motion, and the file stays under a megabyte.
pub const MAX_FRAMES: usize = 400;

/// How long the last frame (the grasp) is held before the animation repeats, seconds.
pub const HOLD_SECONDS: f64 = 1.5;

/// Width of the picture, in SVG user units (pixels at 100 %).
const WIDTH: f64 = 720.0;
/// Height of the title band above the drawing and of the time bar below it.
const TITLE_BAND: f64 = 56.0;
const BAR_BAND: f64 = 44.0;

/// A rigid pose in the world frame: translation and rotation angle (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The frame origin in the world.
    pub origin: P2,
    /// The rotation, radians; consecutive frames are unwrapped so that the motion turns the
    /// short way.
    pub angle: f64,
}

impl Pose {
    fn apply(&self, p: P2) -> P2 {
        let (s, c) = self.angle.sin_cos();
        [
            self.origin[0] + c * p[0] - s * p[1],
            self.origin[1] + s * p[0] + c * p[1],
        ]
    }
}

/// Which part of the procedure a frame belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The sensing motion, while the tactile readings are recorded.
    Sensing,
    /// The controlled rolling to the grasp.
    Control,
}

/// One state of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Simulated time, seconds.
    pub t: f64,
    /// The part of the procedure.
    pub stage: Stage,
    /// World poses of the object, finger 1 and finger 2.
    pub poses: [Pose; 3],
    /// The two contact points in the world.
    pub contacts: [P2; 2],
}

/// Everything the animation draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    /// The title line (the scene's name and what ran).
    pub title: String,
    /// The outlines of the object, finger 1 and finger 2, each in its own frame (closed
    /// polylines).
    pub outlines: [Vec<P2>; 3],
    /// The grasp targets on the object, in the object's frame.
    pub targets: [P2; 2],
    /// The frames, in time order (at least one).
    pub frames: Vec<Frame>,
}

/// How long one pass of the motion plays, seconds: the simulated time, kept between 4 and
/// 20 seconds so that a short run can be followed and a long one does not drag.
pub fn play_seconds(simulated: f64) -> f64 {
    if simulated.is_finite() {
        simulated.clamp(4.0, 20.0)
    } else {
        4.0
    }
}

/// At most `max` indices of `0..n`, evenly spread, with the first and the last, and every index
/// in `keep`.
pub fn spread_indices(n: usize, max: usize, keep: &[usize]) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let max = max.max(2);
    let mut chosen: Vec<usize> = if n <= max {
        (0..n).collect()
    } else {
        (0..max).map(|i| i * (n - 1) / (max - 1)).collect()
    };
    chosen.extend(keep.iter().copied().filter(|&k| k < n));
    chosen.sort_unstable();
    chosen.dedup();
    chosen
}

/// Unwraps consecutive angles so that no step is longer than half a turn.
fn unwrap_angles(angles: &mut [f64]) {
    for i in 1..angles.len() {
        let step = angles[i] - angles[i - 1];
        let turns = (step / std::f64::consts::TAU).round();
        angles[i] -= turns * std::f64::consts::TAU;
    }
}

/// A number with `digits` decimals, without a trailing `-0`.
fn num(x: f64, digits: usize) -> String {
    let text = format!("{x:.digits$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        text
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Animation {
    /// The SVG document.
    ///
    /// Errors: no frame, or a non-finite time, pose or point (the message names which).
    pub fn svg(&self) -> Result<String, String> {
        let (first, last) = match (self.frames.first(), self.frames.last()) {
            (Some(f), Some(l)) => (f, l),
            _ => return Err("the animation has no frame".into()),
        };
        let finite = |p: &P2| p[0].is_finite() && p[1].is_finite();
        for (i, f) in self.frames.iter().enumerate() {
            let poses_ok = f
                .poses
                .iter()
                .all(|p| finite(&p.origin) && p.angle.is_finite());
            if !f.t.is_finite() || !poses_ok || !f.contacts.iter().all(finite) {
                return Err(format!(
                    "frame {i} (t = {}) has a non-finite time, pose or contact",
                    f.t
                ));
            }
        }
        if !self.outlines.iter().flatten().all(finite) || !self.targets.iter().all(finite) {
            return Err("an outline or target point is not finite".into());
        }
        // Bounds over every frame, so that nothing leaves the picture.
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for f in &self.frames {
            for (body, pose) in self.outlines.iter().zip(&f.poses) {
                for p in body {
                    let q = pose.apply(*p);
                    for k in 0..2 {
                        lo[k] = lo[k].min(q[k]);
                        hi[k] = hi[k].max(q[k]);
                    }
                }
            }
        }
        if !(lo[0].is_finite() && hi[0].is_finite() && lo[1].is_finite() && hi[1].is_finite()) {
            return Err("the outlines are empty".into());
        }
        let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
        let pad = 0.05 * size;
        let (x0, y0) = (lo[0] - pad, lo[1] - pad);
        let (w, h) = (hi[0] - lo[0] + 2.0 * pad, hi[1] - lo[1] + 2.0 * pad);
        let draw_h = (WIDTH * h / w).clamp(240.0, 720.0);
        let total_h = TITLE_BAND + draw_h + BAR_BAND;
        // Four significant digits of the picture's size.
        let digits = (4.0 - size.log10().floor()).clamp(0.0, 12.0) as usize;
        let n = |x: f64| num(x, digits);

        let simulated = last.t - first.t;
        let play = play_seconds(simulated);
        let dur = play + HOLD_SECONDS;
        let key = |t: f64| {
            if simulated > 0.0 {
                ((t - first.t) / simulated * play / dur).clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        // Frames with a key time, strictly increasing, then the held last frame at 1.
        let mut keys: Vec<f64> = Vec::with_capacity(self.frames.len() + 1);
        let mut frames: Vec<&Frame> = Vec::with_capacity(self.frames.len() + 1);
        for f in &self.frames {
            let k = key(f.t);
            if keys.last().is_none_or(|&prev| k > prev) {
                keys.push(k);
                frames.push(f);
            }
        }
        if keys.last().is_some_and(|&k| k < 1.0) {
            keys.push(1.0);
            frames.push(last);
        }
        let key_times = keys
            .iter()
            .map(|k| num(*k, 6))
            .collect::<Vec<_>>()
            .join(";");
        let mut angles: [Vec<f64>; 3] =
            std::array::from_fn(|b| frames.iter().map(|f| f.poses[b].angle).collect::<Vec<_>>());
        for a in &mut angles {
            unwrap_angles(a);
        }
        let timing = format!(
            "dur=\"{}s\" keyTimes=\"{key_times}\" repeatCount=\"indefinite\"",
            num(dur, 3)
        );

        let mut svg = String::new();
        let _ = writeln!(
            svg,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{}\" viewBox=\"0 0 {WIDTH} {}\" font-family=\"DejaVu Sans, sans-serif\">",
            num(total_h, 1),
            num(total_h, 1)
        );
        let _ = writeln!(svg, "<title>{}</title>", escape(&self.title));
        let _ = writeln!(
            svg,
            "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n<text x=\"12\" y=\"24\" font-size=\"16\">{}</text>",
            escape(&self.title)
        );
        let speed = if simulated > 0.0 {
            simulated / play
        } else {
            1.0
        };
        let _ = writeln!(
            svg,
            "<text x=\"12\" y=\"44\" font-size=\"12\" fill=\"#444444\">{} s of motion shown in {} s ({}x real time); F1 orange, F2 green, targets as crosses</text>",
            num(simulated, 2),
            num(play, 1),
            num(speed, 2)
        );
        // The drawing, in world coordinates with y up.
        let _ = writeln!(
            svg,
            "<svg x=\"0\" y=\"{TITLE_BAND}\" width=\"{WIDTH}\" height=\"{}\" viewBox=\"{} {} {} {}\" preserveAspectRatio=\"xMidYMid meet\">\n<g transform=\"scale(1,-1)\">",
            num(draw_h, 1),
            n(x0),
            n(-(y0 + h)),
            n(w),
            n(h)
        );
        let styles = [
            ("object", "#dbe6f4", "#1f4e79"),
            ("finger 1", "#f9d9bd", "#c05a00"),
            ("finger 2", "#c8ecd3", "#1e7b3c"),
        ];
        for (b, (name, fill, stroke)) in styles.iter().enumerate() {
            let origins = frames
                .iter()
                .map(|f| format!("{},{}", n(f.poses[b].origin[0]), n(f.poses[b].origin[1])))
                .collect::<Vec<_>>()
                .join(";");
            let rotations = angles[b]
                .iter()
                .map(|a| num(a.to_degrees(), 3))
                .collect::<Vec<_>>()
                .join(";");
            let points = self.outlines[b]
                .iter()
                .map(|p| format!("{},{}", n(p[0]), n(p[1])))
                .collect::<Vec<_>>()
                .join(" ");
            let _ = writeln!(
                svg,
                "<g id=\"{}\"><animateTransform attributeName=\"transform\" type=\"translate\" values=\"{origins}\" {timing}/>\n<g><animateTransform attributeName=\"transform\" type=\"rotate\" values=\"{rotations}\" {timing}/>\n<polygon points=\"{points}\" fill=\"{fill}\" stroke=\"{stroke}\" stroke-width=\"2\" vector-effect=\"non-scaling-stroke\"><title>{name}</title></polygon>",
                name.replace(' ', "-"),
            );
            // A spoke from the frame origin to the outline's first point shows the turning.
            if let Some(p) = self.outlines[b].first() {
                let _ = writeln!(
                    svg,
                    "<line x1=\"0\" y1=\"0\" x2=\"{}\" y2=\"{}\" stroke=\"{stroke}\" stroke-width=\"1\" vector-effect=\"non-scaling-stroke\"/>",
                    n(p[0]),
                    n(p[1])
                );
            }
            if b == 0 {
                let arm = 0.025 * size;
                for (t, colour) in self.targets.iter().zip(["#c05a00", "#1e7b3c"]) {
                    let _ = writeln!(
                        svg,
                        "<path d=\"M{} {}L{} {}M{} {}L{} {}\" stroke=\"{colour}\" stroke-width=\"2\" vector-effect=\"non-scaling-stroke\"><title>grasp target</title></path>",
                        n(t[0] - arm),
                        n(t[1] - arm),
                        n(t[0] + arm),
                        n(t[1] + arm),
                        n(t[0] - arm),
                        n(t[1] + arm),
                        n(t[0] + arm),
                        n(t[1] - arm)
                    );
                }
            }
            svg.push_str("</g></g>\n");
        }
        for (c, colour) in ["#c05a00", "#1e7b3c"].iter().enumerate() {
            let xs = frames
                .iter()
                .map(|f| n(f.contacts[c][0]))
                .collect::<Vec<_>>()
                .join(";");
            let ys = frames
                .iter()
                .map(|f| n(f.contacts[c][1]))
                .collect::<Vec<_>>()
                .join(";");
            let _ = writeln!(
                svg,
                "<circle class=\"contact\" cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{colour}\"><animate attributeName=\"cx\" values=\"{xs}\" {timing}/><animate attributeName=\"cy\" values=\"{ys}\" {timing}/></circle>",
                n(first.contacts[c][0]),
                n(first.contacts[c][1]),
                n(0.012 * size)
            );
        }
        svg.push_str("</g>\n</svg>\n");
        // The time bar: the sensing part, the control part, and a cursor that runs along it.
        let bar_y = TITLE_BAND + draw_h + 10.0;
        let (bar_x, bar_w) = (12.0, WIDTH - 24.0);
        let control_start = self
            .frames
            .iter()
            .find(|f| f.stage == Stage::Control)
            .map(|f| key(f.t) * dur / play)
            .unwrap_or(1.0);
        let split = bar_x + bar_w * control_start;
        let _ = writeln!(
            svg,
            "<rect x=\"{bar_x}\" y=\"{}\" width=\"{}\" height=\"8\" fill=\"#9ecae1\"><title>sensing</title></rect>\n<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"8\" fill=\"#fdd0a2\"><title>rolling to the grasp</title></rect>",
            num(bar_y, 1),
            num(split - bar_x, 1),
            num(split, 1),
            num(bar_y, 1),
            num(bar_x + bar_w - split, 1)
        );
        let cursor_key = format!("0;{};1", num(play / dur, 6));
        let _ = writeln!(
            svg,
            "<rect x=\"{bar_x}\" y=\"{}\" width=\"3\" height=\"16\" fill=\"#222222\"><animate attributeName=\"x\" values=\"{bar_x};{};{}\" keyTimes=\"{cursor_key}\" dur=\"{}s\" repeatCount=\"indefinite\"/></rect>",
            num(bar_y - 4.0, 1),
            num(bar_x + bar_w - 3.0, 1),
            num(bar_x + bar_w - 3.0, 1),
            num(dur, 3)
        );
        let label_y = num(bar_y + 26.0, 1);
        let _ = writeln!(
            svg,
            "<text x=\"{bar_x}\" y=\"{label_y}\" font-size=\"12\">sensing: t = {} to {} s</text>\n<text x=\"{}\" y=\"{label_y}\" font-size=\"12\" text-anchor=\"end\">rolling to the grasp: to t = {} s</text>",
            num(first.t, 2),
            num(
                self.frames
                    .iter()
                    .find(|f| f.stage == Stage::Control)
                    .map_or(last.t, |f| f.t),
                2
            ),
            num(bar_x + bar_w, 1),
            num(last.t, 2)
        );
        svg.push_str("</svg>\n");
        Ok(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(r: f64) -> Vec<P2> {
        vec![[-r, -r], [r, -r], [r, r], [-r, r]]
    }

    fn animation(frames: usize) -> Animation {
        Animation {
            title: "test <scene>".into(),
            outlines: [square(1.0), square(0.3), square(0.3)],
            targets: [[1.0, 0.0], [-1.0, 0.0]],
            frames: (0..frames)
                .map(|i| {
                    let t = i as f64 * 0.1;
                    Frame {
                        t,
                        stage: if i < frames / 2 {
                            Stage::Sensing
                        } else {
                            Stage::Control
                        },
                        poses: [
                            Pose {
                                origin: [0.0, 0.0],
                                angle: 3.0 * t,
                            },
                            Pose {
                                origin: [1.3, 0.0],
                                angle: -t,
                            },
                            Pose {
                                origin: [-1.3, 0.0],
                                angle: t,
                            },
                        ],
                        contacts: [[1.0, 0.0], [-1.0, 0.0]],
                    }
                })
                .collect(),
        }
    }

    #[test]
    fn every_body_moves_through_every_frame_at_its_time() {
        let svg = animation(60).svg().expect("an svg");
        assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert_eq!(svg.matches("<animateTransform").count(), 6);
        assert_eq!(svg.matches("<polygon").count(), 3);
        // Text is escaped.
        assert!(svg.contains("test &lt;scene&gt;"));
        // 60 frames plus the held last one: 61 values, 61 key times in each animation.
        let key_times = svg
            .split("keyTimes=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .expect("keyTimes");
        let keys: Vec<f64> = key_times
            .split(';')
            .map(|k| k.parse().expect("a number"))
            .collect();
        assert_eq!(keys.len(), 61);
        assert_eq!(keys[0], 0.0);
        assert_eq!(keys[60], 1.0);
        assert!(keys.windows(2).all(|w| w[1] > w[0]), "{keys:?}");
        // 5.9 s of motion play in 5.9 s, then the hold.
        assert!(svg.contains("dur=\"7.400s\""), "{svg}");
    }

    #[test]
    fn rotations_are_unwrapped_to_turn_the_short_way() {
        let mut a = animation(3);
        a.frames[0].poses[0].angle = 3.1;
        a.frames[1].poses[0].angle = -3.1;
        a.frames[2].poses[0].angle = 3.0;
        let svg = a.svg().expect("an svg");
        let rotate = svg
            .split("type=\"rotate\" values=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .expect("rotate values");
        let degrees: Vec<f64> = rotate.split(';').map(|d| d.parse().expect("deg")).collect();
        // 3.1 rad, then -3.1 + 2 pi = 3.183 rad, then back to 3.0.
        assert!((degrees[1] - (-3.1f64 + std::f64::consts::TAU).to_degrees()).abs() < 1e-2);
        assert!((degrees[2] - 3.0f64.to_degrees()).abs() < 1e-2);
    }

    #[test]
    fn nothing_leaves_the_picture() {
        let svg = animation(40).svg().expect("an svg");
        // The world bounds: the object's corners reach sqrt(2) as it turns; the fingers
        // reach 1.3 + 0.3 sqrt(2).
        let view = svg
            .split("preserveAspectRatio")
            .next()
            .and_then(|s| s.rsplit("viewBox=\"").next())
            .and_then(|s| s.split('"').next())
            .expect("the drawing's viewBox");
        let v: Vec<f64> = view.split(' ').map(|x| x.parse().expect("num")).collect();
        let reach = 1.3 + 0.3 * 2f64.sqrt();
        assert!(v[0] <= -reach && v[0] + v[2] >= reach, "{v:?}");
        assert!(v[1] <= -2f64.sqrt() && v[1] + v[3] >= 2f64.sqrt(), "{v:?}");
    }

    #[test]
    fn a_non_finite_frame_is_an_error_naming_it() {
        let mut a = animation(5);
        a.frames[3].contacts[1][0] = f64::NAN;
        let e = a.svg().expect_err("NaN");
        assert!(e.contains("frame 3"), "{e}");
        let empty = Animation {
            frames: vec![],
            ..animation(1)
        };
        assert!(empty.svg().is_err());
    }

    #[test]
    fn frames_are_spread_with_the_ends_and_the_kept_ones() {
        assert_eq!(spread_indices(5, 10, &[]), vec![0, 1, 2, 3, 4]);
        let chosen = spread_indices(1000, 10, &[501]);
        assert_eq!(chosen.len(), 11);
        assert_eq!(chosen[0], 0);
        assert_eq!(chosen[10], 999);
        assert!(chosen.contains(&501));
        assert!(spread_indices(0, 10, &[]).is_empty());
    }

    #[test]
    fn play_time_is_kept_between_four_and_twenty_seconds() {
        assert_eq!(play_seconds(1.0), 4.0);
        assert_eq!(play_seconds(7.5), 7.5);
        assert_eq!(play_seconds(1e9), 20.0);
        assert_eq!(play_seconds(f64::NAN), 4.0);
    }
}
