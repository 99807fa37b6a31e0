//! The problem model: foliations, co-parameters, manifolds, intersections and problems
//! (paper Sec. III-B and IV).
//!
//! A [`Foliation`] is a family of manifolds sharing one constraint form; each co-parameter θ
//! selects one manifold M⟨Ξ, θ⟩ ([`ManifoldId`]). Placement foliations have object placements as
//! co-parameters (the robot moves freely, the object rests in the scene); grasp foliations have
//! grasps (the gripper's pose in the object frame) and constrain the held object's pose. An
//! [`Intersection`] is a configuration valid in two manifolds of different foliations. A
//! [`Problem`] gathers them with the start/goal pairs of a task.

pub mod constraint;
pub mod similarity;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

pub use constraint::{Cone, ConstraintSpec, Frame, PoseTolerance};
pub use similarity::{Similarity, SimilarityKind};

/// Index of a foliation in its [`Problem`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct FoliationId(pub usize);

/// A manifold M⟨Ξ, θ⟩: a foliation and one of its co-parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ManifoldId {
    /// The foliation Ξ.
    pub foliation: FoliationId,
    /// Index θ into the foliation's co-parameters.
    pub co_parameter: usize,
}

/// The two constraint forms of the paper's tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FoliationKind {
    /// The object rests at a placement; the robot is free (the un-grasp / re-grasp foliation).
    Placement,
    /// The object is held with a grasp; its pose is constrained.
    Grasp,
    /// An application's own foliation (C ABI): co-parameters are indices whose meaning, and the
    /// constraint of each manifold, belong to the application; the similarity is given.
    Custom,
}

/// A foliation Ξ: a constraint form and its co-parameters Θ.
#[derive(Debug, Clone, PartialEq)]
pub struct Foliation {
    /// Name from the task file, e.g. `slide`.
    pub name: String,
    /// Placement or grasp.
    pub kind: FoliationKind,
    /// Placement: object poses in the root frame. Grasp: gripper poses in the object frame.
    pub co_parameters: Vec<Isometry3<f64>>,
    /// Grasp foliations: the constraint on the held object. `None` for placements.
    pub tolerance: Option<PoseTolerance>,
    /// s(θ, θ') over the co-parameters.
    pub similarity: Similarity,
    /// Co-parameters of the task file that generation could not use (a placement where the
    /// object collides, a grasp the gripper cannot make), by index, ascending. They keep their
    /// place, so every index is the task file's, but no intersection or start/goal uses them.
    pub dropped: Vec<Dropped>,
    /// Whether the manifolds of this foliation are thin, as declared by the application
    /// (`foliated_problem_set_thin`); `None` derives it from [`Foliation::tolerance`] (constrained,
    /// every constrained axis an equality or a narrow band). The Atlas variants of FoliatedRepMap
    /// plan a thin manifold on an atlas. A custom (C ABI) foliation describes no constraint, so
    /// only a declaration makes it thin.
    pub thin: Option<bool>,
}

/// A co-parameter generation could not use ([`Foliation::dropped`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dropped {
    /// Its index in the foliation (the task file's).
    pub index: usize,
    /// Why, in a few words.
    pub reason: String,
}

impl Foliation {
    /// Number of manifolds in this foliation.
    pub fn len(&self) -> usize {
        self.co_parameters.len()
    }

    /// Whether the foliation has no co-parameters.
    pub fn is_empty(&self) -> bool {
        self.co_parameters.is_empty()
    }

    /// Whether co-parameter `i` was [dropped](Foliation::dropped) at generation.
    pub fn is_dropped(&self, i: usize) -> bool {
        self.dropped.binary_search_by_key(&i, |d| d.index).is_ok()
    }
}

/// What crossing an intersection means physically.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// Between a placement and a grasp manifold: close (or, reversed, open) the gripper.
    GraspRelease,
    /// Between two grasp foliations with the same grasp: the constraint changes, the grasp stays.
    Handover,
}

/// A configuration valid in two manifolds of different foliations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Intersection {
    /// One side.
    pub a: ManifoldId,
    /// The other side.
    pub b: ManifoldId,
    /// The configuration, in the robot's joint order.
    pub q: Vec<f64>,
    /// What crossing it means.
    pub action: Action,
    /// Grasp/release intersections: the pre-grasp configuration, `approach` metres back along the
    /// gripper's approach axis; the straight joint-space segment from it to `q` is collision-free.
    #[serde(default)]
    pub pre_grasp: Option<Vec<f64>>,
    /// The IK branch of the intersection within its grasp's chain (the intersections holding one
    /// grasp, `tasks::generate`): intersections of one grasp with the same branch were joined by
    /// continuation while generating (the arm carried the object from one pose to the other by
    /// small IK steps), so a motion inside a grasp manifold can join them; `None` = unknown.
    /// See [`Problem::joined_in`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub branch: Option<u32>,
}

/// A configuration in a manifold: a start or a goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Endpoint {
    /// The manifold.
    pub manifold: ManifoldId,
    /// The configuration.
    pub q: Vec<f64>,
}

mod problem;
pub use problem::{GenerationStats, IntersectionStats, ObjectState, Problem, Unreached};
