//! `report.html`: one self-contained page with what a run did: the animation, the report's
//! tables (scene, estimate and its uncertainty, plan, grasp check) and every figure.
//!
//! The page needs nothing beside it: the animation is inline SVG (SMIL, no script), the
//! figures are embedded as `data:` URIs of their SVG files, and the style sheet is inline. A
//! few lines of script only report, on the `<html>` element, how many figures the browser
//! decoded (`data-figures-loaded`) and whether any script error occurred (`data-errors`),
//! so that a headless browser can tell that the page loaded whole.

use serde_json::Value;
use std::fmt::Write as _;

/// The standard base64 alphabet (RFC 4648), with `=` padding.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= chunk.len() {
                out.push(char::from(ALPHABET[((n >> shift) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Text made safe for HTML content and attribute values.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A number as a person reads it: six significant digits, in scientific notation outside
/// `[1e-3, 1e5)`; the report's JSON keeps every digit.
pub fn readable(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).clamp(0, 8) as usize;
        let text = format!("{x:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    } else {
        format!("{x:.5e}")
    }
}

fn cell(value: Option<&Value>) -> String {
    match value {
        None | Some(Value::Null) => "&mdash;".into(),
        Some(Value::Number(n)) => n.as_f64().map_or_else(|| n.to_string(), readable),
        Some(Value::String(s)) => escape(s),
        Some(Value::Bool(b)) => (if *b { "yes" } else { "no" }).to_string(),
        Some(Value::Array(items)) => items
            .iter()
            .map(|v| cell(Some(v)))
            .collect::<Vec<_>>()
            .join(", "),
        Some(Value::Object(map)) => map
            .iter()
            .map(|(k, v)| format!("{} {}", escape(k), cell(Some(v))))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The value at a `/`-separated path of object keys.
fn at<'a>(root: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('/').try_fold(root, |v, key| v.get(key))
}

/// One table: a caption and rows of (label, path in the report, what the number means).
fn table(out: &mut String, report: &Value, caption: &str, rows: &[(&str, &str, &str)]) {
    let _ = writeln!(out, "<table>\n<caption>{}</caption>", escape(caption));
    for (label, path, note) in rows {
        let value = at(report, path);
        if value.is_none() {
            continue;
        }
        let _ = writeln!(
            out,
            "<tr><th>{}</th><td>{}</td><td class=\"note\">{}</td></tr>",
            escape(label),
            cell(value),
            escape(note)
        );
    }
    out.push_str("</table>\n");
}

/// The page, from the report (`report.json`'s document), the animation's SVG and the figures
/// as `(file name, SVG text)`.
pub fn report_html(report: &Value, animation_svg: &str, figures: &[(String, String)]) -> String {
    let scene = at(report, "scene").and_then(Value::as_str).unwrap_or("");
    let version = at(report, "tool_version")
        .and_then(Value::as_str)
        .unwrap_or("");
    let holds = at(report, "grasp/holds").and_then(Value::as_bool);
    let verdict = match holds {
        Some(true) => "the grasp holds",
        Some(false) => "the grasp check failed",
        None => "no grasp check",
    };
    let mut out = String::new();
    let _ = write!(
        out,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>rollgrasp: {title}</title>
<style>
body {{ font-family: "DejaVu Sans", sans-serif; margin: 1.5em auto; max-width: 1120px; color: #222; }}
h1 {{ font-size: 1.4em; }} h2 {{ font-size: 1.15em; margin-top: 1.6em; }}
table {{ border-collapse: collapse; margin: 1em 0; width: 100%; }}
caption {{ text-align: left; font-weight: bold; padding: 0.3em 0; }}
th, td {{ border-top: 1px solid #ddd; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }}
th {{ width: 14em; font-weight: normal; color: #444; }}
td.note {{ color: #666; font-size: 0.9em; }}
figure {{ margin: 1em 0; }} figure img {{ max-width: 100%; border: 1px solid #eee; }}
.verdict {{ font-weight: bold; color: {colour}; }}
</style>
</head>
<body>
<h1>rollgrasp run of scene &ldquo;{title}&rdquo;: <span class="verdict">{verdict}</span></h1>
<p>Made by rollgrasp {version}. Every number below is in <code>report.json</code> at full precision;
the motion is in <code>trajectory.csv</code>.</p>
<h2>The motion</h2>
"#,
        title = escape(scene),
        version = escape(version),
        verdict = verdict,
        colour = if holds == Some(true) {
            "#1e7b3c"
        } else {
            "#b00020"
        },
    );
    out.push_str(animation_svg);
    out.push_str("<h2>Tables</h2>\n");
    table(
        &mut out,
        report,
        "Scene and sensing",
        &[
            ("scene", "scene", ""),
            (
                "perimeter L",
                "perimeter",
                "arc length of the object's boundary",
            ),
            ("sensing duration", "sensing/duration", "seconds"),
            ("sample interval", "sensing/interval", "seconds"),
            ("samples", "sensing/samples", "pairs of readings used"),
            (
                "offsets sensed",
                "sensing/offsets",
                "finger 2's origin in finger 1's frame",
            ),
            (
                "noise u",
                "localization/noise/u",
                "1-sigma of a tactile reading (arc length)",
            ),
            (
                "noise theta",
                "localization/noise/theta",
                "1-sigma of an encoder reading (rad)",
            ),
            (
                "noise offset",
                "localization/noise/offset",
                "1-sigma of an offset reading",
            ),
            ("noise from", "localization/noise/source", ""),
        ],
    );
    table(
        &mut out,
        report,
        "Estimate of the contacts at t = 0",
        &[
            ("strategy", "localization/strategy/name", ""),
            ("s0", "localization/s0", "finger 1's contact on the object"),
            (
                "s0_bar",
                "localization/s0_bar",
                "finger 2's contact on the object",
            ),
            (
                "1-sigma",
                "localization/std",
                "from the noise model and the Jacobian",
            ),
            ("1-sigma meaningful", "localization/std_meaningful", ""),
            ("cost", "localization/cost", "equation (12) at the estimate"),
            ("equally good answers", "localization/equivalent", ""),
            ("truth", "localization/truth", ""),
            (
                "error",
                "localization/error",
                "distance to the nearest equally good truth",
            ),
            ("relative error", "localization/relative_error", "error / L"),
            ("warnings", "localization/warnings", ""),
        ],
    );
    table(
        &mut out,
        report,
        "Plan",
        &[
            (
                "antipodal pair",
                "plan/pair",
                "index, both ends and chord width",
            ),
            (
                "start",
                "plan/start",
                "estimated contacts when the plan was made",
            ),
            ("target", "plan/target", ""),
            ("tau", "plan/tau", "seconds to arrive"),
            ("omega_max", "plan/omega_max", "rad/s"),
            ("feasible candidates", "plan/feasible_candidates", ""),
            ("candidates", "plan/candidates", ""),
            ("why", "plan/reason", ""),
        ],
    );
    table(
        &mut out,
        report,
        "Grasp",
        &[
            ("control law", "grasp/law", ""),
            ("control rate", "grasp/rate_hz", "Hz"),
            ("final contacts", "grasp/final", ""),
            ("target", "grasp/target", ""),
            ("error", "grasp/error", "arc length from the target"),
            ("holds", "grasp/holds", ""),
            ("friction coefficient", "grasp/check/mu", ""),
            (
                "normal angle error",
                "grasp/check/normal_angle_error",
                "rad",
            ),
            ("check", "grasp/check/reason", ""),
        ],
    );
    out.push_str("<h2>Figures</h2>\n");
    for (name, svg) in figures {
        let _ = writeln!(
            out,
            "<figure><img alt=\"{alt}\" src=\"data:image/svg+xml;base64,{data}\"><figcaption>{alt}</figcaption></figure>",
            alt = escape(name),
            data = base64(svg.as_bytes())
        );
    }
    out.push_str(
        r#"<script>
"use strict";
document.documentElement.dataset.errors = "0";
window.addEventListener("error", function () {
  document.documentElement.dataset.errors = String(Number(document.documentElement.dataset.errors) + 1);
});
window.addEventListener("load", function () {
  var loaded = 0;
  document.querySelectorAll("figure img").forEach(function (img) {
    if (img.complete && img.naturalWidth > 0) { loaded += 1; }
  });
  document.documentElement.dataset.figuresLoaded = String(loaded);
});
</script>
</body>
</html>
"#,
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_examples() {
        // RFC 4648, section 10.
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), coded, "{plain}");
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
    }

    #[test]
    fn numbers_read_well_and_keep_six_digits() {
        assert_eq!(readable(2.4399999999999995), "2.44");
        assert_eq!(readable(6.409999999999998), "6.41");
        assert_eq!(readable(3.6715602988685547), "3.67156");
        assert_eq!(readable(200.0), "200");
        assert_eq!(readable(4.270942244673134e-29), "4.27094e-29");
        assert_eq!(readable(-0.0015), "-0.0015");
        assert_eq!(readable(0.0), "0");
    }

    #[test]
    fn the_page_has_the_tables_figures_and_animation_and_escapes_text() {
        let report = serde_json::json!({
            "scene": "a <b> & c",
            "tool_version": "9.9.9",
            "perimeter": 10.0,
            "localization": {"s0": 1.5, "s0_bar": 7.25, "std": {"s0": 0.001, "s0_bar": 0.002},
                             "strategy": {"name": "global"}, "warnings": []},
            "plan": {"tau": 2.5},
            "grasp": {"holds": true, "law": "feedback"}
        });
        let page = report_html(
            &report,
            "<svg id=\"anim\"></svg>",
            &[("grasp.svg".into(), "<svg/>".into())],
        );
        assert!(page.starts_with("<!DOCTYPE html>"));
        assert!(page.contains("a &lt;b&gt; &amp; c"));
        assert!(!page.contains("a <b>"));
        assert!(page.contains("<svg id=\"anim\"></svg>"));
        assert!(page.contains("the grasp holds"));
        assert!(page.contains("<th>s0_bar</th><td>7.25</td>"));
        assert!(page.contains("<th>1-sigma</th><td>s0 0.001, s0_bar 0.002</td>"));
        assert!(page.contains(&format!("base64,{}", base64(b"<svg/>"))));
        // Rows whose field the report lacks are left out, not shown empty.
        assert!(!page.contains("<th>control rate</th>"));
        assert_eq!(page.matches("<table>").count(), 4);
    }
}
