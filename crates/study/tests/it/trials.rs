//! Whole trials: one runner alone, and the study on a pool of threads.

use rollgrasp_study::{
    ROW_HEADER, Record, Row, RowReader, Shard, StudyConfig, StudyError, Summary, TrialRunner,
    TrialsRun, merge_rows, run_trials,
};
use std::sync::atomic::{AtomicU64, Ordering};

#[test]
fn a_few_trials_run_and_give_rows_for_every_strategy() {
    let config = StudyConfig {
        trials: 6,
        grasp_trials: 1,
        ..StudyConfig::default()
    };
    let mut runner = TrialRunner::new(&config).expect("valid config");
    let mut summary = Summary::default();
    for i in 0..config.trials {
        let rows = runner.run(i);
        assert_eq!(rows[0].record, Record::Scene);
        if rows[0].ok {
            let strategies = config.strategies().len();
            let loc = rows
                .iter()
                .filter(|r| r.record == Record::Localization)
                .count();
            assert_eq!(loc, 2 * strategies);
        }
        for r in &rows {
            summary.add(r);
        }
    }
    assert_eq!(summary.trials, config.trials);
    assert!(summary.accepted() > 0);
    // Global on exact data finds the truth on every accepted scene.
    let exact_global = &summary
        .localization
        .iter()
        .find(|e| e.0 == ("global".to_string(), false))
        .expect("exact Global")
        .1;
    assert_eq!(exact_global.successes, summary.accepted());
}

/// Every row of a study run on `threads`, as untimed CSV lines, in the order handed over.
fn run(config: &StudyConfig, shard: Shard, threads: usize) -> (Vec<String>, TrialsRun) {
    let mut lines = Vec::new();
    let done = AtomicU64::new(0);
    let ran = run_trials(
        config,
        shard,
        Some(threads),
        |row| {
            lines.push(row.to_csv_untimed()?);
            Ok::<(), StudyError>(())
        },
        || {
            done.fetch_add(1, Ordering::Relaxed);
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        done.load(Ordering::Relaxed),
        ran.trials,
        "one progress call per trial"
    );
    (lines, ran)
}

fn small_study() -> StudyConfig {
    StudyConfig {
        trials: 7,
        grasp_trials: 1,
        ..StudyConfig::default()
    }
}

#[test]
fn the_rows_are_the_same_on_any_number_of_threads_in_trial_order() {
    let config = small_study();
    let (one, ran) = run(&config, Shard::WHOLE, 1);
    assert_eq!(
        ran,
        TrialsRun {
            trials: 7,
            threads: 1
        }
    );
    let (two, ran) = run(&config, Shard::WHOLE, 2);
    assert_eq!(ran.threads, 2);
    assert_eq!(one, two);
    let trials: Vec<u64> = one
        .iter()
        .map(|l| Row::parse_csv(l).expect("a row").trial)
        .collect();
    assert!(trials.windows(2).all(|w| w[0] <= w[1]), "{trials:?}");
    assert_eq!(trials.first(), Some(&0));
    assert_eq!(trials.last(), Some(&6));
    // The runner alone gives the same rows.
    let mut runner = TrialRunner::new(&config).expect("valid config");
    let alone: Vec<String> = (0..config.trials)
        .flat_map(|i| runner.run(i))
        .map(|r| r.to_csv_untimed().expect("formats"))
        .collect();
    assert_eq!(alone, one);
}

#[test]
fn merged_shards_give_the_rows_of_the_whole_study() {
    let config = small_study();
    let (whole, _) = run(&config, Shard::WHOLE, 2);
    let files: Vec<String> = (0..3)
        .map(|index| {
            let (lines, ran) = run(&config, Shard { index, count: 3 }, 1);
            assert_eq!(
                ran.trials,
                Shard { index, count: 3 }.trial_count(config.trials)
            );
            format!("{ROW_HEADER}\n{}\n", lines.join("\n"))
        })
        .collect();
    let readers = files
        .iter()
        .enumerate()
        .map(|(i, f)| RowReader::new(f.as_bytes(), &format!("shard {i}")).expect("header"))
        .collect();
    let mut merged = Vec::new();
    merge_rows(readers, &mut |row| {
        merged.push(row.to_csv_untimed()?);
        Ok(())
    })
    .expect("merges");
    assert_eq!(merged, whole);
}

#[test]
fn a_failing_sink_stops_the_study_and_bad_settings_are_refused() {
    let config = small_study();
    let mut seen = 0;
    let e = run_trials(
        &config,
        Shard::WHOLE,
        Some(1),
        |_| {
            seen += 1;
            Err(StudyError::InvalidConfig {
                field: "sink".into(),
                reason: "full".into(),
            })
        },
        || {},
    )
    .expect_err("the sink fails");
    assert_eq!(seen, 1);
    assert!(e.to_string().contains("full"), "{e}");
    let e = run_trials(
        &config,
        Shard::WHOLE,
        Some(0),
        |_| Ok::<(), StudyError>(()),
        || {},
    )
    .expect_err("no threads");
    assert!(e.to_string().starts_with("threads: "), "{e}");
    let empty = StudyConfig {
        noise_levels: vec![],
        ..config
    };
    let e = run_trials(
        &empty,
        Shard::WHOLE,
        None,
        |_| Ok::<(), StudyError>(()),
        || {},
    )
    .expect_err("no noise levels");
    assert!(e.to_string().starts_with("noise_levels: "), "{e}");
}

#[test]
fn more_threads_than_the_cap_are_refused_before_any_trial_runs() {
    let mut rows = 0;
    let result = run_trials(
        &small_study(),
        Shard::WHOLE,
        Some(StudyConfig::MAX_THREADS + 1),
        |_| {
            rows += 1;
            Ok::<(), StudyError>(())
        },
        || {},
    );
    let e = result.expect_err("257 threads");
    assert!(
        e.to_string()
            .contains("threads: must be at most 256, got 257"),
        "{e}"
    );
    assert_eq!(rows, 0);
}
