//! The tables of a study as CSV and Markdown, from its [`Summary`].

use crate::summary::{CrbGroup, GraspGroup, LocalizationGroup, Summary};
use crate::trial::{SIGMA_FACTOR, SUCCESS_FLOOR};
use std::collections::BTreeMap;
use std::fmt::Write as _;

impl Summary {
    fn sorted_crb(&self) -> Vec<&((String, f64), CrbGroup)> {
        let mut v: Vec<_> = self.crb.iter().collect();
        v.sort_by(|a, b| {
            order(&self.localization, &a.0.0)
                .cmp(&order(&self.localization, &b.0.0))
                .then(a.0.1.total_cmp(&b.0.1))
        });
        v
    }

    fn sorted_grasp(&self) -> Vec<&((String, f64), GraspGroup)> {
        let mut v: Vec<_> = self.grasp.iter().collect();
        v.sort_by(|a, b| a.0.0.cmp(&b.0.0).then(a.0.1.total_cmp(&b.0.1)));
        v
    }

    fn sorted_localization(&self) -> Vec<&((String, bool), LocalizationGroup)> {
        let mut v: Vec<_> = self.localization.iter().collect();
        v.sort_by_key(|e| e.0.1);
        v
    }

    /// Every table as CSV, one table per file, `(file stem, text)`: `scenes`, `rejected`,
    /// `localization`, `crb`, `grasp` (which depend only on the rows' results) and `timing`
    /// (which also depends on the machine). Numbers have full precision (the shortest text
    /// that reads back as the same `f64`); an undefined value (no trial to take it from) is
    /// an empty cell.
    pub fn csv_tables(&self) -> Vec<(&'static str, String)> {
        vec![
            ("scenes", self.scenes_table().csv()),
            ("rejected", self.rejected_table().csv()),
            ("localization", self.localization_table(Format::Csv).csv()),
            ("timing", self.timing_table(Format::Csv).csv()),
            ("crb", self.crb_table(Format::Csv).csv()),
            ("grasp", self.grasp_table(Format::Csv).csv()),
        ]
    }

    /// Every table as Markdown, under level-3 headings, with a line explaining each.
    pub fn markdown(&self) -> String {
        let md = Format::Markdown;
        let accepted = self.accepted();
        let mut out = format!(
            "### Scenes\n\n{} trials, {} accepted by the simulator, {} rejected (and counted, not \
             redrawn).\n\n{}",
            self.trials,
            accepted,
            self.trials - accepted,
            self.scenes_table().markdown()
        );
        if !self.rejected.is_empty() {
            let _ = write!(out, "\n{}", self.rejected_table().markdown());
        }
        let _ = write!(
            out,
            "\n### Localization\n\nSuccess: error at most {SUCCESS_FLOOR:e} L plus {SIGMA_FACTOR} \
             times the reported 1-sigma. Errors as fractions of the perimeter L, to the nearest of \
             the truth's equally good answers; failed calls (`errors`) count as failures. `truth among \
             equals` counts the failures where the truth is among the answers the estimator \
             reported as fitting equally well (beyond the object's symmetry): the data could not \
             tell, and the estimator said so.\n\n{}",
            self.localization_table(md).markdown()
        );
        let _ = write!(
            out,
            "\n### Time per localization (microseconds of wall-clock time, one core)\n\n{}",
            self.timing_table(md).markdown()
        );
        let _ = write!(
            out,
            "\n### RMSE against the Cramer-Rao bound\n\nSuccessful noisy localizations with a \
             reported covariance; RMSE and bound per coordinate in arc length; normalized: RMS of \
             each error over its own reported sigma (1 when the estimator is efficient and its \
             covariance right).\n\n{}",
            self.crb_table(md).markdown()
        );
        if !self.grasp.is_empty() {
            let _ = write!(
                out,
                "\n### Grasp error per control law\n\nThe whole procedure on the noisy scene \
                 (the library's default localization, fused with the measured offsets); error: the larger distance from a true final contact to \
                 its target, as a fraction of L.\n\n{}",
                self.grasp_table(md).markdown()
            );
        }
        out
    }

    fn scenes_table(&self) -> Table {
        Table::new(
            "object,trials,accepted,rejected",
            self.objects
                .iter()
                .map(|(k, (n, a))| {
                    vec![
                        k.to_string(),
                        n.to_string(),
                        a.to_string(),
                        (n - a).to_string(),
                    ]
                })
                .collect(),
        )
    }

    fn rejected_table(&self) -> Table {
        Table::new(
            "rejected because,trials",
            self.rejected
                .iter()
                .map(|(r, n)| vec![r.clone(), n.to_string()])
                .collect(),
        )
    }

