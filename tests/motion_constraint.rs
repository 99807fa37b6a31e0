//! The pose constraint through the bridge (`cpp/constraint.h`): F and its analytic Jacobian against
//! central finite differences, the per-axis semantics (equality, dead band, free), projection from
//! perturbed on-manifold points, and agreement with an evaluation from FK poses alone.

mod common;
#[path = "motion_support.rs"]
mod support;

use common::TestRng as Rng;
use foliated::motion::{
    AxisKind, ConstraintSpec, Frame, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE,
};
use foliated::world::{Robot, World};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn world(name: &str) -> World {
    World::new(&Robot::resolve(name, None).unwrap()).unwrap()
}

/// A constraint with an offset object and a tilted reference; tolerances per the arguments.
fn spec(position: [Option<f64>; 3], orientation: [Option<f64>; 3]) -> ConstraintSpec {
    let (object, reference) = common::offset_grasp_and_tilted_reference();
    ConstraintSpec {
        link: "gripper_link".into(),
        object_in_link: Frame::from_isometry(&object),
        reference: Frame::from_isometry(&reference),
        position_tolerance: Some(position),
        orientation_tolerance: Some(orientation),
        tilt_tolerance: None,
        yaw_tolerance: None,
    }
}

#[test]
fn jacobian_matches_central_differences_on_both_robots() {
    // All six rows as equalities: F = e everywhere, so F is smooth and J must equal dF/dq.
    for (name, rows) in [
        ("fetch", [true; 6]),
        ("ur5", [true, true, true, true, false, true]),
    ] {
        let mut w = world(name);
        let orient = |on: bool| if on { Some(0.0) } else { None };
        let c = spec(
            [Some(0.0); 3],
            [orient(rows[3]), orient(rows[4]), orient(rows[5])],
        );
        let mut rng = Rng(11);
        let mut worst: f64 = 0.0;
        for _ in 0..40 {
            let q = rng.config(w.bounds());
            let e = c.errors(&c.object_pose(&mut w, &q).unwrap());
            if e[3..].iter().map(|v| v * v).sum::<f64>().sqrt() > 2.8 {
                continue; // near a rotation of pi the rotation vector is not differentiable
            }
            let (_, j) = c.evaluate(&w, &q).unwrap();
            let fd = common::constraint_jacobian_fd(&w, &c, &q, 1e-6);
            worst = worst.max((j - fd).amax());
        }
        assert!(worst < 1e-6, "{name}: |J - J_fd| = {worst}");
    }
}

#[test]
fn dead_band_rows_keep_the_unbanded_jacobian_and_are_zero_inside() {
    let w = world("fetch");
    let banded = spec([Some(0.05), None, Some(0.0)], [Some(0.2), Some(0.2), None]);
    assert_eq!(banded.rows(), 4);
    let mut unbanded = banded.clone();
    unbanded.position_tolerance = Some([Some(0.0), None, Some(0.0)]);
    unbanded.orientation_tolerance = Some([Some(0.0), Some(0.0), None]);
    let mut rng = Rng(5);
    let (mut inside, mut outside) = (0, 0);
    for _ in 0..200 {
        let q = rng.config(w.bounds());
        let (f, j) = banded.evaluate(&w, &q).unwrap();
        let (e, je) = unbanded.evaluate(&w, &q).unwrap();
        // Same Jacobian rows inside and outside the band (the atlas needs full rank everywhere).
        assert!((&j - &je).amax() < 1e-12);
        for (r, t) in [(0, 0.05), (2, 0.2), (3, 0.2)] {
            if e[r].abs() <= t {
                inside += 1;
                assert_eq!(f[r], 0.0, "row {r} inside its band");
            } else {
                outside += 1;
                assert!(
                    (f[r] - (e[r] - t * e[r].signum())).abs() < 1e-12,
                    "row {r} outside its band"
                );
            }
        }
        assert!(
            (f[1] - e[1]).abs() < 1e-12,
            "the equality row is the error itself"
        );
        // Outside every band, F is smooth: J = dF/dq.
        if [(0, 0.05), (2, 0.2), (3, 0.2)]
            .iter()
            .all(|&(r, t)| e[r].abs() > t + 1e-3)
        {
            let fd = common::constraint_jacobian_fd(&w, &banded, &q, 1e-7);
            assert!((&j - fd).amax() < 1e-5);
        }
    }
    assert!(
        inside > 10 && outside > 10,
        "inside {inside}, outside {outside}"
    );
}

