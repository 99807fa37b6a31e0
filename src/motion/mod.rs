//! Planning inside one manifold (paper Sec. III-A, V-A.3, V-B): one motion task → C++ (OMPL's
//! RRT-Connect on a `ProjectedStateSpace` or `AtlasStateSpace`, FCL collision checks) → a verified
//! path and the record of every sample.
//!
//! Entry points: [`plan_in_manifold`] with a [`MotionRequest`] (start, one or several goals, the
//! manifold's [`ConstraintSpec`] or none, [`SpaceKind`], [`Guidance`], time limit, seed) returns a
//! [`MotionResult`]; a failed search is a result ([`Outcome::Timeout`], [`Outcome::PathRejected`]),
//! bad input is a [`MotionError`].
//!
//! The [`crate::world::World`] passed in already holds the manifold's scene: the object attached to
//! the grasping link (grasp manifolds, [`World::attach_object`]) or placed (placement manifolds).
//! Without a constraint, or with one whose axes are all free, planning happens in the plain joint
//! space.
//!
//! # Sample records (paper Sec. V-A.3)
//! Every sample the planner draws is recorded *before projection* with one of
//! [`SampleStatus::Valid`], [`SampleStatus::EnvCollision`], [`SampleStatus::ObjectCollision`] or
//! [`SampleStatus::ConstraintViolated`] (collision-free but off the manifold). When a projection
//! ran (constrained space, sample not on the manifold yet), an *after projection* record follows
//! it immediately: [`SampleStatus::Valid`], [`SampleStatus::EnvCollision`],
//! [`SampleStatus::ObjectCollision`] or [`SampleStatus::ProjectionFailed`]. Samples that collide
//! before projection are projected too (the planner needs a state on the manifold), so they may
//! have an after-projection record as well.
//!
//! Mapping of the world's verdicts: joint-limit violations and self-collisions of a raw sample are
//! recorded as `EnvCollision` (the robot alone is infeasible there, whatever the co-parameter);
//! after projection, a configuration outside the joint limits counts as `ProjectionFailed` (the
//! projection did not reach a feasible point of the manifold) and a self-collision as
//! `EnvCollision`.
//!
//! # Paths
//! Every returned path is densified and re-checked in C++ before it is reported: a constrained
//! path follows the constrained space's geodesics and is subdivided (with projection) so that
//! consecutive waypoints differ by at most [`MotionOptions::waypoint_step`] per joint; the chords
//! between waypoints are checked every [`MotionOptions::check_step`] for collision and for
//! |F| ≤ tolerance (a chord that leaves the manifold gets projected midpoints). An unconstrained
//! path keeps its (simplified) waypoints, with straight chords checked the same way. A path that
//! fails is [`Outcome::PathRejected`] with the reason. Length = sum of the Euclidean joint-space
//! distances between consecutive waypoints.
//!
//! # Determinism
//! Samples come from [`GuidedSampler`]'s ChaCha generator seeded with [`MotionRequest::seed`]; the
//! trees use exact linear nearest-neighbour search and the path shortcuts a generator seeded from
//! the same seed, so a query that finishes within its time limit is repeatable, whatever else runs
//! in the process. (OMPL's process-wide seed is also re-seeded per query, for OMPL-internal draws
//! such as the atlas's chart index; those are repeatable only when no other query runs
//! concurrently.)

mod constraint;
mod guidance;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use constraint::{
    AxisKind, Cone, ConstraintSpec, Frame, AXES, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE,
    EQUALITY_BELOW, FREE_ORIENTATION_AT, FREE_POSITION_AT, TILT_AXIS, YAW_AXIS,
};
pub use guidance::{ChartSeed, DrawCounts, GaussianComponent, Guidance, GuidedSampler};

use crate::ffi;
use crate::world::{Validity, World, WorldError};

