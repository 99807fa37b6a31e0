//! The independent check of a solution (`foliated verify`, and every planner's result before it
//! counts as a success).
//!
//! A solution is a chain of segments, each a path of waypoints inside one manifold. The check:
//! the chain begins at the start and ends at the goal; consecutive segments meet at an
//! intersection of their two manifolds; each segment's constraint is its manifold's; and along
//! every chord between waypoints, densely (every [`VerifyOptions::step`] rad per joint), each
//! state is inside the joint limits, collision-free and, in a constrained manifold, on the
//! constraint within [`VerifyOptions::tolerance`].
//!
//! The kinematics and the collision shapes are the verifier's own (`model`: the URDF read in
//! Rust, shapes in parry), not the C++ world's (urdfdom, FCL) that planned the path. Given that
//! world too, [`Verifier::verify`] asks FCL for its verdict at every state and reports where the
//! two engines disagree by more than [`DISAGREEMENT_M`].
//!
//! ```no_run
//! use foliated::verify::{Verifier, VerifyOptions};
//! # fn f(robot: &foliated::world::Robot, scene: &foliated::world::Scene,
//! #      problem: &foliated::foliation::Problem, segments: &[foliated::planners::Segment])
//! #      -> Result<(), foliated::verify::VerifyError> {
//! let mut verifier = Verifier::new(robot, scene)?;
//! let (start, goal) = &problem.start_goal[0];
//! let report = verifier.verify(problem, start, goal, segments, &VerifyOptions::default(), None)?;
//! println!("valid: {}, {} states checked", report.valid, report.states_checked);
//! # Ok(()) }
//! ```

pub(crate) mod model;
mod stl;

use nalgebra::Isometry3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query;
use serde::Serialize;

use crate::foliation::{Endpoint, ManifoldId, ObjectState, Problem};
use crate::planners::{close, Segment};
use crate::world::{Robot, Scene, Validity, World};
use model::{Body, RobotModel, SceneModel};

/// The collision engine the verifier uses, as reported.
pub const COLLISION_ENGINE: &str = "parry3d-f64 0.21";
/// Contact depth or clearance (m) beyond which parry and FCL disagreeing is reported.
pub const DISAGREEMENT_M: f64 = 1e-6;
/// Constraint violation |F| (m, rad beyond the tolerance band) a verified state may have: ten
/// times the projection tolerance.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// Largest joint step (rad) between checked states along a chord.
pub const DEFAULT_STEP: f64 = 0.01;

/// Errors that stop a check before it can give a verdict (a verdict itself is a [`Report`]).
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The robot or scene model could not be built for the verifier.
    #[error("{file}: {message}")]
    Model {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// The check options are out of range.
    #[error("verify options: `{field}`: {message}")]
    Options {
        /// The option.
        field: &'static str,
        /// What was expected.
        message: String,
    },
    /// The FCL world failed while being compared.
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
}

/// How densely and how tightly to check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyOptions {
    /// Largest |F| accepted at a state of a constrained segment. Default [`DEFAULT_TOLERANCE`].
    pub tolerance: f64,
    /// Largest joint step between checked states (rad). Default [`DEFAULT_STEP`].
    pub step: f64,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            tolerance: DEFAULT_TOLERANCE,
            step: DEFAULT_STEP,
        }
    }
}

/// Where along a solution a state is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Place {
    /// The solution as a whole (start, goal).
    Solution,
    /// Between two segments.
    Junction {
        /// The earlier segment.
        segment: usize,
    },
    /// A waypoint.
    Waypoint {
        /// Segment index.
        segment: usize,
        /// Waypoint index in the segment.
        waypoint: usize,
    },
    /// A state on the chord from waypoint `from` to `from + 1`, at fraction `t`.
    Chord {
        /// Segment index.
        segment: usize,
        /// The chord's first waypoint.
        from: usize,
        /// Fraction along the chord, in (0, 1).
        t: f64,
    },
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Place::Solution => write!(f, "the solution"),
            Place::Junction { segment } => write!(f, "segments {segment} and {}", segment + 1),
            Place::Waypoint { segment, waypoint } => {
                write!(f, "segment {segment} waypoint {waypoint}")
            }
            Place::Chord { segment, from, t } => write!(
                f,
                "segment {segment} between waypoints {from} and {} (t = {t:.3})",
                from + 1
            ),
        }
    }
}

