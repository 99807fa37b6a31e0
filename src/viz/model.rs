//! The view model: everything the 3-D page draws, as one JSON value, with the link poses of every
//! frame computed here by forward kinematics so that the page only renders.
//!
//! Shapes are `{"kind": "box", "size": [x, y, z]}`, `{"kind": "sphere", "radius"}`,
//! `{"kind": "cylinder" | "capsule", "radius", "length"}` (axis along local z) or
//! `{"kind": "mesh", "mesh": INDEX}` (into `meshes`, nine numbers per triangle). A pose is
//! `[x, y, z, qx, qy, qz, qw]` in the robot's root frame (z up). `frames.links` holds, per frame,
//! one pose per entry of `links`; `frames.object` one pose of the object per frame (when the scene
//! has one); `frames.segment` the segment each frame belongs to.

use std::collections::BTreeMap;
use std::path::PathBuf;

use nalgebra::Isometry3;
use serde_json::{json, Value};

use super::ViewError;
use crate::foliation::{FoliationKind, Problem};
use crate::planners::Segment;
use crate::world::{PosedShape, Scene, Shape, World};

/// Most frames a page animates: a longer solution is shown at every k-th waypoint (each
/// segment's first and last kept), so that the page stays a few MB.
pub const MAX_FRAMES: usize = 3_000;

/// One colour per foliation (by index), as `#rrggbb`.
pub const FOLIATION_COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
];

/// Rounds to 0.01 mm / 1e-5 rad: the page needs no more, and the file stays small.
fn r(x: f64) -> f64 {
    (x * 1e5).round() / 1e5
}

fn pose(p: &Isometry3<f64>) -> [f64; 7] {
    let t = p.translation.vector;
    let q = p.rotation.coords; // (i, j, k, w)
    [r(t.x), r(t.y), r(t.z), r(q.x), r(q.y), r(q.z), r(q.w)]
}

/// Meshes read once each (by file and scale), as flat triangle lists.
#[derive(Default)]
struct Meshes {
    index: BTreeMap<(PathBuf, [u64; 3]), usize>,
    data: Vec<Vec<f64>>,
}

impl Meshes {
    fn shape(&mut self, shape: &Shape) -> Result<Value, ViewError> {
        Ok(match shape {
            Shape::Box { size } => json!({"kind": "box", "size": size.map(r)}),
            Shape::Sphere { radius } => json!({"kind": "sphere", "radius": r(*radius)}),
            Shape::Cylinder { radius, length } => {
                json!({"kind": "cylinder", "radius": r(*radius), "length": r(*length)})
            }
            Shape::Capsule { radius, length } => {
                json!({"kind": "capsule", "radius": r(*radius), "length": r(*length)})
            }
            Shape::Mesh { file, scale } => {
                let key = (file.clone(), scale.map(f64::to_bits));
                let i = match self.index.get(&key) {
                    Some(i) => *i,
                    None => {
                        let t = crate::world::mesh_triangles(file, *scale)?;
                        self.data.push(t.into_iter().map(r).collect());
                        self.index.insert(key, self.data.len() - 1);
                        self.data.len() - 1
                    }
                };
                json!({"kind": "mesh", "mesh": i})
            }
        })
    }

    fn posed(&mut self, s: &PosedShape) -> Result<Value, ViewError> {
        Ok(json!({"shape": self.shape(&s.shape)?, "pose": pose(&s.pose)}))
    }
}

/// Largest joint step (rad) between two frames: a chord between waypoints is shown as several
/// frames, straight in joint space as the planner and the verifier take it.
pub const FRAME_STEP: f64 = 0.04;

/// The configurations shown, with their segments: each segment's waypoints with its chords cut
/// into steps of at most [`FRAME_STEP`]; every k-th of them (each segment's first and last kept)
/// when that makes more than [`MAX_FRAMES`].
fn shown(segments: &[Segment]) -> Vec<(usize, Vec<f64>)> {
    let cuts = |a: &[f64], b: &[f64]| -> usize {
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        ((d / FRAME_STEP).ceil() as usize).clamp(1, MAX_FRAMES)
    };
    // Beyond this many frames chords are no longer cut (the thinning below keeps every k-th).
    let cap = 8 * MAX_FRAMES;
    let mut count = 0usize;
    let mut all = Vec::new();
    for s in segments {
        let mut frames = Vec::new();
        if let Some(first) = s.waypoints.first() {
            frames.push(first.clone());
        }
        for w in s.waypoints.windows(2) {
            let n = if count + frames.len() > cap {
                1
            } else {
                cuts(&w[0], &w[1])
            };
            for k in 1..=n {
                let t = k as f64 / n as f64;
                frames.push(
                    w[0].iter()
                        .zip(&w[1])
                        .map(|(a, b)| a + t * (b - a))
                        .collect(),
                );
            }
        }
        count += frames.len();
        all.push(frames);
    }
    let total: usize = all.iter().map(Vec::len).sum();
    let step = total
        .div_ceil(MAX_FRAMES.saturating_sub(2 * segments.len()).max(1))
        .max(1);
    let mut out = Vec::new();
    for (i, frames) in all.into_iter().enumerate() {
        let n = frames.len();
        for (k, q) in frames.into_iter().enumerate() {
            if k % step == 0 || k + 1 == n {
                out.push((i, q));
            }
        }
    }
    out
}

