//! Generating a problem from a task (paper Sec. IV-A): grasps, intersections (IK with a
//! collision-free straight approach), start/goal pairs. Deterministic for a seed, whatever the
//! number of threads: every attempt draws from its own generator seeded by (seed, entry, attempt).

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::{Isometry3, Vector3};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::format::{IntersectionSpec, TaskSpec};
use super::gripper::Gripper;
use super::{grasps, TaskError};
use crate::foliation::{
    Action, Dropped, Endpoint, Foliation, FoliationId, FoliationKind, GenerationStats,
    Intersection, IntersectionStats, ManifoldId, Problem,
};
use crate::world::{IkOptions, Robot, Scene, Validity, World};

/// Largest joint step of the approach and interpolation checks (rad).
const CHECK_STEP: f64 = 0.01;

fn rng_for(seed: u64, entry: u64, attempt: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(entry.wrapping_mul(0x9E37_79B9).wrapping_add(attempt));
    r
}

/// Whether every state on the straight joint-space segment a → b is valid.
pub fn segment_valid(world: &mut World, a: &[f64], b: &[f64]) -> bool {
    let n = a
        .iter()
        .zip(b)
        .map(|(x, y)| ((x - y).abs() / CHECK_STEP).ceil() as usize)
        .max()
        .unwrap_or(0)
        .max(1);
    let mut q = vec![0.0; a.len()];
    (0..=n).all(|k| {
        let s = k as f64 / n as f64;
        for (i, v) in q.iter_mut().enumerate() {
            *v = a[i] + (b[i] - a[i]) * s;
        }
        matches!(world.check(&q), Ok(Validity::Valid))
    })
}

struct Job {
    entry: usize,
    attempt: usize,
    a: ManifoldId,
    b: ManifoldId,
    /// Object pose at the intersection (root frame).
    object: Isometry3<f64>,
    /// Grasp (gripper in the object frame).
    grasp: Isometry3<f64>,
    /// Whether the object rests (placement) or is held (handover) there.
    placed: bool,
}

/// The chain of intersections of one grasp: the grasp set's name and the grasp's index.
type Chain = (String, usize);