/// What failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// The solution has no segments, or a segment no waypoints.
    Empty,
    /// A waypoint has the wrong number of values or a value that is not finite.
    Configuration,
    /// The first segment does not begin at the start (manifold and configuration).
    Start,
    /// The last segment does not end at the goal.
    Goal,
    /// Consecutive segments do not share their junction configuration.
    Chain,
    /// Consecutive segments meet outside every intersection of their manifolds.
    Intersection,
    /// A segment's stated constraint is not its manifold's.
    Manifold,
    /// A joint value beyond its limit.
    JointLimits,
    /// Two robot links collide.
    SelfCollision,
    /// The robot collides with an obstacle.
    EnvCollision,
    /// The object collides with the robot or an obstacle it must not touch.
    ObjectCollision,
    /// The constraint is violated beyond the tolerance.
    Constraint,
}

/// The first thing that failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// Where.
    pub place: Place,
    /// What.
    pub failure: Failure,
    /// By how much: |F| for a constraint, penetration depth (m) for a collision, the excess (rad
    /// or m) for a joint limit.
    pub amount: Option<f64>,
    /// One line for people, naming the place, the failure and the pair or joint.
    pub message: String,
}

/// A state where parry and FCL give different verdicts by more than [`DISAGREEMENT_M`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Disagreement {
    /// Where.
    pub place: Place,
    /// FCL's verdict (the planner's world).
    pub fcl: Validity,
    /// parry's verdict (the verifier's).
    pub parry: Validity,
    /// The pair the engines disagree on.
    pub pair: (String, String),
    /// parry's penetration depth (when parry sees the contact) or clearance (when only FCL
    /// does), m.
    pub magnitude_m: f64,
}

/// What a check found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Whether the solution holds.
    pub valid: bool,
    /// The first violation (`None` when valid).
    pub violation: Option<Violation>,
    /// The verifier's collision engine ([`COLLISION_ENGINE`]).
    pub collision_engine: &'static str,
    /// States checked (waypoints and chord states).
    pub states_checked: usize,
    /// Largest |F| over the constrained states checked (0 when none is constrained).
    pub worst_constraint_excess: f64,
    /// Smallest distance (m) between any pair checked, over all states checked (`None` when no
    /// pair was checked).
    pub min_clearance: Option<f64>,
    /// Whether FCL's verdicts were compared.
    pub fcl_compared: bool,
    /// Where parry and FCL disagree (at most [`MAX_DISAGREEMENTS`] listed).
    pub disagreements: Vec<Disagreement>,
    /// The options of the check.
    pub step: f64,
    /// The constraint tolerance of the check.
    pub tolerance: f64,
}

/// Most disagreements a report lists.
pub const MAX_DISAGREEMENTS: usize = 100;

impl Report {
    /// The violation as one line, `None` when valid.
    pub fn error(&self) -> Option<String> {
        self.violation.as_ref().map(|v| v.message.clone())
    }
}

/// Where the object is in a manifold.
#[derive(Debug, Clone, Copy)]
enum ObjectFrame {
    /// Placed at a pose in the root frame.
    Placed(Isometry3<f64>),
    /// Held by a link with a fixed transform.
    Held(usize, Isometry3<f64>),
}

/// parry's verdict on one state: the first failing category, with its pair and depth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The first failing category (joint limits, self, environment, object), or valid.
    pub status: Validity,
    /// The deepest pair of that category (a joint and `"limit"` for joint limits).
    pub pair: Option<(String, String)>,
    /// Its penetration depth (m), or how far beyond the limit.
    pub depth: f64,
}

