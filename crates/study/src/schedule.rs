//! Running a study's trials on a pool of threads, in batches, with the rows in trial order.

use crate::config::{Shard, StudyConfig};
use crate::error::StudyError;
use crate::rows::Row;
use crate::trial::TrialRunner;
use rayon::prelude::*;

/// Trials scheduled at once: enough to keep every core busy, few enough that a batch's rows are
/// a few megabytes.
const BATCH: usize = 1024;

/// What [`run_trials`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialsRun {
    /// Trials run (those of the shard).
    pub trials: u64,
    /// Worker threads that ran them.
    pub threads: usize,
}

/// Runs the trials of `shard` of the study `config` on `threads` worker threads (`None`: one
/// per core), each thread with its own [`TrialRunner`]. Trials are scheduled in batches, so
/// memory holds one batch of rows whatever the number of trials; `on_row` receives every row
/// in trial order (the same rows, in the same order, whatever the number of threads), and
/// `on_progress` is called from the worker threads as each trial ends.
///
/// An error of `on_row` stops the study and is returned; so is an invalid configuration or
/// thread count ([`StudyError`], converted into the caller's error type).
pub fn run_trials<E: From<StudyError>>(
    config: &StudyConfig,
    shard: Shard,
    threads: Option<usize>,
    mut on_row: impl FnMut(&Row) -> Result<(), E>,
    on_progress: impl Fn() + Sync,
) -> Result<TrialsRun, E> {
    // Checks the configuration, and the given scene, once, before any thread starts.
    TrialRunner::new(config)?;
    if let Some(scene) = &config.scene {
        crate::trial::check_scene(config, &format!("scene {:?}", scene.name))?;
    }
    if threads == Some(0) {
        return Err(StudyError::InvalidConfig {
            field: "threads".into(),
            reason: "must be at least 1".into(),
        }
        .into());
    }
    if let Some(k) = threads.filter(|&k| k > StudyConfig::MAX_THREADS) {
        return Err(StudyError::InvalidConfig {
            field: "threads".into(),
            reason: format!("must be at most {}, got {k}", StudyConfig::MAX_THREADS),
        }
        .into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| StudyError::Threads {
            reason: e.to_string(),
        })?;
    let mut indices = shard.trials(config.trials);
    let mut trials = 0;
    loop {
        let batch: Vec<u64> = indices.by_ref().take(BATCH).collect();
        if batch.is_empty() {
            break;
        }
        let results: Vec<Result<Vec<Row>, String>> = pool.install(|| {
            batch
                .par_iter()
                .map_init(
                    || TrialRunner::new(config).map_err(|e| e.to_string()),
                    |runner, &i| {
                        let rows = match runner {
                            Ok(runner) => Ok(runner.run(i)),
                            Err(reason) => Err(reason.clone()),
                        };
                        on_progress();
                        rows
                    },
                )
                .collect()
        });
        for rows in results {
            // A runner builds on every thread once it built above; the error is kept anyway.
            let rows = rows.map_err(|reason| StudyError::InvalidConfig {
                field: "config".into(),
                reason,
            })?;
            for row in &rows {
                on_row(row)?;
            }
        }
        trials += batch.len() as u64;
    }
    Ok(TrialsRun {
        trials,
        threads: pool.current_num_threads(),
    })
}
