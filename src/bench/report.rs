//! Reports of a bench run: `table.md` (the layout of the paper's Table I, our figures beside the
//! paper's), OMPL benchmark logs, and SVG bar charts written by hand.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::metrics::Summary;
use super::runner::TrialRecord;

/// The paper's Table I (`benchmarks/paper_table1.csv`, a copy of the reference table), embedded so
/// the program never reads outside its own tree at run time.
pub const PAPER_TABLE1_CSV: &str = include_str!("../../benchmarks/paper_table1.csv");

/// One (task, planner, robot) cell of the paper's Table I.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PaperCell {
    /// Success rate (%).
    pub success_pct: f64,
    /// Mean planning time of the successful trials (s); `None` where the paper has no successes.
    pub time_s: Option<f64>,
    /// Mean solution length of the successful trials; `None` where the paper has no successes.
    pub length: Option<f64>,
}

/// The paper's Table I keyed by (robot, task, planner).
pub fn paper_table() -> BTreeMap<(String, String, String), PaperCell> {
    let mut out = BTreeMap::new();
    let num = |s: &str| s.trim().parse::<f64>().ok();
    for line in PAPER_TABLE1_CSV
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
    {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 8 {
            continue;
        }
        for (robot, c) in [("fetch", 2), ("ur5", 5)] {
            let cell = PaperCell {
                success_pct: num(f[c]).unwrap_or(0.0),
                time_s: num(f[c + 1]),
                length: num(f[c + 2]),
            };
            out.insert((robot.to_owned(), f[0].to_owned(), f[1].to_owned()), cell);
        }
    }
    out
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "–".to_owned(), |v| format!("{v:.digits$}"))
}

/// `table.md`: per robot, task and planner, our figures beside the paper's Table I, measured as
/// the paper measures: success % with its 95 % Wilson interval, the **mean** planning time of the
/// successful trials with its 95 % interval, the ratio of our mean to the paper's mean, the median
/// time beside it, the mean solution length, and how many trials claimed a solution (`claimed`;
/// a claimed solution that fails the independent check is not a success). One section per robot
/// that has figures (both when there are none).
pub fn table_markdown(
    summaries: &[Summary],
    tasks: &[String],
    planners: &[String],
    header: &str,
) -> String {
    let paper = paper_table();
    let ours: BTreeMap<(String, String, String), &Summary> = summaries
        .iter()
        .map(|s| ((s.robot.clone(), s.task.clone(), s.planner.clone()), s))
        .collect();
    let mut robots: Vec<&str> = ["fetch", "ur5"]
        .into_iter()
        .filter(|r| summaries.iter().any(|s| s.robot == *r))
        .collect();
    for s in summaries {
        if !robots.contains(&s.robot.as_str()) {
            robots.push(&s.robot);
        }
    }
    if robots.is_empty() {
        robots = vec!["fetch", "ur5"];
    }
    let mut s = String::new();
    let _ = writeln!(s, "# Table I: ours / paper\n\n{header}\n");
    let _ = writeln!(
        s,
        "Cells are `ours / paper`. Success: % of trials with a verified solution, [95 % Wilson interval]. \
         Mean time: mean planning time of the successful trials in s (planner construction included) ± the \
         half-width of its 95 % interval, as the paper's Table I reports it. Ratio: our mean time / the \
         paper's mean time. Median: our median time of the successful trials. Oracle: our median time / \
         the median time of planning the found solutions' own leads with the same motion planner \
         (`--oracle`). Length: mean joint-space \
         solution length of the successful trials. Claimed: trials whose planner reported a solution, \
         verified or not. `n` = our trials.\n"
    );
    for robot in robots {
        let _ = writeln!(s, "## {robot}\n");
        let _ = writeln!(
            s,
            "| Task | Planner | Success % | Mean time (s) | Ratio | Median (s) | Oracle | Length | Claimed | n |"
        );
        let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
        for task in tasks {
            for planner in planners {
                let key = (robot.to_owned(), task.clone(), planner.clone());
                let p = paper.get(&key);
                let o = ours.get(&key);
                let pp = |f: fn(&PaperCell) -> Option<f64>, d: usize| {
                    p.map_or_else(|| "–".to_owned(), |c| opt(f(c), d))
                };
                let succ = match o {
                    Some(x) => format!(
                        "{:.0} [{:.0}–{:.0}]",
                        x.success_pct, x.success_ci95.0, x.success_ci95.1
                    ),
                    None => "–".to_owned(),
                };
                let mean = match (
                    o.and_then(|x| x.mean_time_s),
                    o.and_then(|x| x.mean_time_ci95),
                ) {
                    (Some(m), Some(h)) => format!("{m:.3} ± {h:.3}"),
                    (m, _) => opt(m, 3),
                };
                let ratio = match (o.and_then(|x| x.mean_time_s), p.and_then(|c| c.time_s)) {
                    (Some(a), Some(b)) if b > 0.0 => format!("{:.3}", a / b),
                    _ => "–".to_owned(),
                };
                let n = o.map_or_else(
                    || "0".to_owned(),
                    |x| {
                        if x.errors > 0 {
                            format!("{} ({} error)", x.trials, x.errors)
                        } else {
                            x.trials.to_string()
                        }
                    },
                );
                // Median planning time / median oracle-lead time (`bench --oracle`).
                let oracle = match (
                    o.and_then(|x| x.median_time_s),
                    o.and_then(|x| x.median_oracle_s),
                ) {
                    (Some(t), Some(r)) if r > 0.0 => format!("{:.2}", t / r),
                    _ => "–".to_owned(),
                };
                let _ = writeln!(
                    s,
                    "| {task} | {planner} | {succ} / {} | {mean} / {} | {ratio} | {} | {oracle} | {} / {} | {} | {n} |",
                    pp(|c| Some(c.success_pct), 0),
                    pp(|c| c.time_s, 3),
                    opt(o.and_then(|x| x.median_time_s), 3),
                    opt(o.and_then(|x| x.mean_length), 3),
                    pp(|c| c.length, 3),
                    o.map_or_else(|| "–".to_owned(), |x| x.claimed.to_string()),
                );
            }
        }
        s.push('\n');
    }
    cost_markdown(&mut s, summaries, tasks, planners);
    s
}

