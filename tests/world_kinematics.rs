//! Forward kinematics, Jacobians and IK of the shipped robot models, checked against independent
//! computations: hand-derived poses, an FK oracle over the third-party reference URDFs, and
//! central finite differences.

mod common;

use std::collections::HashMap;

use common::{pose_distance, reference_dir, OracleFk, TestRng};
use foliated::world::{IkOptions, Robot, World};
use nalgebra::{Isometry3, Vector3};

fn world(name: &str) -> (Robot, World) {
    let robot = Robot::resolve(name, None).expect("shipped robot loads");
    let world = World::new(&robot).expect("shipped robot builds");
    (robot, world)
}

#[test]
fn fetch_gripper_at_zero_matches_hand_computed_pose() {
    // All arm joints at 0, torso at 0.38: every joint origin between base_link and gripper_link is
    // a pure translation, so the gripper sits at the sum of the origins (fetch_description).
    let (_, mut w) = world("fetch");
    let q = vec![0.0; 7];
    let l = w.link_index("gripper_link").unwrap();
    let p = w.link_pose(&q, l).unwrap();
    let x = -0.086875 + 0.119525 + 0.117 + 0.219 + 0.133 + 0.197 + 0.1245 + 0.1385 + 0.16645;
    let z = 0.37743 + 0.38 + 0.34858 + 0.06;
    assert!(
        (p.translation.vector - Vector3::new(x, 0.0, z)).norm() < 1e-9,
        "{p:?}"
    );
    assert!(p.rotation.angle() < 1e-12);
}

#[test]
fn fetch_shoulder_pan_rotates_the_gripper_about_z() {
    let (_, mut w) = world("fetch");
    let l = w.link_index("gripper_link").unwrap();
    let mut q = vec![0.0; 7];
    q[0] = std::f64::consts::FRAC_PI_2 * 0.9;
    let p = w.link_pose(&q, l).unwrap();
    // The shoulder pan axis passes through x = -0.086875 + 0.119525 in base_link.
    let pivot = -0.086875 + 0.119525;
    let reach = 1.1281 - pivot;
    let expect = Vector3::new(pivot + reach * q[0].cos(), reach * q[0].sin(), 1.16601);
    assert!(
        (p.translation.vector - expect).norm() < 1e-9,
        "{:?} vs {expect:?}",
        p.translation
    );
}

fn compare_with_reference(
    name: &str,
    reference: &str,
    base: &str,
    links: &[&str],
    fixed: &[(&str, f64)],
) {
    let Some(dir) = reference_dir() else {
        eprintln!("skipping: ../shared/reference is not beside the repository");
        return;
    };
    let oracle = OracleFk::from_urdf(&std::fs::read_to_string(dir.join(reference)).unwrap());
    let (_, mut w) = world(name);
    let base_index = w.link_index(base).unwrap();
    let mut rng = TestRng(7);
    for _ in 0..50 {
        let q = rng.config(w.bounds());
        let poses = w.fk(&q).unwrap();
        let mut values: HashMap<String, f64> = w
            .joint_names()
            .iter()
            .cloned()
            .zip(q.iter().copied())
            .collect();
        for (j, v) in fixed {
            values.insert((*j).to_owned(), *v);
        }
        for link in links {
            let ours = poses[base_index].inverse() * poses[w.link_index(link).unwrap()];
            let theirs = oracle.pose(base, link, &values);
            let d = pose_distance(&ours, &theirs);
            assert!(
                d < 1e-9,
                "{name} {link}: differs from {reference} by {d:e} at {q:?}"
            );
        }
    }
}

#[test]
fn fetch_fk_matches_reference_urdf() {
    compare_with_reference(
        "fetch",
        "robots/fetch/fetch.urdf",
        "base_link",
        &[
            "shoulder_pan_link",
            "elbow_flex_link",
            "wrist_roll_link",
            "gripper_link",
            "l_gripper_finger_link",
            "r_gripper_finger_link",
        ],
        &[("torso_lift_joint", 0.38)],
    );
}

