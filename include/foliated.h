/* foliated: motion planning in foliated manifolds (FoliatedRepMap, MTG, ALEF), C ABI.
 *
 * BSD-3-Clause, part of the `foliated` project. Link with -lfoliated (libfoliated.so or libfoliated.a, built
 * by `cargo build --release --lib`); from CMake, `find_package(Foliated)` and `Foliated::foliated`.
 *
 * Conventions
 * - Every function returns a foliated_status; FOLIATED_OK (0) is success. On any other status,
 *   foliated_last_error() returns a message naming the argument and what was expected; every call clears it
 *   first, so it never describes an earlier call.
 * - Handles are opaque and created by a *_create / *_load / *_fit function and released by the matching
 *   *_free function (which accepts NULL).
 * - Thread safety. Different handles may be used from different threads at once. One handle takes one call
 *   at a time: a foliated_planner detects a second call while one runs (from another thread, or from a motion
 *   callback of its own solve) and refuses it with FOLIATED_ERROR_BUSY; the other handles (problems, GMMs,
 *   solutions, samplers, and the task and result a callback receives) must not be changed by one thread
 *   while another uses them, and functions taking them as `const` may be called from several threads at
 *   once. A *_free must not race any other call on the same handle. foliated_last_error is per thread.
 * - Limits. Counts and sizes are bounded (src/limits.rs, documented in docs/limits.md): at most 4096
 *   co-parameters per foliation, 256 foliations, 1e6 intersections and queries, 64 joints per problem
 *   (16 for a GMM), 2000 GMM components, 1e6 attempts, 1e7 samples per motion task. A value beyond a limit,
 *   or a size computation that overflows size_t, is FOLIATED_ERROR_RANGE; nothing is allocated for it.
 * - Configurations (starts, goals, intersections, samples, waypoints) must be finite; starts, goals and
 *   intersections must lie within the problem's joint bounds (FOLIATED_ERROR_INVALID otherwise).
 * - Arrays are passed with their length; a length that does not match (configurations of the wrong dof, a
 *   buffer too small) is rejected with FOLIATED_ERROR_SIZE. Structs passed by pointer carry their own size in
 *   `struct_size` (set it to sizeof the struct); a mismatch is FOLIATED_ERROR_SIZE.
 * - No function panics or throws across this boundary; an internal failure is FOLIATED_ERROR_INTERNAL.
 *
 * A problem (paper Sec. IV) is a set of foliations, each a family of manifolds indexed by a co-parameter; a
 * manifold is a foliated_manifold {foliation, co_parameter}; intersections are configurations valid in two
 * manifolds; a query is a start and a goal configuration in their manifolds. A problem is either loaded from
 * a shipped task (robot model, scene and constraints of the paper's tasks; solved with
 * foliated_planner_solve) or built by the application (its own constraints and collision checking; solved
 * with foliated_planner_solve_with, which calls back the application to plan each motion task, e.g. with
 * OMPL: see include/foliated/FoliatedPlanner.h).
 */