/// Generates the problem of `spec` for `robot` in `scene` with `seed`.
pub fn generate(
    spec: &TaskSpec,
    robot: &Robot,
    scene: &Scene,
    seed: u64,
    key: String,
) -> Result<Problem, TaskError> {
    let started = Instant::now();
    let mut stats = GenerationStats::default();
    let object = scene.object.as_ref().ok_or_else(|| TaskError::Field {
        file: spec.name.clone(),
        field: "scene".into(),
        message: format!("scene `{}` has no [object] to manipulate", scene.name),
    })?;
    let mut world = World::new(robot)?;
    world.set_scene(scene)?;
    let initial = robot.srdf.initial.clone();
    if initial.len() != world.dof() {
        return Err(TaskError::Field {
            file: robot.urdf_file.clone(),
            field: "group_state initial".into(),
            message: "the SRDF gives no initial configuration for the arm (add a \
                      <group_state name=\"initial\">, or name another in a robot description \
                      file's `initial_state`, data/robots/README.md)"
                .into(),
        });
    }

    // Grasp sets, and the grasps their checks drop (by index in the set).
    let gripper = if spec
        .grasp_sets
        .values()
        .any(|g| g.check_opening || g.check_palm)
    {
        Some(Gripper::new(robot)?)
    } else {
        None
    };
    let mut sets = BTreeMap::new();
    let mut set_dropped: BTreeMap<String, Vec<Dropped>> = BTreeMap::new();
    for (k, (name, g)) in spec.grasp_sets.iter().enumerate() {
        let mut rng = rng_for(seed, 1000 + k as u64, 0);
        let list = grasps::generate(g, object, &mut rng).map_err(|bad| TaskError::Field {
            file: spec.name.clone(),
            field: if g.generators.len() == 1 {
                format!("grasps.{name}.shape")
            } else {
                format!("grasps.{name}.generators[{bad}].shape")
            },
            message: format!(
                "the object `{}` has no shape named `{}`",
                object.name, g.generators[bad].shape
            ),
        })?;
        let mut dropped = Vec::new();
        if let Some(gripper) = gripper.as_ref().filter(|_| g.check_opening || g.check_palm) {
            for (i, grasp) in list.iter().enumerate() {
                let fault = gripper
                    .fault(grasp, object, g.check_opening, g.check_palm)
                    .map_err(|message| TaskError::Field {
                        file: spec.name.clone(),
                        field: format!("grasps.{name}"),
                        message: format!("robot `{}`: {message}", robot.name),
                    })?;
                if let Some(f) = fault {
                    dropped.push(Dropped {
                        index: i,
                        reason: f.reason().to_owned(),
                    });
                }
            }
        }
        // Grasps are made with x the approach and y the closing direction; the robot's tool frame
        // may approach along another axis (MoveIt arms: z).
        let list: Vec<Isometry3<f64>> = match robot.tool.grasp_to_tool() {
            Some(m) => list.into_iter().map(|g| g.pose * m).collect(),
            None => list.into_iter().map(|g| g.pose).collect(),
        };
        if dropped.len() == list.len() {
            return Err(TaskError::Field {
                file: spec.name.clone(),
                field: format!("grasps.{name}"),
                message: format!(
                    "robot `{}`: every one of the {} grasps is dropped (first: {}); widen the \
                     generators or change `depth`",
                    robot.name,
                    list.len(),
                    dropped.first().map_or("", |d| d.reason.as_str())
                ),
            });
        }
        stats.grasps_dropped += dropped.len();
        set_dropped.insert(name.clone(), dropped);
        sets.insert(name.clone(), list);
    }

    // Foliations. Placements where the object collides with the scene are dropped: they keep
    // their (the file's) index, but nothing uses them.
    let mut foliations = Vec::new();
    for f in &spec.foliations {
        match f.kind {
            FoliationKind::Placement => {
                let mut dropped = Vec::new();
                for (i, p) in f.placements.iter().enumerate() {
                    world.place_object(p);
                    if world.check(&initial)? == Validity::ObjectCollision {
                        stats.placements_dropped += 1;
                        dropped.push(Dropped {
                            index: i,
                            reason: "the object collides with the scene there".into(),
                        });
                    }
                }
                foliations.push(Foliation {
                    dropped,
                    ..Foliation::new(f.name.clone(), f.kind, f.placements.clone(), None)
                });
            }
            FoliationKind::Custom => {
                return Err(TaskError::Field {
                    file: spec.name.clone(),
                    field: format!("foliation `{}`", f.name),
                    message: "custom foliations cannot be generated from a task file".into(),
                })
            }
            FoliationKind::Grasp => {
                let g = sets[&f.grasps].clone();
                foliations.push(Foliation {
                    dropped: set_dropped[&f.grasps].clone(),
                    ..Foliation::new(f.name.clone(), f.kind, g, f.tolerance.clone())
                });
            }
        }
    }

    // Intersection jobs, in a fixed order.
    let mut jobs = Vec::new();
    for (e, x) in spec.intersections.iter().enumerate() {
        let mut rng = rng_for(seed, e as u64, u64::MAX);
        let mut candidates = Vec::new();
        match x {
            IntersectionSpec::PlacementGrasp {
                placement, grasp, ..
            } => {
                let (pf, gf) = (&foliations[*placement], &foliations[*grasp]);
                let tol = gf.tolerance.as_ref();
                for (pi, p) in pf.co_parameters.iter().enumerate() {
                    if pf.is_dropped(pi) || tol.is_some_and(|t| t.excess(p) > 1e-9) {
                        continue;
                    }
                    for (gi, g) in gf.co_parameters.iter().enumerate() {
                        if gf.is_dropped(gi) {
                            continue;
                        }
                        candidates.push(Job {
                            entry: e,
                            attempt: 0,
                            a: ManifoldId {
                                foliation: FoliationId(*placement),
                                co_parameter: pi,
                            },
                            b: ManifoldId {
                                foliation: FoliationId(*grasp),
                                co_parameter: gi,
                            },
                            object: *p,
                            grasp: *g,
                            placed: true,
                        });
                    }
                }
            }
            IntersectionSpec::GraspGrasp {
                a, b, object_poses, ..
            } => {
                for o in object_poses {
                    for (gi, g) in foliations[*a].co_parameters.iter().enumerate() {
                        if foliations[*a].is_dropped(gi) {
                            continue;
                        }
                        candidates.push(Job {
                            entry: e,
                            attempt: 0,
                            a: ManifoldId {
                                foliation: FoliationId(*a),
                                co_parameter: gi,
                            },
                            b: ManifoldId {
                                foliation: FoliationId(*b),
                                co_parameter: gi,
                            },
                            object: *o,
                            grasp: *g,
                            placed: false,
                        });
                    }
                }
            }
        }
        candidates.shuffle(&mut rng);
        let attempts = match x {
            IntersectionSpec::PlacementGrasp { attempts, .. }
            | IntersectionSpec::GraspGrasp { attempts, .. } => *attempts,
        };
        candidates.truncate(attempts);
        let names = match x {
            IntersectionSpec::PlacementGrasp {
                placement, grasp, ..
            } => [
                foliations[*placement].name.clone(),
                foliations[*grasp].name.clone(),
            ],
            IntersectionSpec::GraspGrasp { a, b, .. } => {
                [foliations[*a].name.clone(), foliations[*b].name.clone()]
            }
        };
        stats.intersections.push(IntersectionStats {
            between: names,
            found: 0,
            attempts: candidates.len(),
        });
        for (k, mut j) in candidates.into_iter().enumerate() {
            j.attempt = k;
            jobs.push(j);
        }
    }

    let ee_name = robot.srdf.end_effector.clone();
    let ik_restarts = spec.ik_restarts;
    // The straight pre-grasp approach: back along the tool's approach axis.
    let approach = spec.approach * robot.tool.approach.vector();

    // Intersections are chained per grasp: a job's chain is the grasp it holds, keyed by the grasp
    // set and the grasp's index, so that every foliation holding the same grasp (transport, pour,
    // pour-done, place of one grasp set) shares one chain: grasp/release and handover (grasp × grasp)
    // intersections of one grasp all lie on one IK branch.
    let chain = |j: &Job| {
        (
            spec.foliations[j.b.foliation.0].grasps.clone(),
            j.b.co_parameter,
        )
    };

    // One IK seed per grasp: the arm holding the object at the first placement of the task with that
    // grasp, found from the initial configuration: where an intersection of the grasp has no
    // intersection found before it to be carried from, its IK starts there.
    let mut first_pose: BTreeMap<Chain, (usize, Isometry3<f64>)> = BTreeMap::new();
    for j in &jobs {
        first_pose
            .entry(chain(j))
            .or_insert((j.b.foliation.0, j.object));
    }
    let seed_jobs: Vec<(Chain, (usize, Isometry3<f64>))> = first_pose.into_iter().collect();
    let seeds: BTreeMap<Chain, Vec<f64>> = seed_jobs
        .par_iter()
        .map_init(
            || World::new(robot).ok(),
            |w, (key, (f, object))| {
                let g = &key.1;
                let w = w.as_mut()?;
                let ee = w.link_index(&ee_name).ok()?;
                let grasp = foliations[*f].co_parameters[*g];
                let opts = IkOptions {
                    seed: seed ^ (*g as u64),
                    attempts: ik_restarts,
                    initial: Some(initial.clone()),
                    ..Default::default()
                };
                w.ik(ee, &(object * grasp), &opts)
                    .ok()
                    .flatten()
                    .map(|q| (key.clone(), q))
            },
        )
        .flatten()
        .collect::<Vec<_>>()
        .into_iter()
        .collect();

    // Intersections of one grasp are found along its chain of manifolds ([`next_job`]), each IK
    // starting from the arm of the nearest intersection already found with that grasp in a manifold
    // they share ([`nearest_found`]), carried to the new object pose by small IK steps
    // (continuation): the intersections of a grasp then lie on one IK branch wherever the arm can
    // follow inside the manifold, so a motion in it can join them (and a handover at the pose
    // another intersection of the grasp already holds is the same configuration).
    let mut groups: BTreeMap<Chain, Vec<usize>> = BTreeMap::new();
    for (i, j) in jobs.iter().enumerate() {
        groups.entry(chain(j)).or_default().push(i);
    }
    for idx in groups.values_mut() {
        idx.sort_by_key(|&i| (jobs[i].a.foliation.0, jobs[i].a.co_parameter, i));
    }
    let groups: Vec<(Chain, Vec<usize>)> = groups.into_iter().collect();
    let mut results: Vec<(usize, Result<Option<Intersection>, TaskError>)> = groups
        .par_iter()
        .map_init(
            || {
                let mut w = World::new(robot).ok()?;
                w.set_scene(scene).ok()?;
                Some(w)
            },
            |w, (key, idx)| {
                let Some(w) = w.as_mut() else {
                    let e = || TaskError::Field {
                        file: robot.urdf_file.clone(),
                        field: "world".into(),
                        message: "could not build a worker's world".into(),
                    };
                    return idx.iter().map(|&i| (i, Err(e()))).collect::<Vec<_>>();
                };
                let seed_q = seeds.get(key).unwrap_or(&initial);
                let mut found: Vec<Found> = Vec::new();
                let mut branches = 0u32;
                let mut out = Vec::with_capacity(idx.len());
                let mut left = idx.clone();
                while let Some(at) = next_job(&jobs, &left, &found) {
                    let i = left.remove(at);
                    let job = &jobs[i];
                    // The arm carried from the nearest intersection found, with that one's branch.
                    let followed = nearest_found(&found, job).and_then(|f| {
                        follow(w, &ee_name, &f.object, &job.object, &job.grasp, &f.q)
                            .map(|q| (q, f.branch))
                    });
                    let start = followed.as_ref().map_or(seed_q, |f| &f.0);
                    let mut r =
                        intersection_attempt(w, job, start, &ee_name, seed, ik_restarts, approach);
                    if let Ok(Some(x)) = &mut r {
                        // The carried branch when IK stayed where the continuation ended, else a
                        // new one (a fresh IK solution: no continuation is known to reach it).
                        let branch = match &followed {
                            Some((q, b)) if same_branch(q, &x.q) => *b,
                            _ => {
                                let b = branches;
                                branches += 1;
                                b
                            }
                        };
                        x.branch = Some(branch);
                        found.push(Found {
                            manifolds: [job.a, job.b],
                            object: job.object,
                            q: x.q.clone(),
                            branch,
                        });
                    }
                    out.push((i, r));
                }
                out
            },
        )
        .flatten()
        .collect();
    results.sort_by_key(|(i, _)| *i);
    let results = results.into_iter().map(|(_, r)| r);
    let mut intersections = Vec::new();
    for (job, r) in jobs.iter().zip(results) {
        if let Some(x) = r? {
            stats.intersections[job.entry].found += 1;
            intersections.push(x);
        }
    }

    // Start/goal pairs: a start placement and a different goal placement (each of its own
    // placement foliation), the arm at its initial configuration.
    let sg = &spec.start_goal;
    let valid_at = |world: &mut World, m: ManifoldId| -> Result<bool, TaskError> {
        world.place_object(&foliations[m.foliation.0].co_parameters[m.co_parameter]);
        Ok(world.check(&initial)? == Validity::Valid)
    };
    let mut usable = |set: &super::format::EndSetSpec| -> Result<Vec<ManifoldId>, TaskError> {
        let mut out = Vec::new();
        for &i in &set.placements {
            let m = ManifoldId {
                foliation: FoliationId(set.foliation),
                co_parameter: i,
            };
            if !foliations[set.foliation].is_dropped(i) && valid_at(&mut world, m)? {
                out.push(m);
            }
        }
        Ok(out)
    };
    let ok_starts = usable(&sg.start)?;
    let ok_goals = usable(&sg.goal)?;
    let mut rng = rng_for(seed, 2000, 0);
    let mut start_goal = Vec::new();
    let possible = ok_starts.iter().any(|s| ok_goals.iter().any(|g| g != s));
    if !possible {
        return Err(TaskError::Field {
            file: spec.name.clone(),
            field: "start_goal".into(),
            message: "no pair of different, collision-free start and goal placements".into(),
        });
    }
    while start_goal.len() < sg.pairs {
        let s = ok_starts[rng.gen_range(0..ok_starts.len())];
        let g = ok_goals[rng.gen_range(0..ok_goals.len())];
        if s == g {
            continue;
        }
        let end = |manifold| Endpoint {
            manifold,
            q: initial.clone(),
        };
        start_goal.push((end(s), end(g)));
    }
    stats.time_s = started.elapsed().as_secs_f64();
    Ok(Problem {
        task: spec.name.clone(),
        robot: robot.name.clone(),
        scene: spec.scene.clone(),
        end_effector: robot.srdf.end_effector.clone(),
        joints: world.joint_names().to_vec(),
        foliations,
        intersections,
        start_goal,
        seed,
        key,
        stats,
    })
}

