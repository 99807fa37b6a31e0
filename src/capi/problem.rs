//! `foliated_problem_*`: problems loaded from a task or built by the application.

use std::ffi::c_char;

use super::{
    at_most, call, check_out, checked_mul, free, handle, handle_mut, put, put_handle, sized_put,
    text, values, values_mut, Done, Fail, FOLIATED_ERROR_NOT_FOUND,
};
use crate::bench::Prepared;
use crate::foliation::{
    Action, Endpoint, Foliation, FoliationId, GenerationStats, Intersection, ManifoldId, Problem,
    Similarity,
};
use crate::limits;
use crate::world::{Robot, Scene, World};

/// `foliated_manifold`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct foliated_manifold {
    /// Foliation index.
    pub foliation: usize,
    /// Co-parameter index.
    pub co_parameter: usize,
}

impl From<ManifoldId> for foliated_manifold {
    fn from(m: ManifoldId) -> Self {
        foliated_manifold {
            foliation: m.foliation.0,
            co_parameter: m.co_parameter,
        }
    }
}

/// `foliated_problem_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct foliated_problem_info {
    /// sizeof this struct.
    pub struct_size: usize,
    /// Joints.
    pub dof: usize,
    /// Foliations.
    pub foliations: usize,
    /// Manifolds.
    pub manifolds: usize,
    /// Intersections.
    pub intersections: usize,
    /// Queries.
    pub queries: usize,
    /// Loaded from a task (1) or built (0).
    pub has_world: i32,
}

/// The robot and scene of a problem loaded from a task.
#[derive(Clone)]
pub(crate) struct WorldSource {
    pub robot: Robot,
    pub scene: Scene,
}

/// `foliated_problem`: a problem, its joint bounds and, when loaded from a task, its world.
#[derive(Clone)]
pub struct foliated_problem {
    pub(crate) problem: Problem,
    pub(crate) bounds: Vec<(f64, f64)>,
    pub(crate) world: Option<WorldSource>,
}

impl foliated_problem {
    fn dof(&self) -> usize {
        self.bounds.len()
    }

    /// The manifold `m`, checked against the problem.
    pub(crate) fn manifold(&self, m: foliated_manifold, what: &str) -> Result<ManifoldId, Fail> {
        let f = self.problem.foliations.get(m.foliation).ok_or_else(|| {
            Fail::invalid(format!(
                "`{what}.foliation` is {}, but the problem has {} foliation(s)",
                m.foliation,
                self.problem.foliations.len()
            ))
        })?;
        if m.co_parameter >= f.len() {
            return Err(Fail::invalid(format!(
                "`{what}.co_parameter` is {}, but foliation {} (`{}`) has {} co-parameter(s)",
                m.co_parameter,
                m.foliation,
                f.name,
                f.len()
            )));
        }
        Ok(ManifoldId {
            foliation: FoliationId(m.foliation),
            co_parameter: m.co_parameter,
        })
    }

    /// A configuration of `dof` values, checked.
    pub(crate) fn configuration(
        &self,
        q: &[f64],
        dof: usize,
        what: &str,
    ) -> Result<Vec<f64>, Fail> {
        if dof != self.dof() {
            return Err(Fail::size(format!(
                "`dof` is {dof}, but the problem has {} joints",
                self.dof()
            )));
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(Fail::invalid(format!("`{what}[{i}]` is not finite")));
        }
        if let Some((i, (lo, hi))) = self
            .bounds
            .iter()
            .enumerate()
            .find(|(i, (lo, hi))| !(q[*i] >= *lo && q[*i] <= *hi))
        {
            return Err(Fail::invalid(format!(
                "`{what}[{i}]` is {}, outside the joint bounds [{lo}, {hi}]",
                q[i]
            )));
        }
        Ok(q.to_vec())
    }