/// Errors of a motion request: the request cannot be planned as given.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// A configuration has the wrong number of values. Fix: give one value per joint, in the
    /// order of [`World::joint_names`].
    #[error("{what} has {got} values, expected {expected}")]
    Dof {
        /// Which configuration (`start`, `goal 2`, ...).
        what: String,
        /// Values given.
        got: usize,
        /// Values expected.
        expected: usize,
    },
    /// A configuration contains NaN or an infinity.
    #[error("{what} contains a value that is not a finite number")]
    NotFinite {
        /// Which configuration.
        what: String,
    },
    /// No goal configuration was given.
    #[error("the request has no goal configuration")]
    NoGoal,
    /// The constraint spec is malformed. Fix: correct the named field (DESIGN.md gives the shape).
    #[error("constraint `{field}`: {message}")]
    Constraint {
        /// The field (or the file, for a parse error).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The constraint has as many rows as the robot has joints: the manifold has no dimension.
    /// Fix: free an axis (e.g. a position axis or the rotation about the grasp axis).
    #[error("the constraint has {rows} rows but the robot only {dof} joints; free at least one more axis")]
    OverConstrained {
        /// Constrained rows.
        rows: usize,
        /// Joints.
        dof: usize,
    },
    /// The guidance is malformed. Fix: correct the named field.
    #[error("guidance `{field}`: {message}")]
    Guidance {
        /// The field, e.g. `components[2].cholesky`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// An option is out of range.
    #[error("option `{field}`: {message}")]
    Options {
        /// The option.
        field: String,
        /// What was expected.
        message: String,
    },
    /// The start configuration is invalid in the world (limits or collision).
    #[error("{message}")]
    StartInvalid {
        /// The verdict.
        status: Validity,
        /// The shim's description, with the colliding pairs.
        message: String,
    },
    /// A goal configuration is invalid in the world.
    #[error("{message}")]
    GoalInvalid {
        /// Index of the goal.
        index: usize,
        /// The verdict.
        status: Validity,
        /// The shim's description, with the colliding pairs.
        message: String,
    },
    /// The start is not on the manifold (|F| > tolerance). Fix: project it, or plan from a
    /// configuration that satisfies the constraint.
    #[error("the start is off the manifold: |F| = {violation:.3e} > tolerance {tolerance:.1e}")]
    StartOffManifold {
        /// |F(start)|.
        violation: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// A goal is not on the manifold.
    #[error("goal {index} is off the manifold: |F| = {violation:.3e} > tolerance {tolerance:.1e}")]
    GoalOffManifold {
        /// Index of the goal.
        index: usize,
        /// |F(goal)|.
        violation: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// No atlas chart can be made at the start or a goal (the constraint Jacobian is rank
    /// deficient there). Fix: use the projected space, or move the endpoint off the singularity.
    #[error("degenerate chart: {0}")]
    DegenerateChart(String),
    /// A world query failed.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The C++ shim reported an error (OMPL, FCL), with its context.
    #[error("{0}")]
    Shim(String),
}

impl From<cxx::Exception> for MotionError {
    fn from(e: cxx::Exception) -> Self {
        MotionError::Shim(e.what().to_owned())
    }
}

/// The constrained state space that plans (ignored without a constraint).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpaceKind {
    /// OMPL's `ProjectedStateSpace`: ambient samples projected by Newton's method.
    #[default]
    Projected,
    /// OMPL's `AtlasStateSpace`: charts anchored at the start, the goals and the guidance's chart
    /// origins.
    Atlas,
}

impl SpaceKind {
    /// The name used by the CLI.
    pub fn as_str(self) -> &'static str {
        match self {
            SpaceKind::Projected => "projected",
            SpaceKind::Atlas => "atlas",
        }
    }
}

/// Parameters of OMPL's `AtlasStateSpace`; defaults from `reference/implementation-facts.md`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AtlasOptions {
    /// Largest distance between a chart and the manifold in its validity region. Default 0.4.
    pub epsilon: f64,
    /// Chart radius. Default 0.4.
    pub rho: f64,
    /// Largest angle between a chart and the manifold (rad). Default π/8.
    pub alpha: f64,
    /// Exploration bias in [0, 1). Default 0.75; the sampling radius ρ_s = ρ / (1 − exploration)^(1/k).
    pub exploration: f64,
    /// Charts one extension may create. Default 200.
    pub max_charts_per_extension: u32,
    /// Whether charts are separated by half-spaces. Default true.
    pub separate: bool,
}