/// An intersection found for one grasp chain: its manifolds, the object's pose, the arm, its
/// branch.
struct Found {
    manifolds: [ManifoldId; 2],
    object: Isometry3<f64>,
    q: Vec<f64>,
    branch: u32,
}

impl Found {
    /// Whether this intersection and `job`'s lie in a common manifold.
    fn shares_manifold(&self, job: &Job) -> bool {
        self.manifolds.contains(&job.a) || self.manifolds.contains(&job.b)
    }
}

/// Which of the jobs `left` of one grasp chain (sorted by their `a` side) is solved next: the
/// first that shares a manifold with an intersection `found`, else the first (its position in
/// `left`; `None` when none is left). A chain is then followed along its manifolds — a
/// transport's entries, its exit into the pour, the pour's exit, ..., the release at the goal
/// placement last — so that each intersection is carried from one in a manifold they share.
fn next_job(jobs: &[Job], left: &[usize], found: &[Found]) -> Option<usize> {
    if left.is_empty() {
        return None;
    }
    let joined = |&i: &usize| found.iter().any(|f| f.shares_manifold(&jobs[i]));
    Some(left.iter().position(joined).unwrap_or(0))
}

/// The intersection found so far nearest `job`'s object pose (translation in m plus a tenth of
/// the rotation angle in rad) among those in a manifold shared with it, or among all when none
/// is: a continuation between two intersections of one manifold moves the object between two of
/// its poses (interpolated, not checked against the manifold's tolerance or for collisions, so a
/// branch label is a hint, not a proof, that a motion inside the manifold joins them).
fn nearest_found<'a>(found: &'a [Found], job: &Job) -> Option<&'a Found> {
    let d = |p: &Isometry3<f64>| {
        let rel = p.inverse() * job.object;
        rel.translation.vector.norm() + 0.1 * rel.rotation.angle()
    };
    let shared = found.iter().any(|f| f.shares_manifold(job));
    found
        .iter()
        .filter(|f| !shared || f.shares_manifold(job))
        .min_by(|a, b| d(&a.object).total_cmp(&d(&b.object)))
}

