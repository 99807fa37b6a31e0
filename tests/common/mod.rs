//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// `../shared/reference/` beside the repository, when it exists (tests that compare against the
/// third-party reference models skip otherwise).
pub fn reference_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference");
    dir.exists().then_some(dir)
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// An independent forward-kinematics oracle: parses a URDF with roxmltree and chains joint
/// transforms in nalgebra, without any of the library's code.
pub struct OracleFk {
    /// child link -> (parent link, joint)
    parent: HashMap<String, (String, OracleJoint)>,
}

#[derive(Clone)]
pub struct OracleJoint {
    pub name: String,
    pub kind: String,
    pub origin: Isometry3<f64>,
    pub axis: Vector3<f64>,
}

fn numbers(s: Option<&str>, default: [f64; 3]) -> [f64; 3] {
    match s {
        None => default,
        Some(s) => {
            let v: Vec<f64> = s
                .split_whitespace()
                .map(|x| x.parse().expect("number"))
                .collect();
            [v[0], v[1], v[2]]
        }
    }
}

impl OracleFk {
    pub fn from_urdf(text: &str) -> OracleFk {
        let doc = roxmltree::Document::parse(text).expect("reference URDF is XML");
        let mut parent = HashMap::new();
        for j in doc
            .root_element()
            .children()
            .filter(|n| n.has_tag_name("joint"))
        {
            let child = |tag: &str| j.children().find(|c| c.has_tag_name(tag));
            let origin = child("origin");
            let xyz = numbers(origin.and_then(|o| o.attribute("xyz")), [0.0; 3]);
            let rpy = numbers(origin.and_then(|o| o.attribute("rpy")), [0.0; 3]);
            let axis = numbers(
                child("axis").and_then(|a| a.attribute("xyz")),
                [1.0, 0.0, 0.0],
            );
            let joint = OracleJoint {
                name: j.attribute("name").unwrap().to_owned(),
                kind: j.attribute("type").unwrap().to_owned(),
                origin: Isometry3::from_parts(
                    Translation3::new(xyz[0], xyz[1], xyz[2]),
                    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
                ),
                axis: Vector3::new(axis[0], axis[1], axis[2]),
            };
            let p = child("parent")
                .unwrap()
                .attribute("link")
                .unwrap()
                .to_owned();
            let c = child("child")
                .unwrap()
                .attribute("link")
                .unwrap()
                .to_owned();
            parent.insert(c, (p, joint));
        }
        OracleFk { parent }
    }

    /// Pose of `link` relative to `base` with joint values from `values` (others 0).
    pub fn pose(&self, base: &str, link: &str, values: &HashMap<String, f64>) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        let mut l = link.to_owned();
        while l != base {
            let (p, j) = self
                .parent
                .get(&l)
                .unwrap_or_else(|| panic!("`{base}` is not an ancestor of `{link}`"));
            let v = values.get(&j.name).copied().unwrap_or(0.0);
            let motion = match j.kind.as_str() {
                "revolute" | "continuous" => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&Unit::new_normalize(j.axis), v),
                ),
                "prismatic" => {
                    let d = j.axis.normalize() * v;
                    Isometry3::from_parts(
                        Translation3::new(d.x, d.y, d.z),
                        UnitQuaternion::identity(),
                    )
                }
                _ => Isometry3::identity(),
            };
            t = j.origin * motion * t;
            l = p.clone();
        }
        t
    }
}

/// Largest absolute difference between two poses' translations and rotation matrices.
pub fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    let dt = (a.translation.vector - b.translation.vector).amax();
    let dr = (a.rotation.to_rotation_matrix().matrix() - b.rotation.to_rotation_matrix().matrix())
        .amax();
    dt.max(dr)
}

/// A small deterministic generator for test configurations (splitmix64).
pub struct TestRng(pub u64);

impl TestRng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    pub fn config(&mut self, bounds: &[(f64, f64)]) -> Vec<f64> {
        bounds
            .iter()
            .map(|&(lo, hi)| self.uniform(lo, hi))
            .collect()
    }
}

/// Runs the `foliated` binary with `args`.
pub fn foliated(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_foliated"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs a command that must fail with status 2 and one stderr line containing `needle`.
pub fn rejects(args: &[&str], needle: &str) {
    let out = foliated(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?} should exit 2; stderr: {err}"
    );
    assert!(
        out.stdout.is_empty(),
        "{args:?} printed to stdout on bad input"
    );
    assert!(
        err.contains(needle),
        "{args:?}: stderr `{err}` lacks `{needle}`"
    );
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: expected one line, got `{err}`"
    );
}

