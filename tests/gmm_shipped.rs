//! The shipped GMMs (data/gmm/): they load for their robot's joint order, have the component
//! count their name says, a connected roadmap, and edges whose data match their components.

use foliated::gmm::{connected_component_count, ComponentId};
use foliated::world::Robot;

/// `parts`: connected parts of the roadmap. The UR5 on its pedestal has two: arm above the
/// base plate (shoulder lift in (-pi, 0)) and arm swung below it on the far side (lift beyond
/// pi); no self-collision-free path joins them within the joint limits, so no training path does.
fn check(name: &str, robot: &str, k: usize, parts: usize) {
    let Some(text) = foliated::data::gmm(name) else {
        eprintln!("skipping {name}: not shipped in this build");
        return;
    };
    let g = foliated::gmm::from_str(text, name).unwrap();
    let r = Robot::resolve(robot, None).unwrap();
    assert_eq!(g.robot, robot);
    assert_eq!(
        g.joints, r.srdf.group_joints,
        "{name}: joint order differs from the robot model"
    );
    assert_eq!(g.components.len(), k);
    // Effective: at least a tenth of the mean weight 1/K (at K = 1310 that is 7.6e-5), and
    // never more than 1e-3.
    let floor = (0.1 / k as f64).min(1e-3);
    assert!(
        g.effective_components(floor) > k / 2,
        "{name}: only {} effective components (weight > {floor:.1e})",
        g.effective_components(floor)
    );
    assert!(
        connected_component_count(&g, 1e-3) <= parts,
        "{name}: the roadmap has {} parts",
        connected_component_count(&g, 1e-3)
    );
    for e in &g.edges {
        assert!(e.a.0 < e.b.0 && e.b.0 < k && e.count > 0);
        let (a, b) = (
            g.component(ComponentId(e.a.0)).unwrap(),
            g.component(ComponentId(e.b.0)).unwrap(),
        );
        let d = a
            .mean
            .iter()
            .zip(&b.mean)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        assert!((d - e.mean_distance).abs() < 1e-9);
    }
    assert!(
        g.meta.paths > 1000 && g.meta.heldout_loglik.is_some_and(f64::is_finite),
        "{name}: {:?}",
        g.meta
    );
    // Loading checks the robot: the same file for the other robot is refused.
    let other = if robot == "fetch" { "ur5" } else { "fetch" };
    let dir = std::env::temp_dir().join(format!("foliated-gmm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, text).unwrap();
    let joints = Robot::resolve(other, None).unwrap().srdf.group_joints;
    let err = foliated::gmm::load_for(&path, other, &joints)
        .unwrap_err()
        .to_string();
    assert!(err.contains(robot) || err.contains("robot"), "{err}");
}

#[test]
fn fetch_models() {
    check("fetch-k91", "fetch", 91, 1);
    check("fetch-k262", "fetch", 262, 1);
    check("fetch-k112", "fetch", 112, 1);
    check("fetch-k1310", "fetch", 1310, 1);
}

#[test]
fn ur5_models() {
    check("ur5-k127", "ur5", 127, 2);
    check("ur5-k275", "ur5", 275, 2);
    check("ur5-k186", "ur5", 186, 2);
    check("ur5-k443", "ur5", 443, 2);
}

#[test]
fn refits() {
    check("fetch-k91-refit", "fetch", 91, 1);
    check("fetch-k262-refit", "fetch", 262, 1);
    check("ur5-k127-refit", "ur5", 127, 2);
    check("ur5-k275-refit", "ur5", 275, 2);
}

/// Every shipped GMM that has a recipe is what its recipe makes (robot, K, seed), and the
/// recipes' names say their robot and K.
#[test]
fn shipped_models_match_their_recipes() {
    for r in foliated::data::GMM_RECIPES {
        assert!(
            r.name
                .starts_with(&format!("{}-k{}", r.robot, r.components)),
            "{}",
            r.name
        );
        if let Some(text) = foliated::data::gmm(r.name) {
            let g = foliated::gmm::from_str(text, r.name).unwrap();
            r.check(&g, r.name).unwrap();
        }
    }
}

/// A recipe's GMM that is not made yet names the command that makes it; a file in its place
/// made by another command is refused, naming the field.
#[test]
fn an_unmade_recipe_names_its_command_and_a_wrong_file_is_refused() {
    let dir = std::env::temp_dir().join(format!("foliated-recipes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // This test binary's only use of the cache directory.
    std::env::set_var("FOLIATED_CACHE", &dir);
    // The recipe's made file alone (`load_gmm` finds a shipped one first).
    let r = foliated::data::gmm_recipe("fetch-k1310").unwrap();
    let err = r.load_made().unwrap_err().to_string();
    assert!(
        err.contains("foliated gmm fit --recipe fetch-k1310") && err.contains("not shipped"),
        "{err}"
    );
    std::fs::create_dir_all(r.cached_file().parent().unwrap()).unwrap();
    std::fs::write(r.cached_file(), foliated::data::gmm("fetch-k91").unwrap()).unwrap();
    let err = r.load_made().unwrap_err().to_string();
    assert!(
        err.contains("meta.components_requested") && err.contains("1310") && err.contains("91"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