impl Default for AtlasOptions {
    fn default() -> Self {
        AtlasOptions {
            epsilon: 0.4,
            rho: 0.4,
            alpha: std::f64::consts::PI / 8.0,
            exploration: 0.75,
            max_charts_per_extension: 200,
            separate: true,
        }
    }
}

/// Tunables of one planning query. `impl Default` is the one place the numbers are written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionOptions {
    /// Projection tolerance on |F| (m, rad). Default 1e-4 (OMPL's default).
    pub tolerance: f64,
    /// Newton iterations of one projection. Default 600 (reference code).
    pub max_iterations: u32,
    /// RRT-Connect range (rad, joint-space distance); 0 = OMPL's default (0.2 × the space's
    /// extent). Default 0.5, measured on the slide-cup task (`benchmarks/motion.rs`).
    pub range: f64,
    /// Step of the constrained space's geodesics (rad). Default 0.05 (OMPL's default).
    pub delta: f64,
    /// Largest change of any joint between returned waypoints of a constrained path (rad).
    /// Default 0.02.
    pub waypoint_step: f64,
    /// Largest change of any joint between states of the dense re-check (rad). Default 0.01.
    pub check_step: f64,
    /// Shortcut the path in the planning space (random pairs of path states joined by the
    /// space's motion check, at most 400 attempts, within the time limit). Default true.
    pub simplify: bool,
    /// Atlas parameters.
    pub atlas: AtlasOptions,
}

impl Default for MotionOptions {
    fn default() -> Self {
        MotionOptions {
            tolerance: DEFAULT_TOLERANCE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            range: 0.5,
            delta: 0.05,
            waypoint_step: 0.02,
            check_step: 0.01,
            simplify: true,
            atlas: AtlasOptions::default(),
        }
    }
}

/// One motion task in one manifold.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionRequest {
    /// The manifold's pose constraint; `None` = the robot is free.
    pub constraint: Option<ConstraintSpec>,
    /// Start configuration (on the manifold).
    pub start: Vec<f64>,
    /// Goal configurations (on the manifold); the first one reached ends the search.
    pub goals: Vec<Vec<f64>>,
    /// The constrained state space.
    pub space: SpaceKind,
    /// Wall-clock limit of the search (s). Default 1.0 (reference code).
    pub time_limit: f64,
    /// Seed of every random decision of the query.
    pub seed: u64,
    /// Where samples come from besides the uniform distribution.
    pub guidance: Guidance,
    /// Tunables.
    pub options: MotionOptions,
}

impl MotionRequest {
    /// A request from `start` to `goal` with defaults: projected space, 1 s, seed 0, no guidance.
    pub fn new(
        constraint: Option<ConstraintSpec>,
        start: Vec<f64>,
        goal: Vec<f64>,
    ) -> MotionRequest {
        MotionRequest {
            constraint,
            start,
            goals: vec![goal],
            space: SpaceKind::Projected,
            time_limit: 1.0,
            seed: 0,
            guidance: Guidance::default(),
            options: MotionOptions::default(),
        }
    }
}

/// Whether a record was taken before or after projection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// The raw sample.
    Before,
    /// The sample after projection onto the manifold.
    After,
}

/// Status of a sample (paper Sec. V-A.3). See the module documentation for the mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleStatus {
    /// Collision-free and on the manifold.
    Valid,
    /// The robot collides with the environment (or itself, or is outside its joint limits).
    EnvCollision,
    /// The object collides with the robot or the environment.
    ObjectCollision,
    /// Collision-free but off the manifold (before projection only).
    ConstraintViolated,
    /// The projection did not reach a feasible point of the manifold (after projection only).
    ProjectionFailed,
}

impl SampleStatus {
    /// All statuses, in code order.
    pub const ALL: [SampleStatus; 5] = [
        SampleStatus::Valid,
        SampleStatus::EnvCollision,
        SampleStatus::ObjectCollision,
        SampleStatus::ConstraintViolated,
        SampleStatus::ProjectionFailed,
    ];

