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
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod data;
mod error;
#[allow(unsafe_code)]
mod ffi;
pub mod world;

pub use error::Error;