    /// A start and a goal given through the C ABI (`start_manifold`, `start`, `goal_manifold`,
    /// `goal`, each configuration `dof` values), checked.
    ///
    /// # Safety
    /// `start` and `goal` are NULL or point at `dof` readable values.
    pub(crate) unsafe fn endpoints(
        &self,
        start_manifold: foliated_manifold,
        start: *const f64,
        goal_manifold: foliated_manifold,
        goal: *const f64,
        dof: usize,
    ) -> Result<(Endpoint, Endpoint), Fail> {
        let (ms, mg) = (
            self.manifold(start_manifold, "start_manifold")?,
            self.manifold(goal_manifold, "goal_manifold")?,
        );
        if dof != self.dof() {
            return Err(Fail::size(format!(
                "`dof` is {dof}, but the problem has {} joints",
                self.dof()
            )));
        }
        // SAFETY: `dof` readable values each, as the caller promises (NULL is refused).
        let (s, g) = unsafe { (values(start, dof, "start")?, values(goal, dof, "goal")?) };
        Ok((
            Endpoint {
                manifold: ms,
                q: self.configuration(s, dof, "start")?,
            },
            Endpoint {
                manifold: mg,
                q: self.configuration(g, dof, "goal")?,
            },
        ))
    }

    fn built(&mut self, what: &str) -> Result<&mut Problem, Fail> {
        if self.world.is_some() {
            return Err(Fail::new(
                super::FOLIATED_ERROR_UNSUPPORTED,
                format!("a problem loaded from a task cannot be changed ({what})"),
            ));
        }
        Ok(&mut self.problem)
    }
}

/// `foliated_problem_load`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_load(
    robot: *const c_char,
    task: *const c_char,
    seed: u64,
    out: *mut *mut foliated_problem,
) -> i32 {
    call("foliated_problem_load", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        let (robot, task) = unsafe { (text(robot, "robot")?, text(task, "task")?) };
        let not_found = |e: String| Fail::new(FOLIATED_ERROR_NOT_FOUND, e);
        let robot = Robot::resolve(robot, None).map_err(|e| not_found(e.to_string()))?;
        let prep = Prepared::new(&robot, task, seed).map_err(|e| not_found(e.to_string()))?;
        let world = World::new(&robot).map_err(|e| not_found(e.to_string()))?;
        let handle = foliated_problem {
            problem: prep.problem,
            bounds: world.bounds().to_vec(),
            world: Some(WorldSource {
                robot,
                scene: prep.scene,
            }),
        };
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, handle) };
        Ok(())
    })
}

/// `foliated_problem_create`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_create(
    lower: *const f64,
    upper: *const f64,
    dof: usize,
    out: *mut *mut foliated_problem,
) -> i32 {
    call("foliated_problem_create", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        if dof == 0 {
            return Err(Fail::size("`dof` is 0, expected at least one joint"));
        }
        at_most(dof, limits::MAX_PROBLEM_DOF, "dof")?;
        let (lo, hi) = unsafe { (values(lower, dof, "lower")?, values(upper, dof, "upper")?) };
        let mut bounds = Vec::with_capacity(dof);
        for i in 0..dof {
            if !(lo[i].is_finite() && hi[i].is_finite() && lo[i] < hi[i]) {
                return Err(Fail::invalid(format!(
                    "joint {i}: bounds [{}, {}] are not finite with lower < upper",
                    lo[i], hi[i]
                )));
            }
            bounds.push((lo[i], hi[i]));
        }
        let handle = foliated_problem {
            problem: Problem {
                task: "custom".into(),
                robot: "custom".into(),
                scene: String::new(),
                end_effector: String::new(),
                joints: (0..dof).map(|i| format!("q{i}")).collect(),
                foliations: Vec::new(),
                intersections: Vec::new(),
                start_goal: Vec::new(),
                seed: 0,
                key: String::new(),
                stats: GenerationStats::default(),
            },
            bounds,
            world: None,
        };
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, handle) };
        Ok(())
    })
}