    /// The name used in JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            SampleStatus::Valid => "valid",
            SampleStatus::EnvCollision => "env_collision",
            SampleStatus::ObjectCollision => "object_collision",
            SampleStatus::ConstraintViolated => "constraint_violated",
            SampleStatus::ProjectionFailed => "projection_failed",
        }
    }

    fn from_code(c: u8) -> SampleStatus {
        SampleStatus::ALL
            .get(usize::from(c))
            .copied()
            .unwrap_or(SampleStatus::ProjectionFailed)
    }
}

/// One record: a view into [`SampleRecords`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleRecord<'a> {
    /// The configuration.
    pub q: &'a [f64],
    /// Before or after projection.
    pub stage: Stage,
    /// Its status.
    pub status: SampleStatus,
}

/// Every sample of one query, in drawing order, in one flat buffer (stride = dof); an
/// after-projection record immediately follows the before-projection record of its sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampleRecords {
    dof: usize,
    q: Vec<f64>,
    tags: Vec<u8>,
}

impl SampleRecords {
    /// No records, of configurations with `dof` joints.
    pub fn with_dof(dof: usize) -> SampleRecords {
        SampleRecords {
            dof,
            ..Default::default()
        }
    }

    /// Appends a record; an [`Stage::After`] record must follow the [`Stage::Before`] record of
    /// its sample. Says what is wrong when `q` has the wrong length or the order is broken.
    pub fn push(&mut self, q: &[f64], stage: Stage, status: SampleStatus) -> Result<(), String> {
        if q.len() != self.dof {
            return Err(format!(
                "a sample has {} values, expected {}",
                q.len(),
                self.dof
            ));
        }
        if stage == Stage::After && self.tags.last().is_none_or(|&t| t >= 8) {
            return Err(
                "an after-projection record must follow its before-projection record".into(),
            );
        }
        self.q.extend_from_slice(q);
        self.tags
            .push(status as u8 + if stage == Stage::After { 8 } else { 0 });
        Ok(())
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.tags.len()
    }

    /// Joints per configuration.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Every record's configuration, one after the other (`dof()` values each, in record
    /// order): the rows of [`crate::gmm::Gmm::try_predict_rows`].
    pub fn configurations(&self) -> &[f64] {
        &self.q
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.tags.is_empty()
    }

    /// Record `i`.
    pub fn get(&self, i: usize) -> Option<SampleRecord<'_>> {
        let tag = *self.tags.get(i)?;
        let q = self.q.get(i * self.dof..(i + 1) * self.dof)?;
        let stage = if tag >= 8 {
            Stage::After
        } else {
            Stage::Before
        };
        Some(SampleRecord {
            q,
            stage,
            status: SampleStatus::from_code(tag % 8),
        })
    }

    /// All records in order.
    pub fn iter(&self) -> impl Iterator<Item = SampleRecord<'_>> + '_ {
        (0..self.len()).filter_map(move |i| self.get(i))
    }

    /// Counts per stage and status.
    pub fn counts(&self) -> SampleCounts {
        let mut c = SampleCounts::default();
        let mut pending: Option<SampleStatus> = None;
        for r in self.iter() {
            match r.stage {
                Stage::Before => {
                    c.before[r.status as usize] += 1;
                    if let Some(s) = pending.replace(r.status) {
                        c.last[s as usize] += 1;
                    }
                }
                Stage::After => {
                    c.after[r.status as usize] += 1;
                    pending = None;
                    c.last[r.status as usize] += 1;
                }
            }
        }
        if let Some(s) = pending {
            c.last[s as usize] += 1;
        }
        c
    }
}

/// Sample counts of one query.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SampleCounts {
    /// Before-projection records per status (index = status code).
    pub before: [usize; 5],
    /// After-projection records per status.
    pub after: [usize; 5],
    /// Per sample, its last status (after projection when it was projected).
    pub last: [usize; 5],
}

impl SampleCounts {
    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.before.iter().sum()
    }

    /// Before-projection records with `status`.
    pub fn before(&self, status: SampleStatus) -> usize {
        self.before[status as usize]
    }

    /// After-projection records with `status`.
    pub fn after(&self, status: SampleStatus) -> usize {
        self.after[status as usize]
    }

    /// Samples whose last status is `status`.
    pub fn last(&self, status: SampleStatus) -> usize {
        self.last[status as usize]
    }

    /// `{status: count}` of one of the arrays, zero counts omitted.
    pub fn to_map(counts: &[usize; 5]) -> BTreeMap<&'static str, usize> {
        SampleStatus::ALL
            .iter()
            .zip(counts)
            .filter(|(_, &n)| n > 0)
            .map(|(s, &n)| (s.as_str(), n))
            .collect()
    }
}

