//! `report.html` in a real browser: Debian's chromium, headless. The test needs the browser,
//! so it is ignored by a plain `cargo test`; `.ci/run` installs chromium and runs it with
//! `--ignored`. `ROLLGRASP_CHROMIUM` names another browser binary.

use crate::common::rollgrasp;
use std::path::Path;
use std::process::Command;

fn chromium() -> String {
    std::env::var("ROLLGRASP_CHROMIUM").unwrap_or_else(|_| "chromium".into())
}

/// Runs the headless browser on `page` with `args`; returns its stdout.
fn headless(page: &Path, args: &[&str]) -> String {
    let url = format!("file://{}", page.display());
    let output = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--virtual-time-budget=5000",
        ])
        .args(args)
        .arg(&url)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e} (install chromium)", chromium()));
    assert!(
        output.status.success(),
        "chromium failed on {url}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

#[test]
#[ignore = "needs chromium; .ci/run runs it with --ignored"]
fn report_html_loads_whole_and_its_screenshot_shows_the_object() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("run");
    let out_text = out.to_string_lossy().into_owned();
    let result = rollgrasp(&["demo", "--out", &out_text]);
    assert!(result.status.success(), "{result:?}");
    let page = out.join("report.html");
    assert!(page.is_file());

    // After load, the page's own script has counted the decoded figures and any error.
    let dom = headless(&page, &["--dump-dom"]);
    let html_tag = dom
        .split("<html")
        .nth(1)
        .and_then(|s| s.split('>').next())
        .unwrap_or_else(|| panic!("no <html> in the DOM: {dom:.400}"));
    assert!(html_tag.contains("data-errors=\"0\""), "{html_tag}");
    assert!(
        html_tag.contains("data-figures-loaded=\"5\""),
        "every figure decoded: {html_tag}"
    );
    assert!(
        dom.contains("animateTransform"),
        "the animation is in the page"
    );

    // The first screen shows the animation: the object's fill and both fingers' fills.
    let shot = dir.path().join("screenshot.png");
    let shot_arg = format!("--screenshot={}", shot.display());
    headless(&page, &[&shot_arg, "--window-size=1200,900"]);
    let image = image::open(&shot).expect("a PNG screenshot").to_rgb8();
    assert_eq!((image.width(), image.height()), (1200, 900));
    let count = |rgb: [u8; 3]| {
        image
            .pixels()
            .filter(|p| (0..3).all(|k| p.0[k].abs_diff(rgb[k]) <= 6))
            .count()
    };
    let object = count([0xdb, 0xe6, 0xf4]);
    let finger = count([0xf9, 0xd9, 0xbd]);
    let finger_bar = count([0xc8, 0xec, 0xd3]);
    eprintln!(
        "screenshot {}: object {object} px, finger 1 {finger} px, finger 2 {finger_bar} px",
        shot.display()
    );
    assert!(object > 20_000, "the object fills {object} pixels");
    assert!(
        finger > 1_000 && finger_bar > 1_000,
        "{finger} {finger_bar}"
    );
}
