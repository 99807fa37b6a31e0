//! The documented maximum of every count and size a file, a flag or a C call can ask for, in one
//! place. Each is checked where the input is parsed, before anything is allocated for it, and a
//! value beyond it fails with a [`LimitError`] naming the file, the field, the value and the limit
//! (exit status 2 from the CLI, `FOLIATED_ERROR_RANGE` from the C ABI).
//!
//! The numbers leave a wide margin over the shipped data (the largest shipped task asks for 150
//! grasps, 45 placements, 1,500 attempts and 50 pairs; the largest GMM has K = 275) while keeping
//! the worst case a few hundred MB and minutes, never a crash. `docs/limits.md` lists them with
//! their reasons; change them here and there together.

use std::io::Read;
use std::path::Path;

/// Bytes read from a text input: a task, scene, URDF, SRDF or constraint file. 16 MiB.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;
/// Bytes read from a GMM file or a problem-cache entry (JSON). 256 MiB (the largest shipped
/// GMM is 1.2 MB, the largest cache entry a few MB).
pub const MAX_DATA_FILE_BYTES: u64 = 256 << 20;
/// Bytes of one STL mesh (enforced in `cpp/stl.cpp`, `kMaxMeshBytes`). 64 MiB.
pub const MAX_MESH_BYTES: u64 = 64 << 20;
/// Triangles of one STL mesh (enforced in `cpp/stl.cpp`, `kMaxMeshTriangles`).
pub const MAX_MESH_TRIANGLES: u64 = 1_000_000;

/// Links of a URDF (joints are one fewer).
pub const MAX_LINKS: usize = 1_000;
/// Joints of the planning group (the GMM's [`crate::gmm::MAX_DOF`]).
pub const MAX_GROUP_JOINTS: usize = crate::gmm::MAX_DOF;
/// Obstacles of a scene, and shapes of its object.
pub const MAX_SCENE_SHAPES: usize = 10_000;

/// Grasps of one `[grasps.NAME]` set (`count`; doubled by `flip`).
pub const MAX_GRASPS: usize = 2_000;
/// Co-parameters of one foliation: placements (grid cells, yaw steps and line points together) or
/// grasps after `flip`. The similarity matrix is n² doubles: 4,096² × 8 B = 128 MiB.
pub const MAX_CO_PARAMETERS: usize = 4_096;
/// Foliations of a problem.
pub const MAX_FOLIATIONS: usize = 256;
/// `[[intersection]]` entries of a task file (and intersections added through the C ABI per
/// foliation pair are bounded by [`MAX_INTERSECTIONS`]).
pub const MAX_INTERSECTION_ENTRIES: usize = 1_024;
/// Intersections of a problem.
pub const MAX_INTERSECTIONS: usize = 1_000_000;
/// `attempts` of one intersection entry.
pub const MAX_INTERSECTION_ATTEMPTS: usize = 100_000;
/// `object_poses` of one grasp/grasp intersection entry.
pub const MAX_OBJECT_POSES: usize = 4_096;
/// `generation.ik_restarts`.
pub const MAX_IK_RESTARTS: u32 = 1_000;
/// Start/goal `pairs` of a task file (trials).
pub const MAX_PAIRS: usize = 10_000;
/// Queries of a problem built through the C ABI.
pub const MAX_QUERIES: usize = 1_000_000;
/// Samples one motion task may record through the C ABI (`foliated_motion_result_add_sample`).
pub const MAX_TASK_SAMPLES: usize = 10_000_000;
/// Joints of a problem built through the C ABI (`foliated_problem_create`); the GMM of the
/// `repmap*` planners has at most [`crate::gmm::MAX_DOF`].
pub const MAX_PROBLEM_DOF: usize = 64;

/// `--attempts` of a query.
pub const MAX_ATTEMPTS: usize = 1_000_000;
/// `--threads` of `gmm fit`.
pub const MAX_THREADS: usize = 256;
/// `--paths` of `gmm fit` (the paper used 10,000).
pub const MAX_TRAINING_PATHS: usize = 100_000;
/// Components K of a GMM (fit or file).
pub const MAX_GMM_COMPONENTS: usize = 2_000;
/// Edges of a GMM file (at most K² / 2 are distinct).
pub const MAX_GMM_EDGES: usize = 2_000_000;
/// Restarts of a GMM fit.
pub const MAX_GMM_RESTARTS: usize = 100;
/// Iterations of one GMM fit restart.
pub const MAX_GMM_ITERATIONS: usize = 100_000;
/// Rows × components of a GMM fit: the work of one iteration (about 10 ns per cell on one core)
/// and the statistics the E-step keeps per chunk of 4,096 rows (K × (1 + d + d(d + 1)/2) values
/// per chunk, 140 MB at this limit for d = 7). The responsibilities are never stored whole. The
/// paper's largest model, `fetch-k1310`, is 6.3e8 (479,340 waypoints × K = 1310); the other
/// recipes at most 2.1e8.
pub const MAX_FIT_CELLS: usize = 2_000_000_000;
/// Smallest `--resolution` of `gmm fit` (rad): the waypoint spacing of the training paths.
pub const MIN_RESOLUTION: f64 = 1e-3;
/// Waypoints of one resampled training path (a path longer than this at `--resolution` is
/// skipped, counted as failed).
pub const MAX_PATH_WAYPOINTS: usize = 100_000;

