//! Aggregation of trial rows into the Table I figures, as the paper reports them: success rate,
//! **mean** planning time and mean solution length over the successful trials (the paper's
//! Table I), with the medians beside them, a 95 % Wilson interval for the success rate and a 95 %
//! Student-t interval for the mean time.

use std::collections::BTreeMap;

use super::runner::TrialRecord;

/// Median of `xs` (mean of the two middle values for an even count); `None` when empty.
///
/// # Example
/// ```
/// assert_eq!(foliated::bench::median(&[3.0, 1.0, 2.0]), Some(2.0));
/// assert_eq!(foliated::bench::median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
/// assert_eq!(foliated::bench::median(&[]), None);
/// ```
pub fn median(xs: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Mean of the finite values of `xs`; `None` when there are none.
///
/// # Example
/// ```
/// assert_eq!(foliated::bench::mean(&[1.0, 2.0, 6.0]), Some(3.0));
/// assert_eq!(foliated::bench::mean(&[]), None);
/// ```
pub fn mean(xs: &[f64]) -> Option<f64> {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Two-sided 97.5 % quantile of Student's t with `df` degrees of freedom (df 1..30 tabulated,
/// the normal 1.96 beyond).
fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => T[df - 1],
        31..=60 => 2.000 + (2.042 - 2.000) * (60 - df) as f64 / 30.0,
        _ => 1.96,
    }
}

/// Half-width of the 95 % confidence interval of the mean of `xs` (Student t); `None` for fewer
/// than two values.
pub fn mean_ci95(xs: &[f64]) -> Option<f64> {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n < 2 {
        return None;
    }
    let m = v.iter().sum::<f64>() / n as f64;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
    Some(t975(n - 1) * (var / n as f64).sqrt())
}

/// The 95 % Wilson score interval of a success rate, in percent: (low, high).
///
/// # Example
/// ```
/// let (lo, hi) = foliated::bench::wilson95(20, 20);
/// assert!((lo - 83.89).abs() < 0.01 && hi == 100.0);
/// ```
pub fn wilson95(successes: usize, trials: usize) -> (f64, f64) {
    if trials == 0 {
        return (0.0, 100.0);
    }
    let (n, z) = (trials as f64, 1.959_964);
    let p = successes as f64 / n;
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / (1.0 + z * z / n);
    (
        (100.0 * (centre - half)).max(0.0),
        (100.0 * (centre + half)).min(100.0),
    )
}

/// The figures of one (robot, task, planner) cell of Table I.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Robot name.
    pub robot: String,
    /// Task name.
    pub task: String,
    /// Planner name.
    pub planner: String,
    /// Trials run (error rows included).
    pub trials: usize,
    /// Verified successes.
    pub successes: usize,
    /// Trials that could not be run at all (error rows).
    pub errors: usize,
    /// 100 · successes / trials.
    pub success_pct: f64,
    /// 95 % Wilson interval of the success rate (%): (low, high).
    pub success_ci95: (f64, f64),
    /// Trials whose planner claimed a solution (verified or not).
    pub claimed: usize,
    /// Mean planning time of the successful trials (s), as the paper's Table I; `None` without one.
    pub mean_time_s: Option<f64>,
    /// Half-width of the 95 % interval of the mean time (s); `None` below two successes.
    pub mean_time_ci95: Option<f64>,
    /// Median planning time of the successful trials (s); `None` without one.
    pub median_time_s: Option<f64>,
    /// Mean solution length of the successful trials (rad), as the paper's Table I.
    pub mean_length: Option<f64>,
    /// Median solution length of the successful trials (rad); `None` without one.
    pub median_length: Option<f64>,
    /// Median oracle-lead time of the successful trials that have one (s).
    pub median_oracle_s: Option<f64>,
    /// Where the time of every trial that ran (successful or not, errors left out) went, on
    /// average; `None` when none ran.
    pub cost: Option<Cost>,
}

