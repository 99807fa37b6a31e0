//! Cone constraints (issue 16): `tilt_tolerance` bounds the angle between the held object's z
//! axis and the reference's, exactly and at every yaw, with one row; `yaw_tolerance` bounds the
//! twist about it. Checked against an independent reading of the tilt (the angle between the two
//! z axes from the rotation matrices), through the C++ rows (Jacobian against central
//! differences, F against the Rust model), the projection and both constrained state spaces.

mod common;

use std::f64::consts::{PI, TAU};

use common::TestRng as Rng;
use foliated::foliation::{Cone, PoseTolerance};
use foliated::motion::{
    plan_in_manifold, AxisKind, ConstraintSpec, Frame, MotionRequest, Outcome, SpaceKind,
    DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE,
};
use foliated::world::{Robot, Validity, World};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn world(name: &str) -> World {
    World::new(&Robot::resolve(name, None).unwrap()).unwrap()
}

/// A cone about a tilted, turned reference, held with an offset grasp.
fn cone_spec(tilt: f64, yaw: Option<f64>, position: [Option<f64>; 3]) -> ConstraintSpec {
    let (object, reference) = common::offset_grasp_and_tilted_reference();
    ConstraintSpec {
        link: "gripper_link".into(),
        object_in_link: Frame::from_isometry(&object),
        reference: Frame::from_isometry(&reference),
        position_tolerance: Some(position),
        orientation_tolerance: None,
        tilt_tolerance: Some(tilt),
        yaw_tolerance: yaw,
    }
}

#[test]
fn the_cone_bounds_the_tilt_exactly_at_every_yaw() {
    let t = 0.05;
    for k_ref in 0..4 {
        let reference = Isometry3::from_parts(
            Translation3::new(0.5, 0.1, 0.8),
            UnitQuaternion::from_euler_angles(0.0, 0.0, k_ref as f64 * 1.3),
        );
        let cone = PoseTolerance {
            reference,
            position: [None; 3],
            orientation: [None; 3],
            cone: Some(Cone { tilt: t, yaw: None }),
        };
        let per_axis = PoseTolerance {
            cone: None,
            orientation: [Some(t), Some(t), None],
            ..cone.clone()
        };
        assert_eq!(cone.rows(7).rows.len(), 1, "one row");
        let mut per_axis_beyond = 0.0f64;
        for i in 0..24 {
            let yaw = i as f64 * TAU / 24.0;
            for j in 0..24 {
                let direction = j as f64 * TAU / 24.0;
                for scale in [0.0, 0.5, 0.999, 1.001, 1.3, 2.0] {
                    let theta = scale * t;
                    // Tilt by theta towards `direction`, then turn by `yaw` about the object's z.
                    let axis = nalgebra::Unit::new_normalize(Vector3::new(
                        -direction.sin(),
                        direction.cos(),
                        0.0,
                    ));
                    let rot = reference.rotation
                        * UnitQuaternion::from_axis_angle(&axis, theta)
                        * UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
                    let object = Isometry3::from_parts(Translation3::new(0.9, -0.4, 1.2), rot);
                    let tilt = common::tilt_between(&reference, &object);
                    assert!(
                        (tilt - theta).abs() < 1e-9,
                        "the premise: {tilt} vs {theta}"
                    );
                    let excess = cone.excess(&object);
                    if theta <= t {
                        assert!(excess == 0.0, "tilt {theta} within {t}: excess {excess}");
                    } else {
                        assert!(
                            (excess - (theta - t)).abs() < 1e-9,
                            "tilt {theta}, yaw {yaw}, direction {direction}: excess {excess}"
                        );
                    }
                    if per_axis.excess(&object) == 0.0 {
                        per_axis_beyond = per_axis_beyond.max(tilt);
                    }
                }
            }
        }
        // The per-axis bounds the cone replaces let a diagonal tilt through (issue 16: up to
        // sqrt(2) times the bound).
        assert!(per_axis_beyond > 1.25 * t, "{per_axis_beyond}");
    }
}