/// Largest magnitude of a coordinate, angle or range end in a task or scene file (m or rad):
/// beyond it differences overflow and samplers panic.
pub const MAX_ABS_COORDINATE: f64 = 1e4;

/// A TOML parser error as one line: its message and the line and column it points at.
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text.as_bytes()[..span.start.min(text.len())];
            let line = before.iter().filter(|b| **b == b'\n').count() + 1;
            let column = before.iter().rev().take_while(|b| **b != b'\n').count() + 1;
            format!("{message} (line {line}, column {column})")
        }
        None => message,
    }
}

/// A number as messages write it: plain (`0.25`, `10000`) in the usual range, in exponent form
/// (`-1e308`, `1e-7`) when the plain form would run to many digits.
pub fn number(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A count, size or number outside its documented limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: `{field}`: {value} is beyond the limit ({limit})")]
pub struct LimitError {
    /// The file (or `"command line"`, or the C function).
    pub file: String,
    /// The field, flag or argument.
    pub field: String,
    /// The value asked for.
    pub value: String,
    /// The limit, e.g. `at most 2000`.
    pub limit: String,
}

impl LimitError {
    /// A limit error.
    pub fn new(
        file: impl Into<String>,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        limit: impl Into<String>,
    ) -> LimitError {
        LimitError {
            file: file.into(),
            field: field.into(),
            value: value.to_string(),
            limit: limit.into(),
        }
    }
}

/// `Err` when `value > max`.
pub fn at_most<T: PartialOrd + std::fmt::Display>(
    file: &str,
    field: &str,
    value: T,
    max: T,
) -> Result<T, LimitError> {
    if value > max {
        Err(LimitError::new(
            file,
            field,
            value,
            format!("at most {max}"),
        ))
    } else {
        Ok(value)
    }
}

/// Why a capped read failed.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The OS error (missing file, permissions, not valid UTF-8 for text).
    #[error("{path}: cannot read: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The file is larger than the cap (or endless, like `/dev/zero`).
    #[error(transparent)]
    Limit(#[from] LimitError),
}

/// Reads at most `max` bytes of `path`; a file with more fails after reading `max + 1` bytes,
/// whatever its metadata says (devices and pipes report a length of 0).
pub fn read_capped(path: &Path, max: u64) -> Result<Vec<u8>, ReadError> {
    let name = path.display().to_string();
    let io = |e: std::io::Error| ReadError::Io {
        path: name.clone(),
        message: e.to_string(),
    };
    let file = std::fs::File::open(path).map_err(io)?;
    if let Ok(m) = file.metadata() {
        if m.is_dir() {
            return Err(ReadError::Io {
                path: name,
                message: "is a directory".into(),
            });
        }
        if m.len() > max {
            return Err(LimitError::new(
                &name,
                "file size",
                format!("{} bytes", m.len()),
                format!("at most {max} bytes"),
            )
            .into());
        }
    }
    let mut bytes = Vec::new();
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(LimitError::new(
            &name,
            "file size",
            format!("more than {max} bytes"),
            format!("at most {max} bytes"),
        )
        .into());
    }
    Ok(bytes)
}

/// [`read_capped`] for UTF-8 text.
pub fn read_text_capped(path: &Path, max: u64) -> Result<String, ReadError> {
    let bytes = read_capped(path, max)?;
    String::from_utf8(bytes).map_err(|_| ReadError::Io {
        path: path.display().to_string(),
        message: "not UTF-8 text".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(10000.0), "10000");
        assert_eq!(number(-1e308), "-1e308");
        assert_eq!(number(1e-7), "1e-7");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(f64::NAN), "NaN");
    }

    #[test]
    fn an_endless_device_fails_fast_at_the_cap() {
        let t = std::time::Instant::now();
        match read_capped(Path::new("/dev/zero"), 1 << 20) {
            Err(ReadError::Limit(e)) => assert_eq!(e.field, "file size"),
            other => panic!("expected a limit error, got {other:?}"),
        }
        assert!(t.elapsed().as_secs_f64() < 5.0);
    }

    #[test]
    fn the_mesh_limits_of_the_shim_are_these() {
        let header = include_str!("../cpp/stl.h");
        assert_eq!(MAX_MESH_BYTES, 64 << 20);
        assert!(header.contains("kMaxMeshBytes = 64ull << 20;"), "cpp/stl.h");
        assert!(
            header.contains(&format!("kMaxMeshTriangles = {MAX_MESH_TRIANGLES};")),
            "cpp/stl.h"
        );
    }

    #[test]
    fn at_most_names_the_value_and_the_limit() {
        let e = at_most("t.toml", "grasps.g.count", 5usize, 4).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: `grasps.g.count`: 5 is beyond the limit (at most 4)"
        );
        assert_eq!(at_most("t", "f", 4usize, 4).unwrap(), 4);
    }
}
