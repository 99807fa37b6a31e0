//! A foliated-manifold planning problem (paper Sec. IV): foliations, intersections and the
//! start/goal pairs of a task, with the facts needed to plan in any of its manifolds.

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use super::{ConstraintSpec, Frame};
use super::{
    Endpoint, Foliation, FoliationId, FoliationKind, Intersection, ManifoldId, PoseTolerance,
    Similarity,
};
use crate::world::{World, WorldError};

/// Where the manipulated object is in a manifold ([`Problem::object_state`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectState {
    /// Resting at this pose (root frame).
    Placed(Isometry3<f64>),
    /// Held by the end effector, at this pose in its frame.
    Held(Isometry3<f64>),
    /// A custom foliation: the application places the object.
    Application,
}

/// How one `[[intersection]]` entry of a task file fared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IntersectionStats {
    /// The two foliations.
    pub between: [String; 2],
    /// Intersections found.
    pub found: usize,
    /// Attempts made.
    pub attempts: usize,
}

/// What generating the problem cost.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GenerationStats {
    /// One entry per `[[intersection]]` of the task file.
    pub intersections: Vec<IntersectionStats>,
    /// Placements dropped because the object collides there.
    pub placements_dropped: usize,
    /// Grasps dropped by a grasp set's checks (`check_opening`, `check_palm`), over all sets.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub grasps_dropped: usize,
    /// Wall-clock generation time (s).
    pub time_s: f64,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// A placement no intersection reaches ([`Problem::unreached`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unreached {
    /// The placement's manifold.
    pub manifold: ManifoldId,
    /// Start/goal pairs whose start is there.
    pub starts: usize,
    /// Start/goal pairs whose goal is there.
    pub goals: usize,
}

/// A generated problem: everything every planner of a benchmark sees (the paper's fairness rule:
/// all planners plan on the same pre-generated set).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Problem {
    /// Task name.
    pub task: String,
    /// Robot name.
    pub robot: String,
    /// Scene name or file.
    pub scene: String,
    /// The link that holds the object (SRDF end effector).
    pub end_effector: String,
    /// Joint names in configuration order.
    pub joints: Vec<String>,
    /// The foliations, indexed by [`FoliationId`].
    #[serde(with = "foliations_serde")]
    pub foliations: Vec<Foliation>,
    /// All intersections.
    pub intersections: Vec<Intersection>,
    /// Start/goal pairs (one per trial).
    pub start_goal: Vec<(Endpoint, Endpoint)>,
    /// Seed the problem was generated with.
    pub seed: u64,
    /// Cache key: hash of the task file, robot model, scene and seed.
    pub key: String,
    /// Generation figures.
    pub stats: GenerationStats,
}

impl Problem {
    /// The foliation of an id.
    pub fn foliation(&self, id: FoliationId) -> &Foliation {
        &self.foliations[id.0]
    }

    /// A manifold as users read it, `"<foliation name> #<co-parameter>"` (e.g. `pour-done #110`).
    pub fn manifold_name(&self, m: ManifoldId) -> String {
        let name = self
            .foliations
            .get(m.foliation.0)
            .map_or("?", |f| f.name.as_str());
        format!("{name} #{}", m.co_parameter)
    }

    /// Number of manifolds over all foliations.
    pub fn manifold_count(&self) -> usize {
        self.foliations.iter().map(Foliation::len).sum()
    }

    /// The pose constraint of a manifold: `None` for a placement manifold (robot free), the held
    /// object's constraint for a grasp manifold (grasp = gripper pose in the object frame, so
    /// `object_in_link` = grasp⁻¹).
    pub fn constraint(&self, m: ManifoldId) -> Option<ConstraintSpec> {
        let f = self.foliation(m.foliation);
        let tol = f.tolerance.as_ref()?;
        let grasp = f.co_parameters[m.co_parameter];
        let axes = |t: &[Option<f64>; 3]| Some(*t);
        Some(ConstraintSpec {
            link: self.end_effector.clone(),
            object_in_link: Frame::from_isometry(&grasp.inverse()),
            reference: Frame::from_isometry(&tol.reference),
            position_tolerance: axes(&tol.position),
            orientation_tolerance: axes(&tol.orientation),
            tilt_tolerance: tol.cone.map(|c| c.tilt),
            yaw_tolerance: tol.cone.and_then(|c| c.yaw),
        })
    }