/// How a search ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum Outcome {
    /// A path was found and passed the dense re-check.
    Solved,
    /// No path within the time limit.
    Timeout,
    /// A path was found but failed the dense re-check (or could not be densified).
    PathRejected {
        /// Why, naming the segment and the failed test.
        reason: String,
    },
}

/// The result of one query: a verified path or a failure, and every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionResult {
    /// How the search ended.
    pub outcome: Outcome,
    /// Waypoints from the start to the reached goal (empty unless solved).
    pub path: Vec<Vec<f64>>,
    /// Index of the reached goal.
    pub goal_index: Option<usize>,
    /// Sum of joint-space segment lengths of `path` (rad).
    pub length: f64,
    /// Wall-clock time of the whole query, including densification and re-checks (s).
    pub time_s: f64,
    /// Every sample with its status.
    pub samples: SampleRecords,
    /// Draws per kind (uniform, Gaussian, chart).
    pub draws: DrawCounts,
    /// Per chart seed of the guidance: whether a chart could be made there (origin projected,
    /// Jacobian of full rank).
    pub charts_usable: Vec<bool>,
    /// Charts of the atlas at the end of the search (0 for the projected space).
    pub atlas_charts: usize,
    /// States in RRT-Connect's two trees at the end of the search (0 when nothing was searched,
    /// or an application's motion planner did not say). Against [`DrawCounts`] it shows how the
    /// trees grew: at most a few states per draw, unless extensions make no progress.
    pub tree_states: usize,
}

impl MotionResult {
    /// Whether a verified path was found.
    pub fn solved(&self) -> bool {
        self.outcome == Outcome::Solved
    }
}

fn validity_from_ffi(v: ffi::Validity) -> Validity {
    match v {
        ffi::Validity::Valid => Validity::Valid,
        ffi::Validity::JointLimits => Validity::JointLimits,
        ffi::Validity::SelfCollision => Validity::SelfCollision,
        ffi::Validity::EnvCollision => Validity::EnvCollision,
        _ => Validity::ObjectCollision,
    }
}

fn positive(field: &str, v: f64) -> Result<(), MotionError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(MotionError::Options {
            field: field.to_owned(),
            message: format!("{v} must be a positive number"),
        })
    }
}

fn validate_options(r: &MotionRequest) -> Result<(), MotionError> {
    let o = &r.options;
    positive("time_limit", r.time_limit)?;
    positive("tolerance", o.tolerance)?;
    positive("delta", o.delta)?;
    positive("waypoint_step", o.waypoint_step)?;
    positive("check_step", o.check_step)?;
    if !(o.range.is_finite() && o.range >= 0.0) {
        return Err(MotionError::Options {
            field: "range".into(),
            message: format!("{} must be >= 0", o.range),
        });
    }
    if o.max_iterations == 0 {
        return Err(MotionError::Options {
            field: "max_iterations".into(),
            message: "must be positive".into(),
        });
    }
    let a = &o.atlas;
    positive("atlas.epsilon", a.epsilon)?;
    positive("atlas.rho", a.rho)?;
    if !(a.alpha > 0.0 && a.alpha < std::f64::consts::FRAC_PI_2) {
        return Err(MotionError::Options {
            field: "atlas.alpha".into(),
            message: "must be in (0, π/2)".into(),
        });
    }
    if !(0.0..1.0).contains(&a.exploration) {
        return Err(MotionError::Options {
            field: "atlas.exploration".into(),
            message: "must be in [0, 1)".into(),
        });
    }
    Ok(())
}