    fn localization_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_localization()
            .into_iter()
            .map(|((name, noisy), g)| {
                let rate = g.successes as f64 / g.trials as f64;
                vec![
                    name.clone(),
                    data_name(*noisy).into(),
                    g.trials.to_string(),
                    g.successes.to_string(),
                    match f {
                        Format::Csv => full(rate),
                        Format::Markdown => format!("{:.1} %", 100.0 * rate),
                    },
                    g.errors.to_string(),
                    g.ambiguous.to_string(),
                    f.sci(g.error.quantile(0.5)),
                    f.sci(g.error.quantile(0.9)),
                    f.sci(g.error.quantile(0.99)),
                    f.sci(g.error.max()),
                ]
            })
            .collect();
        let head = match f {
            Format::Csv => {
                "strategy,data,trials,successes,success_rate,errors,ambiguous,error_p50,error_p90,error_p99,error_max"
            }
            Format::Markdown => {
                "strategy,data,trials,successes,success rate,errors,truth among equals,error p50,p90,p99,max"
            }
        };
        Table::new(head, rows)
    }

    fn timing_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_localization()
            .into_iter()
            .map(|((name, noisy), g)| {
                let mut row = vec![name.clone(), data_name(*noisy).into(), g.trials.to_string()];
                row.extend([0.5, 0.9, 0.99].map(|q| f.number(g.time_us.quantile(q))));
                row.push(f.number(g.time_us.max()));
                row
            })
            .collect();
        let head = match f {
            Format::Csv => "strategy,data,trials,time_p50_us,time_p90_us,time_p99_us,time_max_us",
            Format::Markdown => "strategy,data,trials,p50,p90,p99,max",
        };
        Table::new(head, rows)
    }

    fn crb_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_crb()
            .into_iter()
            .map(|((name, noise), c)| {
                vec![
                    name.clone(),
                    noise.to_string(),
                    c.trials.to_string(),
                    c.compared.to_string(),
                    f.sci(c.rmse()),
                    f.sci(c.bound()),
                    f.number(c.rmse() / c.bound()),
                    f.number(c.normalized()),
                ]
            })
            .collect();
        let head = match f {
            Format::Csv => "strategy,noise,trials,compared,rmse,crb,ratio,normalized_rms",
            Format::Markdown => {
                "strategy,noise sigma,trials,compared,RMSE,CRB,RMSE / CRB,normalized RMS"
            }
        };
        Table::new(head, rows)
    }

    fn grasp_table(&self, f: Format) -> Table {
        let rows = self
            .sorted_grasp()
            .into_iter()
            .map(|((law, noise), g)| {
                let failures = failures(&g.failures);
                vec![
                    law.clone(),
                    noise.to_string(),
                    g.trials.to_string(),
                    g.completed.to_string(),
                    g.holds.to_string(),
                    f.sci(g.error.quantile(0.5)),
                    f.sci(g.error.quantile(0.9)),
                    f.sci(g.error.quantile(0.99)),
                    f.sci(g.error.max()),
                    match f {
                        Format::Csv => failures,
                        Format::Markdown => failures.replace(';', ", "),
                    },
                ]
            })
            .collect();
        let head = match f {
            Format::Csv => {
                "law,noise,trials,completed,holds,error_p50,error_p90,error_p99,error_max,failures"
            }
            Format::Markdown => {
                "law,noise sigma,trials,completed,grasp holds,error p50,p90,p99,max,failures"
            }
        };
        Table::new(head, rows)
    }
}

/// How a table's cells are written: CSV for programs (full precision), Markdown for people
/// (three significant digits, plain for moderate values; errors in scientific notation).
#[derive(Debug, Clone, Copy)]
enum Format {
    Csv,
    Markdown,
}

impl Format {
    /// A moderate number: full precision, or three significant digits.
    fn number(self, v: f64) -> String {
        match self {
            Format::Csv => full(v),
            Format::Markdown => sig3(v),
        }
    }

    /// A number of any size (errors, bounds): full precision, or two significant digits in
    /// scientific notation.
    fn sci(self, v: f64) -> String {
        match self {
            Format::Csv => full(v),
            Format::Markdown => sig(v),
        }
    }
}

/// Full precision: the shortest text that reads back as the same `f64`; empty for NaN.
fn full(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v:?}")
    }
}

/// A table's header and cells, written as CSV or Markdown from the same cells.
struct Table {
    head: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// `head`: the column names, separated by commas.
    fn new(head: &str, rows: Vec<Vec<String>>) -> Table {
        Table {
            head: head.split(',').map(str::to_string).collect(),
            rows,
        }
    }

    fn csv(&self) -> String {
        let mut out = self.head.join(",");
        out.push('\n');
        for r in &self.rows {
            out.push_str(&r.join(","));
            out.push('\n');
        }
        out
    }

    /// Text columns (the first ones, whose cells are not numbers) left-aligned, numbers right.
    fn markdown(&self) -> String {
        let numeric = |c: usize| {
            !self.rows.is_empty()
                && self.rows.iter().all(|r| {
                    r.get(c).is_some_and(|v| {
                        v == "-" || v.trim_end_matches(" %").parse::<f64>().is_ok()
                    })
                })
        };
        let align: Vec<&str> = (0..self.head.len())
            .map(|c| if numeric(c) { "---:" } else { "---" })
            .collect();
        let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
        let mut out = line(&self.head);
        out.push_str(&format!("|{}|\n", align.join("|")));
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }
}

fn order(loc: &[((String, bool), LocalizationGroup)], name: &str) -> usize {
    loc.iter().position(|e| e.0.0 == name).unwrap_or(usize::MAX)
}

fn data_name(noisy: bool) -> &'static str {
    if noisy { "noisy" } else { "exact" }
}

fn failures(f: &BTreeMap<String, u64>) -> String {
    f.iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect::<Vec<_>>()
        .join(";")
}

/// Two significant digits in scientific notation (`-` for NaN).
fn sig(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.1e}")
    }
}

/// Three significant digits, plain for moderate values.
fn sig3(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if (0.01..1e5).contains(&v.abs()) {
        let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.2e}")
    }
}
