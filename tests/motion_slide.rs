//! Planning inside one manifold on the paper's slide-cup task: Fetch and UR5 slide a grasped cup
//! across the table (cup upright within 0.01 rad, height fixed, x/y free), on the projected and
//! the atlas space, with and without guidance. Every returned path is re-checked here from FK
//! alone (`motion_support::verify_path`), independently of the planner's own re-check.

#[path = "motion_support.rs"]
mod support;

use foliated::motion::{
    plan_in_manifold, ChartSeed, GaussianComponent, Guidance, MotionRequest, MotionResult, Outcome,
    SampleStatus, SpaceKind, Stage,
};
use support::{slide, verify_path, Slide};

fn request(s: &Slide, space: SpaceKind, seed: u64) -> MotionRequest {
    let mut r = MotionRequest::new(Some(s.spec.clone()), s.start.clone(), s.goal.clone());
    r.space = space;
    r.seed = seed;
    r.time_limit = 5.0;
    r
}

fn plan(s: &mut Slide, space: SpaceKind, seed: u64) -> MotionResult {
    let req = request(s, space, seed);
    plan_in_manifold(&mut s.world, &req).unwrap()
}

fn check_solution(s: &mut Slide, r: &MotionResult) {
    assert_eq!(r.outcome, Outcome::Solved, "{:?}", r.outcome);
    let first = r.path.first().unwrap();
    let last = r.path.last().unwrap();
    assert!(
        first
            .iter()
            .zip(&s.start)
            .all(|(a, b)| (a - b).abs() < 1e-12),
        "path does not start at the start"
    );
    assert!(
        last.iter().zip(&s.goal).all(|(a, b)| (a - b).abs() < 1e-9),
        "path does not end at the goal"
    );
    // Waypoints at most 0.02 rad apart per joint (the default waypoint step), four states checked
    // inside every segment.
    verify_path(&mut s.world, Some(&s.spec), &r.path, 4, 0.02 + 1e-9).unwrap();
    assert!((support::length(&r.path) - r.length).abs() < 1e-9);
    // The cup really moved from one placement to the other.
    let e0 = support::pose_errors(&mut s.world, &s.spec, first);
    let e1 = support::pose_errors(&mut s.world, &s.spec, last);
    assert!(
        e0[1].abs() < 1e-3 && (e1[1] - 0.3).abs() < 1e-3,
        "cup y: {} -> {}",
        e0[1],
        e1[1]
    );
}

#[test]
fn fetch_slides_the_cup_on_the_projected_space() {
    let mut s = slide("fetch");
    let r = plan(&mut s, SpaceKind::Projected, 1);
    check_solution(&mut s, &r);
    // Every sample was recorded before projection; after-projection records follow their sample.
    let c = r.samples.counts();
    assert!(c.samples() > 0);
    assert_eq!(
        c.before(SampleStatus::Valid),
        0,
        "a raw sample cannot satisfy a z equality"
    );
    assert_eq!(c.before(SampleStatus::ProjectionFailed), 0);
    assert_eq!(c.after(SampleStatus::ConstraintViolated), 0);
    let mut prev = Stage::After;
    for rec in r.samples.iter() {
        assert!(
            !(rec.stage == Stage::After && prev == Stage::After),
            "an after record without its before record"
        );
        prev = rec.stage;
        assert_eq!(rec.q.len(), 7);
    }
}

#[test]
fn fetch_slides_the_cup_on_the_atlas_space_seeded_with_charts() {
    let mut s = slide("fetch");
    // Charts along a path found before (the paper's atlas of a similar manifold).
    let prior = plan(&mut s, SpaceKind::Projected, 2);
    assert!(prior.solved());
    let charts: Vec<ChartSeed> = prior
        .path
        .iter()
        .step_by(8)
        .map(|q| ChartSeed {
            origin: q.clone(),
            weight: 1.0,
        })
        .collect();
    let n = charts.len();
    let mut req = request(&s, SpaceKind::Atlas, 3);
    req.guidance = Guidance {
        charts,
        beta: 1.0,
        sample_ratio: 1.0,
        ..Guidance::default()
    };
    let r = plan_in_manifold(&mut s.world, &req).unwrap();
    check_solution(&mut s, &r);
    assert_eq!(r.charts_usable, vec![true; n]);
    assert!(
        r.atlas_charts >= n + 2,
        "{} charts for {n} seeds + start + goal",
        r.atlas_charts
    );
    assert!(
        r.draws.chart > 0 && r.draws.uniform == 0 && r.draws.gaussian == 0,
        "{:?}",
        r.draws
    );
}