/// Plans one motion task inside one manifold (paper Sec. III-A; the samples feed Sec. V-A.3).
///
/// # Behavior
/// Validates the request, then runs OMPL's RRT-Connect in C++: on the constrained space of
/// `request.space` when the constraint has rows, otherwise in the joint space. Samples are drawn
/// by a `GuidedStateSampler` from `request.guidance`; for the atlas space, charts are anchored at
/// the start, the goals and the guidance's chart origins (origins are projected first; degenerate
/// ones are skipped and reported in [`MotionResult::charts_usable`]). The found path is simplified,
/// densified and re-checked (module docs).
///
/// # Returns
/// A [`MotionResult`] whose outcome is `Solved`, `Timeout` or `PathRejected`; the sample records
/// are filled in every case.
///
/// # Errors
/// [`MotionError`] for a request that cannot be planned: wrong joint counts, a start or goal in
/// collision or off the manifold, a degenerate chart at an endpoint, a malformed constraint or
/// guidance, or a failure inside OMPL.
///
/// # Example
/// ```no_run
/// use foliated::motion::{plan_in_manifold, MotionRequest};
/// use foliated::world::{Robot, World};
/// let robot = Robot::resolve("fetch", None)?;
/// let mut world = World::new(&robot)?;
/// let start = robot.srdf.initial.clone();
/// let mut goal = start.clone();
/// goal[0] += 0.5;
/// let result = plan_in_manifold(&mut world, &MotionRequest::new(None, start, goal))?;
/// println!("{:?} in {:.3} s, {} waypoints", result.outcome, result.time_s, result.path.len());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn plan_in_manifold(
    world: &mut World,
    request: &MotionRequest,
) -> Result<MotionResult, MotionError> {
    let dof = world.dof();
    constraint::check_dof("start", &request.start, world)?;
    if request.goals.is_empty() {
        return Err(MotionError::NoGoal);
    }
    for (i, g) in request.goals.iter().enumerate() {
        constraint::check_dof(&format!("goal {i}"), g, world)?;
    }
    validate_options(request)?;
    request.guidance.validate(dof)?;
    let o = &request.options;

    let (constrained, data) = match &request.constraint {
        Some(spec) => {
            let link = spec.validate(world)?;
            let rows = spec.codimension(dof);
            if rows >= dof {
                return Err(MotionError::OverConstrained { rows, dof });
            }
            (
                rows > 0,
                spec.to_ffi(link, dof, o.tolerance, o.max_iterations),
            )
        }
        None => (
            false,
            ConstraintSpec::free().to_ffi(0, dof, o.tolerance, o.max_iterations),
        ),
    };

    let mut sampler = GuidedSampler::new(&request.guidance, world.bounds(), request.seed);
    let req = ffi::PlanRequest {
        constrained,
        constraint: data,
        space: match request.space {
            SpaceKind::Projected => ffi::SpaceKind::Projected,
            SpaceKind::Atlas => ffi::SpaceKind::Atlas,
        },
        start: request.start.clone(),
        goals: request.goals.concat(),
        chart_origins: request
            .guidance
            .charts
            .iter()
            .flat_map(|c| c.origin.iter().copied())
            .collect(),
        time_limit: request.time_limit,
        seed: request.seed,
        range: o.range,
        delta: o.delta,
        waypoint_step: o.waypoint_step,
        check_step: o.check_step,
        simplify: o.simplify,
        atlas: ffi::AtlasParams {
            epsilon: o.atlas.epsilon,
            rho: o.atlas.rho,
            alpha: o.atlas.alpha,
            exploration: o.atlas.exploration,
            max_charts_per_extension: o.atlas.max_charts_per_extension,
            separate: o.atlas.separate,
        },
        record_capacity: 4096,
    };
    let reply = ffi::plan_in_manifold(world.shim_mut(), &req, &mut sampler)?;

    let outcome = match reply.status {
        ffi::PlanStatus::Solved => Outcome::Solved,
        ffi::PlanStatus::Timeout => Outcome::Timeout,
        ffi::PlanStatus::PathRejected => Outcome::PathRejected {
            reason: reply.message.clone(),
        },
        ffi::PlanStatus::StartInvalid => {
            return Err(MotionError::StartInvalid {
                status: validity_from_ffi(reply.validity),
                message: reply.message,
            })
        }
        ffi::PlanStatus::GoalInvalid => {
            return Err(MotionError::GoalInvalid {
                index: reply.index,
                status: validity_from_ffi(reply.validity),
                message: reply.message,
            })
        }
        ffi::PlanStatus::StartOffManifold => {
            return Err(MotionError::StartOffManifold {
                violation: reply.violation,
                tolerance: o.tolerance,
            })
        }
        ffi::PlanStatus::GoalOffManifold => {
            return Err(MotionError::GoalOffManifold {
                index: reply.index,
                violation: reply.violation,
                tolerance: o.tolerance,
            })
        }
        ffi::PlanStatus::DegenerateChart => {
            return Err(MotionError::DegenerateChart(reply.message))
        }
        _ => {
            return Err(MotionError::Shim(format!(
                "plan_in_manifold: {}",
                reply.message
            )))
        }
    };
    let path: Vec<Vec<f64>> = reply.path.chunks(dof).map(<[f64]>::to_vec).collect();
    let length = crate::joint_space::path_length(&path);
    Ok(MotionResult {
        goal_index: (outcome == Outcome::Solved).then_some(reply.index),
        outcome,
        path,
        length,
        time_s: reply.time_s,
        samples: SampleRecords {
            dof,
            q: reply.record_q,
            tags: reply.record_tag,
        },
        draws: sampler.counts(),
        charts_usable: reply.charts_usable.iter().map(|&u| u == 1).collect(),
        atlas_charts: reply.atlas_charts,
        tree_states: reply.tree_states,
    })
}

