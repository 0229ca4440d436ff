//! The rows file: its bytes, and reading back what was written.

use crate::{line, row};
use rand::Rng;
use rollgrasp_study::{ObjectKind, ROW_HEADER, Record, Row, RowReader, RowWriter};
use rollgrasp_test_support::random;

/// The rows file's layout spelled out by hand: every number in Rust's `{:e}`, the time with
/// two decimals, `ok` as 1 or 0.
fn by_hand(r: &Row) -> String {
    let record = match r.record {
        Record::Scene => "scene",
        Record::Localization => "localization",
        Record::Grasp => "grasp",
    };
    format!(
        "{},{record},{},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:.2},{}",
        r.trial,
        r.object.as_str(),
        r.perimeter,
        r.noise,
        r.label,
        u8::from(r.ok),
        r.error,
        r.e0,
        r.e1,
        r.var0,
        r.var1,
        r.time_us,
        r.detail
    )
}

/// Rows with numbers of every kind: tiny, huge, negative, zero, NaN, infinite.
fn random_rows(n: usize) -> Vec<Row> {
    let mut rng = random::rng(11);
    let special = [
        0.0,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        5e-324,
        1e308,
    ];
    let number = |rng: &mut rand_chacha::ChaCha8Rng| {
        if rng.random_bool(0.2) {
            special[rng.random_range(0..special.len())]
        } else {
            let sign = if rng.random_bool(0.5) { -1.0 } else { 1.0 };
            sign * 10f64.powf(rng.random_range(-20.0..20.0))
        }
    };
    (0..n)
        .map(|i| {
            let records = [Record::Scene, Record::Localization, Record::Grasp];
            Row {
                trial: rng.random(),
                record: records[i % 3],
                object: if rng.random_bool(0.5) {
                    ObjectKind::Ellipse
                } else {
                    ObjectKind::Spline
                },
                perimeter: number(&mut rng),
                noise: number(&mut rng),
                label: ["", "global", "open-loop"][i % 3].into(),
                ok: rng.random_bool(0.5),
                error: number(&mut rng),
                e0: number(&mut rng),
                e1: number(&mut rng),
                var0: number(&mut rng),
                var1: number(&mut rng),
                time_us: rng.random_range(0.0..1e5),
                detail: ["", "ambiguous", "planning-no_feasible_grasp"][i % 3].into(),
            }
        })
        .collect()
}

#[test]
fn rows_are_written_byte_for_byte_as_the_layout_says() {
    // A line of a study's rows file.
    let written = "0,localization,spline,8.701929800085367e0,0e0,SingleStart,0,\
                   3.917854303595888e0,3.917854303595888e0,-2.223094065324233e0,\
                   2.9282282328841384e-3,4.519612963299949e-4,868.08,";
    let parsed = Row::parse_csv(written).expect("parses");
    assert_eq!(line(&parsed), written);
    for r in random_rows(500) {
        assert_eq!(line(&r), by_hand(&r), "{r:?}");
    }
}

#[test]
fn rows_round_trip_through_csv() {
    let r = row(
        7,
        Record::Localization,
        "global",
        0.003,
        true,
        1.234_567_890_123e-13,
    );
    assert_eq!(Row::parse_csv(&line(&r)), Ok(r.clone()));
    let mut f = r;
    f.error = f64::NAN;
    let back = Row::parse_csv(&line(&f)).expect("parses");
    assert!(back.error.is_nan());
    let untimed = f.to_csv_untimed().expect("formats");
    assert!(untimed.contains(",0.00,"), "{untimed}");
    assert!(
        Row::parse_csv("1,scene,spline,1,0")
            .expect_err("short")
            .contains("14 fields")
    );
    assert!(
        Row::parse_csv(&line(&f).replace(",localization,", ",nope,"))
            .expect_err("record")
            .contains("nope")
    );
    let e = Row::parse_csv(&line(&f).replace(",global,1,", ",global,yes,")).expect_err("ok");
    assert!(e.contains("column ok") && e.contains("not 0 or 1"), "{e}");
    let e = Row::parse_csv(&line(&f).replace(",3e-3,", ",x,")).expect_err("noise");
    assert!(e.contains("column noise"), "{e}");
}

#[test]
fn a_written_file_reads_back_row_for_row() {
    let rows = random_rows(60);
    let mut writer = RowWriter::new(Vec::new()).expect("header");
    for r in &rows {
        writer.write(r).expect("writes");
    }
    let bytes = writer.into_inner().expect("flushes");
    let text = String::from_utf8(bytes).expect("utf-8");
    assert_eq!(text.lines().next(), Some(ROW_HEADER));
    assert_eq!(text.lines().count(), rows.len() + 1);
    for (written, r) in text.lines().skip(1).zip(&rows) {
        assert_eq!(written, line(r));
    }
    let back: Vec<Row> = RowReader::new(text.as_bytes(), "rows.csv")
        .expect("header")
        .collect::<Result<_, _>>()
        .expect("rows");
    assert_eq!(back.len(), rows.len());
    // Equal as text: NaN is not equal to itself as a number.
    for (a, b) in back.iter().zip(&rows) {
        assert_eq!(line(a), line(b));
    }
}

#[test]
fn reading_names_the_file_and_the_line() {
    let e = RowReader::new("x,y\n".as_bytes(), "bad.csv").expect_err("header");
    assert!(
        e.to_string().starts_with("bad.csv:1: expected the header"),
        "{e}"
    );
    let e = RowReader::new("".as_bytes(), "empty.csv").expect_err("empty");
    assert!(e.to_string().contains("no header"), "{e}");
    let good = line(&row(0, Record::Scene, "", 0.01, true, f64::NAN));
    let text = format!("{ROW_HEADER}\n{good}\n{good}\n1,scene,spline\n");
    let results: Vec<_> = RowReader::new(text.as_bytes(), "rows.csv")
        .expect("header")
        .collect();
    assert_eq!(results.len(), 3);
    assert!(results[0].is_ok() && results[1].is_ok());
    let e = results[2].as_ref().expect_err("short row");
    assert!(
        e.to_string().starts_with("rows.csv:4: expected 14 fields"),
        "{e}"
    );
}