/// Means over a cell's trials of what the planning cost (issue 12's cost growth): roadmap size,
/// the time of its parts, and the process's peak memory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Cost {
    /// Roadmap nodes (`roadmap_total`).
    pub nodes: f64,
    /// Building the roadmap (s).
    pub build_s: f64,
    /// Generating leads (s).
    pub lead_s: f64,
    /// Updating the weights after each motion task (s).
    pub update_s: f64,
    /// Motion planning (s).
    pub motion_s: f64,
    /// Whole planning time (s).
    pub planning_s: f64,
    /// Largest peak resident memory of the trials (MB), if known.
    pub peak_memory_mb: Option<f64>,
}

impl Cost {
    /// `(lead + update) / planning`, in %.
    pub fn lead_update_pct(&self) -> f64 {
        if self.planning_s > 0.0 {
            100.0 * (self.lead_s + self.update_s) / self.planning_s
        } else {
            0.0
        }
    }

    fn of(rows: &[&TrialRecord]) -> Option<Cost> {
        let ran: Vec<&&TrialRecord> = rows.iter().filter(|r| !r.is_error()).collect();
        let avg = |f: fn(&TrialRecord) -> f64| mean(&ran.iter().map(|r| f(r)).collect::<Vec<_>>());
        Some(Cost {
            nodes: avg(|r| r.roadmap_total as f64)?,
            build_s: avg(|r| r.roadmap_build_s)?,
            lead_s: avg(|r| r.lead_s)?,
            update_s: avg(|r| r.update_s)?,
            motion_s: avg(|r| r.motion_s)?,
            planning_s: avg(|r| r.planning_time_s)?,
            peak_memory_mb: ran.iter().filter_map(|r| r.peak_memory_mb).reduce(f64::max),
        })
    }
}