/// The `## Where the time goes` section of `table.md`: per robot, task and planner, the means
/// over the trials that ran (successful or not) of roadmap nodes, build, lead, update, motion and
/// planning time, the share of lead + update in the planning time, and the peak memory.
fn cost_markdown(s: &mut String, summaries: &[Summary], tasks: &[String], planners: &[String]) {
    if summaries.iter().all(|x| x.cost.is_none()) {
        return;
    }
    let _ = writeln!(
        s,
        "## Where the time goes\n\nMeans over every trial that ran, successful or not: roadmap \
         nodes, the time to build the roadmap, to generate leads, to update the weights, in the \
         motion planner, and in all (s); `lead + update` as a share of the planning time; the \
         largest peak resident memory of the process at the end of a trial (MB; `–` when not \
         recorded).\n"
    );
    let _ = writeln!(
        s,
        "| Robot | Task | Planner | Nodes | Build | Lead | Update | Motion | Planning | Lead + update | Peak memory |"
    );
    let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows: Vec<&Summary> = summaries.iter().filter(|x| x.cost.is_some()).collect();
    let at = |list: &[String], x: &str| list.iter().position(|y| y == x).unwrap_or(usize::MAX);
    rows.sort_by_key(|x| {
        (
            x.robot.clone(),
            at(tasks, &x.task),
            at(planners, &x.planner),
        )
    });
    for x in rows {
        let Some(c) = x.cost else { continue };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.0} | {:.4} | {:.4} | {:.4} | {:.3} | {:.3} | {:.1} % | {} |",
            x.robot,
            x.task,
            x.planner,
            c.nodes,
            c.build_s,
            c.lead_s,
            c.update_s,
            c.motion_s,
            c.planning_s,
            c.lead_update_pct(),
            opt(c.peak_memory_mb, 0)
        );
    }
    s.push('\n');
}

