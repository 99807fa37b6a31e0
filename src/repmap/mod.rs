//! FoliatedRepMap (paper Sec. V-A to V-C): the task graph of nodes ⟨foliation, co-parameter,
//! component⟩ over the GMM roadmap, node weights (Eq. 1), leads (Dijkstra), guidance
//! (Alg. 1) and the dynamic sub-roadmap. Data and algorithms are apart: [`graph`] and
//! [`weights`] are plain data, [`leads`], [`guidance`] and [`dynamic`] free functions over them.

pub mod dynamic;
pub mod graph;
pub mod guidance;
pub mod leads;
pub mod weights;

pub use graph::{NodeId, NodeKey, NodeRange, TaskGraph};
pub use weights::{NodeWeights, ParamError, RepMapParams};
