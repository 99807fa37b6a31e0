//! Training data of the GMM (paper Sec. V-A.1(a)): RRT-Connect paths between random
//! self-collision-free configurations in an empty world, resampled at a fixed joint-space
//! resolution.
//!
//! The endpoints of path `i` are drawn from a generator seeded by (seed, i), so they are the same
//! on every run. The RRT-Connect search between them draws from OMPL's process-wide seed, so the
//! paths themselves are repeatable only with one thread (`threads = 1`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::GmmError;
use crate::motion::{plan_in_manifold, MotionRequest};
use crate::world::{Robot, Validity, World};

/// Options of [`training_paths`].
#[derive(Debug, Clone, PartialEq)]
pub struct PathOptions {
    /// Number of paths. The paper used 10,000.
    pub paths: usize,
    /// Joint-space spacing of the resampled waypoints (rad, Euclidean). Default 0.1.
    pub resolution: f64,
    /// Time limit of one RRT-Connect query (s). Default 1.0.
    pub time_limit: f64,
    /// Seed of the endpoints.
    pub seed: u64,
    /// Worker threads (0 = one per core).
    pub threads: usize,
}

impl Default for PathOptions {
    fn default() -> Self {
        PathOptions {
            paths: 10_000,
            resolution: 0.1,
            time_limit: 1.0,
            seed: 0,
            threads: 0,
        }
    }
}

impl PathOptions {
    /// Checks every option against its limit ([`crate::limits`]) before anything is planned;
    /// `source` names where they came from in messages (e.g. `"command line"`).
    ///
    /// # Errors
    /// [`GmmError::Limit`] for a count beyond its limit, [`GmmError::Options`] for a value that
    /// is not a positive finite number.
    pub fn validate(&self, source: &str) -> Result<(), GmmError> {
        use crate::limits::{at_most, LimitError, MAX_THREADS, MAX_TRAINING_PATHS, MIN_RESOLUTION};
        at_most(source, "paths", self.paths, MAX_TRAINING_PATHS)?;
        at_most(source, "threads", self.threads, MAX_THREADS)?;
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(GmmError::Options {
                field: "resolution",
                expected: "a finite spacing > 0 (rad)",
                found: self.resolution.to_string(),
            });
        }
        if self.resolution < MIN_RESOLUTION {
            return Err(LimitError::new(
                source,
                "resolution",
                self.resolution,
                format!("at least {MIN_RESOLUTION} rad"),
            )
            .into());
        }
        if !(self.time_limit.is_finite() && self.time_limit > 0.0) {
            return Err(GmmError::Options {
                field: "time_limit",
                expected: "a finite time > 0 (s)",
                found: self.time_limit.to_string(),
            });
        }
        Ok(())
    }
}

/// Resamples a polyline at `step` spacing along its length (both ends kept).
pub fn resample(path: &[Vec<f64>], step: f64) -> Vec<Vec<f64>> {
    let Some(first) = path.first() else {
        return Vec::new();
    };
    let mut out = vec![first.clone()];
    let mut carried = 0.0; // distance travelled since the last emitted point
    for w in path.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let len = crate::joint_space::distance(a, b);
        let mut s = step - carried;
        while s <= len {
            let t = s / len;
            out.push(a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect());
            s += step;
        }
        carried = len - (s - step);
    }
    if let Some(last) = path.last() {
        if out.last() != Some(last) {
            out.push(last.clone());
        }
    }
    out
}

fn random_free(world: &mut World, rng: &mut ChaCha8Rng) -> Result<Vec<f64>, GmmError> {
    let bounds = world.bounds().to_vec();
    for _ in 0..10_000 {
        let q: Vec<f64> = bounds
            .iter()
            .map(|&(lo, hi)| rng.gen_range(lo..hi))
            .collect();
        if world
            .check(&q)
            .map_err(|e| GmmError::Training(e.to_string()))?
            == Validity::Valid
        {
            return Ok(q);
        }
    }
    Err(GmmError::Training(
        "no self-collision-free configuration in 10,000 draws".into(),
    ))
}

/// Resampled training paths, each a list of waypoints.
pub type Paths = Vec<Vec<Vec<f64>>>;

/// Plans `opts.paths` self-collision-free paths for `robot`; `progress(done)` is called after each.
/// Returns the resampled paths (failed queries are skipped) and the number of failures.
pub fn training_paths(
    robot: &Robot,
    opts: &PathOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Paths, usize), GmmError> {
    opts.validate("training paths")?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| GmmError::Training(format!("thread pool: {e}")))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<Option<Vec<Vec<f64>>>, GmmError>> = pool.install(|| {
        (0..opts.paths)
            .into_par_iter()
            .map_init(
                || World::new(robot).map_err(|e| GmmError::Training(e.to_string())),
                |world, i| {
                    let world = world
                        .as_mut()
                        .map_err(|e| GmmError::Training(e.to_string()))?;
                    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
                    rng.set_stream(i as u64);
                    let a = random_free(world, &mut rng)?;
                    let b = random_free(world, &mut rng)?;
                    let mut request = MotionRequest::new(None, a, b);
                    request.time_limit = opts.time_limit;
                    request.seed = rng.gen();
                    let result = plan_in_manifold(world, &request)
                        .map_err(|e| GmmError::Training(e.to_string()))?;
                    progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                    // A path that would resample to more than the limit is skipped (failed).
                    let waypoints = crate::joint_space::path_length(&result.path) / opts.resolution;
                    Ok(
                        (result.solved() && waypoints < crate::limits::MAX_PATH_WAYPOINTS as f64)
                            .then(|| resample(&result.path, opts.resolution)),
                    )
                },
            )
            .collect()
    });
    let mut paths = Vec::new();
    let mut failed = 0;
    for r in results {
        match r? {
            Some(p) => paths.push(p),
            None => failed += 1,
        }
    }
    Ok((paths, failed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resample_keeps_ends_and_spacing() {
        let path = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 0.55]];
        let r = resample(&path, 0.1);
        assert_eq!(r.first(), Some(&vec![0.0, 0.0]));
        assert_eq!(r.last(), Some(&vec![1.0, 0.55]));
        for w in r.windows(2).take(r.len() - 2) {
            let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            assert!(d <= 0.1 + 1e-9, "{d}");
        }
        assert_eq!(r.len(), 17); // 15.5 steps of 0.1 along 1.55, plus both ends
    }
}
