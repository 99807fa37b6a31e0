//! Task files and problem generation (paper Sec. IV-A, VI-A, Appendix B).
//!
//! Entry points: [`TaskSpec::parse`] reads a task file (format in `data/tasks/README.md`);
//! [`load_problem`] resolves a shipped task (`data/tasks/<task>.toml`, robot-independent, with
//! per-robot `[robot.NAME]` overrides) or a path, and
//! generates its [`Problem`] for a seed — or reads it from the cache, keyed by a hash of the task
//! file, the robot model, the scene and the seed, so that every planner of a benchmark sees the
//! same pre-generated problem (the paper's fairness rule).

mod format;
mod generate;
mod grasps;
mod gripper;

use std::path::{Path, PathBuf};

pub use format::{
    EndSetSpec, FoliationSpec, GeneratorSpec, GraspGenerator, GraspSpec, IntersectionSpec,
    StartGoalSpec, TaskSpec, DEFAULT_INTERSECTION_ATTEMPTS,
};
pub use generate::{generate, segment_valid};
pub use grasps::Grasp;
pub use gripper::{GraspFault, Gripper, PALM_ALLOWANCE};

use crate::foliation::Problem;
use crate::world::{Robot, Scene, WorldError};

/// The seven paper tasks, in the order of the paper's Table I.
pub const PAPER_TASKS: [&str; 7] = [
    "slide_cup",
    "rearrange_shelf",
    "pour_water",
    "open_bottle",
    "open_door",
    "open_drawer",
    "navigate_maze",
];

/// The hard set (`data/tasks/hard/`): the paper's counts where the seven are smaller
/// (Table V's nine placements, the authors' grasp counts) and harder scenes and tolerances.
/// Benchmarked with `foliated bench --tasks hard`.
pub const HARD_TASKS: [&str; 3] = ["hard/pour_water", "hard/slide_cup", "hard/rearrange_shelf"];

/// Version of the generated problem format; part of the cache key.
const PROBLEM_FORMAT: u32 = 8;