#ifndef FOLIATED_H_
#define FOLIATED_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C"
{
#endif

    /* ---- Status, errors, version
     * ------------------------------------------------------------------------------- */

    /** Result of every call: FOLIATED_OK or one of the FOLIATED_ERROR_* codes. */
    typedef int32_t foliated_status;

/** Success. */
#define FOLIATED_OK 0
/** A required pointer argument (handle or buffer) was NULL. */
#define FOLIATED_ERROR_NULL 1
/** A length or struct_size did not match what the call expects. */
#define FOLIATED_ERROR_SIZE 2
/** An argument is out of range or malformed (an index, a name, a non-finite value). */
#define FOLIATED_ERROR_INVALID 3
/** A robot, task, GMM or planner name is unknown, or a file could not be read (or written). */
#define FOLIATED_ERROR_NOT_FOUND 4
/** The call is not possible on this handle (e.g. foliated_planner_solve on a problem built by the
 * application). */
#define FOLIATED_ERROR_UNSUPPORTED 5
/** An internal failure (a bug): the message says where. */
#define FOLIATED_ERROR_INTERNAL 6
/** Not an error: returned by a motion callback (foliated_motion_fn) to end the query now, e.g. when the
    application's termination condition fired during the motion task. The solve then returns FOLIATED_OK with
    a solution of success 0 whose failure says it was stopped; the samples recorded so far are kept. */
#define FOLIATED_STOPPED 7
/** A count or size beyond a documented limit of the library (see "Limits" above), or a size computation
    (a product or sum of the lengths given) that would overflow size_t. Nothing was allocated. */
#define FOLIATED_ERROR_RANGE 8
/** The handle is in use by another call: from another thread, or reentrantly from a motion callback of the
    same planner's solve. Nothing was done; retry when the other call has returned. */
#define FOLIATED_ERROR_BUSY 9

/** Version of this ABI; FOLIATED_ABI_VERSION of the header the application was compiled with must equal
    foliated_abi_version() of the library it runs with. */
#define FOLIATED_ABI_VERSION 1u

    /** The ABI version of the library.  Thread safety: any thread, at any time. */
    uint32_t foliated_abi_version(void);

    /** The library's version string, e.g. "0.1.0" (static storage).  Thread safety: any thread, at any time.
       */
    const char *foliated_version(void);

    /** The message of the latest call on this thread if it did not return FOLIATED_OK, "" if it did (every
       call clears the message first). Valid until the next call into the library on this thread. Thread
       safe: each thread has its own message.  Thread safety: any thread, at any time. */
    const char *foliated_last_error(void);

    /* ---- Problems
     * ---------------------------------------------------------------------------------------------- */

    /** A foliated problem. */
    typedef struct foliated_problem foliated_problem;

    /** A manifold M<foliation, co_parameter>. */
    typedef struct foliated_manifold
    {
        /** Index of the foliation in its problem. */
        size_t foliation;
        /** Index of the co-parameter in its foliation. */
        size_t co_parameter;
    } foliated_manifold;

    /** Loads a shipped task (`slide_cup`, ..., or a task file path) for a shipped robot (`fetch`, `ur5`, or a
       URDF path with its SRDF beside it) and generates its problem with `seed` (cached on disk like `foliated
       task generate`).  Thread safety: any thread, concurrently with other calls (the new handle is the
       caller's). */
    foliated_status foliated_problem_load(const char *robot, const char *task, uint64_t seed,
                                          foliated_problem **out);

    /** An empty problem of the application's own: `dof` joints bounded by `lower[i] <= q[i] <= upper[i]`.
       Thread safety: any thread, concurrently with other calls (the new handle is the caller's). */
    foliated_status foliated_problem_create(const double *lower, const double *upper, size_t dof,
                                            foliated_problem **out);

    /** Adds a foliation of `co_parameters` manifolds to a problem made by foliated_problem_create.
       `similarity` is the row-major co_parameters x co_parameters matrix s(i, j) (symmetric, in [0, 1], ones
       on the diagonal; `similarity_len` = co_parameters^2), or NULL with similarity_len 0 for the identity
       (manifolds unrelated). Writes the new foliation's index to `foliation` (may be NULL).  Thread safety:
       no other call on the same handle at the same time. */
    foliated_status foliated_problem_add_foliation(foliated_problem *problem, const char *name,
                                                   size_t co_parameters, const double *similarity,
                                                   size_t similarity_len, size_t *foliation);

    /** Declares whether the manifolds of foliation `foliation` are thin: `thin` 1 (thin), 0 (not thin) or -1
       (derived, the default: a loaded task's foliation is thin when it is constrained and every constrained
       axis is an equality or a band of at most 0.05; a foliation added by foliated_problem_add_foliation
       describes no constraint and is never thin). The Atlas variants (`repmap-atlas`,
       `repmap-atlas-dynamic`) plan the motion tasks of a thin manifold on an atlas: foliated_motion_task_info's
       `use_atlas` is 1 for them (ManifoldMotion then plans on an ompl::base::AtlasStateSpace). Declare a
       foliation thin when its manifolds are equality constraints (or narrow bands) of low dimension, where an
       atlas covers the manifold better than projection; the other planners ignore it. Any problem, before the
       planner is created (a planner copies the problem).  Thread safety: no other call on the same handle at
       the same time. */
    foliated_status foliated_problem_set_thin(foliated_problem *problem, size_t foliation, int thin);

    /** Adds an intersection: configuration `q` (dof values) valid in manifolds `a` and `b` of different
     * foliations.  Thread safety: no other call on the same handle at the same time. */
    foliated_status foliated_problem_add_intersection(foliated_problem *problem, foliated_manifold a,
                                                      foliated_manifold b, const double *q, size_t dof);

    /** Adds a query: from `start` (dof values) in manifold `start_manifold` to `goal` in `goal_manifold`.
       Writes its index to `query` (may be NULL).  Thread safety: no other call on the same handle at the same
       time. */
    foliated_status foliated_problem_add_query(foliated_problem *problem, foliated_manifold start_manifold,
                                               const double *start, foliated_manifold goal_manifold,
                                               const double *goal, size_t dof, size_t *query);

    /** Facts about a problem. */
    typedef struct foliated_problem_info
    {
        /** Set to sizeof(foliated_problem_info) before the call. */
        size_t struct_size;
        /** Joints. */
        size_t dof;
        /** Foliations. */
        size_t foliations;
        /** Manifolds over all foliations. */
        size_t manifolds;
        /** Intersections. */
        size_t intersections;
        /** Queries (start/goal pairs). */
        size_t queries;
        /** 1 when loaded from a task (solvable by foliated_planner_solve), 0 when built by the application.
         */
        int32_t has_world;
    } foliated_problem_info;

    /** Fills `info` (whose struct_size must be set).  Thread safety: concurrently with other calls that only
       read the same handle; not while it is being changed or freed. */
    foliated_status foliated_problem_get_info(const foliated_problem *problem, foliated_problem_info *info);

    /** The joint bounds of a problem into `lower` and `upper` (`dof` values each, the problem's dof).  Thread
       safety: concurrently with other calls that only read the same handle; not while it is being changed or
       freed. */
    foliated_status foliated_problem_bounds(const foliated_problem *problem, double *lower, double *upper,
                                            size_t dof);

    /** Intersection `i` (< foliated_problem_info.intersections): its two manifolds into `a` and `b` and its
       configuration into `q` (`dof` values).  Thread safety: concurrently with other calls that only read the
       same handle; not while it is being changed or freed. */
    foliated_status foliated_problem_intersection(const foliated_problem *problem, size_t i,
                                                  foliated_manifold *a, foliated_manifold *b, double *q,
                                                  size_t dof);

    /** Number of co-parameters of foliation `foliation`.  Thread safety: concurrently with other calls that
       only read the same handle; not while it is being changed or freed. */
    foliated_status foliated_problem_foliation_size(const foliated_problem *problem, size_t foliation,
                                                    size_t *size);

    /** Releases a problem (NULL is ignored).  Thread safety: no other call on the same handle at the same
       time, or after. */
    void foliated_problem_free(foliated_problem *problem);

    /* ---- GMMs (the repetition roadmap's distributions)
     * ------------------------------------------------------- */

    /** A Gaussian mixture over configurations with its component graph. */
    typedef struct foliated_gmm foliated_gmm;

    /** Loads a shipped GMM (`fetch-k91`, `ur5-k127`, ...) or a GMM file (the `foliated-gmm` JSON format
       written by `foliated gmm fit` and foliated_gmm_save). A file that cannot be read is
       FOLIATED_ERROR_NOT_FOUND, one that is not a valid model FOLIATED_ERROR_INVALID (the message names the
       field).  Thread safety: any thread, concurrently with other calls (the new handle is the caller's). */
    foliated_status foliated_gmm_load(const char *name_or_path, foliated_gmm **out);

/** Fitting method: variational Bayesian GMM with a truncated Dirichlet-process prior (the paper's; unused
    components are switched off, their weights go to ~0). */
#define FOLIATED_GMM_DP 0
/** Fitting method: maximum-likelihood EM with exactly `components` components. */
#define FOLIATED_GMM_EM 1

    /** How foliated_gmm_fit_with fits; foliated_gmm_fit_options_default gives the defaults. */
    typedef struct foliated_gmm_fit_options
    {
        /** Set to sizeof(foliated_gmm_fit_options); foliated_gmm_fit_options_default sets it. */
        size_t struct_size;
        /** FOLIATED_GMM_DP (default) or FOLIATED_GMM_EM. */
        int32_t method;
        /** Components K, >= 1 and <= the number of configurations (the truncation level for DP); default
            91 (the paper's Fetch roadmap). */
        size_t components;
        /** Restarts from different k-means++ seeds, >= 1; the best lower bound is kept. Default 4. */
        size_t restarts;
        /** Convergence tolerance, > 0, on the change of the total lower bound (nats summed over all
            configurations, not per configuration) between two iterations, as scikit-learn's
            BayesianGaussianMixture. Default 1e-3. */
        double tolerance;
        /** Iteration limit per restart, >= 1; default 500. */
        size_t max_iterations;
        /** Seed of the initialisation; default 0. The fit is deterministic for a seed. */
        uint64_t seed;
    } foliated_gmm_fit_options;

    /** Fills `options` with the defaults (including struct_size).  Thread safety: any thread, concurrently
       with other calls (the new handle is the caller's). */
    foliated_status foliated_gmm_fit_options_default(foliated_gmm_fit_options *options);

    /** Fits a GMM to `path_count` paths of configurations as `options` says: path i has `path_lengths[i]`
       waypoints; `configurations` holds all waypoints, row-major, `configuration_count` x `dof`
       (configuration_count = the sum of path_lengths). Consecutive waypoints of a path give the component
       graph's edges. Deterministic for a seed. The joints are named q0, q1, ... and the robot `custom`.
       Thread safety: any thread, concurrently with other calls (the new handle is the caller's). */
    foliated_status foliated_gmm_fit_with(const double *configurations, size_t configuration_count,
                                          size_t dof, const size_t *path_lengths, size_t path_count,
                                          const foliated_gmm_fit_options *options, foliated_gmm **out);

    /** foliated_gmm_fit_with with the default options (Dirichlet process) but `components` and `seed`.
       Thread safety: any thread, concurrently with other calls (the new handle is the caller's). */
    foliated_status foliated_gmm_fit(const double *configurations, size_t configuration_count, size_t dof,
                                     const size_t *path_lengths, size_t path_count, size_t components,
                                     uint64_t seed, foliated_gmm **out);

    /** Number of components K (every component, also those the Dirichlet process switched off: the length
       of the arrays below; see foliated_gmm_effective_components) and of joints of a GMM.  Thread safety:
       concurrently with other calls that only read the same handle; not while it is being changed or freed.
       */
    foliated_status foliated_gmm_size(const foliated_gmm *gmm, size_t *components, size_t *dof);

    /** Facts about a GMM and its fit. */
    typedef struct foliated_gmm_info
    {
        /** Set to sizeof(foliated_gmm_info) before the call. */
        size_t struct_size;
        /** Components K. */
        size_t components;
        /** Joints. */
        size_t dof;
        /** Edges of the component graph. */
        size_t edges;
        /** FOLIATED_GMM_DP or FOLIATED_GMM_EM. */
        int32_t method;
        /** 1 when the kept restart met the tolerance before the iteration limit. */
        int32_t converged;
        /** Iterations run by the kept restart. */
        size_t iterations;
        /** Lower bound per configuration at the last iteration (the ELBO for DP, the mean log-likelihood
            for EM). */
        double lower_bound;
    } foliated_gmm_info;

    /** Fills `info` (whose struct_size must be set).  Thread safety: concurrently with other calls that only
       read the same handle; not while it is being changed or freed. */
    foliated_status foliated_gmm_get_info(const foliated_gmm *gmm, foliated_gmm_info *info);

    /** Number of components whose weight exceeds `threshold` (in [0, 1); `foliated gmm info` reports 1e-3):
       the components the Dirichlet process kept.  Thread safety: concurrently with other calls that only read
       the same handle; not while it is being changed or freed. */
    foliated_status foliated_gmm_effective_components(const foliated_gmm *gmm, double threshold,
                                                      size_t *count);

    /** The mixture weights (they sum to 1) into `weights`; `len` must be K.  Thread safety: concurrently with
       other calls that only read the same handle; not while it is being changed or freed. */
    foliated_status foliated_gmm_weights(const foliated_gmm *gmm, double *weights, size_t len);

    /** The means, one row of dof values per component, into `means`; `len` must be K * dof.  Thread safety:
       concurrently with other calls that only read the same handle; not while it is being changed or freed. */
    foliated_status foliated_gmm_means(const foliated_gmm *gmm, double *means, size_t len);

    /** The covariances, one row-major dof x dof matrix per component, into `covariances`; `len` must be
       K * dof * dof.  Thread safety: concurrently with other calls that only read the same handle; not while
       it is being changed or freed. */
    foliated_status foliated_gmm_covariances(const foliated_gmm *gmm, double *covariances, size_t len);

    /** The component configuration `q` (dof finite values) belongs to: argmax_k log w_k + log N(q | mean_k,
       covariance_k), ties to the lower index; what the planners use for every sample.  Thread safety:
       concurrently with other calls that only read the same handle; not while it is being changed or freed.
       */
    foliated_status foliated_gmm_predict(const foliated_gmm *gmm, const double *q, size_t dof,
                                         size_t *component);

    /** Writes the GMM (components, edges, fit figures) to `path` in the `foliated-gmm` JSON format that
       foliated_gmm_load and `foliated gmm info` read; the numbers round-trip exactly, so the loaded GMM
       predicts the same components. A file that cannot be written is FOLIATED_ERROR_NOT_FOUND.  Thread
       safety: concurrently with other calls that only read the same handle; not while it is being changed or
       freed. */
    foliated_status foliated_gmm_save(const foliated_gmm *gmm, const char *path);

    /** Releases a GMM (NULL is ignored).  Thread safety: no other call on the same handle at the same time,
       or after. */
    void foliated_gmm_free(foliated_gmm *gmm);

    /* ---- Planners
     * ------------------------------------------------------------------------------------------------ */

    /** A task planner with its experience. */
    typedef struct foliated_planner foliated_planner;

    /** Creates planner `name` (`mtg`, `alef`, `repmap`, `repmap-dynamic`, `repmap-atlas`,
       `repmap-atlas-dynamic`) for `problem` (copied). The `repmap*` planners need a `gmm` of the problem's
       dof (copied); the baselines take NULL.  Thread safety: any thread, concurrently with other calls (the
       new handle is the caller's). */
    foliated_status foliated_planner_create(const char *name, const foliated_problem *problem,
                                            const foliated_gmm *gmm, foliated_planner **out);

    /** Sets tunable `name` of a FoliatedRepMap planner to `value` (the RepMapParams keys of
       src/repmap/weights.rs: `p_small` and `p_large` (the penalties of Eq. 1), `failure_penalty`,
       `within_cost`, `intersection_cost`, `sample_ratio` (in [0, 1]), `atlas_similarity`, `atlas_per_update`,
       `max_charts`, `dynamic_threshold`, `dynamic_growth`, `dynamic_initial`, `max_goals`, `branch_aware`
       and `branch_pieces` (0 or 1), `budget_start` (in (0, 1]: the share of `options.motion_time` a motion task gets in a
       manifold before any timeout, doubled by each timeout there and by every second one in its foliation,
       never under 50 ms), `failure_route` (the share of its route's cost a failed motion task adds to the
       cost of crossing its goal intersection); whole numbers for the counts, >= 0 for all). The planner is
       remade with the new value, so its experience is forgotten.
       An unknown name is FOLIATED_ERROR_NOT_FOUND, a value out of range FOLIATED_ERROR_INVALID. MTG and ALEF
       accept the keys and ignore them.  Thread safety: one call per planner at a time; a concurrent or
       reentrant call (from another thread, or from a motion callback of this planner's solve) returns
       FOLIATED_ERROR_BUSY. */
    foliated_status foliated_planner_set_param(foliated_planner *planner, const char *name, double value);

    /** The value of tunable `name` (see foliated_planner_set_param) into `value`.  Thread safety: one call
       per planner at a time; a concurrent or reentrant call (from another thread, or from a motion callback of
       this planner's solve) returns FOLIATED_ERROR_BUSY. */
    foliated_status foliated_planner_get_param(const foliated_planner *planner, const char *name,
                                               double *value);

    /** Limits and seed of one query. */
    typedef struct foliated_options
    {
        /** Set to sizeof(foliated_options); foliated_options_default sets it. */
        size_t struct_size;
        /** Attempts (leads) per query; default 50. */
        uint32_t max_attempts;
        /** Keep the planner's experience from earlier queries (1) or reset it first (0, the paper's
         * benchmark); default 0. */
        int32_t keep_experience;
        /** Time limit of one motion task (s); default 1. FoliatedRepMap gives a task a share of it
         * (`budget_start`, see foliated_planner_set_param): the task's own time_limit. */
        double motion_time;
        /** Time limit of the whole query (s); <= 0 for none (default). */
        double query_time;
        /** Seed of every random choice of the query; default 0. */
        uint64_t seed;
    } foliated_options;

    /** Fills `options` with the defaults (including struct_size).  Thread safety: any thread, concurrently
       with other calls (the new handle is the caller's). */
    foliated_status foliated_options_default(foliated_options *options);

    /** A solution (or the record of a failed query). */
    typedef struct foliated_solution foliated_solution;

    /** Solves query `query` of a problem loaded from a task, planning every motion task in the task's robot
       and scene with OMPL and FCL; the solution is verified independently before success is reported.
       `options` may be NULL (defaults). A query that finds no solution is not an error: *out reports success
       0 and why.  Thread safety: one call per planner at a time; a concurrent or reentrant call (from another
       thread, or from a motion callback of this planner's solve) returns FOLIATED_ERROR_BUSY. */
    foliated_status foliated_planner_solve(foliated_planner *planner, size_t query,
                                           const foliated_options *options, foliated_solution **out);

    /** A motion task handed to the application's motion planner (borrowed for the duration of the callback).
     */
    typedef struct foliated_motion_task foliated_motion_task;

    /** What the application's motion planner reports for one task (borrowed for the duration of the
     * callback). */
    typedef struct foliated_motion_result foliated_motion_result;

    /** The application's motion planner: plan `task` (read it with foliated_motion_task_*), record the
       outcome in `result` (foliated_motion_result_*), return FOLIATED_OK. FOLIATED_STOPPED ends the query
       without error (no further motion task); any other status aborts the query with that status. It must not
       throw or longjmp across the library. */
    typedef foliated_status (*foliated_motion_fn)(void *user_data, const foliated_motion_task *task,
                                                  foliated_motion_result *result);

    /** Solves query `query` of any problem, calling `motion` for every motion task of every attempt. The
       solution's segments are what the callbacks reported; checking them against the application's
       constraints is the application's part. `options` may be NULL.  Thread safety: one call per planner at a
       time; a concurrent or reentrant call (from another thread, or from a motion callback of this planner's
       solve) returns FOLIATED_ERROR_BUSY. */
    foliated_status foliated_planner_solve_with(foliated_planner *planner, size_t query,
                                                const foliated_options *options, foliated_motion_fn motion,
                                                void *user_data, foliated_solution **out);

    /** foliated_planner_solve_with from `start` (dof values) in `start_manifold` to `goal` in
       `goal_manifold`, given here instead of as a query of the problem (checked as foliated_problem_add_query
       checks them); what an OMPL planner uses, whose start and goal come from its ProblemDefinition.  Thread
       safety: one call per planner at a time; a concurrent or reentrant call (from another thread, or from a
       motion callback of this planner's solve) returns FOLIATED_ERROR_BUSY. */
    foliated_status foliated_planner_solve_between_with(foliated_planner *planner,
                                                        foliated_manifold start_manifold, const double *start,
                                                        foliated_manifold goal_manifold, const double *goal,
                                                        size_t dof, const foliated_options *options,
                                                        foliated_motion_fn motion, void *user_data,
                                                        foliated_solution **out);

    /** Releases a planner (NULL is ignored).  Thread safety: no other call on the same handle at the same
       time, or after. */
    void foliated_planner_free(foliated_planner *planner);

    /* ---- Motion tasks (inside the callback)
     * -------------------------------------------------------------------- */

    /** Facts of a motion task. */
    typedef struct foliated_motion_task_info
    {
        /** Set to sizeof(foliated_motion_task_info) before the call. */
        size_t struct_size;
        /** The manifold to plan in. */
        foliated_manifold manifold;
        /** Joints. */
        size_t dof;
        /** Time limit (s): at most options.motion_time and what is left of options.query_time. */
        double time_limit;
        /** Seed for the motion planner's random choices. */
        uint64_t seed;
        /** 1 when the planner asks for an atlas (AtlasStateSpace), 0 for projection (ProjectedStateSpace). */
        int32_t use_atlas;
        /** Index of this task in its lead (0 = from the query's start). */
        size_t index;
        /** Chart seeds of the guidance (foliated_motion_task_chart). */
        size_t charts;
        /** Gaussian components of the guidance. */
        size_t gaussians;
    } foliated_motion_task_info;

    /** Fills `info` (whose struct_size must be set).  Thread safety: only inside the motion callback that
       received the handle, on its thread. */
    foliated_status foliated_motion_task_get_info(const foliated_motion_task *task,
                                                  foliated_motion_task_info *info);

    /** The start configuration (dof values).  Thread safety: only inside the motion callback that received
       the handle, on its thread. */
    foliated_status foliated_motion_task_start(const foliated_motion_task *task, double *q, size_t dof);

    /** The first goal configuration (dof values): foliated_motion_task_goal_at(task, 0, ...).  Thread safety:
       only inside the motion callback that received the handle, on its thread. */
    foliated_status foliated_motion_task_goal(const foliated_motion_task *task, double *q, size_t dof);

    /** Number of goals of the task (at least 1). A motion task may have several goals (every candidate
       intersection toward the query's goal, as in the paper's authors' framework): the path reported must
       end at one of them, and the goal it ends at decides the next manifold.  Thread safety: only inside the
       motion callback that received the handle, on its thread. */
    foliated_status foliated_motion_task_goal_count(const foliated_motion_task *task, size_t *count);

    /** Goal `i` (< foliated_motion_task_goal_count) of the task (dof values), cheapest first.  Thread safety:
       only inside the motion callback that received the handle, on its thread. */
    foliated_status foliated_motion_task_goal_at(const foliated_motion_task *task, size_t i, double *q,
                                                 size_t dof);

    /** Chart seed `i` of the guidance: its origin (dof values, to be projected onto the manifold) and weight.
      Thread safety: only inside the motion callback that received the handle, on its thread. */
    foliated_status foliated_motion_task_chart(const foliated_motion_task *task, size_t i, double *origin,
                                               size_t dof, double *weight);

    /** Records the path found: `waypoint_count` configurations, row-major (`len` = waypoint_count * dof),
       from the task's start to one of its goals (the goal it ends at is the goal reached). Marks the task
       solved.  Thread safety: only inside the motion callback that received the handle, on its thread. */
    foliated_status foliated_motion_result_set_path(foliated_motion_result *result, const double *waypoints,
                                                    size_t waypoint_count, size_t len);

/** Sample stage: the raw sample. */
#define FOLIATED_STAGE_BEFORE 0
/** Sample stage: the same sample after projection (must follow its FOLIATED_STAGE_BEFORE record). */
#define FOLIATED_STAGE_AFTER 1

/** Sample status (paper Sec. V-A.3): collision-free and on the manifold. */
#define FOLIATED_SAMPLE_VALID 0
/** The robot collides with the environment or itself, or is outside its limits. */
#define FOLIATED_SAMPLE_ENV_COLLISION 1
/** The manipulated object collides. */
#define FOLIATED_SAMPLE_OBJECT_COLLISION 2
/** Collision-free but off the manifold (before projection only). */
#define FOLIATED_SAMPLE_CONSTRAINT_VIOLATED 3
/** The projection did not reach a valid point of the manifold (after projection only). */
#define FOLIATED_SAMPLE_PROJECTION_FAILED 4

    /** Records one sample the motion planner drew (the FoliatedRepMap planners learn from them, Eq. 1).
       Thread safety: only inside the motion callback that received the handle, on its thread. */
    foliated_status foliated_motion_result_add_sample(foliated_motion_result *result, const double *q,
                                                      size_t dof, int32_t stage, int32_t status);

    /** Records that the task failed, with a reason (may be NULL). A result without a path is a failure.
       Thread safety: only inside the motion callback that received the handle, on its thread. */
    foliated_status foliated_motion_result_set_failure(foliated_motion_result *result, const char *reason);

    /* ---- Guided sampling (inside the callback)
     * ----------------------------------------------------------------- */

    /** The guidance of one motion task as a seeded sampler: every random choice of the paper's guided
     * sampling. */
    typedef struct foliated_sampler foliated_sampler;

    /** A sampler for `task`'s guidance, seeded with the task's seed; uniform draws are within the problem's
       joint bounds.  Thread safety: any thread, concurrently with other calls (the new handle is the
       caller's). */
    foliated_status foliated_sampler_create(const foliated_motion_task *task, foliated_sampler **out);

    /** Tells the sampler which chart seeds became charts (`usable[i]` = 1; `count` = the task's charts) and
       the radius of their tangent balls; chart draws need this call.  Thread safety: no other call on the
       same handle at the same time. */
    foliated_status foliated_sampler_set_charts(foliated_sampler *sampler, const uint8_t *usable,
                                                size_t count, double radius);

    /** Draws one raw sample: either a configuration into `q` (dof values; *chart = -1) or a point of the
       tangent space of chart *chart into `u` (k values, the manifold's dimension; k may be 0 when no charts
       are used).  Thread safety: no other call on the same handle at the same time. */
    foliated_status foliated_sampler_draw(foliated_sampler *sampler, double *q, size_t dof, double *u,
                                          size_t k, int64_t *chart);

    /** Releases a sampler (NULL is ignored).  Thread safety: no other call on the same handle at the same
       time, or after. */
    void foliated_sampler_free(foliated_sampler *sampler);

    /* ---- Solutions
     * ----------------------------------------------------------------------------------------------- */

    /** Figures of one query. */
    typedef struct foliated_solution_info
    {
        /** Set to sizeof(foliated_solution_info) before the call. */
        size_t struct_size;
        /** 1 when a solution was found (and, for foliated_planner_solve, verified). */
        int32_t success;
        /** Segments (one per manifold visited). */
        size_t segments;
        /** Joints. */
        size_t dof;
        /** Wall clock of the query (s). */
        double planning_time_s;
        /** Sum of joint-space segment lengths. */
        double solution_length;
        /** Time computing leads, planning motions, updating the planner (s). */
        double lead_s, motion_s, update_s;
        /** Leads tried and motion tasks planned. */
        size_t attempts, motion_tasks;
        /** Samples drawn by all motion tasks. */
        size_t samples;
        /** Roadmap nodes in use and in all. */
        size_t roadmap_used, roadmap_total;
    } foliated_solution_info;

    /** Fills `info` (whose struct_size must be set).  Thread safety: concurrently with other calls that only
       read the same handle; not while it is being changed or freed. */
    foliated_status foliated_solution_get_info(const foliated_solution *solution,
                                               foliated_solution_info *info);

    /** Why the query failed: a message in static-for-the-handle storage, "" on success.  Thread safety:
       concurrently with other calls that only read the same handle; not while it is being changed or freed. */
    const char *foliated_solution_failure(const foliated_solution *solution);

    /** Segment `i`: its manifold and number of waypoints.  Thread safety: concurrently with other calls that
       only read the same handle; not while it is being changed or freed. */
    foliated_status foliated_solution_segment(const foliated_solution *solution, size_t i,
                                              foliated_manifold *manifold, size_t *waypoint_count);

    /** The waypoints of segment `i`, row-major into `out` (`len` = waypoint_count * dof).  Thread safety:
       concurrently with other calls that only read the same handle; not while it is being changed or freed. */
    foliated_status foliated_solution_waypoints(const foliated_solution *solution, size_t i, double *out,
                                                size_t len);

    /** Releases a solution (NULL is ignored).  Thread safety: no other call on the same handle at the same
       time, or after. */
    void foliated_solution_free(foliated_solution *solution);

#ifdef __cplusplus
}
#endif

#endif
