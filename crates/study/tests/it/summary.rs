//! Histograms, summaries and their tables.

use crate::row;
use rand::Rng;
use rollgrasp_study::{LogHistogram, Record, Summary};
use rollgrasp_test_support::random;

#[test]
fn histogram_quantiles_match_sorted_values_to_half_a_percent() {
    let mut rng = random::rng(3);
    let mut h = LogHistogram::default();
    let mut v: Vec<f64> = (0..5000)
        .map(|_| 10f64.powf(rng.random_range(-15.0..2.0)))
        .collect();
    v.push(0.0);
    for &x in &v {
        h.add(x);
    }
    h.add(f64::NAN);
    assert_eq!(h.count(), v.len() as u64);
    v.sort_by(f64::total_cmp);
    for q in [0.0, 0.1, 0.5, 0.9, 0.99, 1.0] {
        let rank = ((q * v.len() as f64).ceil() as usize).max(1);
        let exact = v[rank - 1];
        let got = h.quantile(q);
        assert!(
            (got - exact).abs() <= 0.006 * exact,
            "q {q}: {got} vs {exact}"
        );
    }
    assert_eq!(h.quantile(1.0), v[v.len() - 1]);
    assert_eq!(h.quantile(0.0), 0.0);
    assert!((h.fraction_below(v[2500]) - 2501.0 / v.len() as f64).abs() < 0.01);
    assert!(LogHistogram::default().quantile(0.5).is_nan());
}

#[test]
fn summary_counts_successes_rejections_and_the_bound() {
    let mut s = Summary::default();
    s.add(&row(0, Record::Scene, "", 0.01, true, f64::NAN));
    s.add(&row(1, Record::Scene, "", 0.01, false, f64::NAN));
    s.add(&row(0, Record::Localization, "global", 0.0, true, 1e-12));
    s.add(&row(0, Record::Localization, "global", 0.01, true, 0.2));
    s.add(&row(2, Record::Localization, "global", 0.01, false, 3.0));
    s.add(&row(
        3,
        Record::Localization,
        "global",
        0.01,
        false,
        f64::NAN,
    ));
    assert_eq!((s.trials, s.accepted()), (2, 1));
    assert_eq!(s.rejected.get("contact_lost"), Some(&1));
    let noisy = &s
        .localization
        .iter()
        .find(|e| e.0 == ("global".to_string(), true))
        .expect("noisy group")
        .1;
    assert_eq!((noisy.trials, noisy.successes, noisy.errors), (3, 1, 1));
    // Errors are fractions of the perimeter; the failed call has none.
    assert_eq!(noisy.error.count(), 2);
    assert!((noisy.error.max() - 0.3).abs() < 1e-15);
    // Only the success enters the bound: e = (0.2, -0.1), var = (0.01, 0.04).
    let c = &s.crb[0].1;
    assert_eq!((c.trials, c.compared), (3, 1));
    assert!((c.rmse() - (0.5f64 * (0.04 + 0.01)).sqrt()).abs() < 1e-15);
    assert!((c.bound() - (0.5f64 * 0.05).sqrt()).abs() < 1e-15);
    assert!((c.normalized() - (0.5f64 * (4.0 + 0.25)).sqrt()).abs() < 1e-12);
    let md = s.markdown();
    assert!(
        md.contains("| global | noisy | 3 | 1 | 33.3 % | 1 |"),
        "{md}"
    );
    let csv = s.csv_tables();
    assert!(
        csv.iter()
            .any(|(n, t)| *n == "crb" && t.contains("global,0.01,3,1,"))
    );
}