/// `foliated_problem_add_foliation`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_add_foliation(
    problem: *mut foliated_problem,
    name: *const c_char,
    co_parameters: usize,
    similarity: *const f64,
    similarity_len: usize,
    foliation: *mut usize,
) -> i32 {
    call("foliated_problem_add_foliation", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle_mut(problem, "problem")? };
        let name = unsafe { text(name, "name")? }.to_owned();
        if co_parameters == 0 {
            return Err(Fail::size(
                "`co_parameters` is 0, expected at least one manifold",
            ));
        }
        // Checked before anything is allocated for them.
        at_most(co_parameters, limits::MAX_CO_PARAMETERS, "co_parameters")?;
        at_most(
            p.problem.foliations.len() + 1,
            limits::MAX_FOLIATIONS,
            "foliations after this one",
        )?;
        let square = checked_mul(co_parameters, co_parameters, "co_parameters²")?;
        let s = if similarity.is_null() && similarity_len == 0 {
            Similarity::identity(co_parameters)
        } else {
            if similarity_len != square {
                return Err(Fail::size(format!(
                    "`similarity_len` is {similarity_len}, expected co_parameters² = {square}"
                )));
            }
            let m = unsafe { values(similarity, similarity_len, "similarity")? };
            Similarity::from_matrix(co_parameters, m).map_err(Fail::invalid)?
        };
        let prob = p.built("add a foliation")?;
        if prob.foliations.iter().any(|f| f.name == name) {
            return Err(Fail::invalid(format!(
                "a foliation is already named `{name}`"
            )));
        }
        prob.foliations.push(Foliation::custom(name, s));
        let id = prob.foliations.len() - 1;
        if !foliation.is_null() {
            // SAFETY: non-null out-pointer as the header documents.
            unsafe { put(foliation, id, "foliation")? };
        }
        Ok(())
    })
}

/// `foliated_problem_set_thin`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_set_thin(
    problem: *mut foliated_problem,
    foliation: usize,
    thin: i32,
) -> i32 {
    call("foliated_problem_set_thin", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle_mut(problem, "problem")? };
        let declared = match thin {
            0 => Some(false),
            1 => Some(true),
            -1 => None,
            _ => {
                return Err(Fail::invalid(format!(
                    "`thin` is {thin}, expected 1 (thin), 0 (not thin) or -1 (derived)"
                )))
            }
        };
        let count = p.problem.foliations.len();
        let f = p.problem.foliations.get_mut(foliation).ok_or_else(|| {
            Fail::invalid(format!(
                "`foliation` is {foliation}, but the problem has {count} foliation(s)"
            ))
        })?;
        f.thin = declared;
        Ok(())
    })
}

/// `foliated_problem_add_intersection`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_add_intersection(
    problem: *mut foliated_problem,
    a: foliated_manifold,
    b: foliated_manifold,
    q: *const f64,
    dof: usize,
) -> i32 {
    call("foliated_problem_add_intersection", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle_mut(problem, "problem")? };
        let (ma, mb) = (p.manifold(a, "a")?, p.manifold(b, "b")?);
        if ma.foliation == mb.foliation {
            return Err(Fail::invalid(
                "`a` and `b` are in the same foliation; an intersection joins two foliations",
            ));
        }
        at_most(
            p.problem.intersections.len() + 1,
            limits::MAX_INTERSECTIONS,
            "intersections after this one",
        )?;
        if dof != p.dof() {
            return Err(Fail::size(format!(
                "`dof` is {dof}, but the problem has {} joints",
                p.dof()
            )));
        }
        let q = unsafe { values(q, dof, "q")? };
        let q = p.configuration(q, dof, "q")?;
        p.built("add an intersection")?
            .intersections
            .push(Intersection {
                a: ma,
                b: mb,
                q,
                action: Action::Handover,
                pre_grasp: None,
                branch: None,
            });
        Ok(())
    })
}

