//! The attempt loops of `planners::solve`: the authors' loop (one multi-goal motion task per
//! attempt) and the whole-lead loop, their goals, their budget, and the query deadline that bounds
//! every motion task.

use std::time::Instant;

mod common;

use foliated::foliation::{Endpoint, Problem};
use foliated::planners::{by_name, solve, LoopKind, SolveOptions};
use foliated::repmap::RepMapParams;
use foliated::world::{Robot, World};

fn setup(robot: &str, task: &str) -> (Robot, Problem, World) {
    common::task_world(robot, task)
}

fn planner(
    name: &str,
    robot: &Robot,
    problem: &Problem,
) -> Box<dyn foliated::planners::TaskPlanner> {
    planner_with(name, robot, problem, RepMapParams::for_robot(&robot.name))
}

fn planner_with(
    name: &str,
    robot: &Robot,
    problem: &Problem,
    params: RepMapParams,
) -> Box<dyn foliated::planners::TaskPlanner> {
    let gmm = name
        .starts_with("repmap")
        .then(|| foliated::data::load_gmm(&robot.name, None).unwrap());
    by_name(name, problem, gmm.as_ref(), &params).unwrap()
}

/// The authors' candidate rule: every downhill intersection edge a goal (up to 100).
fn authors_goals(robot: &Robot) -> RepMapParams {
    RepMapParams {
        max_goals: 100,
        ..RepMapParams::for_robot(&robot.name)
    }
}

#[test]
fn by_default_the_roadmap_chooses_the_one_goal_the_authors_rule_ranks_first() {
    let (robot, problem, _) = setup("fetch", "slide_cup");
    for trial in 0..3 {
        let (start, goal) = problem.start_goal[trial].clone();
        let mut all = planner_with("repmap", &robot, &problem, authors_goals(&robot));
        let mut one = planner("repmap", &robot, &problem);
        all.reset(&problem);
        one.reset(&problem);
        let all = all.next_task(&start, None, &goal).unwrap();
        let one = one.next_task(&start, None, &goal).unwrap();
        assert!(
            all.goals.len() > 1,
            "trial {trial}: {} goal(s)",
            all.goals.len()
        );
        assert_eq!(one.goals.len(), 1, "trial {trial}");
        assert_eq!(one.goals[0].exit, all.goals[0].exit, "trial {trial}");
    }
}

#[test]
fn first_tasks_have_every_candidate_intersection_as_a_goal() {
    let (robot, problem, _) = setup("fetch", "slide_cup");
    let (start, goal) = problem.start_goal[0].clone();
    for name in ["repmap", "mtg", "alef"] {
        let mut p = planner_with(name, &robot, &problem, authors_goals(&robot));
        p.reset(&problem);
        let task = p.next_task(&start, None, &goal).unwrap();
        assert_eq!(task.manifold, start.manifold);
        assert_eq!(task.start, start.q);
        if name == "repmap" {
            // Every downhill intersection edge leaving the start manifold (many grasps).
            assert!(task.goals.len() > 1, "{name}: {} goal(s)", task.goals.len());
        }
        let mut next = None;
        for g in &task.goals {
            // Every goal is an intersection leaving the start manifold, at its configuration.
            let x = &problem.intersections[g.exit.unwrap()];
            assert!(x.a == start.manifold || x.b == start.manifold, "{name}");
            assert_eq!(g.q, x.q);
            let other = if x.a == start.manifold { x.b } else { x.a };
            if name != "repmap" {
                // MTG and ALEF: every goal leads to the lead's next manifold.
                assert_eq!(*next.get_or_insert(other), other, "{name}");
            }
        }
        if let Some(next) = next {
            // MTG and ALEF: all the intersections to that manifold.
            let all = problem
                .intersections_of(start.manifold)
                .filter(|(_, m)| *m == next)
                .count();
            assert_eq!(task.goals.len(), all, "{name}");
        } else {
            // FoliatedRepMap (branch-aware by default): no goal into a dead end when some goal
            // is not one.
            let dead = problem.dead_ends();
            if task.goals.iter().any(|g| !dead[g.exit.unwrap()]) {
                assert!(
                    task.goals.iter().all(|g| !dead[g.exit.unwrap()]),
                    "{name}: a goal into a dead end"
                );
            }
        }
        // The whole-lead loop's tasks have one goal each and chain.
        let lead = p.lead(&start, &goal);
        assert!(lead.len() >= 3, "{name}");
        assert!(lead.iter().all(|t| t.goals.len() == 1));
        assert_eq!(lead.last().unwrap().goals[0].exit, None);
        assert_eq!(lead.last().unwrap().goals[0].q, goal.q);
    }
}