#[test]
fn gaussian_guidance_on_a_free_corridor_gives_more_valid_samples() {
    let mut s = slide("fetch");
    let prior = plan(&mut s, SpaceKind::Projected, 4);
    assert!(prior.solved());
    let components: Vec<GaussianComponent> = prior
        .path
        .iter()
        .step_by(4)
        .map(|q| GaussianComponent::isotropic(q.clone(), 0.05))
        .collect();
    let (mut guided, mut uniform) = ([0usize; 2], [0usize; 2]); // [valid, all] by last status
    for seed in 10..40 {
        for (guide, acc) in [(true, &mut guided), (false, &mut uniform)] {
            let mut req = request(&s, SpaceKind::Projected, seed);
            if guide {
                req.guidance = Guidance::gaussians(components.clone(), 0.9);
            }
            let r = plan_in_manifold(&mut s.world, &req).unwrap();
            check_solution(&mut s, &r);
            let c = r.samples.counts();
            acc[0] += c.last(SampleStatus::Valid);
            acc[1] += c.samples();
        }
    }
    let frac = |a: [usize; 2]| a[0] as f64 / a[1].max(1) as f64;
    eprintln!("valid/all samples: guided {guided:?}, uniform {uniform:?}");
    assert!(guided[1] > 0 && uniform[1] > 0);
    assert!(
        frac(guided) > frac(uniform) + 0.2,
        "valid/all: guided {guided:?} ({:.2}) vs uniform {uniform:?} ({:.2})",
        frac(guided),
        frac(uniform)
    );
}

#[test]
fn several_goals_end_at_one_of_them() {
    let mut s = slide("fetch");
    let mut req = request(&s, SpaceKind::Projected, 5);
    let far = support::grasp_configuration(&mut s.world, [0.75, -0.1, 0.78], Some(s.goal.clone()));
    req.goals = vec![far.clone(), s.goal.clone()];
    let r = plan_in_manifold(&mut s.world, &req).unwrap();
    assert!(r.solved(), "{:?}", r.outcome);
    let g = r.goal_index.unwrap();
    let last = r.path.last().unwrap();
    assert!(last
        .iter()
        .zip(&req.goals[g])
        .all(|(a, b)| (a - b).abs() < 1e-9));
    verify_path(&mut s.world, Some(&s.spec), &r.path, 2, 0.02 + 1e-9).unwrap();
}

#[test]
fn the_same_seed_gives_the_same_path() {
    let mut s = slide("fetch");
    let a = plan(&mut s, SpaceKind::Projected, 6);
    let b = plan(&mut s, SpaceKind::Projected, 6);
    assert!(a.solved() && b.solved());
    assert_eq!(a.path, b.path);
    assert_eq!(a.samples, b.samples);
}

#[test]
fn ur5_slides_the_cup() {
    let mut s = slide("ur5");
    for space in [SpaceKind::Projected, SpaceKind::Atlas] {
        let r = plan(&mut s, space, 7);
        check_solution(&mut s, &r);
    }
}

#[test]
fn an_unconstrained_motion_plans_in_the_joint_space() {
    // The placement manifold: the cup rests on the table, the robot is free.
    let mut s = slide("fetch");
    let cup = support::CUP_START;
    s.world
        .place_object(&nalgebra::Isometry3::translation(cup[0], cup[1], cup[2]));
    let robot = s.world.robot().clone();
    let start = robot.srdf.initial.clone();
    let r = plan_in_manifold(
        &mut s.world,
        &MotionRequest::new(None, start.clone(), s.start.clone()),
    )
    .unwrap();
    assert!(r.solved(), "{:?}", r.outcome);
    verify_path(&mut s.world, None, &r.path, 50, 10.0).unwrap();
    let c = r.samples.counts();
    assert_eq!(
        c.after.iter().sum::<usize>(),
        0,
        "no projection without a constraint"
    );
    assert_eq!(c.before(SampleStatus::ConstraintViolated), 0);
}