/// The verifier: the robot and scene rebuilt in parry, and buffers for checking states.
pub struct Verifier {
    robot: RobotModel,
    scene: SceneModel,
    poses: Vec<Isometry3<f64>>,
    robot_at: Vec<(Isometry3<f64>, Aabb)>,
    object_at: Vec<(Isometry3<f64>, Aabb)>,
    obstacle_at: Vec<(Isometry3<f64>, Aabb)>,
    min_clearance: f64,
}

/// Distance between two boxes (0 when they overlap).
fn aabb_gap(a: &Aabb, b: &Aabb) -> f64 {
    let mut s = 0.0;
    for k in 0..3 {
        let g = (a.mins[k] - b.maxs[k]).max(b.mins[k] - a.maxs[k]).max(0.0);
        s += g * g;
    }
    s.sqrt()
}

/// A body and its pose and bounding box in the current state.
type BodyAt<'a> = (&'a Body, &'a (Isometry3<f64>, Aabb));

fn posed(body: &Body, frame: &Isometry3<f64>) -> (Isometry3<f64>, Aabb) {
    let pose = frame * body.local;
    (pose, body.shape.compute_aabb(&pose))
}

/// parry's distance between two posed bodies; 0 when they touch or overlap. Shapes parry cannot
/// pair (none of ours) count as touching, so nothing unchecked passes.
fn distance(a: &Body, pa: &Isometry3<f64>, b: &Body, pb: &Isometry3<f64>) -> f64 {
    query::distance(pa, &*a.shape.0, pb, &*b.shape.0).unwrap_or(0.0)
}

/// parry's penetration depth of two touching bodies (0 when merely touching).
fn depth(a: &Body, pa: &Isometry3<f64>, b: &Body, pb: &Isometry3<f64>) -> f64 {
    match query::contact(pa, &*a.shape.0, pb, &*b.shape.0, 0.0) {
        Ok(Some(c)) => (-c.dist).max(0.0),
        _ => 0.0,
    }
}

impl Verifier {
    /// The verifier of a robot in a scene.
    ///
    /// # Errors
    /// [`VerifyError::Model`] naming the file when the URDF, the scene or a mesh cannot be
    /// rebuilt in parry.
    pub fn new(robot: &Robot, scene: &Scene) -> Result<Verifier, VerifyError> {
        Ok(Verifier {
            robot: RobotModel::new(robot)?,
            scene: SceneModel::new(scene)?,
            poses: Vec::new(),
            robot_at: Vec::new(),
            object_at: Vec::new(),
            obstacle_at: Vec::new(),
            min_clearance: f64::INFINITY,
        })
    }

    /// Joint names of the verifier's model, in configuration order.
    pub fn joints(&self) -> &[String] {
        &self.robot.joints
    }

    /// Link poses from the verifier's own forward kinematics, by link name (for cross-checks).
    pub fn link_pose(&mut self, q: &[f64], link: &str) -> Option<Isometry3<f64>> {
        let l = self.robot.link(link)?;
        if q.len() != self.robot.joints.len() {
            return None;
        }
        self.robot.forward(q, &mut self.poses);
        Some(self.poses[l])
    }

    fn object_frame(&self, problem: &Problem, m: ManifoldId) -> Option<ObjectFrame> {
        let f = problem.foliations.get(m.foliation.0)?;
        if m.co_parameter >= f.len() {
            return None;
        }
        Some(match problem.object_state(m) {
            ObjectState::Placed(pose) => ObjectFrame::Placed(pose),
            ObjectState::Held(t) => ObjectFrame::Held(self.robot.link(&problem.end_effector)?, t),
            // The verifier has no application to ask: the object stays where the scene puts it.
            ObjectState::Application => ObjectFrame::Placed(self.scene.object_placement),
        })
    }