/// Errors of task files and problem generation.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// The file is not valid TOML or has an unknown key. Fix: see `data/tasks/README.md`.
    #[error("{file}: {message}")]
    Toml {
        /// The task file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A field is missing or inconsistent. Fix: correct the named field.
    #[error("{file}: `{field}`: {message}")]
    Field {
        /// The task file (or task name).
        file: String,
        /// The offending key, e.g. `foliation[1].position_tolerance[2]`.
        field: String,
        /// What was expected.
        message: String,
    },
    /// `--task` names neither a shipped task nor a file.
    #[error("unknown task `{name}` for robot `{robot}` (expected one of {known}, or a path to a .toml task file)")]
    Unknown {
        /// What was asked for.
        name: String,
        /// The robot.
        robot: String,
        /// The shipped tasks of the robot.
        known: String,
    },
    /// A count or size beyond its documented limit ([`crate::limits`]). Fix: ask for less.
    #[error(transparent)]
    Limit(#[from] crate::limits::LimitError),
    /// The robot or scene could not be loaded, or a world query failed.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
}

impl From<crate::limits::ReadError> for TaskError {
    fn from(e: crate::limits::ReadError) -> Self {
        match e {
            crate::limits::ReadError::Io { path, message } => TaskError::Io { path, message },
            crate::limits::ReadError::Limit(l) => TaskError::Limit(l),
        }
    }
}

/// A task file resolved: its text, where it came from, and its scene.
#[derive(Debug, Clone)]
pub struct TaskSource {
    /// Name for messages (`data/tasks/slide_cup.toml` or the path).
    pub file: String,
    /// The robot whose `[robot.NAME]` section of the file applies.
    pub robot: String,
    /// The file's stem.
    pub name: String,
    /// The TOML text.
    pub text: String,
    /// Directory scene paths are resolved against.
    pub dir: PathBuf,
}

impl TaskSource {
    /// A shipped task by name, or a task file path, for `robot` (whose `[robot.NAME]` section
    /// of the file applies).
    pub fn resolve(robot: &str, arg: &str) -> Result<TaskSource, TaskError> {
        if let Some(text) = crate::data::task(arg) {
            let file = format!("data/tasks/{arg}.toml");
            return Ok(TaskSource {
                dir: Path::new(&file)
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_default(),
                file,
                robot: robot.to_owned(),
                name: arg.to_owned(),
                text: text.to_owned(),
            });
        }
        let path = Path::new(arg);
        if path.is_file() {
            let text = crate::limits::read_text_capped(path, crate::limits::MAX_TEXT_FILE_BYTES)?;
            return Ok(TaskSource {
                file: arg.to_owned(),
                robot: robot.to_owned(),
                name: path
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or("task")
                    .to_owned(),
                text,
                dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            });
        }
        Err(TaskError::Unknown {
            name: arg.to_owned(),
            robot: robot.to_owned(),
            known: crate::data::task_names().join(", "),
        })
    }

    /// [`TaskSource::resolve`], then [`TaskSource::with_grasps`] when `grasps` is given.
    ///
    /// # Errors
    /// As those two.
    pub fn resolve_with(
        robot: &str,
        arg: &str,
        grasps: Option<usize>,
    ) -> Result<TaskSource, TaskError> {
        let source = TaskSource::resolve(robot, arg)?;
        match grasps {
            Some(n) => source.with_grasps(n),
            None => Ok(source),
        }
    }

    /// This task with `grasps` grasps in every grasp set (before `flip` doubles them and the
    /// gripper checks drop some), for sweeps over the grasp count: the generators of a set share
    /// the count in proportion to theirs, and every intersection entry's `attempts` (default
    /// [`DEFAULT_INTERSECTION_ATTEMPTS`], and those of the `[robot.NAME]` sections) is scaled by the ratio of the new count
    /// to the largest set's, so that as large a share of the (placement, grasp) pairs is tried.
    /// The text is rewritten (its comments dropped) and `file` says `(grasps N)`, so the problem
    /// is cached apart from the task's own.
    ///
    /// # Errors
    /// [`TaskError::Field`] for a count of 0 or beyond [`crate::limits::MAX_GRASPS`], a task
    /// without grasp sets, or a file that does not parse.
    pub fn with_grasps(&self, grasps: usize) -> Result<TaskSource, TaskError> {
        use toml::Value;
        let field = |message: String| TaskError::Field {
            file: self.file.clone(),
            field: "grasps".into(),
            message,
        };
        if grasps == 0 || grasps > crate::limits::MAX_GRASPS {
            return Err(field(format!(
                "{grasps} grasps asked for (expected 1..={})",
                crate::limits::MAX_GRASPS
            )));
        }
        let mut doc: toml::Table = toml::from_str(&self.text).map_err(|e| TaskError::Toml {
            file: self.file.clone(),
            message: crate::limits::toml_message(&self.text, &e),
        })?;
        let count = |t: &toml::Table| t.get("count").and_then(Value::as_integer).unwrap_or(0);
        let mut largest = 0;
        let Some(Value::Table(sets)) = doc.get_mut("grasps") else {
            return Err(field("the task has no grasp sets to scale".into()));
        };
        for set in sets.iter_mut().filter_map(|(_, v)| v.as_table_mut()) {
            let own = count(set);
            match set.get_mut("generators").and_then(Value::as_array_mut) {
                Some(list) => {
                    let tables: Vec<&mut toml::Table> =
                        list.iter_mut().filter_map(Value::as_table_mut).collect();
                    let counts: Vec<i64> = tables
                        .iter()
                        .map(|g| if count(g) > 0 { count(g) } else { own })
                        .collect();
                    let total: i64 = counts.iter().sum();
                    largest = largest.max(total);
                    for (g, c) in tables.into_iter().zip(counts) {
                        let share = (c as f64 * grasps as f64 / total.max(1) as f64).round();
                        g.insert("count".into(), Value::Integer((share as i64).max(1)));
                    }
                }
                None => {
                    largest = largest.max(own);
                    set.insert("count".into(), Value::Integer(grasps as i64));
                }
            }
        }
        if largest <= 0 {
            return Err(field(
                "the task's grasp sets have no `count` to scale".into(),
            ));
        }
        let ratio = grasps as f64 / largest as f64;
        let scale = |entries: Option<&mut Value>, default: Option<i64>| {
            for e in entries
                .and_then(Value::as_array_mut)
                .into_iter()
                .flatten()
                .filter_map(Value::as_table_mut)
            {
                let Some(a) = e.get("attempts").and_then(Value::as_integer).or(default) else {
                    continue;
                };
                let scaled = ((a as f64 * ratio).ceil() as i64)
                    .clamp(1, crate::limits::MAX_INTERSECTION_ATTEMPTS as i64);
                e.insert("attempts".into(), Value::Integer(scaled));
            }
        };
        let default = DEFAULT_INTERSECTION_ATTEMPTS as i64;
        scale(doc.get_mut("intersection"), Some(default));
        if let Some(Value::Table(robots)) = doc.get_mut("robot") {
            for r in robots.iter_mut().filter_map(|(_, v)| v.as_table_mut()) {
                scale(r.get_mut("intersection"), None);
                // A section's own count would undo the sweep's.
                let sets = r.get_mut("grasps").and_then(Value::as_table_mut);
                for (_, set) in sets.into_iter().flat_map(|t| t.iter_mut()) {
                    if let Some(set) = set.as_table_mut().filter(|t| t.contains_key("count")) {
                        set.insert("count".into(), Value::Integer(grasps as i64));
                    }
                }
            }
        }
        let text =
            toml::to_string(&doc).map_err(|e| field(format!("cannot write the task: {e}")))?;
        Ok(TaskSource {
            file: format!("{} (grasps {grasps})", self.file),
            text,
            ..self.clone()
        })
    }

    /// Parses the task file, with the robot's `[robot.NAME]` section applied.
    pub fn spec(&self) -> Result<TaskSpec, TaskError> {
        TaskSpec::parse_for(&self.file, &self.name, &self.text, Some(&self.robot))
    }

    /// The task's scene: a shipped scene name, or a path relative to the task file.
    pub fn scene(&self, spec: &TaskSpec) -> Result<Scene, TaskError> {
        if crate::data::scene(&spec.scene).is_some() {
            return Ok(Scene::resolve(&spec.scene)?);
        }
        let p = self.dir.join(&spec.scene);
        if !p.exists() {
            return Err(TaskError::Field {
                file: self.file.clone(),
                field: "scene".into(),
                message: format!(
                    "`{}` is neither a shipped scene ({}) nor a file (looked for {})",
                    spec.scene,
                    crate::data::scene_names().join(", "),
                    p.display()
                ),
            });
        }
        Ok(Scene::resolve(p.to_str().unwrap_or(&spec.scene))?)
    }
}

/// FNV-1a, 64 bit: a stable hash for cache keys (the same on every machine and release).
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.iter().chain(&[0xff]) {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The cache key of a problem: task text and the robot it is read for, robot model (URDF with its
/// mount, SRDF, tool frame), scene, seed and format version.
pub fn problem_key(task: &TaskSource, robot: &Robot, scene: &Scene, seed: u64) -> String {
    let scene_text = format!("{scene:?}");
    let h = fnv1a(&[
        task.text.as_bytes(),
        robot.urdf.as_bytes(),
        format!("{:?}", robot.srdf).as_bytes(),
        // The tool frame and the override section the task file applies.
        format!("{:?} {}", robot.tool, task.robot).as_bytes(),
        scene_text.as_bytes(),
        &seed.to_le_bytes(),
        &PROBLEM_FORMAT.to_le_bytes(),
    ]);
    format!("{h:016x}")
}

/// Where generated problems are cached: `$FOLIATED_CACHE`, else `.foliated-cache/` in the
/// current directory.
pub fn cache_dir() -> PathBuf {
    std::env::var_os("FOLIATED_CACHE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(".foliated-cache"))
}

/// Generates (or reads from the cache) the problem of `task` for `robot` and `seed`.
/// Returns the problem and whether it came from the cache.
pub fn load_problem(
    robot: &Robot,
    task: &TaskSource,
    seed: u64,
    use_cache: bool,
) -> Result<(Problem, bool), TaskError> {
    let spec = task.spec()?;
    let scene = task.scene(&spec)?;
    let key = problem_key(task, robot, &scene, seed);
    let cached = cache_dir().join(format!("{}-{}-{key}.json", robot.name, spec.name));
    if use_cache {
        match read_cache_entry(&cached, &key) {
            Ok(Some(p)) => return Ok((p, true)),
            Ok(None) => {}
            // The cache is an optimisation, never a source of truth: a damaged or edited entry is
            // reported (once: it is rewritten below) and the problem generated again.
            Err(why) => eprintln!(
                "warning: {}: damaged cache entry ({why}); generating the problem again",
                cached.display()
            ),
        }
    }
    let problem = generate(&spec, robot, &scene, seed, key.clone())?;
    if use_cache {
        // A cache that cannot be written only costs time later.
        if std::fs::create_dir_all(cache_dir()).is_ok() {
            let _ = write_atomically(&cached, &cache_entry(&key, &problem.to_json()));
        }
    }
    Ok((problem, false))
}

/// The first words of a cache entry's header line (then its checksum and its key).
const CACHE_HEADER: &str = "foliated-problem-cache 1";

/// A cache entry: a header line with the FNV-1a checksum of the key and the problem JSON, and the
/// key; then the problem JSON.
pub fn cache_entry(key: &str, problem_json: &str) -> String {
    let sum = fnv1a(&[key.as_bytes(), problem_json.as_bytes()]);
    format!("{CACHE_HEADER} {sum:016x} {key}\n{problem_json}")
}

/// The problem of the cache entry at `path` for `key`: `Ok(None)` when there is none, `Err` (why)
/// when it exists but cannot be trusted: unreadable, too large, a header, checksum or key that does
/// not match, or a problem that does not validate ([`Problem::validate`]).
pub fn read_cache_entry(path: &Path, key: &str) -> Result<Option<Problem>, String> {
    if !path.exists() {
        return Ok(None);
    }
    let text = crate::limits::read_text_capped(path, crate::limits::MAX_DATA_FILE_BYTES)
        .map_err(|e| e.to_string())?;
    let (header, body) = text.split_once('\n').ok_or("no header line")?;
    let (sum, entry_key) = header
        .strip_prefix(CACHE_HEADER)
        .and_then(|rest| rest.trim_start().split_once(' '))
        .ok_or_else(|| format!("the header is not `{CACHE_HEADER} <checksum> <key>`"))?;
    if entry_key != key {
        return Err(format!("its key {entry_key} is not the file name's {key}"));
    }
    let want = format!("{:016x}", fnv1a(&[key.as_bytes(), body.as_bytes()]));
    if sum != want {
        return Err(format!(
            "checksum {sum} does not match the content ({want}): edited or damaged"
        ));
    }
    let p = Problem::from_json(&path.display().to_string(), body)?;
    if p.key != key {
        return Err(format!("the problem's key {} is not {key}", p.key));
    }
    // Written before dropped placements kept the task file's indices (they were removed and the
    // later ones renumbered): its indices are not the file's.
    if p.stats.placements_dropped > 0 && p.foliations.iter().all(|f| f.dropped.is_empty()) {
        return Err("written before dropped placements kept their file indices".into());
    }
    Ok(Some(p))
}

/// Writes `text` to `path` through a temporary file in the same folder and a rename, so a reader
/// never sees a half-written file.
fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