/// The view model of `segments`, a solution of `problem` in `scene`, with `caption` as its title.
///
/// # Errors
/// [`ViewError::World`] when forward kinematics refuses a waypoint (wrong length) or a mesh
/// cannot be read.
pub fn view_model(
    world: &mut World,
    scene: &Scene,
    problem: &Problem,
    segments: &[Segment],
    caption: &str,
) -> Result<Value, ViewError> {
    let mut meshes = Meshes::default();
    let obstacles = scene
        .obstacles
        .iter()
        .map(|o| {
            let mut v = meshes.posed(&o.geometry)?;
            v["name"] = json!(o.name);
            Ok(v)
        })
        .collect::<Result<Vec<_>, ViewError>>()?;
    // The links that have shapes, in the World's link order.
    let names = world.link_names().to_vec();
    let mut by_link: BTreeMap<usize, Vec<Value>> = BTreeMap::new();
    for (link, s) in world.link_shapes() {
        by_link.entry(link).or_default().push(meshes.posed(&s)?);
    }
    let drawn: Vec<usize> = by_link.keys().copied().collect();
    let links: Vec<Value> = by_link
        .into_iter()
        .map(|(l, shapes)| json!({"name": names.get(l), "shapes": shapes}))
        .collect();
    let object = match &scene.object {
        Some(o) => Some(json!({
            "name": o.name,
            "shapes": o.shapes.iter().map(|s| meshes.posed(s)).collect::<Result<Vec<_>, _>>()?,
        })),
        None => None,
    };
    let ee = world.link_index(&problem.end_effector)?;
    let link_of = |name: &str| names.iter().position(|n| n == name);
    let (mut seg_of, mut link_poses, mut object_poses, mut gripper) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, q) in shown(segments) {
        let s = &segments[i];
        let poses = world.fk(&q)?;
        seg_of.push(i);
        for &l in &drawn {
            link_poses.extend(pose(&poses[l]));
        }
        let t = poses[ee];
        gripper.extend([t.translation.x, t.translation.y, t.translation.z].map(r));
        if scene.object.is_some() {
            let f = problem.foliation(s.manifold.foliation);
            let c = &f.co_parameters[s.manifold.co_parameter];
            let held = match &s.constraint {
                Some(spec) => link_of(&spec.link)
                    .map(|l| poses[l] * spec.object_in_link.to_isometry())
                    .unwrap_or(t * c.inverse()),
                None if f.kind == FoliationKind::Grasp => t * c.inverse(),
                None => *c,
            };
            object_poses.extend(pose(&held));
        }
    }
    let foliations: Vec<Value> = problem
        .foliations
        .iter()
        .enumerate()
        .map(|(i, f)| {
            json!({
                "name": f.name,
                "kind": format!("{:?}", f.kind).to_lowercase(),
                "colour": FOLIATION_COLOURS[i % FOLIATION_COLOURS.len()],
            })
        })
        .collect();
    let placements: Vec<Value> = problem
        .foliations
        .iter()
        .enumerate()
        .filter(|(_, f)| f.kind == FoliationKind::Placement)
        .flat_map(|(i, f)| {
            // A dropped placement (the object collides there) is no place the object can be.
            f.co_parameters
                .iter()
                .enumerate()
                .filter(move |(k, _)| !f.is_dropped(*k))
                .map(move |(k, p)| json!({"foliation": i, "index": k, "pose": pose(p)}))
        })
        .collect();
    let segs: Vec<Value> = segments
        .iter()
        .map(|s| {
            json!({
                "foliation": s.manifold.foliation.0,
                "co_parameter": s.manifold.co_parameter,
                "waypoints": s.waypoints.len(),
                "constraint": s.constraint.as_ref().map(|c| json!({
                    "link": c.link,
                    "reference": pose(&c.reference.to_isometry()),
                })),
            })
        })
        .collect();
    Ok(json!({
        "title": caption,
        "robot": problem.robot,
        "task": problem.task,
        "meshes": meshes.data,
        "obstacles": obstacles,
        "links": links,
        "object": object,
        "foliations": foliations,
        "placements": placements,
        "segments": segs,
        "frames": {
            "count": seg_of.len(),
            "segment": seg_of,
            "links": link_poses,
            "object": object_poses,
            "gripper": gripper,
        },
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foliation::{FoliationId, ManifoldId};

    fn seg(n: usize) -> Segment {
        Segment {
            manifold: ManifoldId {
                foliation: FoliationId(0),
                co_parameter: 0,
            },
            constraint: None,
            waypoints: (0..n).map(|k| vec![k as f64]).collect(),
        }
    }

    #[test]
    fn chords_are_cut_into_small_steps_and_long_solutions_thinned_keeping_segment_ends() {
        let small = [seg(3), seg(1)];
        let s = shown(&small);
        assert_eq!(
            s.len(),
            1 + 2 * 25 + 1,
            "two chords of 1 rad in steps of 0.04"
        );
        assert!(s
            .windows(2)
            .all(|w| w[0].0 != w[1].0 || (w[1].1[0] - w[0].1[0]).abs() <= FRAME_STEP + 1e-12));
        let long = [seg(10_000), seg(5), seg(7_001)];
        let s = shown(&long);
        assert!(s.len() <= MAX_FRAMES, "{} frames", s.len());
        for (i, sg) in long.iter().enumerate() {
            let mine: Vec<&Vec<f64>> = s.iter().filter(|f| f.0 == i).map(|f| &f.1).collect();
            assert_eq!(mine.first().copied(), sg.waypoints.first());
            assert_eq!(mine.last().copied(), sg.waypoints.last());
        }
    }
}
