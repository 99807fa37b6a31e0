//! Pictures of a scene and a solution.
//!
//! - [`solution_svg`] (`svg`): a 2-D SVG with a top view (x-y) and a side view (x-z) of the
//!   obstacles, the placements, the gripper's path and the held object's path.
//! - [`solution_html`] ([`html`]): one self-contained HTML page (three.js embedded, no network)
//!   that shows the scene, the robot's links, the held object, the placements and the constraint
//!   frames in 3-D and animates the solution. The link poses of every frame are computed here in
//!   Rust ([`model`]); the page only renders them.
//! - [`read_solution`], [`SolutionFile`], [`FileSegment`]: re-exported from
//!   [`crate::solution_file`], where the reader of solution files lives (`view` and `verify`
//!   read them); [`solution`] keeps the old paths.

pub mod html;
pub mod model;
mod svg;

/// The solution-file reader under its old path; it lives in [`crate::solution_file`].
pub mod solution {
    pub use crate::solution_file::{parse_solution, read_solution, FileSegment, SolutionFile};
}

pub use crate::solution_file::{read_solution, FileSegment, SolutionError, SolutionFile};
pub use html::solution_html;
pub use svg::solution_svg;

/// Errors of `foliated view`: a solution file that cannot be read or does not fit its problem
/// ([`SolutionError`]), or a picture that cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The solution file cannot be read or does not fit its problem.
    #[error(transparent)]
    Solution(#[from] SolutionError),
    /// Forward kinematics or a mesh failed; see [`crate::world::WorldError`].
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
}