    /// Puts the world in the state of manifold `m`: the object placed at the placement, or held
    /// with the grasp by the end effector. The world must hold the problem's scene.
    pub fn prepare_world(&self, world: &mut World, m: ManifoldId) -> Result<(), WorldError> {
        match self.object_state(m) {
            ObjectState::Placed(pose) => {
                world.place_object(&pose);
                Ok(())
            }
            ObjectState::Held(object_in_link) => {
                let link = world.link_index(&self.end_effector)?;
                world.attach_object(link, &object_in_link)
            }
            ObjectState::Application => Ok(()),
        }
    }

    /// Where the manipulated object is in manifold `m`: at the placement (a placement
    /// manifold), held by the end effector with grasp⁻¹ (a grasp manifold), or the
    /// application's business (a custom foliation).
    pub fn object_state(&self, m: ManifoldId) -> ObjectState {
        let f = self.foliation(m.foliation);
        let c = f.co_parameters[m.co_parameter];
        match f.kind {
            FoliationKind::Placement => ObjectState::Placed(c),
            FoliationKind::Grasp => ObjectState::Held(c.inverse()),
            FoliationKind::Custom => ObjectState::Application,
        }
    }

    /// Intersections touching manifold `m`, each with the manifold on the other side.
    pub fn intersections_of(
        &self,
        m: ManifoldId,
    ) -> impl Iterator<Item = (usize, ManifoldId)> + '_ {
        self.intersections
            .iter()
            .enumerate()
            .filter_map(move |(i, x)| {
                if x.a == m {
                    Some((i, x.b))
                } else if x.b == m {
                    Some((i, x.a))
                } else {
                    None
                }
            })
    }

    /// Whether a motion inside manifold `m` may join intersections `x` and `y`, both touching `m`:
    /// always in an unconstrained manifold; in a constrained one unless both carry a
    /// [`branch`](crate::foliation::Intersection::branch) and the branches differ (generation
    /// found no continuation between them: other IK branches of one grasp are, in a thin grasp
    /// manifold, usually other connected pieces of it, split by joint limits).
    pub fn joined_in(&self, m: ManifoldId, x: usize, y: usize) -> bool {
        if self.foliation(m.foliation).tolerance.is_none() {
            return true;
        }
        match (self.intersections[x].branch, self.intersections[y].branch) {
            (Some(a), Some(b)) => a == b,
            _ => true,
        }
    }

    /// Whether crossing intersection `x` into manifold `m` leaves a way on: `m` is the goal's
    /// manifold, or another intersection of `m` is [joined](Problem::joined_in) to `x` inside it.
    pub fn leads_on(&self, m: ManifoldId, x: usize, goal: ManifoldId) -> bool {
        m == goal
            || self
                .intersections_of(m)
                .any(|(y, _)| y != x && self.joined_in(m, x, y))
    }

    /// Per intersection: whether it is a dead end, one of its sides a constrained manifold in which
    /// no other intersection is [joined](Problem::joined_in) to it (entering there, the only way on
    /// is back). O(Σ deg²) over the manifolds' intersection counts.
    pub fn dead_ends(&self) -> Vec<bool> {
        let mut by_manifold: std::collections::HashMap<ManifoldId, Vec<usize>> =
            std::collections::HashMap::new();
        for (i, x) in self.intersections.iter().enumerate() {
            by_manifold.entry(x.a).or_default().push(i);
            by_manifold.entry(x.b).or_default().push(i);
        }
        let mut dead = vec![false; self.intersections.len()];
        for (m, xs) in &by_manifold {
            if self.foliation(m.foliation).tolerance.is_none() {
                continue;
            }
            for &x in xs {
                if !xs.iter().any(|&y| y != x && self.joined_in(*m, x, y)) {
                    dead[x] = true;
                }
            }
        }
        dead
    }

    /// The start and goal manifolds of [`start_goal`](Problem::start_goal) that no way leaves:
    /// every intersection touching one is a [dead end](Problem::dead_ends) on its other side (or it
    /// has none), so a query that starts or ends there most likely has no solution (branches the
    /// generator could not join are, in a thin grasp manifold, usually separate pieces of it). A
    /// generation matter (too few grasps or attempts reach the placement on a branch its grasps
    /// share), reported by `task show` and `plan`. Each manifold once, with the number of pairs it
    /// is in, sorted.
    pub fn stranded_endpoints(&self) -> Vec<(ManifoldId, usize)> {
        let dead = self.dead_ends();
        let mut stranded: std::collections::BTreeMap<ManifoldId, usize> = Default::default();
        for (s, g) in &self.start_goal {
            if s.manifold == g.manifold {
                continue;
            }
            for m in [s.manifold, g.manifold] {
                if self.intersections_of(m).all(|(x, _)| dead[x]) {
                    *stranded.entry(m).or_default() += 1;
                }
            }
        }
        stranded.into_iter().collect()
    }

    /// The placements (not [dropped](Foliation::dropped)) that no intersection touches, with the
    /// number of start/goal pairs that start or end there: the object can never be picked up
    /// there (or put down), so a query from or to one has no solution. Reported at generation
    /// (`task show`, `plan`) naming each; ascending.
    pub fn unreached(&self) -> Vec<Unreached> {
        let mut touched = std::collections::HashSet::new();
        for x in &self.intersections {
            touched.insert(x.a);
            touched.insert(x.b);
        }
        let mut out = Vec::new();
        for (fi, f) in self.foliations.iter().enumerate() {
            if f.kind != FoliationKind::Placement {
                continue;
            }
            for c in 0..f.len() {
                let m = ManifoldId {
                    foliation: FoliationId(fi),
                    co_parameter: c,
                };
                if f.is_dropped(c) || touched.contains(&m) {
                    continue;
                }
                let starts = self
                    .start_goal
                    .iter()
                    .filter(|(s, _)| s.manifold == m)
                    .count();
                let goals = self
                    .start_goal
                    .iter()
                    .filter(|(_, g)| g.manifold == m)
                    .count();
                out.push(Unreached {
                    manifold: m,
                    starts,
                    goals,
                });
            }
        }
        out
    }

    /// Writes the problem as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a problem written by [`Problem::to_json`]; `file` names it in errors.
    pub fn from_json(file: &str, text: &str) -> Result<Problem, String> {
        let p: Problem =
            serde_json::from_str(text).map_err(|e| format!("{file}: not a problem file: {e}"))?;
        p.validate().map_err(|e| format!("{file}: {e}"))?;
        Ok(p)
    }

    /// Checks what the planners index without bounds checks: every manifold of an intersection or
    /// an endpoint exists, every configuration has one finite value per joint, the counts are within
    /// [`crate::limits`]. A problem read from a file (a cache entry) is validated before use.
    ///
    /// # Errors
    /// A message naming the first bad field, e.g. `intersections[3].b.co_parameter`.
    pub fn validate(&self) -> Result<(), String> {
        use crate::limits::{
            MAX_CO_PARAMETERS, MAX_FOLIATIONS, MAX_INTERSECTIONS, MAX_PROBLEM_DOF, MAX_QUERIES,
        };
        let dof = self.joints.len();
        if dof == 0 || dof > MAX_PROBLEM_DOF {
            return Err(format!(
                "`joints`: {dof} joints, expected 1 to {MAX_PROBLEM_DOF}"
            ));
        }
        let count = |field: &str, n: usize, max: usize| {
            if n > max {
                Err(format!(
                    "`{field}`: {n} is beyond the limit (at most {max})"
                ))
            } else {
                Ok(())
            }
        };
        count("foliations", self.foliations.len(), MAX_FOLIATIONS)?;
        count("intersections", self.intersections.len(), MAX_INTERSECTIONS)?;
        count("start_goal", self.start_goal.len(), MAX_QUERIES)?;
        for (i, f) in self.foliations.iter().enumerate() {
            count(
                &format!("foliations[{i}].co_parameters"),
                f.co_parameters.len(),
                MAX_CO_PARAMETERS,
            )?;
            if f.co_parameters.is_empty() || f.similarity.len() != f.co_parameters.len() {
                return Err(format!(
                    "`foliations[{i}]`: {} co-parameters and a similarity of {}",
                    f.co_parameters.len(),
                    f.similarity.len()
                ));
            }
            let finite = |p: &Isometry3<f64>| {
                p.translation.vector.iter().all(|v| v.is_finite())
                    && p.rotation.coords.iter().all(|v| v.is_finite())
            };
            if let Some(w) = f.dropped.windows(2).find(|w| w[0].index >= w[1].index) {
                return Err(format!(
                    "`foliations[{i}].dropped`: indices must ascend ({} then {})",
                    w[0].index, w[1].index
                ));
            }
            if let Some(d) = f.dropped.iter().find(|d| d.index >= f.co_parameters.len()) {
                return Err(format!(
                    "`foliations[{i}].dropped`: {} does not exist ({} co-parameters)",
                    d.index,
                    f.co_parameters.len()
                ));
            }
            if let Some(k) = f.co_parameters.iter().position(|p| !finite(p)) {
                return Err(format!("`foliations[{i}].co_parameters[{k}]`: not finite"));
            }
            if let Some(t) = &f.tolerance {
                if !finite(&t.reference) {
                    return Err(format!("`foliations[{i}].tolerance.reference`: not finite"));
                }
                if let Some(v) = t
                    .position
                    .iter()
                    .chain(&t.orientation)
                    .flatten()
                    .find(|v| v.is_nan() || **v < 0.0)
                {
                    return Err(format!(
                        "`foliations[{i}].tolerance`: {v} is not a tolerance (>= 0 or null)"
                    ));
                }
                t.validate()
                    .map_err(|e| format!("`foliations[{i}].tolerance`: {e}"))?;
            }
        }
        let manifold = |field: String, m: &ManifoldId| -> Result<(), String> {
            let f = self.foliations.get(m.foliation.0).ok_or_else(|| {
                format!(
                    "`{field}.foliation`: {} does not exist ({} foliations)",
                    m.foliation.0,
                    self.foliations.len()
                )
            })?;
            if m.co_parameter >= f.len() {
                return Err(format!(
                    "`{field}.co_parameter`: {} does not exist (`{}` has {})",
                    m.co_parameter,
                    f.name,
                    f.len()
                ));
            }
            Ok(())
        };
        let configuration = |field: String, q: &[f64]| -> Result<(), String> {
            if q.len() != dof {
                return Err(format!("`{field}`: {} values, expected {dof}", q.len()));
            }
            if let Some(j) = q.iter().position(|v| !v.is_finite()) {
                return Err(format!("`{field}[{j}]`: not finite"));
            }
            Ok(())
        };
        let usable = |field: String, m: &ManifoldId| -> Result<(), String> {
            manifold(field.clone(), m)?;
            if self.foliations[m.foliation.0].is_dropped(m.co_parameter) {
                return Err(format!(
                    "`{field}.co_parameter`: {} was dropped at generation",
                    m.co_parameter
                ));
            }
            Ok(())
        };
        for (i, x) in self.intersections.iter().enumerate() {
            usable(format!("intersections[{i}].a"), &x.a)?;
            usable(format!("intersections[{i}].b"), &x.b)?;
            if x.a.foliation == x.b.foliation {
                return Err(format!(
                    "`intersections[{i}]`: both manifolds in foliation {}",
                    x.a.foliation.0
                ));
            }
            configuration(format!("intersections[{i}].q"), &x.q)?;
            if let Some(g) = &x.pre_grasp {
                configuration(format!("intersections[{i}].pre_grasp"), g)?;
            }
        }
        for (i, (s, g)) in self.start_goal.iter().enumerate() {
            for (name, e) in [("start", s), ("goal", g)] {
                usable(format!("start_goal[{i}].{name}.manifold"), &e.manifold)?;
                configuration(format!("start_goal[{i}].{name}.q"), &e.q)?;
            }
        }
        Ok(())
    }
}

