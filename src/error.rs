//! The crate's error type: one variant per module error.

/// Any error of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A robot, scene or world query failed; see [`crate::world::WorldError`].
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// A task file or problem generation failed; see [`crate::tasks::TaskError`].
    #[error(transparent)]
    Task(#[from] crate::tasks::TaskError),
    /// A motion request could not be planned as given; see [`crate::motion::MotionError`].
    #[error(transparent)]
    Motion(#[from] crate::motion::MotionError),
    /// A planner could not be built; see [`crate::planners::PlannerError`].
    #[error(transparent)]
    Planner(#[from] crate::planners::PlannerError),
    /// A GMM could not be fitted, read or written; see [`crate::gmm::GmmError`].
    #[error(transparent)]
    Gmm(#[from] crate::gmm::GmmError),
    /// A solution file could not be read; see [`crate::solution_file::SolutionError`].
    #[error(transparent)]
    Solution(#[from] crate::solution_file::SolutionError),
    /// A solution could not be shown; see [`crate::viz::ViewError`].
    #[error(transparent)]
    View(#[from] crate::viz::ViewError),
}
