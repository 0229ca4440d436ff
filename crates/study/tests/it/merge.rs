//! Merging the rows of shards.

use crate::row;
use rollgrasp_study::{ROW_HEADER, Record, RowReader, merge_rows};

#[test]
fn merge_restores_trial_order_and_refuses_duplicates() {
    let file = |trials: &[u64]| {
        let mut s = format!("{ROW_HEADER}\n");
        for &t in trials {
            s.push_str(
                &row(t, Record::Scene, "", 0.01, true, f64::NAN)
                    .to_csv()
                    .expect("formats"),
            );
            s.push('\n');
            s.push_str(
                &row(t, Record::Localization, "global", 0.0, true, 1e-9)
                    .to_csv()
                    .expect("formats"),
            );
            s.push('\n');
        }
        s
    };
    let (a, b) = (file(&[0, 2, 4]), file(&[1, 3]));
    let readers = vec![
        RowReader::new(a.as_bytes(), "a").expect("header"),
        RowReader::new(b.as_bytes(), "b").expect("header"),
    ];
    let mut seen = Vec::new();
    merge_rows(readers, &mut |r| {
        seen.push((r.trial, r.record));
        Ok(())
    })
    .expect("merges");
    let trials: Vec<u64> = seen.iter().map(|s| s.0).collect();
    assert_eq!(trials, vec![0, 0, 1, 1, 2, 2, 3, 3, 4, 4]);
    assert_eq!(seen[0].1, Record::Scene);

    let dup = vec![
        RowReader::new(a.as_bytes(), "a").expect("header"),
        RowReader::new(a.as_bytes(), "a2").expect("header"),
    ];
    let e = merge_rows(dup, &mut |_| Ok(())).expect_err("duplicate trials");
    assert!(e.to_string().contains("trial 0"), "{e}");
    assert!(RowReader::new("x,y\n".as_bytes(), "bad").is_err());
}