    /// parry's verdict at `q` (poses computed), the categories tested in the C++ world's order.
    /// Tracks the smallest clearance seen.
    fn collide(&mut self, q: &[f64], object: ObjectFrame) -> Verdict {
        for (j, &v) in q.iter().enumerate() {
            let (lo, hi) = self.robot.bounds[j];
            if !(v >= lo - 1e-9 && v <= hi + 1e-9) {
                return Verdict {
                    status: Validity::JointLimits,
                    pair: Some((self.robot.joints[j].clone(), "limit".into())),
                    depth: (lo - v).max(v - hi),
                };
            }
        }
        self.robot.forward(q, &mut self.poses);
        self.robot_at.clear();
        for b in &self.robot.bodies {
            self.robot_at.push(posed(b, &self.poses[b.link]));
        }
        let frame = match object {
            ObjectFrame::Placed(p) => p,
            ObjectFrame::Held(l, t) => self.poses[l] * t,
        };
        let held = match object {
            ObjectFrame::Held(l, _) => Some(l),
            ObjectFrame::Placed(_) => None,
        };
        self.object_at.clear();
        for b in &self.scene.object {
            self.object_at.push(posed(b, &frame));
        }
        if self.obstacle_at.len() != self.scene.obstacles.len() {
            self.obstacle_at = self
                .scene
                .obstacles
                .iter()
                .map(|b| posed(b, &Isometry3::identity()))
                .collect();
        }
        let rb = &self.robot.bodies;
        let pairs_self = self
            .robot
            .self_pairs
            .iter()
            .map(|&(i, j)| ((&rb[i], &self.robot_at[i]), (&rb[j], &self.robot_at[j])));
        let mut min = self.min_clearance;
        let mut check = |pairs: &mut dyn Iterator<Item = (BodyAt, BodyAt)>,
                         status: Validity|
         -> Option<Verdict> {
            let mut hit: Option<Verdict> = None;
            for ((a, (pa, ba)), (b, (pb, bb))) in pairs {
                let gap = aabb_gap(ba, bb);
                if gap > 0.0 && gap >= min {
                    continue;
                }
                let d = distance(a, pa, b, pb);
                min = min.min(d);
                if d <= 0.0 {
                    let depth = depth(a, pa, b, pb);
                    if hit.as_ref().is_none_or(|h| depth > h.depth) {
                        hit = Some(Verdict {
                            status,
                            pair: Some((a.owner.clone(), b.owner.clone())),
                            depth,
                        });
                    }
                }
            }
            hit
        };
        let gripper = &self.robot.gripper;
        let mut verdict = check(&mut pairs_self.into_iter(), Validity::SelfCollision);
        if verdict.is_none() {
            let mut env = rb.iter().zip(&self.robot_at).flat_map(|r| {
                self.scene
                    .obstacles
                    .iter()
                    .zip(&self.obstacle_at)
                    .map(move |o| (r, o))
            });
            verdict = check(&mut env, Validity::EnvCollision);
        }
        if verdict.is_none() {
            let robot_side = rb
                .iter()
                .zip(&self.robot_at)
                .filter(|(b, _)| !gripper[b.link] && Some(b.link) != held);
            let obstacle_side = self
                .scene
                .obstacles
                .iter()
                .zip(&self.obstacle_at)
                .zip(&self.scene.object_allowed)
                .filter(|(_, allowed)| !**allowed)
                .map(|(o, _)| o);
            let mut obj = self.scene.object.iter().zip(&self.object_at).flat_map(|g| {
                robot_side
                    .clone()
                    .map(move |r| (g, r))
                    .chain(obstacle_side.clone().map(move |o| (g, o)))
            });
            verdict = check(&mut obj, Validity::ObjectCollision);
        }
        self.min_clearance = min;
        verdict.unwrap_or(Verdict {
            status: Validity::Valid,
            pair: None,
            depth: 0.0,
        })
    }

    /// parry's distance between the bodies of two owners (names as FCL reports them) in the state
    /// last checked.
    fn owner_distance(&self, a: &str, b: &str) -> f64 {
        let all = self
            .robot
            .bodies
            .iter()
            .zip(&self.robot_at)
            .chain(self.scene.obstacles.iter().zip(&self.obstacle_at))
            .chain(self.scene.object.iter().zip(&self.object_at));
        let mut best = f64::INFINITY;
        for (x, (px, _)) in all.clone().filter(|(x, _)| x.owner == a) {
            for (y, (py, _)) in all.clone().filter(|(y, _)| y.owner == b) {
                best = best.min(distance(x, px, y, py));
            }
        }
        best
    }

