//! Helpers shared by the motion tests (included with `#[path]`; as a test target of its own it
//! has no tests). The path check here is independent of the library's constraint code: it takes
//! link poses from `World::link_pose` (FK in C++) and computes the pose errors itself.
#![allow(dead_code)]

use foliated::motion::{ConstraintSpec, Frame};
use foliated::world::{IkOptions, Robot, Scene, Validity, World};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The projection tolerance the planner uses (`foliated::motion::DEFAULT_TOLERANCE`), restated.
pub const TOLERANCE: f64 = 1e-4;

/// Cup placements of the slide: start and goal cup positions on the `slide_cup` table (z = table top).
pub const CUP_START: [f64; 3] = [0.68, -0.55, 0.78];
pub const CUP_GOAL: [f64; 3] = [0.68, -0.25, 0.78];

/// The side grasp: the cup frame (centre of its bottom face) 2 cm ahead of the grasp point along
/// the approach axis and 9 cm below it; the gripper's z axis is the cup's.
pub fn grasp() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.02, 0.0, -0.09),
        UnitQuaternion::identity(),
    )
}

fn frame(p: &Isometry3<f64>) -> Frame {
    Frame::from_isometry(p)
}

fn at(p: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::identity(),
    )
}

/// The slide-cup constraint of the paper's task: the cup stays upright (orientation tolerance
/// 0.01 rad about every axis), its height is fixed (z tolerance 0.0008 m, an equality row), x and
/// y are free.
pub fn slide_constraint() -> ConstraintSpec {
    ConstraintSpec {
        link: "gripper_link".into(),
        object_in_link: frame(&grasp()),
        reference: frame(&at(CUP_START)),
        position_tolerance: Some([None, None, Some(0.0008)]),
        orientation_tolerance: Some([Some(0.01); 3]),
        tilt_tolerance: None,
        yaw_tolerance: None,
    }
}

/// A world, the constraint and start/goal configurations of the slide.
pub struct Slide {
    pub world: World,
    pub spec: ConstraintSpec,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}

/// Collision-free IK of the gripper for a cup placement, with a fixed seed sequence.
pub fn grasp_configuration(
    world: &mut World,
    cup: [f64; 3],
    initial: Option<Vec<f64>>,
) -> Vec<f64> {
    let link = world.link_index("gripper_link").unwrap();
    let target = at(cup) * grasp().inverse();
    for seed in 0..50 {
        let opts = IkOptions {
            seed,
            attempts: 50,
            collision_free: true,
            initial: initial.clone(),
            ..Default::default()
        };
        if let Some(q) = world.ik(link, &target, &opts).unwrap() {
            return q;
        }
    }
    panic!("no collision-free IK for the cup at {cup:?}");
}

/// The slide-cup problem on `robot`: scene `slide_cup`, cup held with [`grasp`], start and goal
/// from IK (the goal's IK starts from the start configuration, to stay on its branch).
pub fn slide(robot: &str) -> Slide {
    let r = Robot::resolve(robot, None).unwrap();
    let mut world = World::new(&r).unwrap();
    world
        .set_scene(&Scene::resolve("slide_cup").unwrap())
        .unwrap();
    let spec = slide_constraint();
    spec.hold_object(&mut world).unwrap();
    let start = grasp_configuration(&mut world, CUP_START, None);
    let goal = grasp_configuration(&mut world, CUP_GOAL, Some(start.clone()));
    Slide {
        world,
        spec,
        start,
        goal,
    }
}

fn matrix(f: &Frame) -> Matrix3<f64> {
    let r = &f.rotation;
    Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

/// Position errors in the reference frame and the rotation vector of R_refᵀ R, from the link
/// pose alone (no library constraint code).
pub fn pose_errors(world: &mut World, spec: &ConstraintSpec, q: &[f64]) -> [f64; 6] {
    let link = world.link_index(&spec.link).unwrap();
    let link_pose = world.link_pose(q, link).unwrap();
    let t = spec.object_in_link.translation;
    let obj_rot = matrix(&spec.object_in_link);
    let link_rot = *link_pose.rotation.to_rotation_matrix().matrix();
    let p = link_pose.translation.vector + link_rot * Vector3::new(t[0], t[1], t[2]);
    let r = link_rot * obj_rot;
    let ref_rot = matrix(&spec.reference);
    let rt = spec.reference.translation;
    let ep = ref_rot.transpose() * (p - Vector3::new(rt[0], rt[1], rt[2]));
    let err = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        ref_rot.transpose() * r,
    ));
    let eo = err.scaled_axis();
    [ep.x, ep.y, ep.z, eo.x, eo.y, eo.z]
}

/// The largest amount by which q exceeds a constrained axis' tolerance (m or rad; ≤ 0 inside).
pub fn excess(world: &mut World, spec: &ConstraintSpec, q: &[f64]) -> f64 {
    let e = pose_errors(world, spec, q);
    let tol = |t: &Option<[Option<f64>; 3]>, a: usize, free_at: f64| -> Option<f64> {
        t.as_ref().and_then(|v| v[a]).filter(|&x| x < free_at)
    };
    let mut worst = f64::NEG_INFINITY;
    for a in 0..3 {
        if let Some(t) = tol(&spec.position_tolerance, a, 10.0) {
            worst = worst.max(e[a].abs() - t);
        }
        if let Some(t) = tol(&spec.orientation_tolerance, a, std::f64::consts::PI) {
            worst = worst.max(e[3 + a].abs() - t);
        }
    }
    worst
}

/// Re-checks a path independently: every waypoint and `sub` evenly spaced states inside every
/// segment must be collision-free and within every tolerance (plus the projection tolerance);
/// consecutive waypoints may differ by at most `max_step` in any joint.
pub fn verify_path(
    world: &mut World,
    spec: Option<&ConstraintSpec>,
    path: &[Vec<f64>],
    sub: usize,
    max_step: f64,
) -> Result<(), String> {
    if path.len() < 2 {
        return Err(format!("path has {} waypoints", path.len()));
    }
    for (i, w) in path.windows(2).enumerate() {
        let step = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if step > max_step {
            return Err(format!("segment {i}: joints move {step} > {max_step}"));
        }
        for k in 0..=sub {
            let t = k as f64 / (sub + 1) as f64;
            let q: Vec<f64> = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| a + t * (b - a))
                .collect();
            let v = world.check(&q).unwrap();
            if v != Validity::Valid {
                return Err(format!(
                    "segment {i} at t = {t}: {v:?} ({:?})",
                    world.check_report(&q).unwrap().pairs
                ));
            }
            if let Some(spec) = spec {
                let x = excess(world, spec, &q);
                if x > TOLERANCE {
                    return Err(format!(
                        "segment {i} at t = {t}: a tolerance is exceeded by {x}"
                    ));
                }
            }
        }
    }
    let last = path.last().unwrap();
    if world.check(last).unwrap() != Validity::Valid {
        return Err("last waypoint invalid".into());
    }
    if let Some(spec) = spec {
        if excess(world, spec, last) > TOLERANCE {
            return Err("last waypoint off the manifold".into());
        }
    }
    Ok(())
}

/// Sum of joint-space segment lengths.
pub fn length(path: &[Vec<f64>]) -> f64 {
    path.windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}