/// Serialised form of a foliation (the similarity is recomputed on load).
#[derive(Serialize, Deserialize)]
struct FoliationFile {
    name: String,
    kind: FoliationKind,
    co_parameters: Vec<Isometry3<f64>>,
    tolerance: Option<PoseTolerance>,
    /// Custom foliations only: the given similarity, row-major.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    similarity: Option<Vec<f64>>,
    /// [`Foliation::dropped`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    dropped: Vec<super::Dropped>,
    /// Declared thinness ([`Foliation::thin`]); absent when derived.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    thin: Option<bool>,
}

impl Foliation {
    /// Builds a foliation, computing its similarity (identity for placements, the grasp kernel
    /// for grasps).
    pub fn new(
        name: String,
        kind: FoliationKind,
        co_parameters: Vec<Isometry3<f64>>,
        tolerance: Option<PoseTolerance>,
    ) -> Foliation {
        let similarity = match kind {
            FoliationKind::Placement => Similarity::identity(co_parameters.len()),
            FoliationKind::Grasp => {
                Similarity::grasp_kernel(&co_parameters, super::similarity::GRASP_SIGMA)
            }
            FoliationKind::Custom => Similarity::identity(co_parameters.len()),
        };
        Foliation {
            name,
            kind,
            co_parameters,
            tolerance,
            similarity,
            dropped: Vec::new(),
            thin: None,
        }
    }
}

