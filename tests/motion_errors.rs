//! Bad motion requests give typed errors with clear messages, never a crash.

#[path = "motion_support.rs"]
mod support;

use foliated::motion::{
    plan_in_manifold, ConstraintSpec, Frame, GaussianComponent, Guidance, MotionError,
    MotionRequest, SpaceKind, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE,
};
use foliated::world::{Robot, Validity, World};
use support::{slide, Slide};

fn plan(s: &mut Slide, req: &MotionRequest) -> Result<foliated::motion::MotionResult, MotionError> {
    plan_in_manifold(&mut s.world, req)
}

fn base(s: &Slide) -> MotionRequest {
    let mut r = MotionRequest::new(Some(s.spec.clone()), s.start.clone(), s.goal.clone());
    r.time_limit = 2.0;
    r
}

#[test]
fn wrong_joint_counts_are_refused() {
    let mut s = slide("fetch");
    let mut req = base(&s);
    req.start.pop();
    let e = plan(&mut s, &req).unwrap_err();
    assert!(
        matches!(
            e,
            MotionError::Dof {
                got: 6,
                expected: 7,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "start has 6 values, expected 7");
    let mut req = base(&s);
    req.goals.push(vec![0.0; 8]);
    let e = plan(&mut s, &req).unwrap_err();
    assert_eq!(e.to_string(), "goal 1 has 8 values, expected 7");
    let mut req = base(&s);
    req.goals.clear();
    assert!(matches!(plan(&mut s, &req), Err(MotionError::NoGoal)));
    let mut req = base(&s);
    req.start[2] = f64::NAN;
    assert!(matches!(
        plan(&mut s, &req),
        Err(MotionError::NotFinite { .. })
    ));
}

#[test]
fn a_start_in_collision_is_refused_with_the_colliding_pair() {
    let mut s = slide("fetch");
    let mut req = base(&s);
    // Lift the shoulder down into the table; the premise is checked here.
    req.start[1] += 0.35;
    assert_eq!(s.world.check(&req.start).unwrap(), Validity::EnvCollision);
    req.constraint = None; // the collision is reported whatever the manifold
    let e = plan(&mut s, &req).unwrap_err();
    match &e {
        MotionError::StartInvalid { status, message } => {
            assert_eq!(*status, Validity::EnvCollision);
            assert!(
                message.contains("env_collision") && message.contains("table"),
                "{message}"
            );
        }
        other => panic!("expected StartInvalid, got {other:?}"),
    }
}

#[test]
fn a_goal_off_the_manifold_is_refused() {
    let mut s = slide("fetch");
    // The same grasp with the cup lifted 3 cm: collision-free, but z is fixed on the manifold.
    let lifted =
        support::grasp_configuration(&mut s.world, [0.68, -0.25, 0.81], Some(s.goal.clone()));
    let mut req = base(&s);
    req.goals = vec![s.goal.clone(), lifted];
    let e = plan(&mut s, &req).unwrap_err();
    match e {
        MotionError::GoalOffManifold {
            index,
            violation,
            tolerance,
        } => {
            assert_eq!(index, 1);
            assert!((violation - 0.03).abs() < 1e-3, "{violation}");
            assert_eq!(tolerance, DEFAULT_TOLERANCE);
        }
        other => panic!("expected GoalOffManifold, got {other:?}"),
    }
    // And the start.
    let mut req = base(&s);
    std::mem::swap(&mut req.start, &mut req.goals[0]);
    let mut lower = s.spec.clone();
    lower.reference.translation[2] -= 0.01;
    req.constraint = Some(lower);
    let e = plan(&mut s, &req).unwrap_err();
    assert!(matches!(e, MotionError::StartOffManifold { .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("the start is off the manifold: |F| = 1.000e-2"),
        "{e}"
    );
}

#[test]
fn malformed_constraints_and_guidance_name_the_field() {
    let mut s = slide("fetch");
    let mut req = base(&s);
    let mut c = s.spec.clone();
    c.link = "no_such_link".into();
    req.constraint = Some(c);
    let e = plan(&mut s, &req).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("constraint `link`: unknown link `no_such_link`"),
        "{e}"
    );

    let mut c = s.spec.clone();
    c.reference.rotation[0][0] = 2.0;
    req.constraint = Some(c);
    let e = plan(&mut s, &req).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("constraint `reference`: `rotation` is not a rotation matrix"),
        "{e}"
    );

    let mut c = s.spec.clone();
    c.orientation_tolerance = Some([Some(-0.1), None, None]);
    req.constraint = Some(c);
    let e = plan(&mut s, &req).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("constraint `orientation_tolerance[0]`"),
        "{e}"
    );

    let mut req = base(&s);
    req.guidance = Guidance::gaussians(vec![GaussianComponent::isotropic(vec![0.0; 6], 0.1)], 0.5);
    let e = plan(&mut s, &req).unwrap_err();
    assert_eq!(
        e.to_string(),
        "guidance `components[0].mean`: has 6 values, expected 7"
    );
    req.guidance = Guidance {
        sample_ratio: 1.5,
        ..Guidance::default()
    };
    assert!(matches!(
        plan(&mut s, &req),
        Err(MotionError::Guidance { .. })
    ));

    let mut req = base(&s);
    req.time_limit = 0.0;
    assert!(matches!(
        plan(&mut s, &req),
        Err(MotionError::Options { .. })
    ));

    let e = ConstraintSpec::from_json("slide.json", r#"{"link": "gripper_link", "reference": 3}"#)
        .unwrap_err();
    assert!(e.to_string().starts_with("constraint `slide.json`:"), "{e}");
}

#[test]
fn an_over_constrained_manifold_is_refused() {
    // UR5: six joints, six constrained rows.
    let mut s = slide("ur5");
    let mut c = s.spec.clone();
    c.position_tolerance = Some([Some(0.0); 3]);
    c.orientation_tolerance = Some([Some(0.0); 3]);
    let mut req = base(&s);
    req.constraint = Some(c);
    let e = plan(&mut s, &req).unwrap_err();
    assert!(
        matches!(e, MotionError::OverConstrained { rows: 6, dof: 6 }),
        "{e:?}"
    );
}

#[test]
fn six_rows_with_a_band_on_six_joints_leave_the_band_as_an_inequality() {
    // Turning a lid with UR5: five tight rows and a wide yaw band. The band is no row of F, so the
    // manifold has one dimension; with the yaw also tight there is nothing left to move.
    let s = slide("ur5");
    let mut c = s.spec.clone();
    c.position_tolerance = Some([Some(0.0008); 3]);
    c.orientation_tolerance = Some([Some(0.01), Some(0.01), Some(1.6)]);
    assert_eq!(c.rows(), 6);
    assert_eq!(c.codimension(6), 5);
    assert_eq!(c.codimension(7), 6);
    c.orientation_tolerance = Some([Some(0.0); 3]);
    c.position_tolerance = Some([Some(0.0); 3]);
    assert_eq!(c.codimension(6), 6);
}

#[test]
fn a_degenerate_chart_at_the_start_is_refused_by_the_atlas() {
    // Fetch with the arm stretched straight out (all zeros): no joint moves the gripper along the
    // arm, so a constraint on that axis alone has a zero Jacobian row there.
    let robot = Robot::resolve("fetch", None).unwrap();
    let mut w = World::new(&robot).unwrap();
    let start = vec![0.0; 7];
    assert_eq!(w.check(&start).unwrap(), Validity::Valid);
    let link = w.link_index("gripper_link").unwrap();
    let pose = w.link_pose(&start, link).unwrap();
    let c = ConstraintSpec {
        link: "gripper_link".into(),
        object_in_link: Frame::identity(),
        reference: Frame::from_isometry(&pose),
        position_tolerance: Some([Some(0.0), None, None]),
        orientation_tolerance: None,
        tilt_tolerance: None,
        yaw_tolerance: None,
    };
    let (_, j) = c.evaluate(&w, &start).unwrap();
    assert!(j.amax() < 1e-12, "the premise: a zero row at the start");
    let mut goal = vec![0.4, 0.3, 0.0, -0.6, 0.0, 0.3, 0.0];
    assert!(c
        .project(&w, &mut goal, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS)
        .unwrap());
    assert_eq!(w.check(&goal).unwrap(), Validity::Valid);
    let mut req = MotionRequest::new(Some(c), start, goal);
    req.space = SpaceKind::Atlas;
    let e = plan_in_manifold(&mut w, &req).unwrap_err();
    match &e {
        MotionError::DegenerateChart(m) => assert!(m.contains("at the start"), "{m}"),
        other => panic!("expected DegenerateChart, got {other:?}"),
    }
}