#[test]
fn both_loops_solve_and_the_authors_budget_counts_motion_tasks() {
    let (robot, problem, mut world) = setup("fetch", "slide_cup");
    let (start, goal) = problem.start_goal[1].clone();
    for name in ["repmap", "repmap-atlas-dynamic", "mtg", "alef"] {
        for loop_kind in [LoopKind::Authors, LoopKind::Lead] {
            let mut p = planner(name, &robot, &problem);
            let opts = SolveOptions {
                seed: 3,
                loop_kind,
                query_time: Some(20.0),
                ..Default::default()
            };
            let r = solve(
                &mut world,
                &problem,
                p.as_mut(),
                &start,
                &goal,
                &opts,
                false,
            );
            assert!(r.success, "{name} {loop_kind:?}: {:?}", r.failure);
            common::verify_segments(
                &robot,
                "slide_cup",
                &problem,
                (&start, &goal),
                &r.segments,
                &mut world,
            )
            .unwrap_or_else(|e| panic!("{name} {loop_kind:?}: {e}"));
            assert!(r.attempts <= opts.max_attempts);
            if loop_kind == LoopKind::Authors {
                // One attempt is one motion task.
                assert_eq!(r.attempts, r.motion_tasks, "{name}");
                assert!(r.segments.len() <= r.motion_tasks);
            } else {
                assert!(r.motion_tasks >= r.attempts, "{name}");
            }
        }
    }
}

#[test]
fn the_authors_loop_is_deterministic_for_a_seed() {
    let (robot, problem, mut world) = setup("fetch", "pour_water");
    let (start, goal) = problem.start_goal[2].clone();
    let run = |world: &mut World| {
        let mut p = planner("repmap", &robot, &problem);
        let opts = SolveOptions {
            seed: 11,
            max_attempts: 8,
            motion_time: 0.2,
            ..Default::default()
        };
        let r = solve(world, &problem, p.as_mut(), &start, &goal, &opts, false);
        (r.success, r.attempts, r.motion_tasks, r.segments)
    };
    let a = run(&mut world);
    let b = run(&mut world);
    assert_eq!(a, b);
}

/// A query returns within its limit plus one check interval (50 ms), also when the limit falls
/// inside a motion task: the remaining time bounds the motion planner's termination condition.
#[test]
fn a_query_returns_within_its_limit() {
    let (robot, problem, mut world) = setup("fetch", "pour_water");
    let mut limited = std::collections::BTreeMap::new();
    for (name, limit) in [
        ("mtg", 0.15),
        ("repmap", 0.03),
        ("repmap-atlas-dynamic", 0.04),
        ("alef", 0.05),
    ] {
        for trial in 0..3 {
            let (start, goal): (Endpoint, Endpoint) = problem.start_goal[trial].clone();
            let mut p = planner(name, &robot, &problem);
            for loop_kind in [LoopKind::Authors, LoopKind::Lead] {
                let opts = SolveOptions {
                    seed: trial as u64,
                    query_time: Some(limit),
                    loop_kind,
                    ..Default::default()
                };
                let t = Instant::now();
                let r = solve(
                    &mut world,
                    &problem,
                    p.as_mut(),
                    &start,
                    &goal,
                    &opts,
                    false,
                );
                let wall = t.elapsed().as_secs_f64();
                assert!(
                    wall <= limit + 0.05 && r.planning_time_s <= limit + 0.05,
                    "{name} {loop_kind:?} trial {trial}: {wall:.3} s wall for a {limit} s limit ({:?})",
                    r.failure
                );
                *limited.entry(name).or_insert(0) +=
                    usize::from(r.failure.as_deref() == Some("query time limit"));
            }
        }
    }
    // The limits are below these planners' planning times (FoliatedRepMap's 0.1 s mean on this
    // problem, MTG's and ALEF's 0.9 s): most queries end at the limit, and some of each planner's.
    let total: usize = limited.values().sum();
    assert!(
        total >= 12,
        "only {total} queries reached the limit: {limited:?}"
    );
    assert!(
        limited.values().all(|&n| n > 0),
        "a planner never reached its limit: {limited:?}"
    );
}