    /// Checks a solution from `start` to `goal` of `problem`. With `fcl`, the planner's world
    /// (holding the problem's scene), FCL's verdicts are compared at every state checked.
    ///
    /// # Errors
    /// [`VerifyError::Options`] for a step or tolerance that is not positive and finite;
    /// [`VerifyError::World`] when the FCL world fails.
    pub fn verify(
        &mut self,
        problem: &Problem,
        start: &Endpoint,
        goal: &Endpoint,
        segments: &[Segment],
        opts: &VerifyOptions,
        mut fcl: Option<&mut World>,
    ) -> Result<Report, VerifyError> {
        if !(opts.step.is_finite() && opts.step > 0.0) {
            return Err(VerifyError::Options {
                field: "step",
                message: format!("{} is not a positive finite step", opts.step),
            });
        }
        if !(opts.tolerance.is_finite() && opts.tolerance >= 0.0) {
            return Err(VerifyError::Options {
                field: "tolerance",
                message: format!("{} is not a non-negative finite tolerance", opts.tolerance),
            });
        }
        self.min_clearance = f64::INFINITY;
        let mut report = Report {
            valid: false,
            violation: None,
            collision_engine: COLLISION_ENGINE,
            states_checked: 0,
            worst_constraint_excess: 0.0,
            min_clearance: None,
            fcl_compared: fcl.is_some(),
            disagreements: Vec::new(),
            step: opts.step,
            tolerance: opts.tolerance,
        };
        let outcome = self.check_all(problem, start, goal, segments, opts, &mut fcl, &mut report);
        report.min_clearance = self.min_clearance.is_finite().then_some(self.min_clearance);
        report.violation = outcome?;
        report.valid = report.violation.is_none();
        Ok(report)
    }