impl ConstraintSpec {
    /// A spec with every axis free (no rows), used where the bridge needs a constraint value.
    fn free() -> ConstraintSpec {
        ConstraintSpec {
            link: String::new(),
            object_in_link: Frame::identity(),
            reference: Frame::identity(),
            position_tolerance: None,
            orientation_tolerance: None,
            tilt_tolerance: None,
            yaw_tolerance: None,
        }
    }

    /// Attaches `world`'s manipulated object to this constraint's link with `object_in_link`: the
    /// world of a grasp manifold.
    pub fn hold_object(&self, world: &mut World) -> Result<(), MotionError> {
        let link = self.validate(world)?;
        world.attach_object(link, &self.object_in_link.to_isometry())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_counts_pair_after_with_before() {
        // Samples: valid; constraint-violated then projected valid; env; constraint-violated then failed.
        let r = SampleRecords {
            dof: 1,
            q: vec![0.0; 6],
            tags: vec![0, 3, 8, 1, 3, 8 + 4],
        };
        let c = r.counts();
        assert_eq!(c.samples(), 4);
        assert_eq!(c.before(SampleStatus::ConstraintViolated), 2);
        assert_eq!(c.after(SampleStatus::Valid), 1);
        assert_eq!(c.after(SampleStatus::ProjectionFailed), 1);
        assert_eq!(c.last(SampleStatus::Valid), 2);
        assert_eq!(c.last(SampleStatus::EnvCollision), 1);
        assert_eq!(c.last(SampleStatus::ProjectionFailed), 1);
        assert_eq!(r.get(2).map(|x| x.stage), Some(Stage::After));
    }

    #[test]
    fn constraint_spec_reads_the_design_shape() {
        let text = r#"{"link": "gripper_link",
            "object_in_link": {"translation": [0, 0, -0.06], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
            "reference": {"translation": [0.68, -0.55, 0.78], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
            "position_tolerance": [null, null, 0.0008],
            "orientation_tolerance": [0.01, 0.01, 0.01]}"#;
        let c = ConstraintSpec::from_json("c.json", text).unwrap();
        assert_eq!(c.rows(), 4);
        assert_eq!(c.axes()[2], AxisKind::Equality);
        assert_eq!(c.axes()[0], AxisKind::Free);
        assert_eq!(c.axes()[3], AxisKind::Band(0.01));
        let back: ConstraintSpec =
            serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
        let mut wide = c.clone();
        wide.position_tolerance = Some([Some(0.05), Some(20.0), None]);
        wide.orientation_tolerance = None;
        assert_eq!(wide.axes()[0], AxisKind::Band(0.05));
        assert_eq!(wide.rows(), 1);
        assert!(ConstraintSpec::from_json("c.json", r#"{"link": "x"}"#).is_err());
    }
}