/// The preamble of one OMPL experiment (one (robot, task) pair).
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentInfo {
    /// Experiment name, e.g. `fetch-slide_cup` (no whitespace needed, but allowed).
    pub name: String,
    /// Host name (one word).
    pub host: String,
    /// Start date, e.g. `2026-12-13 08:30:00 UTC`.
    pub date: String,
    /// Free text for the `setup` field (one line per entry).
    pub setup: Vec<String>,
    /// CPU description for the `cpuinfo` field.
    pub cpuinfo: String,
    /// Seed of the problem generation.
    pub seed: u64,
    /// Time limit of one run (s); the query time limit.
    pub time_limit_s: f64,
    /// Trials per planner.
    pub runs_per_planner: usize,
    /// Wall clock of the whole experiment (s).
    pub total_time_s: f64,
    /// Planner settings written as OMPL "common properties" (`name = value`).
    pub settings: Vec<(String, String)>,
}

/// The per-run properties in OMPL's "name TYPE" form, in the order they are written.
pub const RUN_PROPERTIES: [&str; 14] = [
    "time REAL",
    "solved BOOLEAN",
    "correct solution BOOLEAN",
    "solution length REAL",
    "attempts INTEGER",
    "motion tasks INTEGER",
    "lead time REAL",
    "motion time REAL",
    "update time REAL",
    "roadmap build time REAL",
    "roadmap used INTEGER",
    "roadmap total INTEGER",
    "samples INTEGER",
    "trial INTEGER",
];

fn real(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "nan".to_owned()
    }
}

fn run_values(r: &TrialRecord) -> [String; 14] {
    let b = |x: bool| if x { "1".to_owned() } else { "0".to_owned() };
    [
        real(r.planning_time_s),
        b(r.claimed),
        b(r.verified),
        // No verified solution, no length: an empty field becomes NULL in the database.
        if r.success {
            real(r.solution_length)
        } else {
            String::new()
        },
        r.attempts.to_string(),
        r.motion_tasks.to_string(),
        real(r.lead_s),
        real(r.motion_s),
        real(r.update_s),
        real(r.roadmap_build_s),
        r.roadmap_used.to_string(),
        r.roadmap_total.to_string(),
        r.samples.to_string(),
        r.trial.to_string(),
    ]
}

/// One experiment in OMPL's benchmark log grammar (OMPL `doc/markdown/benchmark.md`, "The
/// benchmark logfile format"), as `ompl_benchmark_statistics` parses it: the preamble, then each
/// planner of `planners` (in that order) with its rows from `rows`. Planners without rows are
/// left out. `ompl_benchmark_statistics` reads one experiment per file.
pub fn ompl_log(info: &ExperimentInfo, planners: &[String], rows: &[TrialRecord]) -> String {
    let mut s = String::new();
    let line = |s: &mut String, l: &str| {
        s.push_str(l);
        s.push('\n');
    };
    line(
        &mut s,
        &format!("foliated version {}", env!("CARGO_PKG_VERSION")),
    );
    line(&mut s, &format!("Experiment {}", info.name));
    line(
        &mut s,
        &format!(
            "Running on {}",
            if info.host.trim().is_empty() {
                "localhost"
            } else {
                info.host.trim()
            }
        ),
    );
    line(&mut s, &format!("Starting at {}", info.date));
    line(&mut s, "<<<|");
    for l in &info.setup {
        line(&mut s, l);
    }
    line(&mut s, "|>>>");
    line(&mut s, "<<<|");
    line(&mut s, &info.cpuinfo);
    line(&mut s, "|>>>");
    line(&mut s, &format!("{} is the random seed", info.seed));
    line(
        &mut s,
        &format!("{} seconds per run", real(info.time_limit_s)),
    );
    line(&mut s, "0 MB per run");
    line(
        &mut s,
        &format!("{} runs per planner", info.runs_per_planner),
    );
    line(
        &mut s,
        &format!(
            "{} seconds spent to collect the data",
            real(info.total_time_s)
        ),
    );
    line(&mut s, "0 enum types");
    let present: Vec<&String> = planners
        .iter()
        .filter(|p| rows.iter().any(|r| &r.planner == *p))
        .collect();
    line(&mut s, &format!("{} planners", present.len()));
    for p in present {
        line(&mut s, p);
        line(
            &mut s,
            &format!("{} common properties", info.settings.len()),
        );
        for (k, v) in &info.settings {
            line(&mut s, &format!("{k} = {v}"));
        }
        line(
            &mut s,
            &format!("{} properties for each run", RUN_PROPERTIES.len()),
        );
        for prop in RUN_PROPERTIES {
            line(&mut s, prop);
        }
        let mine: Vec<&TrialRecord> = rows.iter().filter(|r| &r.planner == p).collect();
        line(&mut s, &format!("{} runs", mine.len()));
        for r in mine {
            let mut l = String::new();
            for v in run_values(r) {
                l.push_str(&v);
                l.push_str("; ");
            }
            line(&mut s, &l);
        }
        line(&mut s, ".");
    }
    s
}