    #[allow(clippy::too_many_arguments)]
    fn check_all(
        &mut self,
        problem: &Problem,
        start: &Endpoint,
        goal: &Endpoint,
        segments: &[Segment],
        opts: &VerifyOptions,
        fcl: &mut Option<&mut World>,
        report: &mut Report,
    ) -> Result<Option<Violation>, VerifyError> {
        let fail = |place: Place, failure: Failure, amount: Option<f64>, what: String| {
            Ok(Some(Violation {
                place,
                failure,
                amount,
                message: format!("{place}: {what}"),
            }))
        };
        if let Some(v) = chain_violation(problem, start, goal, segments, self.robot.joints.len()) {
            return Ok(Some(v));
        }
        for (i, s) in segments.iter().enumerate() {
            let expected = problem.constraint(s.manifold);
            if expected != s.constraint {
                return fail(
                    Place::Junction { segment: i },
                    Failure::Manifold,
                    None,
                    format!("segment {i}'s constraint is not its manifold's"),
                );
            }
            let Some(object) = self.object_frame(problem, s.manifold) else {
                return fail(
                    Place::Waypoint {
                        segment: i,
                        waypoint: 0,
                    },
                    Failure::Manifold,
                    None,
                    "the manifold is not part of the problem, or the end effector is not a link"
                        .into(),
                );
            };
            let constraint = match &expected {
                // The tolerance and the grasp, converted once per segment.
                Some(c) => match self.robot.link(&c.link) {
                    Some(l) => Some((c.tolerance(), c.object_in_link.to_isometry(), l)),
                    None => {
                        return fail(
                            Place::Waypoint {
                                segment: i,
                                waypoint: 0,
                            },
                            Failure::Manifold,
                            None,
                            format!("the constraint's link `{}` is not a link", c.link),
                        )
                    }
                },
                None => None,
            };
            if let Some(w) = fcl.as_deref_mut() {
                problem.prepare_world(w, s.manifold)?;
            }
            let mut q = vec![0.0; self.robot.joints.len()];
            for k in 0..s.waypoints.len() {
                let n = if k == 0 {
                    0
                } else {
                    let (a, b) = (&s.waypoints[k - 1], &s.waypoints[k]);
                    a.iter()
                        .zip(b)
                        .map(|(x, y)| ((x - y).abs() / opts.step).ceil() as usize)
                        .max()
                        .unwrap_or(1)
                        .max(1)
                };
                // Chord states of chord k-1 (t = j/n, j < n), then waypoint k itself.
                for j in (1..n).chain(std::iter::once(n)) {
                    let place = if j == n || k == 0 {
                        q.copy_from_slice(&s.waypoints[k]);
                        Place::Waypoint {
                            segment: i,
                            waypoint: k,
                        }
                    } else {
                        let t = j as f64 / n as f64;
                        let (a, b) = (&s.waypoints[k - 1], &s.waypoints[k]);
                        for (x, (p, r)) in q.iter_mut().zip(a.iter().zip(b)) {
                            *x = p + (r - p) * t;
                        }
                        Place::Chord {
                            segment: i,
                            from: k - 1,
                            t,
                        }
                    };
                    report.states_checked += 1;
                    let verdict = self.collide(&q, object);
                    if let Some(w) = fcl.as_deref_mut() {
                        if report.disagreements.len() < MAX_DISAGREEMENTS {
                            if let Some(d) = self.disagreement(w, &q, place, &verdict)? {
                                report.disagreements.push(d);
                            }
                        }
                    }
                    if verdict.status != Validity::Valid {
                        let (a, b) = verdict.pair.clone().unwrap_or_default();
                        return fail(
                            place,
                            failure_of(verdict.status),
                            Some(verdict.depth),
                            format!(
                                "{} ({a} – {b}, {} {:.2e} m)",
                                verdict.status.as_str(),
                                if verdict.status == Validity::JointLimits {
                                    "beyond by"
                                } else {
                                    "depth"
                                },
                                verdict.depth
                            ),
                        );
                    }
                    if let Some((tolerance, grasp, link)) = &constraint {
                        let excess = tolerance.excess(&(self.poses[*link] * grasp));
                        report.worst_constraint_excess = report.worst_constraint_excess.max(excess);
                        // NaN fails too.
                        if excess.is_nan() || excess > opts.tolerance {
                            return fail(
                                place,
                                Failure::Constraint,
                                Some(excess),
                                format!(
                                    "constraint violated by {excess:.2e} (tolerance {:.0e})",
                                    opts.tolerance
                                ),
                            );
                        }
                    }
                }
            }
        }
        Ok(None)
    }

    /// parry's verdict on configuration `q` in manifold `m` (the object placed or held as `m`
    /// says); `None` when `m` is not the problem's or `q` has the wrong length.
    pub fn check_state(&mut self, problem: &Problem, m: ManifoldId, q: &[f64]) -> Option<Verdict> {
        if q.len() != self.robot.joints.len() || q.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let object = self.object_frame(problem, m)?;
        Some(self.collide(q, object))
    }

    /// FCL's verdict at `q` (the state [`Verifier::check_state`] or the check last looked at)
    /// against parry's `verdict`: the disagreement when they differ by more than
    /// [`DISAGREEMENT_M`]. `world` must be in the same manifold.
    ///
    /// # Errors
    /// [`VerifyError::World`] when FCL fails.
    pub fn disagreement(
        &self,
        world: &mut World,
        q: &[f64],
        place: Place,
        verdict: &Verdict,
    ) -> Result<Option<Disagreement>, VerifyError> {
        let fcl = world.check(q)?;
        if fcl == verdict.status {
            return Ok(None);
        }
        // The engine whose failing category comes first saw a contact the other did not.
        let (pair, magnitude) = if rank(verdict.status) < rank(fcl) {
            (verdict.pair.clone().unwrap_or_default(), verdict.depth)
        } else {
            let fcl_report = world.check_report(q)?;
            let (a, b) = fcl_report.pairs.first().cloned().unwrap_or_default();
            let d = if fcl == Validity::JointLimits {
                0.0
            } else {
                self.owner_distance(&a, &b)
            };
            ((a, b), d)
        };
        Ok((magnitude > DISAGREEMENT_M).then_some(Disagreement {
            place,
            fcl,
            parry: verdict.status,
            pair,
            magnitude_m: magnitude,
        }))
    }
}

