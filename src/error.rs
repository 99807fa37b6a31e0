//! The crate's error type: one variant per module error.

/// Any error of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A robot, scene or world query failed; see [`crate::world::WorldError`].
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
}