#[test]
fn ur5_fk_matches_reference_urdf() {
    compare_with_reference(
        "ur5",
        "robots/ur5/ur5_robot.urdf",
        "base_link",
        &[
            "shoulder_link",
            "upper_arm_link",
            "forearm_link",
            "wrist_1_link",
            "wrist_2_link",
            "wrist_3_link",
            "tool0",
        ],
        &[],
    );
}

/// Rotation vector taking `a` to `b` in the root frame.
fn rotation_delta(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Vector3<f64> {
    (b.rotation * a.rotation.inverse()).scaled_axis()
}

fn jacobian_matches_finite_differences(name: &str) {
    let (robot, mut w) = world(name);
    let mut rng = TestRng(11);
    let links = [
        robot.srdf.end_effector.clone(),
        w.link_names()[w.link_names().len() / 2].clone(),
    ];
    for _ in 0..20 {
        let q = rng.config(w.bounds());
        for link in &links {
            let l = w.link_index(link).unwrap();
            let j = w.jacobian(&q, l).unwrap();
            let h = 1e-6;
            for c in 0..w.dof() {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[c] += h;
                qm[c] -= h;
                let (pp, pm) = (w.link_pose(&qp, l).unwrap(), w.link_pose(&qm, l).unwrap());
                let lin = (pp.translation.vector - pm.translation.vector) / (2.0 * h);
                let ang = rotation_delta(&pm, &pp) / (2.0 * h);
                for r in 0..3 {
                    assert!(
                        (j[(r, c)] - lin[r]).abs() < 1e-6,
                        "{name} {link} J[{r},{c}] {} vs {}",
                        j[(r, c)],
                        lin[r]
                    );
                    assert!(
                        (j[(r + 3, c)] - ang[r]).abs() < 1e-6,
                        "{name} {link} J[{},{c}] {} vs {}",
                        r + 3,
                        j[(r + 3, c)],
                        ang[r]
                    );
                }
            }
        }
    }
}

#[test]
fn fetch_jacobian_matches_finite_differences() {
    jacobian_matches_finite_differences("fetch");
}

#[test]
fn ur5_jacobian_matches_finite_differences() {
    jacobian_matches_finite_differences("ur5");
}

fn ik_round_trip(name: &str) {
    let (robot, mut w) = world(name);
    let ee = w.link_index(&robot.srdf.end_effector).unwrap();
    let mut rng = TestRng(3);
    let trials = 20;
    let mut found = 0;
    for i in 0..trials {
        let q = rng.config(w.bounds());
        let target = w.link_pose(&q, ee).unwrap();
        let opts = IkOptions {
            seed: i,
            ..Default::default()
        };
        if let Some(sol) = w.ik(ee, &target, &opts).unwrap() {
            found += 1;
            let got = w.link_pose(&sol, ee).unwrap();
            assert!((got.translation.vector - target.translation.vector).norm() < 1e-5);
            assert!(rotation_delta(&got, &target).norm() < 1e-4);
            for (v, (lo, hi)) in sol.iter().zip(w.bounds()) {
                assert!(
                    *v >= lo - 1e-12 && *v <= hi + 1e-12,
                    "IK left the joint limits"
                );
            }
        }
    }
    assert!(
        found >= trials * 9 / 10,
        "{name}: IK found only {found}/{trials} reachable poses"
    );
}

#[test]
fn fetch_ik_round_trip() {
    ik_round_trip("fetch");
}

#[test]
fn ur5_ik_round_trip() {
    ik_round_trip("ur5");
}

#[test]
fn ik_is_deterministic_for_a_seed() {
    let (robot, mut w) = world("fetch");
    let ee = w.link_index(&robot.srdf.end_effector).unwrap();
    let target = w
        .link_pose(&[0.3, 0.2, 0.1, -1.0, 0.2, 0.5, 0.1], ee)
        .unwrap();
    let opts = IkOptions {
        seed: 42,
        ..Default::default()
    };
    let a = w.ik(ee, &target, &opts).unwrap();
    let b = w.ik(ee, &target, &opts).unwrap();
    assert!(a.is_some());
    assert_eq!(a, b);
}

#[test]
fn unreachable_pose_is_not_found() {
    let (robot, mut w) = world("fetch");
    let ee = w.link_index(&robot.srdf.end_effector).unwrap();
    let far = Isometry3::translation(5.0, 0.0, 1.0);
    let opts = IkOptions {
        attempts: 5,
        ..Default::default()
    };
    assert_eq!(w.ik(ee, &far, &opts).unwrap(), None);
}

#[test]
fn ur5_ik_keeps_each_full_turn_joint_nearest_the_initial_guess() {
    // The UR5's joints span ±2π, so every angle is reachable twice; IK restarts sample the whole
    // range. A solution must be the copy nearest the guess (a path to the other copy sweeps a full
    // turn), with the pose unchanged.
    let (robot, mut w) = world("ur5");
    let ee = w.link_index(&robot.srdf.end_effector).unwrap();
    let bounds = w.bounds().to_vec();
    let mut rng = TestRng(11);
    let mut checked = 0;
    for i in 0..20 {
        let target = w.link_pose(&rng.config(&bounds), ee).unwrap();
        let guess = rng.config(&bounds);
        let opts = IkOptions {
            seed: i,
            attempts: 20,
            initial: Some(guess.clone()),
            ..Default::default()
        };
        let Some(sol) = w.ik(ee, &target, &opts).unwrap() else {
            continue;
        };
        checked += 1;
        let got = w.link_pose(&sol, ee).unwrap();
        assert!((got.translation.vector - target.translation.vector).norm() < 1e-5);
        for (j, ((v, g), (lo, hi))) in sol.iter().zip(&guess).zip(&bounds).enumerate() {
            let turn = std::f64::consts::TAU;
            let nearer = (v - turn >= *lo && (v - turn - g).abs() < (v - g).abs())
                || (v + turn <= *hi && (v + turn - g).abs() < (v - g).abs());
            assert!(
                !nearer,
                "trial {i}: joint {j} at {v:.3} while {g:.3} was guessed: the other turn is nearer"
            );
        }
    }
    assert!(checked >= 10, "IK found only {checked} of 20 poses");
}

#[test]
fn a_rotation_by_pi_survives_re_orthonormalisation() {
    // A flipped grasp is a rotation by π (quaternion w = 0). Iterating from the identity (nalgebra's
    // `Rotation3::from_matrix`) stalls there; the verifier then read such grasps' intersections as
    // π off their constraint (UR5 open_door: 37 of 635).
    use foliated::motion::Frame;
    use nalgebra::{Unit, UnitQuaternion};
    for axis in [
        Vector3::new(0.2228, 0.9749, 0.0),
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, -2.0, 0.5),
    ] {
        // `None`: exactly π, w = 0 as a flipped grasp's quaternion is stored.
        for angle in [
            None,
            Some(std::f64::consts::PI),
            Some(3.1),
            Some(2.0),
            Some(0.3),
        ] {
            let r = match angle {
                None => UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                    0.0, axis.x, axis.y, axis.z,
                )),
                Some(a) => UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), a),
            };
            let p = Isometry3::from_parts(nalgebra::Translation3::new(0.1, 0.2, 0.3), r);
            let back = Frame::from_isometry(&p).to_isometry();
            assert!(
                back.rotation.angle_to(&r) < 1e-9,
                "axis {axis:?} angle {angle:?}: got {:?}",
                back.rotation
            );
            let m = r.to_rotation_matrix();
            let rows: Vec<f64> = (0..9).map(|k| m[(k / 3, k % 3)]).collect();
            let q = foliated::world::pose_from_parts([0.0; 3], &rows);
            assert!(
                q.rotation.angle_to(&r) < 1e-9,
                "pose_from_parts at {angle:?}"
            );
        }
    }
}