/// Test order of the categories (valid last).
fn rank(v: Validity) -> u8 {
    match v {
        Validity::JointLimits => 0,
        Validity::SelfCollision => 1,
        Validity::EnvCollision => 2,
        Validity::ObjectCollision => 3,
        Validity::Valid => 4,
    }
}

fn failure_of(v: Validity) -> Failure {
    match v {
        Validity::JointLimits => Failure::JointLimits,
        Validity::SelfCollision => Failure::SelfCollision,
        Validity::EnvCollision => Failure::EnvCollision,
        Validity::ObjectCollision | Validity::Valid => Failure::ObjectCollision,
    }
}

/// The chain's structure: non-empty, well-formed waypoints, from the start to the goal, meeting
/// at intersections.
fn chain_violation(
    problem: &Problem,
    start: &Endpoint,
    goal: &Endpoint,
    segments: &[Segment],
    dof: usize,
) -> Option<Violation> {
    let v = |place: Place, failure: Failure, what: String| {
        Some(Violation {
            place,
            failure,
            amount: None,
            message: format!("{place}: {what}"),
        })
    };
    if segments.is_empty() {
        return v(Place::Solution, Failure::Empty, "no segments".into());
    }
    for (i, s) in segments.iter().enumerate() {
        if s.waypoints.is_empty() {
            return v(
                Place::Junction { segment: i },
                Failure::Empty,
                format!("segment {i} has no waypoints"),
            );
        }
        let known = s.manifold.foliation.0 < problem.foliations.len()
            && s.manifold.co_parameter < problem.foliation(s.manifold.foliation).len();
        if !known {
            return v(
                Place::Junction { segment: i },
                Failure::Manifold,
                format!("segment {i}'s manifold is not one of the problem's"),
            );
        }
        for (k, q) in s.waypoints.iter().enumerate() {
            if q.len() != dof || q.iter().any(|x| !x.is_finite()) {
                return v(
                    Place::Waypoint {
                        segment: i,
                        waypoint: k,
                    },
                    Failure::Configuration,
                    format!("expected {dof} finite joint values, found {q:?}"),
                );
            }
        }
    }
    let (first, last) = (&segments[0], &segments[segments.len() - 1]);
    if first.manifold != start.manifold || !close(&first.waypoints[0], &start.q) {
        return v(
            Place::Solution,
            Failure::Start,
            "does not begin at the start (its manifold and configuration)".into(),
        );
    }
    if last.manifold != goal.manifold || !last.waypoints.last().is_some_and(|q| close(q, &goal.q)) {
        return v(
            Place::Solution,
            Failure::Goal,
            "does not end at the goal (its manifold and configuration)".into(),
        );
    }
    for (i, w) in segments.windows(2).enumerate() {
        let (a, b) = (
            &w[0].waypoints[w[0].waypoints.len() - 1],
            &w[1].waypoints[0],
        );
        if !close(a, b) {
            return v(
                Place::Junction { segment: i },
                Failure::Chain,
                "do not meet (the last waypoint of one is not the first of the next)".into(),
            );
        }
        let joined = problem.intersections.iter().any(|x| {
            ((x.a == w[0].manifold && x.b == w[1].manifold)
                || (x.b == w[0].manifold && x.a == w[1].manifold))
                && close(&x.q, a)
        });
        if !joined {
            return v(
                Place::Junction { segment: i },
                Failure::Intersection,
                "meet outside every intersection of their two manifolds".into(),
            );
        }
    }
    None
}