#[test]
fn rows_follow_the_tolerance_rules() {
    let rows = |p: [Option<f64>; 3], o: [Option<f64>; 3]| spec(p, o).rows();
    assert_eq!(rows([None; 3], [None; 3]), 0);
    assert_eq!(rows([Some(0.00099), Some(0.001), Some(9.99)], [None; 3]), 3);
    assert_eq!(
        rows(
            [Some(10.0), Some(f64::INFINITY), None],
            [Some(std::f64::consts::PI), Some(3.1), None]
        ),
        1
    );
    let c = spec(
        [Some(0.00099), Some(0.001), Some(10.0)],
        [Some(0.0), Some(0.5), Some(4.0)],
    );
    let axes = c.axes();
    assert_eq!(axes[0], AxisKind::Equality);
    assert_eq!(axes[1], AxisKind::Band(0.001));
    assert_eq!(axes[2], AxisKind::Free);
    assert_eq!(axes[3], AxisKind::Equality);
    assert_eq!(axes[4], AxisKind::Band(0.5));
    assert_eq!(axes[5], AxisKind::Free);
    // The C++ constraint has the same rows (the bridge returns one value per row).
    let w = world("fetch");
    let (f, j) = c.evaluate(&w, &[0.1; 7]).unwrap();
    assert_eq!(c.rows(), 4);
    assert_eq!((f.len(), j.nrows(), j.ncols()), (4, 4, 7));
}

#[test]
fn free_axes_are_free() {
    let mut w = world("fetch");
    let q = [0.3, 0.2, -0.4, 1.2, 0.5, -0.8, 0.9];
    let base = spec(
        [None, None, Some(0.0)],
        [Some(0.01), Some(0.01), Some(0.01)],
    );
    let object = base.object_pose(&mut w, &q).unwrap();
    // Reference = the object's pose: on the manifold.
    let at = |shift: Vector3<f64>, rot: UnitQuaternion<f64>| {
        let mut c = base.clone();
        let r = Isometry3::from_parts(
            Translation3::from(object.translation.vector),
            object.rotation * rot,
        );
        let r = Isometry3::from_parts(
            Translation3::from(r.translation.vector + r.rotation * shift),
            r.rotation,
        );
        c.reference = Frame::from_isometry(&r);
        c
    };
    let f = |c: &ConstraintSpec| c.evaluate(&w, &q).unwrap().0;
    let id = UnitQuaternion::identity();
    assert!(f(&at(Vector3::zeros(), id)).iter().all(|v| v.abs() < 1e-9));
    // Moving the reference along the free x and y axes changes nothing.
    assert!(f(&at(Vector3::new(0.4, -0.7, 0.0), id))
        .iter()
        .all(|v| v.abs() < 1e-9));
    // Along z (an equality row) it does, by the shift.
    let fz = f(&at(Vector3::new(0.0, 0.0, 0.02), id));
    assert!((fz[0] + 0.02).abs() < 1e-9, "{fz:?}");
    // A rotation inside the 0.01 band is free, one beyond it costs the excess.
    assert!(f(&at(
        Vector3::zeros(),
        UnitQuaternion::from_euler_angles(0.008, 0.0, 0.0)
    ))
    .iter()
    .all(|v| v.abs() < 1e-9));
    let fr = f(&at(
        Vector3::zeros(),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.05),
    ));
    assert!(
        (fr[3].abs() - 0.04).abs() < 1e-6 && fr[1].abs() < 1e-9,
        "{fr:?}"
    );
    // Large position tolerances (>= 10 m) are free too.
    let mut wide = at(Vector3::new(3.0, 0.0, 0.0), id);
    wide.position_tolerance = Some([Some(10.0), None, Some(0.0)]);
    assert_eq!(wide.rows(), 4);
    assert!(f(&wide).iter().all(|v| v.abs() < 1e-9));
    // Moving the robot so that only free axes change keeps F = 0: IK for the object shifted along x.
    let link = w.link_index("gripper_link").unwrap();
    let shifted = object * Isometry3::translation(0.05, -0.03, 0.0); // along the reference's x and y
    let target = shifted * base.object_in_link.to_isometry().inverse();
    let opts = foliated::world::IkOptions {
        initial: Some(q.to_vec()),
        ..Default::default()
    };
    let q2 = w.ik(link, &target, &opts).unwrap().expect("IK near q");
    let on = at(Vector3::zeros(), id);
    let f2 = on.evaluate(&w, &q2).unwrap().0;
    assert!(f2.iter().all(|v| v.abs() < 1e-5), "{f2:?}");
}

#[test]
fn rust_row_values_agree_with_the_shim() {
    // The Rust re-evaluation (from FK poses) and the C++ constraint compute the same F.
    let mut w = world("ur5");
    let c = spec(
        [Some(0.0005), Some(0.02), None],
        [Some(0.05), None, Some(0.0)],
    );
    let mut rng = Rng(21);
    for _ in 0..50 {
        let q = rng.config(w.bounds());
        let (f, _) = c.evaluate(&w, &q).unwrap();
        let pose = c.object_pose(&mut w, &q).unwrap();
        let r = c.row_values(&pose);
        assert_eq!(f.len(), r.len());
        for (a, b) in f.iter().zip(&r) {
            assert!((a - b).abs() < 1e-9, "{f:?} vs {r:?}");
        }
    }
}

