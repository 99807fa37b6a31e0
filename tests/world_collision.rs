//! Validity verdicts on hand-built configurations that surely collide or surely do not.

use std::path::PathBuf;

use foliated::world::{Robot, Scene, Validity, World};
use nalgebra::Isometry3;

const SCENES: [&str; 7] = [
    "slide_cup",
    "pour_water",
    "rearrange_shelf",
    "open_bottle",
    "open_door",
    "open_drawer",
    "navigate_maze",
];
const FETCH_TUCKED: [f64; 7] = [1.32, 1.4, -0.2, 1.72, 0.0, 1.66, 0.0];
const FETCH_THROUGH_TABLE: [f64; 7] = [0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
const FETCH_FOLDED_INTO_TORSO: [f64; 7] = [0.0, -1.2, 0.0, -2.2, 0.0, 0.0, 0.0];

fn world(name: &str, scene: Option<&str>) -> (Robot, World) {
    let robot = Robot::resolve(name, None).unwrap();
    let mut w = World::new(&robot).unwrap();
    if let Some(s) = scene {
        w.set_scene(&Scene::resolve(s).unwrap()).unwrap();
    }
    (robot, w)
}

fn has_pair(pairs: &[(String, String)], a: &str, b: &str) -> bool {
    pairs
        .iter()
        .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
}

#[test]
fn tucked_fetch_in_an_empty_world_is_valid() {
    let (_, mut w) = world("fetch", None);
    assert_eq!(w.check(&FETCH_TUCKED).unwrap(), Validity::Valid);
    assert!(w.check_report(&FETCH_TUCKED).unwrap().pairs.is_empty());
}

#[test]
fn initial_configuration_is_valid_in_every_scene() {
    for robot in ["fetch", "ur5"] {
        for scene in SCENES {
            let (r, mut w) = world(robot, Some(scene));
            let report = w.check_report(&r.srdf.initial).unwrap();
            assert_eq!(
                report.status,
                Validity::Valid,
                "{robot} in {scene}: {:?}",
                report.pairs
            );
        }
    }
}

#[test]
fn fetch_arm_through_the_table_collides_with_the_table() {
    let (_, mut w) = world("fetch", Some("slide_cup"));
    let report = w.check_report(&FETCH_THROUGH_TABLE).unwrap();
    assert_eq!(report.status, Validity::EnvCollision);
    assert!(
        has_pair(&report.pairs, "gripper_link", "table"),
        "{:?}",
        report.pairs
    );
    // Without the table the same configuration is free.
    let (_, mut empty) = world("fetch", None);
    assert_eq!(empty.check(&FETCH_THROUGH_TABLE).unwrap(), Validity::Valid);
}

#[test]
fn fetch_arm_folded_into_the_torso_self_collides() {
    let (_, mut w) = world("fetch", None);
    let report = w.check_report(&FETCH_FOLDED_INTO_TORSO).unwrap();
    assert_eq!(report.status, Validity::SelfCollision);
    assert!(
        has_pair(&report.pairs, "torso_lift_link", "gripper_link"),
        "{:?}",
        report.pairs
    );
    assert_eq!(
        w.check(&FETCH_FOLDED_INTO_TORSO).unwrap(),
        Validity::SelfCollision
    );
}

#[test]
fn joint_outside_its_limit_is_reported_first() {
    let (_, mut w) = world("fetch", Some("slide_cup"));
    let mut q = FETCH_THROUGH_TABLE;
    q[1] = 1.6; // shoulder_lift_joint upper limit is 1.518
    let report = w.check_report(&q).unwrap();
    assert_eq!(report.status, Validity::JointLimits);
    assert_eq!(
        report.pairs,
        vec![("shoulder_lift_joint".to_owned(), "limit".to_owned())]
    );
}

#[test]
fn placed_object_collides_with_the_arm_but_not_with_the_gripper() {
    let (r, mut w) = world("fetch", Some("slide_cup"));
    let q = r.srdf.initial.clone();
    assert_eq!(w.check(&q).unwrap(), Validity::Valid);
    let elbow = w
        .link_pose(&q, w.link_index("elbow_flex_link").unwrap())
        .unwrap();
    w.place_object(&elbow);
    let report = w.check_report(&q).unwrap();
    assert_eq!(report.status, Validity::ObjectCollision);
    assert!(
        has_pair(&report.pairs, "cup", "elbow_flex_link"),
        "{:?}",
        report.pairs
    );
    // The gripper may touch the object (it grasps it there).
    let gripper = w
        .link_pose(&q, w.link_index("gripper_link").unwrap())
        .unwrap();
    w.place_object(&(gripper * Isometry3::translation(0.0, 0.0, -0.06)));
    assert_eq!(
        w.check(&q).unwrap(),
        Validity::Valid,
        "{:?}",
        w.check_report(&q).unwrap()
    );
}

#[test]
fn held_object_collides_with_obstacles_it_may_not_touch() {
    // Pour water: the target cup is an obstacle the held cup must not touch.
    let (r, mut w) = world("fetch", Some("pour_water"));
    let scene = Scene::resolve("pour_water").unwrap();
    let q = r.srdf.initial.clone();
    let ee = w.link_index("gripper_link").unwrap();
    let target = scene
        .obstacles
        .iter()
        .find(|o| {
            !scene
                .object
                .as_ref()
                .unwrap()
                .allowed_contacts
                .contains(&o.name)
        })
        .unwrap();
    // Attach the cup so that, at q, it sits exactly on that obstacle.
    let gripper = w.link_pose(&q, ee).unwrap();
    w.attach_object(ee, &(gripper.inverse() * target.geometry.pose))
        .unwrap();
    let report = w.check_report(&q).unwrap();
    assert_eq!(
        report.status,
        Validity::ObjectCollision,
        "{:?}",
        report.pairs
    );
    assert!(
        has_pair(&report.pairs, "cup", &target.name)
            || report.pairs.iter().any(|(a, _)| a == "cup"),
        "{:?}",
        report.pairs
    );
    // Held at the gripper itself, the cup is free.
    w.attach_object(ee, &Isometry3::translation(0.0, 0.0, -0.06))
        .unwrap();
    assert_eq!(
        w.check(&q).unwrap(),
        Validity::Valid,
        "{:?}",
        w.check_report(&q).unwrap()
    );
}

#[test]
fn ur5_reaching_into_its_pedestal_collides() {
    let (r, mut w) = world("ur5", None);
    assert_eq!(w.check(&r.srdf.initial).unwrap(), Validity::Valid);
    // Shoulder lift pointing the upper arm straight down beside the pedestal, elbow folded in.
    let q = [0.0, 1.2, 1.0, 0.0, 0.0, 0.0];
    let report = w.check_report(&q).unwrap();
    assert_ne!(report.status, Validity::Valid, "{:?}", report);
}

fn tiny(srdf_extra: &str, collision: &str) -> World {
    let urdf = format!(
        r#"<robot name="tiny">
  <link name="base"><collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="a"/>
  <link name="b">{collision}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#
    );
    let srdf = format!(
        r#"<robot name="tiny"><group name="arm"><chain base_link="base" tip_link="b"/></group>
  <end_effector name="e" parent_link="b" group="arm"/>{srdf_extra}</robot>"#
    );
    let robot = Robot::from_text(
        "tiny",
        "tiny.urdf",
        &urdf,
        "tiny.srdf",
        &srdf,
        PathBuf::new(),
    )
    .unwrap();
    World::new(&robot).unwrap()
}

#[test]
fn srdf_disabled_pairs_are_not_checked() {
    // Link b's box overlaps the base; base and b are not adjacent (a is between them).
    let shape = r#"<collision><origin xyz="0 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision>"#;
    let mut checked = tiny("", shape);
    assert_eq!(checked.check(&[0.0, 0.0]).unwrap(), Validity::SelfCollision);
    let mut disabled = tiny(
        r#"<disable_collisions link1="b" link2="base" reason="Never"/>"#,
        shape,
    );
    assert_eq!(disabled.check(&[0.0, 0.0]).unwrap(), Validity::Valid);
}

#[test]
fn capsule_convention_adds_round_caps() {
    // Joint j2 sits at z = 0.1, the base box's top. A z-axis cylinder of length 0.2 and radius 0.06
    // centred 0.14 above the joint spans z 0.14..0.34: clear of the base. The capsule with the same
    // segment has a cap reaching down to z = 0.08, into the base.
    let body = |name: &str| {
        format!(
            r#"<collision {name}><origin xyz="0 0 0.14"/><geometry><cylinder radius="0.06" length="0.2"/></geometry></collision>"#
        )
    };
    let mut cylinder = tiny("", &body(""));
    let mut capsule = tiny("", &body(r#"name="capsule""#));
    assert_eq!(cylinder.check(&[0.0, 0.0]).unwrap(), Validity::Valid);
    assert_eq!(capsule.check(&[0.0, 0.0]).unwrap(), Validity::SelfCollision);
}

// The world checks once what no configuration changes (a static link against the scene, a placed
// object against the scene and the static links) and must forget it when the scene or the object moves.
#[test]
fn verdicts_of_static_links_follow_the_scene_and_the_placed_object() {
    let (r, mut w) = world("fetch", Some("slide_cup"));
    let q = r.srdf.initial.clone();
    assert_eq!(w.check(&q).unwrap(), Validity::Valid);

    // An obstacle moved onto the base: every configuration collides, whatever the arm does.
    let scene = Scene::resolve("slide_cup").unwrap();
    let mut blocked = scene.clone();
    blocked.obstacles[0].geometry.pose = Isometry3::translation(0.0, 0.0, 0.2);
    w.set_scene(&blocked).unwrap();
    assert_eq!(w.check(&q).unwrap(), Validity::EnvCollision);
    assert_eq!(w.check(&FETCH_TUCKED).unwrap(), Validity::EnvCollision);
    let report = w.check_report(&q).unwrap();
    assert!(
        report.pairs.iter().any(|(a, _)| a == "base_link"),
        "{:?}",
        report.pairs
    );
    w.set_scene(&scene).unwrap();
    assert_eq!(w.check(&q).unwrap(), Validity::Valid);

    // The object placed inside the torso (no group joint moves it), then at the gripper, then back.
    let torso = w
        .link_pose(&q, w.link_index("torso_lift_link").unwrap())
        .unwrap();
    let gripper = w
        .link_pose(&q, w.link_index("gripper_link").unwrap())
        .unwrap();
    let at_gripper = gripper * Isometry3::translation(0.0, 0.0, -0.06);
    for _ in 0..2 {
        w.place_object(&(torso * Isometry3::translation(0.0, 0.0, 0.3)));
        assert_eq!(w.check(&q).unwrap(), Validity::ObjectCollision);
        assert_eq!(w.check(&FETCH_TUCKED).unwrap(), Validity::ObjectCollision);
        w.place_object(&at_gripper);
        assert_eq!(
            w.check(&q).unwrap(),
            Validity::Valid,
            "{:?}",
            w.check_report(&q).unwrap()
        );
    }
}
