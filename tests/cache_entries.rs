//! The problem cache is an optimisation, never a source of truth (issue 14): an entry carries a
//! checksum over its key and content, is validated on load (every index, every configuration), is
//! written atomically, and an edited, damaged or hostile entry is reported and regenerated.

use foliated::tasks::{cache_entry, load_problem, read_cache_entry, TaskSource};
use foliated::world::Robot;

/// slide_cup, small: few grasps, few attempts, two pairs.
fn small_task(dir: &std::path::Path) -> std::path::PathBuf {
    let text = foliated::data::task("slide_cup")
        .unwrap()
        .replacen("count = 150", "count = 6", 1)
        .replacen("attempts = 300", "attempts = 80", 1)
        .replacen("pairs = 50", "pairs = 2", 1);
    let path = dir.join("small_slide.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The same problem (generation statistics aside: they hold the time it took).
fn same(a: &foliated::foliation::Problem, b: &foliated::foliation::Problem) {
    assert_eq!(a.key, b.key);
    assert_eq!(a.foliations, b.foliations);
    assert_eq!(a.intersections, b.intersections);
    assert_eq!(a.start_goal, b.start_goal);
    assert!(
        !a.intersections.is_empty(),
        "the small task has intersections"
    );
}

#[test]
fn edited_damaged_and_hostile_entries_are_regenerated() {
    let dir = std::env::temp_dir().join(format!("foliated-cache-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The only test of this binary: the cache folder is process-wide.
    std::env::set_var("FOLIATED_CACHE", dir.join("cache"));
    let robot = Robot::resolve("fetch", None).unwrap();
    let task = small_task(&dir);
    let source = TaskSource::resolve("fetch", task.to_str().unwrap()).unwrap();

    let (fresh, cached) = load_problem(&robot, &source, 3, true).unwrap();
    assert!(!cached);
    let entries: Vec<_> = std::fs::read_dir(dir.join("cache"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(
        entries.len(),
        1,
        "one entry, no temporary file left: {entries:?}"
    );
    let entry = &entries[0];
    let key = fresh.key.clone();
    assert_eq!(
        read_cache_entry(entry, &key).unwrap().as_ref(),
        Some(&fresh)
    );
    let (again, cached) = load_problem(&robot, &source, 3, true).unwrap();
    assert!(cached, "a valid entry is used");
    same(&again, &fresh);

    let text = std::fs::read_to_string(entry).unwrap();
    let (_, body) = text.split_once('\n').unwrap();
    // Edited by hand: the slide's z tolerance freed (the key still matches the file name).
    assert!(body.contains("0.0008"));
    let edited = text.replacen("0.0008", "1e9", 1);
    std::fs::write(entry, &edited).unwrap();
    let why = read_cache_entry(entry, &key).unwrap_err();
    assert!(why.contains("checksum"), "{why}");
    let (p, cached) = load_problem(&robot, &source, 3, true).unwrap();
    assert!(!cached, "an edited entry must not be trusted");
    same(&p, &fresh);
    same(
        &read_cache_entry(entry, &key).unwrap().expect("rewritten"),
        &fresh,
    );

    // Consistent checksums over hostile content: indices and configurations are validated.
    let mut doc: serde_json::Value = serde_json::from_str(body).unwrap();
    let hostile = [
        (
            "/intersections/0/b/co_parameter",
            serde_json::json!(1_000_000),
        ),
        ("/intersections/0/a/foliation", serde_json::json!(7)),
        (
            "/start_goal/0/1/manifold/co_parameter",
            serde_json::json!(99),
        ),
    ];
    for (pointer, value) in hostile {
        let original = doc
            .pointer(pointer)
            .unwrap_or_else(|| panic!("{pointer}"))
            .clone();
        *doc.pointer_mut(pointer).unwrap() = value;
        let json = doc.to_string();
        std::fs::write(entry, cache_entry(&key, &json)).unwrap();
        let result = std::panic::catch_unwind(|| read_cache_entry(entry, &key));
        match result {
            Ok(Err(why)) => assert!(why.contains("does not exist"), "{pointer}: {why}"),
            other => panic!("{pointer}: expected a validation error, got {other:?}"),
        }
        *doc.pointer_mut(pointer).unwrap() = original;
    }
    let mut wrong_q = doc.clone();
    wrong_q["intersections"][0]["q"] = serde_json::json!([0.0, 1.0]);
    std::fs::write(entry, cache_entry(&key, &wrong_q.to_string())).unwrap();
    let why = read_cache_entry(entry, &key).unwrap_err();
    assert!(why.contains("intersections[0].q"), "{why}");

    // Truncated, empty, and an endless device in its place.
    for damaged in [
        &text[..text.len() / 2],
        "",
        "foliated-problem-cache 1 00 x\n{}",
    ] {
        std::fs::write(entry, damaged).unwrap();
        assert!(read_cache_entry(entry, &key).is_err(), "{damaged:.40}");
    }
    std::fs::remove_file(entry).unwrap();
    std::os::unix::fs::symlink("/dev/zero", entry).unwrap();
    let t = std::time::Instant::now();
    let why = read_cache_entry(entry, &key).unwrap_err();
    assert!(why.contains("limit"), "{why}");
    assert!(t.elapsed().as_secs_f64() < 10.0);
    std::fs::remove_file(entry).unwrap();
    let (p, cached) = load_problem(&robot, &source, 3, true).unwrap();
    assert!(!cached);
    same(&p, &fresh);
    let _ = std::fs::remove_dir_all(&dir);
}