/// Groups rows by (robot, task, planner) and summarises each group. Means and medians are over
/// successful trials only (a failed trial has no solution length, and its time is the time limit),
/// as in the paper.
pub fn summarize(rows: &[TrialRecord]) -> Vec<Summary> {
    let mut groups: BTreeMap<(String, String, String), Vec<&TrialRecord>> = BTreeMap::new();
    for r in rows {
        groups
            .entry((r.robot.clone(), r.task.clone(), r.planner.clone()))
            .or_default()
            .push(r);
    }
    groups
        .into_iter()
        .map(|((robot, task, planner), rs)| {
            let ok: Vec<&&TrialRecord> = rs.iter().filter(|r| r.success).collect();
            let times: Vec<f64> = ok.iter().map(|r| r.planning_time_s).collect();
            let lengths: Vec<f64> = ok.iter().map(|r| r.solution_length).collect();
            Summary {
                robot,
                task,
                planner,
                trials: rs.len(),
                successes: ok.len(),
                errors: rs.iter().filter(|r| r.is_error()).count(),
                success_pct: if rs.is_empty() {
                    0.0
                } else {
                    100.0 * ok.len() as f64 / rs.len() as f64
                },
                success_ci95: wilson95(ok.len(), rs.len()),
                claimed: rs.iter().filter(|r| r.claimed).count(),
                mean_time_s: mean(&times),
                mean_time_ci95: mean_ci95(&times),
                median_time_s: median(&times),
                mean_length: mean(&lengths),
                median_length: median(&lengths),
                median_oracle_s: median(&ok.iter().filter_map(|r| r.oracle_s).collect::<Vec<_>>()),
                cost: Cost::of(&rs),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(planner: &str, success: bool, time: f64, length: f64) -> TrialRecord {
        let mut r = TrialRecord::error("fetch", "slide_cup", planner, 0, 0, "x");
        r.failure = if success {
            None
        } else {
            Some("no lead".into())
        };
        r.success = success;
        r.claimed = success;
        r.verified = success;
        r.planning_time_s = time;
        r.solution_length = length;
        r
    }

    #[test]
    fn the_cost_is_the_mean_of_the_trials_that_ran_and_the_largest_peak() {
        let mut a = row("repmap", true, 2.0, 1.0);
        (a.lead_s, a.update_s, a.roadmap_total, a.peak_memory_mb) = (0.1, 0.1, 100, Some(30.0));
        let mut b = row("repmap", false, 4.0, 0.0);
        (b.lead_s, b.update_s, b.roadmap_total, b.peak_memory_mb) = (0.3, 0.1, 300, Some(50.0));
        let error = TrialRecord::error("fetch", "slide_cup", "repmap", 2, 0, "no GMM");
        let s = summarize(&[a, b, error]);
        let c = s[0].cost.unwrap();
        assert_eq!(
            (c.nodes, c.planning_s, c.peak_memory_mb),
            (200.0, 3.0, Some(50.0))
        );
        assert!((c.lead_s - 0.2).abs() < 1e-12 && (c.update_s - 0.1).abs() < 1e-12);
        assert!((c.lead_update_pct() - 10.0).abs() < 1e-9);
        let only_errors = summarize(&[TrialRecord::error("fetch", "x", "mtg", 0, 0, "e")]);
        assert_eq!(only_errors[0].cost, None);
    }

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(&[5.0]), Some(5.0));
        assert_eq!(median(&[9.0, 1.0, 5.0]), Some(5.0));
        assert_eq!(median(&[1.0, 2.0, 10.0, 3.0]), Some(2.5));
        assert_eq!(median(&[f64::NAN]), None);
        assert_eq!(median(&[]), None);
    }

    #[test]
    fn summaries_count_successes_and_take_medians_over_successes() {
        let rows = vec![
            row("alef", true, 1.0, 10.0),
            row("alef", false, 30.0, 0.0),
            row("alef", true, 3.0, 14.0),
            row("alef", true, 2.0, 12.0),
            row("mtg", false, 30.0, 0.0),
            TrialRecord::error("fetch", "slide_cup", "repmap", 0, 0, "no GMM"),
        ];
        let s = summarize(&rows);
        assert_eq!(s.len(), 3);
        let alef = s.iter().find(|x| x.planner == "alef").unwrap();
        assert_eq!((alef.trials, alef.successes, alef.errors), (4, 3, 0));
        assert_eq!(alef.success_pct, 75.0);
        assert_eq!(alef.median_time_s, Some(2.0));
        assert_eq!(alef.median_length, Some(12.0));
        // The paper's figure is the mean over successes: (1 + 3 + 2) / 3, not the median.
        assert_eq!(alef.mean_time_s, Some(2.0));
        assert_eq!(alef.mean_length, Some(12.0));
        let mtg = s.iter().find(|x| x.planner == "mtg").unwrap();
        assert_eq!(
            (mtg.success_pct, mtg.median_time_s, mtg.median_length),
            (0.0, None, None)
        );
        let rm = s.iter().find(|x| x.planner == "repmap").unwrap();
        assert_eq!((rm.trials, rm.errors, rm.successes), (1, 1, 0));
    }

    #[test]
    fn the_mean_is_the_mean_not_the_median() {
        // Skewed times: median 1, mean 4; a failure's 30 s is left out of both.
        let rows = vec![
            row("repmap", true, 1.0, 2.0),
            row("repmap", true, 1.0, 2.0),
            row("repmap", true, 10.0, 8.0),
            row("repmap", false, 30.0, 0.0),
        ];
        let s = &summarize(&rows)[0];
        assert_eq!(s.median_time_s, Some(1.0));
        assert_eq!(s.mean_time_s, Some(4.0));
        assert_eq!(s.mean_length, Some(4.0));
        // sd = sqrt(27), t(2) = 4.303: half-width 4.303 * sqrt(27 / 3).
        let half = s.mean_time_ci95.unwrap();
        assert!((half - 4.303 * 3.0).abs() < 1e-9, "{half}");
        let table = crate::bench::table_markdown(
            &summarize(&rows),
            &["slide_cup".into()],
            &["repmap".into()],
            "",
        );
        assert!(table.contains("| 4.000 ± 12.909 / 4.689 |"), "{table}");
        assert!(table.contains("| 1.000 |"), "{table}");
    }

    #[test]
    fn wilson_interval_matches_known_values() {
        // Known values (Wilson 1927; e.g. 7/10 -> 39.68..89.22 %, 0/10 -> 0..27.75 %).
        let (lo, hi) = wilson95(7, 10);
        assert!(
            (lo - 39.68).abs() < 0.01 && (hi - 89.22).abs() < 0.01,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson95(0, 10);
        assert!(lo.abs() < 1e-9 && (hi - 27.75).abs() < 0.01, "{lo} {hi}");
        assert_eq!(wilson95(0, 0), (0.0, 100.0));
    }
}