/// A shipped task's problem (seed 0, cached) on `robot`, and a world holding its scene.
pub fn task_world(
    robot: &str,
    task: &str,
) -> (
    foliated::world::Robot,
    foliated::foliation::Problem,
    foliated::world::World,
) {
    use foliated::tasks::{load_problem, TaskSource};
    let robot = foliated::world::Robot::resolve(robot, None).unwrap();
    let source = TaskSource::resolve(&robot.name, task).unwrap();
    let (problem, _) = load_problem(&robot, &source, 0, true).unwrap();
    let mut world = foliated::world::World::new(&robot).unwrap();
    world
        .set_scene(&source.scene(&source.spec().unwrap()).unwrap())
        .unwrap();
    (robot, problem, world)
}

/// The independent check of a solution of `task` (its scene rebuilt in the verifier), with FCL
/// compared in `world`: `Err` with the first violation when it does not hold.
pub fn verify_segments(
    robot: &foliated::world::Robot,
    task: &str,
    problem: &foliated::foliation::Problem,
    (start, goal): (
        &foliated::foliation::Endpoint,
        &foliated::foliation::Endpoint,
    ),
    segments: &[foliated::planners::Segment],
    world: &mut foliated::world::World,
) -> Result<foliated::verify::Report, String> {
    use foliated::tasks::TaskSource;
    let source = TaskSource::resolve(&robot.name, task).unwrap();
    let scene = source.scene(&source.spec().unwrap()).unwrap();
    let mut verifier = foliated::verify::Verifier::new(robot, &scene).unwrap();
    let report = verifier
        .verify(
            problem,
            start,
            goal,
            segments,
            &foliated::verify::VerifyOptions::default(),
            Some(world),
        )
        .unwrap();
    match report.error() {
        Some(e) => Err(e),
        None => Ok(report),
    }
}

/// Query `trial` of `problem` planned by `planner` (the robot's shipped GMM and parameters,
/// `seed`, a 30 s query limit) and independently verified: the record, after asserting that the
/// verifier accepted it and that its worst constraint excess is within the tolerance.
pub fn verified_query(
    robot: &foliated::world::Robot,
    scene: &foliated::world::Scene,
    problem: &foliated::foliation::Problem,
    planner: foliated::planners::PlannerKind,
    (trial, seed): (usize, u64),
    world: &mut foliated::world::World,
) -> foliated::query::QueryRecord {
    use foliated::query::{run_query, Query};
    let gmm = planner
        .needs_gmm()
        .then(|| foliated::data::load_gmm(&robot.name, None).unwrap());
    let params = foliated::repmap::RepMapParams::for_robot(&robot.name);
    let opts = foliated::planners::SolveOptions {
        seed,
        query_time: Some(30.0),
        ..Default::default()
    };
    let record = run_query(
        &Query {
            robot,
            scene,
            problem,
            planner,
            gmm: gmm.as_ref(),
            params: &params,
            trial,
            opts: &opts,
        },
        world,
    )
    .unwrap();
    assert!(
        record.verified,
        "{} {planner} trial {trial}: {:?}",
        robot.name, record.failure
    );
    let report = record.report.as_ref().unwrap();
    assert!(report.valid && report.worst_constraint_excess <= report.tolerance);
    record
}

/// dF/dq of constraint `c` at `q` by central differences of step `h` (one row per row of F).
pub fn constraint_jacobian_fd(
    w: &foliated::world::World,
    c: &foliated::motion::ConstraintSpec,
    q: &[f64],
    h: f64,
) -> nalgebra::DMatrix<f64> {
    let rows = c.evaluate(w, q).unwrap().0.len();
    let mut j = nalgebra::DMatrix::zeros(rows, q.len());
    for k in 0..q.len() {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[k] += h;
        qm[k] -= h;
        let (fp, _) = c.evaluate(w, &qp).unwrap();
        let (fm, _) = c.evaluate(w, &qm).unwrap();
        for r in 0..rows {
            j[(r, k)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    j
}

/// The angle between the z axes of two poses, read from their rotation matrices
/// (atan2(|a × b|, a · b), accurate near 0).
pub fn tilt_between(reference: &Isometry3<f64>, object: &Isometry3<f64>) -> f64 {
    let a = reference
        .rotation
        .to_rotation_matrix()
        .matrix()
        .column(2)
        .into_owned();
    let b = object
        .rotation
        .to_rotation_matrix()
        .matrix()
        .column(2)
        .into_owned();
    a.cross(&b).norm().atan2(a.dot(&b))
}

/// The constraint tests' frames: an object held with an offset grasp, and a tilted, turned
/// reference.
pub fn offset_grasp_and_tilted_reference() -> (Isometry3<f64>, Isometry3<f64>) {
    let object = Isometry3::from_parts(
        Translation3::new(0.03, -0.02, -0.09),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7),
    );
    let reference = Isometry3::from_parts(
        Translation3::new(0.6, -0.3, 0.9),
        UnitQuaternion::from_euler_angles(-0.4, 0.25, 1.1),
    );
    (object, reference)
}