/// `foliated_problem_add_query`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_add_query(
    problem: *mut foliated_problem,
    start_manifold: foliated_manifold,
    start: *const f64,
    goal_manifold: foliated_manifold,
    goal: *const f64,
    dof: usize,
    query: *mut usize,
) -> i32 {
    call("foliated_problem_add_query", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle_mut(problem, "problem")? };
        at_most(
            p.problem.start_goal.len() + 1,
            limits::MAX_QUERIES,
            "queries after this one",
        )?;
        // SAFETY: `start` and `goal` hold `dof` values as the header documents.
        let ends = unsafe { p.endpoints(start_manifold, start, goal_manifold, goal, dof)? };
        let prob = p.built("add a query")?;
        prob.start_goal.push(ends);
        let id = prob.start_goal.len() - 1;
        if !query.is_null() {
            // SAFETY: non-null out-pointer as the header documents.
            unsafe { put(query, id, "query")? };
        }
        Ok(())
    })
}

/// `foliated_problem_get_info`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_get_info(
    problem: *const foliated_problem,
    info: *mut foliated_problem_info,
) -> i32 {
    call("foliated_problem_get_info", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle(problem, "problem")? };
        let value = foliated_problem_info {
            struct_size: std::mem::size_of::<foliated_problem_info>(),
            dof: p.dof(),
            foliations: p.problem.foliations.len(),
            manifolds: p.problem.manifold_count(),
            intersections: p.problem.intersections.len(),
            queries: p.problem.start_goal.len(),
            has_world: i32::from(p.world.is_some()),
        };
        unsafe { sized_put(info, value, "info") }
    })
}

/// `foliated_problem_foliation_size`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_foliation_size(
    problem: *const foliated_problem,
    foliation: usize,
    size: *mut usize,
) -> i32 {
    call("foliated_problem_foliation_size", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle(problem, "problem")? };
        let f = p.problem.foliations.get(foliation).ok_or_else(|| {
            Fail::invalid(format!(
                "`foliation` is {foliation}, but the problem has {} foliation(s)",
                p.problem.foliations.len()
            ))
        })?;
        unsafe { put(size, f.len(), "size") }
    })
}

/// `foliated_problem_bounds`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_bounds(
    problem: *const foliated_problem,
    lower: *mut f64,
    upper: *mut f64,
    dof: usize,
) -> i32 {
    call("foliated_problem_bounds", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle(problem, "problem")? };
        if dof != p.dof() {
            return Err(Fail::size(format!(
                "`dof` is {dof}, but the problem has {} joints",
                p.dof()
            )));
        }
        let (lo, hi) = unsafe {
            (
                values_mut(lower, dof, "lower")?,
                values_mut(upper, dof, "upper")?,
            )
        };
        for (j, (l, h)) in p.bounds.iter().enumerate() {
            lo[j] = *l;
            hi[j] = *h;
        }
        Ok(())
    })
}

/// `foliated_problem_intersection`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_intersection(
    problem: *const foliated_problem,
    i: usize,
    a: *mut foliated_manifold,
    b: *mut foliated_manifold,
    q: *mut f64,
    dof: usize,
) -> i32 {
    call("foliated_problem_intersection", || -> Done {
        // SAFETY: pointers as the header documents.
        let p = unsafe { handle(problem, "problem")? };
        let x = p.problem.intersections.get(i).ok_or_else(|| {
            Fail::invalid(format!(
                "`i` is {i}, but the problem has {} intersection(s)",
                p.problem.intersections.len()
            ))
        })?;
        if dof != p.dof() {
            return Err(Fail::size(format!(
                "`dof` is {dof}, but the problem has {} joints",
                p.dof()
            )));
        }
        unsafe {
            values_mut(q, dof, "q")?.copy_from_slice(&x.q);
            put(a, x.a.into(), "a")?;
            put(b, x.b.into(), "b")
        }
    })
}

/// `foliated_problem_free`.
#[no_mangle]
pub unsafe extern "C" fn foliated_problem_free(problem: *mut foliated_problem) {
    // SAFETY: a handle from foliated_problem_load/create, released once.
    unsafe { free(problem) }
}
