//! Aggregation of trial rows into the Table I figures: success rate, median planning time and
//! median solution length per (robot, task, planner).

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
    /// Median planning time of the successful trials (s), as in the paper; `None` without one.
    pub median_time_s: Option<f64>,
    /// Median solution length of the successful trials (rad); `None` without one.
    pub median_length: Option<f64>,
}

/// Groups rows by (robot, task, planner) and summarises each group. Medians are over successful
/// trials only (a failed trial has no solution length, and its time is the time limit).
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
                median_time_s: median(&times),
                median_length: median(&lengths),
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
        r.verified = success;
        r.planning_time_s = time;
        r.solution_length = length;
        r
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
        let mtg = s.iter().find(|x| x.planner == "mtg").unwrap();
        assert_eq!(
            (mtg.success_pct, mtg.median_time_s, mtg.median_length),
            (0.0, None, None)
        );
        let rm = s.iter().find(|x| x.planner == "repmap").unwrap();
        assert_eq!((rm.trials, rm.errors, rm.successes), (1, 1, 0));
    }
}