impl Foliation {
    /// An application's own foliation of `similarity.len()` manifolds (co-parameters are indices;
    /// the constraint of each manifold is the application's).
    pub fn custom(name: String, similarity: Similarity) -> Foliation {
        Foliation {
            name,
            kind: FoliationKind::Custom,
            co_parameters: vec![Isometry3::identity(); similarity.len()],
            tolerance: None,
            similarity,
            dropped: Vec::new(),
            thin: None,
        }
    }
}

mod foliations_serde {
    use super::*;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(f: &[Foliation], s: S) -> Result<S::Ok, S::Error> {
        let files: Vec<FoliationFile> = f
            .iter()
            .map(|f| FoliationFile {
                name: f.name.clone(),
                kind: f.kind,
                co_parameters: f.co_parameters.clone(),
                tolerance: f.tolerance.clone(),
                similarity: (f.kind == FoliationKind::Custom).then(|| f.similarity.to_matrix()),
                dropped: f.dropped.clone(),
                thin: f.thin,
            })
            .collect();
        files.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Foliation>, D::Error> {
        let files = Vec::<FoliationFile>::deserialize(d)?;
        // The similarity is n² values: bound n before computing it.
        if let Some(f) = files
            .iter()
            .find(|f| f.co_parameters.len() > crate::limits::MAX_CO_PARAMETERS)
        {
            return Err(serde::de::Error::custom(format!(
                "foliation `{}`: {} co-parameters is beyond the limit (at most {})",
                f.name,
                f.co_parameters.len(),
                crate::limits::MAX_CO_PARAMETERS
            )));
        }
        files
            .into_iter()
            .map(|f| {
                let thin = f.thin;
                match (f.kind, f.similarity) {
                    (FoliationKind::Custom, Some(m)) => {
                        Similarity::from_matrix(f.co_parameters.len(), &m)
                            .map(|s| Foliation::custom(f.name, s))
                            .map_err(serde::de::Error::custom)
                    }
                    _ => Ok(Foliation {
                        dropped: f.dropped,
                        ..Foliation::new(f.name, f.kind, f.co_parameters, f.tolerance)
                    }),
                }
                .map(|mut foliation| {
                    foliation.thin = thin;
                    foliation
                })
            })
            .collect()
    }
}