#[test]
fn projection_lands_within_tolerance_from_perturbed_manifold_points() {
    let mut w = world("fetch");
    let c = support::slide_constraint();
    let mut rng = Rng(3);
    let (mut tried, mut converged) = (0, 0);
    while tried < 100 {
        // An on-manifold point: project a random configuration; keep those inside the joint limits.
        let mut q = rng.config(w.bounds());
        if !c
            .project(&w, &mut q, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
            .unwrap()
            || q.iter()
                .zip(w.bounds())
                .any(|(v, (lo, hi))| v < lo || v > hi)
        {
            continue;
        }
        assert!(c.violation(&mut w, &q).unwrap() <= DEFAULT_TOLERANCE);
        // Perturb by up to 0.1 rad per joint and project back.
        let mut p: Vec<f64> = q.iter().map(|v| v + rng.uniform(-0.1, 0.1)).collect();
        assert!(
            c.violation(&mut w, &p).unwrap() > DEFAULT_TOLERANCE,
            "the perturbation leaves the manifold"
        );
        tried += 1;
        if c.project(&w, &mut p, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
            .unwrap()
        {
            converged += 1;
            // Independent check from FK: |F| and every tolerance.
            assert!(c.violation(&mut w, &p).unwrap() <= DEFAULT_TOLERANCE);
            assert!(support::excess(&mut w, &c, &p) <= DEFAULT_TOLERANCE);
            // It stays near where it started.
            let d = p
                .iter()
                .zip(&q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(d < 0.5, "projected {d} rad away");
        }
    }
    assert!(converged >= 98, "{converged}/{tried} projections converged");
}

/// A 4-joint robot whose first three joints turn the tip about x, y and z at the origin.
const XYZ_URDF: &str = r#"<robot name="xyz">
  <link name="base"/><link name="lx"/><link name="ly"/><link name="lz"/><link name="tip"/>
  <joint name="jx" type="revolute"><parent link="base"/><child link="lx"/><axis xyz="1 0 0"/><limit lower="-4" upper="4" effort="1" velocity="1"/></joint>
  <joint name="jy" type="revolute"><parent link="lx"/><child link="ly"/><axis xyz="0 1 0"/><limit lower="-4" upper="4" effort="1" velocity="1"/></joint>
  <joint name="jz" type="revolute"><parent link="ly"/><child link="lz"/><axis xyz="0 0 1"/><limit lower="-4" upper="4" effort="1" velocity="1"/></joint>
  <joint name="jw" type="revolute"><parent link="lz"/><child link="tip"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-4" upper="4" effort="1" velocity="1"/></joint>
</robot>"#;

const XYZ_SRDF: &str = r#"<robot name="xyz">
  <group name="arm"><chain base_link="base" tip_link="tip"/></group>
  <end_effector name="tip" parent_link="lz" group="arm"/>
</robot>"#;

#[test]
fn the_constraint_and_the_verifier_read_rotations_near_pi_alike() {
    use std::f64::consts::PI;
    let robot =
        Robot::from_text("", "xyz.urdf", XYZ_URDF, "xyz.srdf", XYZ_SRDF, ".".into()).unwrap();
    let mut w = World::new(&robot).unwrap();
    for reference_roll in [0.0, PI] {
        // Orientation as equality rows (F = e, the rotation vector itself), position free.
        let reference = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_euler_angles(reference_roll, 0.0, 0.0),
        );
        let c = ConstraintSpec {
            link: "lz".into(),
            object_in_link: Frame::from_isometry(&Isometry3::identity()),
            reference: Frame::from_isometry(&reference),
            position_tolerance: Some([None; 3]),
            orientation_tolerance: Some([Some(0.0); 3]),
            tilt_tolerance: None,
            yaw_tolerance: None,
        };
        for axis in 0..3 {
            for angle in [PI - 1e-6, PI, PI + 1e-6] {
                let mut q = vec![0.0; 4];
                q[axis] = angle;
                let (f, _) = c.evaluate(&w, &q).unwrap();
                let pose = c.object_pose(&mut w, &q).unwrap();
                let r = c.row_values(&pose);
                let tol = foliated::foliation::PoseTolerance {
                    reference,
                    position: [None; 3],
                    orientation: [Some(0.0); 3],
                    cone: None,
                };
                let case = format!("reference roll {reference_roll}, axis {axis}, angle {angle}");
                assert_eq!(f.len(), 3, "{case}");
                for i in 0..3 {
                    assert!(
                        (f[i] - r[i]).abs() < 1e-9,
                        "{case}: C++ {f:?} vs Rust {r:?}"
                    );
                }
                // The excess the verifier and the generator read is |F| of the same rows.
                let v = tol.excess(&pose);
                let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
                assert!((v - norm).abs() < 1e-9, "{case}: excess {v} vs {r:?}");
                if reference_roll == 0.0 {
                    // The expected vector: angle about +axis below π, about −axis (by 2π − angle)
                    // above, and +π at π (the tie rule: the largest component positive).
                    let mut want = [0.0; 3];
                    want[axis] = if angle > PI { angle - 2.0 * PI } else { angle };
                    for i in 0..3 {
                        assert!(
                            (r[i] - want[i]).abs() < 1e-9,
                            "{case}: {r:?}, expected {want:?}"
                        );
                    }
                }
            }
        }
    }
}