#[test]
fn the_yaw_tolerance_bounds_the_twist_about_the_axis() {
    let reference = Isometry3::translation(0.5, 0.0, 0.8);
    let tol = PoseTolerance {
        reference,
        position: [None; 3],
        orientation: [None; 3],
        cone: Some(Cone {
            tilt: 0.1,
            yaw: Some(0.3),
        }),
    };
    assert_eq!(tol.axes()[6], AxisKind::Band(0.1));
    assert_eq!(tol.axes()[7], AxisKind::Band(0.3));
    for (tilt, yaw, inside) in [
        (0.05, 0.2, true),
        (0.05, -0.29, true),
        (0.05, 0.31, false),
        (0.09, -2.0, false),
        (0.12, 0.0, false),
    ] {
        let rot = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt)
            * UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        let object = Isometry3::from_parts(Translation3::new(0.5, 0.0, 0.8), rot);
        let [t, y] = tol.cone_errors(&object);
        assert!(
            (t - tilt).abs() < 1e-12 && (y - yaw).abs() < 1e-12,
            "{t} {y}"
        );
        assert_eq!(tol.excess(&object) == 0.0, inside, "tilt {tilt} yaw {yaw}");
    }
}

#[test]
fn the_spec_json_takes_the_cone_and_refuses_mixed_or_bad_ones() {
    let base = r#"{"link": "gripper_link",
        "object_in_link": {"translation": [0,0,0], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
        "reference": {"translation": [0.6,0,0.8], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
        "position_tolerance": [null, null, 0.0005]"#;
    let c =
        ConstraintSpec::from_json("c.json", &format!("{base}, \"tilt_tolerance\": 0.1}}")).unwrap();
    c.validate_fields().unwrap();
    assert_eq!(
        c.tolerance().cone,
        Some(Cone {
            tilt: 0.1,
            yaw: None
        })
    );
    assert_eq!(c.codimension(7), 2);
    // Written back with the same field; a spec without a cone is written without it.
    let text = serde_json::to_string(&c).unwrap();
    assert!(text.contains("\"tilt_tolerance\":0.1") && !text.contains("yaw_tolerance"));
    let plain = ConstraintSpec::from_json("p.json", &format!("{base}}}")).unwrap();
    assert!(!serde_json::to_string(&plain).unwrap().contains("tilt"));
    for (extra, field) in [
        (
            r#", "tilt_tolerance": 0.1, "orientation_tolerance": [0.1, null, null]}"#,
            "orientation_tolerance[0]",
        ),
        (r#", "yaw_tolerance": 0.1}"#, "yaw_tolerance"),
        (r#", "tilt_tolerance": -0.1}"#, "tilt_tolerance"),
        (
            r#", "tilt_tolerance": 0.1, "yaw_tolerance": -1}"#,
            "yaw_tolerance",
        ),
    ] {
        let c = ConstraintSpec::from_json("bad.json", &format!("{base}{extra}")).unwrap();
        let e = c.validate_fields().unwrap_err();
        assert_eq!(e.field, field, "{extra}: {e}");
    }
}

#[test]
fn cone_rows_have_the_analytic_jacobian_and_the_rust_values() {
    // Tilt and yaw as equality rows (F = theta, F = psi): smooth away from theta = 0, theta = pi
    // and psi = +-pi, so J must equal dF/dq there.
    for name in ["fetch", "ur5"] {
        let mut w = world(name);
        let c = cone_spec(0.0, Some(0.0), [Some(0.0), None, None]);
        assert_eq!(c.codimension(w.dof()), 3);
        let mut rng = Rng(17);
        let (mut worst, mut tried) = (0.0f64, 0);
        for _ in 0..60 {
            let q = rng.config(w.bounds());
            let pose = c.object_pose(&mut w, &q).unwrap();
            let [tilt, yaw] = c.tolerance().cone_errors(&pose);
            let reference = c.reference.to_isometry();
            assert!((tilt - common::tilt_between(&reference, &pose)).abs() < 1e-9);
            // F from C++ equals the Rust model's rows.
            let (f, j) = c.evaluate(&w, &q).unwrap();
            let r = c.row_values(&pose);
            for (a, b) in f.iter().zip(&r) {
                assert!((a - b).abs() < 1e-9, "{name}: {f:?} vs {r:?}");
            }
            if !(0.05..3.0).contains(&tilt) || yaw.abs() > 3.0 {
                continue;
            }
            tried += 1;
            let fd = common::constraint_jacobian_fd(&w, &c, &q, 1e-6);
            worst = worst.max((j - fd).amax());
        }
        assert!(tried > 20, "{name}: {tried} configurations tried");
        assert!(worst < 1e-5, "{name}: |J - J_fd| = {worst}");
    }
}

#[test]
fn projection_lands_inside_the_cone() {
    for name in ["fetch", "ur5"] {
        let mut w = world(name);
        let t = 0.1;
        let c = cone_spec(t, None, [None, None, Some(0.0)]);
        let reference = c.reference.to_isometry();
        let mut rng = Rng(23);
        let mut converged = 0;
        for _ in 0..100 {
            let mut q = rng.config(w.bounds());
            if !c
                .project(&w, &mut q, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
                .unwrap()
            {
                continue;
            }
            converged += 1;
            let tilt = common::tilt_between(&reference, &c.object_pose(&mut w, &q).unwrap());
            assert!(tilt <= t + DEFAULT_TOLERANCE, "{name}: tilt {tilt} > {t}");
        }
        assert!(converged > 50, "{name}: {converged} of 100 converged");
    }
}

/// Largest tilt over every waypoint of `path` and `sub` states inside each chord.
fn worst_tilt(w: &mut World, c: &ConstraintSpec, path: &[Vec<f64>], sub: usize) -> f64 {
    let reference = c.reference.to_isometry();
    let mut worst = 0.0f64;
    for seg in path.windows(2) {
        for k in 0..=sub {
            let s = k as f64 / (sub + 1) as f64;
            let q: Vec<f64> = seg[0]
                .iter()
                .zip(&seg[1])
                .map(|(a, b)| a + s * (b - a))
                .collect();
            worst = worst.max(common::tilt_between(
                &reference,
                &c.object_pose(w, &q).unwrap(),
            ));
        }
    }
    let last = path.last().unwrap();
    worst.max(common::tilt_between(
        &reference,
        &c.object_pose(w, last).unwrap(),
    ))
}

#[test]
fn both_constrained_spaces_plan_inside_the_cone() {
    // The object upright under the gripper at the start (tilt 0, where every horizontal axis is
    // the tilt axis), a goal elsewhere in the cone; every waypoint and chord within the bound.
    let mut w = world("fetch");
    let t = 0.1;
    let mut c = cone_spec(t, None, [None, None, None]);
    let mut rng = Rng(31);
    let mut ends = Vec::new();
    while ends.len() < 2 {
        let mut q = rng.config(w.bounds());
        if c.project(&w, &mut q, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
            .unwrap()
            && w.check(&q).unwrap() == Validity::Valid
        {
            ends.push(q);
        }
    }
    // Make the start exactly upright: the reference is the object's pose there.
    let upright = c.object_pose(&mut w, &ends[0]).unwrap();
    c.reference = Frame::from_isometry(&upright);
    let mut goal = ends[1].clone();
    assert!(c
        .project(&w, &mut goal, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
        .unwrap());
    for space in [SpaceKind::Projected, SpaceKind::Atlas] {
        let mut req = MotionRequest::new(Some(c.clone()), ends[0].clone(), goal.clone());
        req.space = space;
        req.time_limit = 10.0;
        req.seed = 3;
        let r = plan_in_manifold(&mut w, &req).unwrap();
        assert_eq!(r.outcome, Outcome::Solved, "{space:?}");
        let tilt = worst_tilt(&mut w, &c, &r.path, 20);
        assert!(tilt <= t + 1e-3, "{space:?}: tilt {tilt} beyond {t}");
        eprintln!(
            "{space:?}: {} waypoints, worst tilt {tilt:.4}",
            r.path.len()
        );
    }
}

#[test]
fn tilt_zero_is_an_equality_row_and_pi_frees_it() {
    let c = cone_spec(0.0, None, [None; 3]);
    assert_eq!(c.axes()[6], AxisKind::Equality);
    let free = cone_spec(PI, None, [None; 3]);
    assert_eq!(free.axes()[6], AxisKind::Free);
    assert_eq!(free.rows(), 0);
}
