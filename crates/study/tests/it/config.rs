//! The configuration, the shards and the manifest.

use rollgrasp_study::{Manifest, Shard, StudyConfig};

#[test]
fn shards_parse_and_partition() {
    let s = Shard::parse("1/3").expect("valid");
    assert_eq!(s, Shard { index: 1, count: 3 });
    assert_eq!(s.trials(8).collect::<Vec<_>>(), vec![1, 4, 7]);
    assert!(s.trials(8).all(|i| s.contains(i)));
    for bad in ["3/3", "1", "a/2", "0/0", "-1/2", "1/2/3"] {
        let e = Shard::parse(bad).expect_err(bad);
        assert!(e.to_string().contains("--shard"), "{e}");
    }
    // Together the shards hold every trial exactly once.
    let mut all: Vec<u64> = (0..3)
        .flat_map(|i| Shard { index: i, count: 3 }.trials(10))
        .collect();
    all.sort_unstable();
    assert_eq!(all, (0..10).collect::<Vec<_>>());
}

#[test]
fn a_shards_trial_count_is_the_length_of_its_trials() {
    for count in 1..6 {
        for index in 0..count {
            let shard = Shard { index, count };
            for trials in 0..20 {
                assert_eq!(
                    shard.trial_count(trials),
                    shard.trials(trials).count() as u64,
                    "{shard} of {trials}"
                );
            }
        }
    }
    // Counted without listing: a shard of a huge study answers at once.
    let shard = Shard { index: 2, count: 7 };
    assert_eq!(shard.trial_count(u64::MAX), (u64::MAX - 3) / 7 + 1);
    assert_eq!(Shard::WHOLE.trial_count(u64::MAX), u64::MAX);
}

#[test]
fn invalid_settings_are_refused_by_name() {
    let good = StudyConfig::default();
    assert!(good.validate().is_ok());
    for (bad, field) in [
        (
            StudyConfig {
                trials: 0,
                ..good.clone()
            },
            "trials",
        ),
        (
            StudyConfig {
                noise_levels: vec![],
                ..good.clone()
            },
            "noise_levels",
        ),
        (
            StudyConfig {
                noise_levels: vec![0.01, f64::NAN],
                ..good.clone()
            },
            "noise_levels",
        ),
        (
            StudyConfig {
                multistart: 0,
                ..good.clone()
            },
            "multistart",
        ),
    ] {
        let e = bad.validate().expect_err(field);
        assert!(e.to_string().starts_with(field), "{e}");
    }
    assert_eq!(good.strategies(), ["single", "multi", "global", "fused"]);
    let unfused = StudyConfig {
        fused: false,
        ..good
    };
    assert_eq!(unfused.strategies(), ["single", "multi", "global"]);
}

#[test]
fn the_manifest_round_trips() {
    let manifest = Manifest {
        config: StudyConfig::default(),
        shard: Shard { index: 2, count: 5 },
    };
    let text = manifest.to_ron_string().expect("formats");
    assert_eq!(
        Manifest::from_ron_str(&text, "study.ron").expect("parses"),
        manifest
    );
    let e = Manifest::from_ron_str("(config: 1)", "study.ron").expect_err("not a manifest");
    assert!(e.to_string().starts_with("study.ron:1: "), "{e}");
}

#[test]
fn the_counts_of_a_study_are_capped_and_accepted_at_the_cap() {
    let good = StudyConfig::default();
    let at_cap = StudyConfig {
        trials: StudyConfig::MAX_TRIALS,
        grasp_trials: StudyConfig::MAX_TRIALS,
        multistart: 10_000,
        ..good.clone()
    };
    assert!(at_cap.validate().is_ok());
    for (bad, field, says) in [
        (
            StudyConfig {
                trials: u64::MAX,
                ..good.clone()
            },
            "trials",
            "at most 10000000 (10^7), got 18446744073709551615",
        ),
        (
            StudyConfig {
                trials: StudyConfig::MAX_TRIALS + 1,
                ..good.clone()
            },
            "trials",
            "at most 10000000",
        ),
        (
            StudyConfig {
                grasp_trials: 1_000_000_000_000,
                ..good.clone()
            },
            "grasp_trials",
            "at most 10000000",
        ),
        (
            StudyConfig {
                multistart: 100_000_000,
                ..good.clone()
            },
            "multistart",
            "at most 10000, got 100000000",
        ),
    ] {
        let e = bad.validate().expect_err(field);
        let text = e.to_string();
        assert!(text.starts_with(field) && text.contains(says), "{text}");
    }
}