/// Largest joint difference (rad) between where a continuation ended and the intersection's IK
/// solution for the two to count as one branch.
const BRANCH_STEP: f64 = 0.05;

/// Whether IK solution `q` stayed at the continuation's end `carried` ([`BRANCH_STEP`]).
fn same_branch(carried: &[f64], q: &[f64]) -> bool {
    carried
        .iter()
        .zip(q)
        .all(|(a, b)| (a - b).abs() <= BRANCH_STEP)
}

/// Largest object-pose step of [`follow`]: 2 cm, 0.1 rad.
const FOLLOW_STEP: (f64, f64) = (0.02, 0.1);

/// Carries the arm holding the object with `grasp` at `q` from object pose `from` to `to` by small
/// IK steps, each starting where the last ended; `None` when a step has no solution nearby.
fn follow(
    w: &mut World,
    ee_name: &str,
    from: &Isometry3<f64>,
    to: &Isometry3<f64>,
    grasp: &Isometry3<f64>,
    q: &[f64],
) -> Option<Vec<f64>> {
    let ee = w.link_index(ee_name).ok()?;
    let rel = from.inverse() * to;
    let steps = (rel.translation.vector.norm() / FOLLOW_STEP.0)
        .max(rel.rotation.angle() / FOLLOW_STEP.1)
        .ceil()
        .max(1.0) as usize;
    let mut q = q.to_vec();
    for k in 1..=steps {
        let pose = from.lerp_slerp(to, k as f64 / steps as f64);
        let opts = IkOptions {
            attempts: 1,
            initial: Some(q.clone()),
            ..Default::default()
        };
        q = w.ik(ee, &(pose * grasp), &opts).ok().flatten()?;
    }
    Some(q)
}

