//! # foliated
//!
//! Motion planning in foliated manifolds: the FoliatedRepMap planner of *Motion Planning in
//! Foliated Manifolds using Repetition Roadmap* (with its Atlas and Dynamic-roadmap variants and
//! the MTG and ALEF baselines), planning inside each manifold with OMPL's constrained state spaces
//! through a thin C++ shim, collision checked with FCL.
//!
//! Geometry and OMPL live in C++ (`cpp/`); decisions live in Rust. The entry points so far:
//!
//! - [`world`]: robots (URDF + SRDF), scenes, forward kinematics, Jacobians, validity checks, IK.
//! - [`data`]: the robots and scenes shipped under `data/`, embedded in the library.
//! - [`foliation`]: foliations, manifolds, intersections, problems, similarity.
//! - [`gmm`]: the Dirichlet-process GMM of the self-collision-free space.
//! - [`viz`]: pictures of a scene and a solution: a 2-D SVG, a 3-D HTML page (three.js).
//! - [`solution_file`]: the solution file `foliated plan --out` writes, read back and checked
//!   (for `foliated view` and `foliated verify`).
//! - [`tasks`]: task files and problem generation (the seven paper tasks).
//! - [`repmap`]: the FoliatedRepMap graph, weights (Eq. 1), leads, guidance (Alg. 1), dynamic roadmap.
//! - [`search`]: the one shortest-path search (Dijkstra / A*, petgraph's visit traits) of the
//!   planners.
//! - [`planners`]: the six task planners and the shared attempt loop.
//! - [`motion`]: planning inside one manifold (pose constraints, guided sampling, sample records).
//! - [`bench`](mod@bench): the Table I harness: trial runner, metrics, reports (markdown, SVG, OMPL log).
//! - [`capi`]: the C ABI of `include/foliated.h` for C and C++ applications.
//! - [`limits`]: the documented maximum of every count and size an input can ask for.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod bench;
pub mod capi;
pub mod data;
mod error;
#[allow(unsafe_code)]
mod ffi;
pub mod foliation;
pub mod gmm;
pub mod joint_space;
pub mod limits;
pub mod motion;
pub mod planners;
pub mod query;
pub mod repmap;
pub mod search;
pub mod solution_file;
pub mod tasks;
pub mod verify;
pub mod viz;
pub mod world;

pub use error::Error;