/// The motion backend of our world: it records each task's share and the limit it was given,
/// and fails the `fail_at`-th task it is asked for (0-based), if any.
struct Recording<'a> {
    inner: foliated::planners::WorldMotion<'a>,
    seen: Vec<(f64, f64)>,
    fail_at: Option<usize>,
}

impl<'a> Recording<'a> {
    fn new(world: &'a mut World, fail_at: Option<usize>) -> Self {
        Recording {
            inner: foliated::planners::WorldMotion(world),
            seen: Vec::new(),
            fail_at,
        }
    }
}

impl foliated::planners::MotionBackend for Recording<'_> {
    fn plan(
        &mut self,
        problem: &Problem,
        task: &foliated::planners::MotionTask,
        opts: &SolveOptions,
        seed: u64,
        index: usize,
    ) -> foliated::motion::MotionResult {
        self.seen.push((task.budget, opts.motion_time));
        if self.fail_at == Some(self.seen.len() - 1) {
            return foliated::planners::motion_failure("failed on purpose".into());
        }
        self.inner.plan(problem, task, opts, seed, index)
    }
}

#[test]
fn each_motion_task_gets_the_share_of_the_motion_limit_its_planner_gave_it() {
    let (robot, problem, mut world) = setup("fetch", "pour_water");
    let (start, goal) = problem.start_goal[0].clone();
    let floor = foliated::planners::MIN_TASK_SHARE;
    // The (share, limit) of every motion task of one query.
    let mut shares = |params: RepMapParams, name: &str, motion_time: f64| {
        let mut p = planner_with(name, &robot, &problem, params);
        let opts = SolveOptions {
            max_attempts: 12,
            motion_time,
            ..Default::default()
        };
        let mut backend = Recording::new(&mut world, None);
        foliated::planners::solve_with(
            &mut backend,
            &problem,
            p.as_mut(),
            &start,
            &goal,
            &opts,
            false,
        );
        assert!(!backend.seen.is_empty(), "{name}");
        backend.seen
    };
    // Short first tries are off by default (`budget_start` 1): asked for here.
    let short_tries = RepMapParams {
        budget_start: 0.125,
        ..RepMapParams::for_robot(&robot.name)
    };
    for (name, motion_time) in [("repmap", 0.4), ("repmap", 0.2), ("mtg", 0.4)] {
        let seen = shares(short_tries.clone(), name, motion_time);
        for &(budget, limit) in &seen {
            assert!(budget > 0.0 && budget <= 1.0, "{name}: share {budget}");
            // The share, never below the floor (0.2 s * 0.125 = 25 ms is raised to 50 ms).
            let expected = (motion_time * budget).max(floor);
            assert!(
                (limit - expected).abs() < 1e-9,
                "{name}: {limit} s for share {budget} of {motion_time} s"
            );
        }
        let short = seen.iter().filter(|s| s.0 < 1.0).count();
        if name == "repmap" {
            assert!(short > 0, "repmap gave every task the whole limit");
        } else {
            assert_eq!(short, 0, "{name} shortened a task");
        }
    }
    // By default every motion task gets the whole limit.
    let seen = shares(RepMapParams::for_robot(&robot.name), "repmap", 0.4);
    assert!(
        seen.iter().all(|s| s.0 == 1.0),
        "a default share below the whole limit: {seen:?}"
    );
}