/// One intersection attempt: IK for the gripper at object·grasp, collision-free, and (for a
/// placement) a collision-free straight approach back by `approach` (in the tool frame: the task's
/// approach length along the tool's approach axis).
#[allow(clippy::too_many_arguments)]
fn intersection_attempt(
    w: &mut World,
    job: &Job,
    initial: &[f64],
    ee_name: &str,
    seed: u64,
    restarts: u32,
    approach: Vector3<f64>,
) -> Result<Option<Intersection>, TaskError> {
    let ee = w.link_index(ee_name)?;
    let target = job.object * job.grasp;
    if job.placed {
        w.place_object(&job.object);
    } else {
        w.attach_object(ee, &job.grasp.inverse())?;
    }
    let ik_seed = rng_for(seed, job.entry as u64, job.attempt as u64).gen::<u64>();
    // The first restart starts from the grasp's seed configuration (see `generate`).
    let opts = IkOptions {
        seed: ik_seed,
        attempts: restarts,
        collision_free: true,
        initial: Some(initial.to_vec()),
        ..Default::default()
    };
    let Some(q) = w.ik(ee, &target, &opts)? else {
        return Ok(None);
    };
    if job.placed {
        // The grasp side of the intersection: the same configuration holding the object.
        w.attach_object(ee, &job.grasp.inverse())?;
        let held = w.check(&q)?;
        w.place_object(&job.object);
        if held != Validity::Valid {
            return Ok(None);
        }
        let pre = target * Isometry3::translation(-approach.x, -approach.y, -approach.z);
        let pre_opts = IkOptions {
            seed: ik_seed ^ 1,
            attempts: 1,
            collision_free: true,
            initial: Some(q.clone()),
            ..Default::default()
        };
        let Some(qp) = w.ik(ee, &pre, &pre_opts)? else {
            return Ok(None);
        };
        if !segment_valid(w, &qp, &q) {
            return Ok(None);
        }
        return Ok(Some(Intersection {
            a: job.a,
            b: job.b,
            q,
            action: Action::GraspRelease,
            pre_grasp: Some(qp),
            branch: None,
        }));
    }
    Ok(Some(Intersection {
        a: job.a,
        b: job.b,
        q,
        action: Action::Handover,
        pre_grasp: None,
        branch: None,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foliation::FoliationId;

    fn job(a: (usize, usize), b: (usize, usize)) -> Job {
        let m = |(f, c): (usize, usize)| ManifoldId {
            foliation: FoliationId(f),
            co_parameter: c,
        };
        Job {
            entry: 0,
            attempt: 0,
            a: m(a),
            b: m(b),
            object: Isometry3::identity(),
            grasp: Isometry3::identity(),
            placed: false,
        }
    }

    fn found(j: &Job) -> Found {
        Found {
            manifolds: [j.a, j.b],
            object: j.object,
            q: vec![0.0],
            branch: 0,
        }
    }

    /// A chain sorted by its `a` sides (entry at placement 0, release at the goal placement 3,
    /// the transport's exit, the pour's exit) is solved along its manifolds: the release, which
    /// shares a manifold only with the last handover, comes last.
    #[test]
    fn a_chain_is_solved_along_its_manifolds() {
        // Foliations: 0 placements, 1 transport, 2 pour, 3 place (grasp 7 throughout).
        let jobs = vec![
            job((0, 0), (1, 7)),
            job((0, 3), (3, 7)),
            job((1, 7), (2, 7)),
            job((2, 7), (3, 7)),
        ];
        let mut left: Vec<usize> = (0..jobs.len()).collect();
        let mut found_so_far = Vec::new();
        let mut order = Vec::new();
        while let Some(at) = next_job(&jobs, &left, &found_so_far) {
            let i = left.remove(at);
            found_so_far.push(found(&jobs[i]));
            order.push(i);
        }
        assert_eq!(order, vec![0, 2, 3, 1]);
        // With nothing found that shares a manifold, the first job left is next.
        assert_eq!(next_job(&jobs, &[1, 3], &[found(&jobs[0])]), Some(0));
        assert_eq!(next_job(&jobs, &[], &[]), None);
    }

    /// The continuation starts from an intersection in a shared manifold, even a farther one.
    #[test]
    fn the_nearest_intersection_in_a_shared_manifold_is_carried() {
        let mut entry = job((0, 0), (1, 7));
        entry.object = Isometry3::translation(0.0, -0.4, 0.0);
        let release = job((0, 3), (3, 7)); // at the origin, in no manifold of the exit
        let mut exit = job((1, 7), (2, 7));
        exit.object = Isometry3::translation(0.0, 0.1, 0.0);
        let found = vec![found(&entry), found(&release)];
        let from = nearest_found(&found, &exit).unwrap();
        assert_eq!(from.manifolds, [entry.a, entry.b]);
        // Sharing nothing with any, the nearest of all.
        let other = job((5, 1), (6, 1));
        assert_eq!(
            nearest_found(&found, &other).unwrap().manifolds,
            [release.a, release.b]
        );
    }
}