const COLORS: [&str; 6] = [
    "#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#b07aa1",
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A grouped bar chart: one group per label in `groups`, one bar per series; `value(g, s)` is the
/// bar height (`None` = no bar, drawn as a small "–"). `y_max` fixes the axis (else the data max).
pub fn bar_chart_svg(
    title: &str,
    y_label: &str,
    groups: &[String],
    series: &[String],
    y_max: Option<f64>,
    value: impl Fn(usize, usize) -> Option<f64>,
) -> String {
    let (left, right, top, bottom) = (70.0, 170.0, 40.0, 90.0);
    let bar_w = 12.0;
    let group_w = bar_w * series.len().max(1) as f64 + 16.0;
    let plot_w = group_w * groups.len().max(1) as f64;
    let plot_h = 260.0;
    let (w, h) = (left + plot_w + right, top + plot_h + bottom);
    let data_max = (0..groups.len())
        .flat_map(|g| (0..series.len()).map(move |s| (g, s)))
        .filter_map(|(g, s)| value(g, s))
        .fold(0.0_f64, f64::max);
    let ymax = y_max.unwrap_or(if data_max > 0.0 { data_max * 1.1 } else { 1.0 });
    let y = |v: f64| top + plot_h - plot_h * (v / ymax).clamp(0.0, 1.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="20" font-size="14" text-anchor="middle">{}</text>"#,
        left + plot_w / 2.0,
        esc(title)
    );
    for i in 0..=5 {
        let v = ymax * i as f64 / 5.0;
        let yy = y(v);
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            left + plot_w,
            left - 6.0,
            yy + 4.0,
            if ymax >= 10.0 {
                format!("{v:.0}")
            } else {
                format!("{v:.2}")
            }
        );
    }
    let _ = writeln!(
        s,
        r#"<text transform="translate(18,{:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        top + plot_h / 2.0,
        esc(y_label)
    );
    for (g, name) in groups.iter().enumerate() {
        let x0 = left + g as f64 * group_w + 8.0;
        for si in 0..series.len() {
            let x = x0 + si as f64 * bar_w;
            match value(g, si) {
                Some(v) => {
                    let yy = y(v);
                    let _ = writeln!(
                        s,
                        r#"<rect x="{x:.1}" y="{yy:.1}" width="{:.1}" height="{:.1}" fill="{}"><title>{} {}: {v:.3}</title></rect>"#,
                        bar_w - 1.0,
                        top + plot_h - yy,
                        COLORS[si % COLORS.len()],
                        esc(name),
                        esc(&series[si])
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        r##"<text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#999">–</text>"##,
                        x + bar_w / 2.0,
                        top + plot_h - 3.0
                    );
                }
            }
        }
        let cx = x0 + bar_w * series.len() as f64 / 2.0;
        let _ = writeln!(
            s,
            r#"<text transform="translate({cx:.1},{:.1}) rotate(30)" text-anchor="start">{}</text>"#,
            top + plot_h + 14.0,
            esc(name)
        );
    }
    let _ = writeln!(
        s,
        r#"<line x1="{left}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="black"/><line x1="{left}" y1="{top}" x2="{left}" y2="{:.1}" stroke="black"/>"#,
        top + plot_h,
        left + plot_w,
        top + plot_h,
        top + plot_h
    );
    for (si, name) in series.iter().enumerate() {
        let (lx, ly) = (left + plot_w + 16.0, top + 10.0 + 18.0 * si as f64);
        let _ = writeln!(
            s,
            r#"<rect x="{lx:.1}" y="{:.1}" width="12" height="12" fill="{}"/><text x="{:.1}" y="{ly:.1}">{}</text>"#,
            ly - 10.0,
            COLORS[si % COLORS.len()],
            lx + 18.0,
            esc(name)
        );
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_table_has_every_cell() {
        let t = paper_table();
        assert_eq!(t.len(), 7 * 6 * 2);
        let c = t[&(
            "fetch".to_owned(),
            "slide_cup".to_owned(),
            "repmap".to_owned(),
        )];
        assert_eq!(
            (c.success_pct, c.time_s, c.length),
            (100.0, Some(4.689), Some(18.043))
        );
        let u = t[&("ur5".to_owned(), "pour_water".to_owned(), "mtg".to_owned())];
        assert_eq!((u.success_pct, u.time_s, u.length), (0.0, None, None));
    }

    #[test]
    fn ompl_log_exact_text_for_a_tiny_input() {
        let info = ExperimentInfo {
            name: "fetch-slide_cup".into(),
            host: "box".into(),
            date: "2026-12-13 08:00:00 UTC".into(),
            setup: vec!["robot fetch".into(), "task slide_cup".into()],
            cpuinfo: "cpu".into(),
            seed: 7,
            time_limit_s: 30.0,
            runs_per_planner: 1,
            total_time_s: 2.5,
            settings: vec![("max_attempts".into(), "50".into())],
        };
        let mut ok = TrialRecord::error("fetch", "slide_cup", "alef", 0, 7, "x");
        ok.failure = None;
        ok.success = true;
        ok.claimed = true;
        ok.verified = true;
        ok.planning_time_s = 1.5;
        ok.solution_length = 12.25;
        ok.attempts = 2;
        ok.motion_tasks = 5;
        ok.lead_s = 0.25;
        ok.motion_s = 1.0;
        ok.update_s = 0.125;
        ok.samples = 100;
        let bad = TrialRecord::error("fetch", "slide_cup", "repmap", 0, 7, "no GMM");
        // A claimed solution the independent check rejected: solved 1, correct solution 0.
        let mut rejected = TrialRecord::error("fetch", "slide_cup", "mtg", 0, 7, "x");
        rejected.failure = Some("the solution failed the independent check: ...".into());
        rejected.claimed = true;
        rejected.planning_time_s = 2.0;
        let text = ompl_log(
            &info,
            &["repmap".into(), "alef".into(), "mtg".into()],
            &[ok, bad, rejected],
        );
        let props = RUN_PROPERTIES.join("\n");
        let expected = format!(
            "foliated version {v}\nExperiment fetch-slide_cup\nRunning on box\nStarting at 2026-12-13 08:00:00 UTC\n\
             <<<|\nrobot fetch\ntask slide_cup\n|>>>\n<<<|\ncpu\n|>>>\n7 is the random seed\n30 seconds per run\n\
             0 MB per run\n1 runs per planner\n2.5 seconds spent to collect the data\n0 enum types\n3 planners\n\
             repmap\n1 common properties\nmax_attempts = 50\n14 properties for each run\n{props}\n1 runs\n\
             0; 0; 0; ; 0; 0; 0; 0; 0; 0; 0; 0; 0; 0; \n.\n\
             alef\n1 common properties\nmax_attempts = 50\n14 properties for each run\n{props}\n1 runs\n\
             1.5; 1; 1; 12.25; 2; 5; 0.25; 1; 0.125; 0; 0; 0; 100; 0; \n.\n\
             mtg\n1 common properties\nmax_attempts = 50\n14 properties for each run\n{props}\n1 runs\n\
             2; 1; 0; ; 0; 0; 0; 0; 0; 0; 0; 0; 0; 0; \n.\n",
            v = env!("CARGO_PKG_VERSION")
        );
        assert_eq!(text, expected);
    }

    #[test]
    fn bar_chart_is_svg_with_one_rect_per_bar() {
        let svg = bar_chart_svg(
            "t",
            "y",
            &["a".into(), "b".into()],
            &["p".into(), "q".into()],
            Some(100.0),
            |g, s| {
                if g == 1 && s == 1 {
                    None
                } else {
                    Some(50.0)
                }
            },
        );
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<title>").count(), 3);
    }
}