/// A planner that asks for the same motion task whenever it stands where it stood before: MTG's
/// answer from each (manifold, entry), kept until a task from there fails. MTG itself changes its route after a failure
/// (and adds a penalty to every route it takes), so a restart seldom asks it for a task solved
/// before; this one always does, which is what `reuse_motions` answers.
struct SameTasks {
    inner: Box<dyn foliated::planners::TaskPlanner>,
    asked: std::collections::HashMap<
        (foliated::foliation::ManifoldId, Option<usize>),
        foliated::planners::MotionTask,
    >,
}

impl foliated::planners::TaskPlanner for SameTasks {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn reset(&mut self, problem: &Problem) {
        self.inner.reset(problem)
    }
    fn lead(&mut self, start: &Endpoint, goal: &Endpoint) -> Vec<foliated::planners::MotionTask> {
        self.inner.lead(start, goal)
    }
    fn next_task(
        &mut self,
        current: &Endpoint,
        entry: Option<usize>,
        goal: &Endpoint,
    ) -> Option<foliated::planners::MotionTask> {
        let key = (current.manifold, entry);
        if let Some(task) = self.asked.get(&key) {
            return Some(task.clone());
        }
        let task = self.inner.next_task(current, entry, goal)?;
        self.asked.insert(key, task.clone());
        Some(task)
    }
    fn update(
        &mut self,
        task: &foliated::planners::MotionTask,
        result: &foliated::motion::MotionResult,
    ) {
        if !result.solved() {
            self.asked.remove(&(task.manifold, task.entry));
        }
        self.inner.update(task, result)
    }
    fn roadmap_size(&self) -> (usize, usize) {
        self.inner.roadmap_size()
    }
}

/// After a failure restarts the query, `reuse_motions` answers the tasks solved before it from
/// their paths (not planned, not counted); off, every task is planned again. Either way the
/// solution holds (verified).
#[test]
fn reused_motions_replay_the_solved_tasks_after_a_restart_and_are_not_counted() {
    let (robot, problem, mut world) = setup("fetch", "pour_water");
    let (start, goal) = problem.start_goal[0].clone();
    let mut runs = Vec::new();
    for reuse_motions in [false, true] {
        // The 4th motion task fails: three solved tasks lie before the restart, and the planner
        // asks for them again.
        let mut p = SameTasks {
            inner: planner("mtg", &robot, &problem),
            asked: Default::default(),
        };
        // A motion limit of 3 s: the three tasks before the planned failure must not time out on
        // a loaded machine (they take well under 1 s alone), or no solved task lies before it.
        let opts = SolveOptions {
            reuse_motions,
            motion_time: 3.0,
            ..Default::default()
        };
        let mut backend = Recording::new(&mut world, Some(3));
        let r = foliated::planners::solve_with(
            &mut backend,
            &problem,
            &mut p,
            &start,
            &goal,
            &opts,
            false,
        );
        assert!(r.success, "reuse {reuse_motions}: {:?}", r.failure);
        // Motion tasks are the backend's calls, and the goals met at a task's start.
        assert!(
            r.motion_tasks >= backend.seen.len(),
            "reuse {reuse_motions}"
        );
        common::verify_segments(
            &robot,
            "pour_water",
            &problem,
            (&start, &goal),
            &r.segments,
            &mut world,
        )
        .unwrap_or_else(|e| panic!("reuse {reuse_motions}: {e}"));
        runs.push(r);
    }
    assert_eq!(runs[0].reused_motions, 0);
    assert!(
        runs[1].reused_motions > 0,
        "nothing reused after the restart ({} motion tasks)",
        runs[1].motion_tasks
    );
}
