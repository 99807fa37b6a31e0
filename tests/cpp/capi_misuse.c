/* The C ABI under misuse, from C, built with AddressSanitizer and UndefinedBehaviorSanitizer (tests/cpp_client.rs
 * runs it in the FOLIATED_SANITIZE=ON build): every foliated_* function of include/foliated.h is called with
 * NULL handles and buffers, zero and huge sizes, size products and sums that wrap size_t, out-of-range
 * indices, wrong struct sizes and non-finite numbers. Each call must return a non-OK status with a message
 * (the status the header documents where it names one) and nothing may abort, leak or touch memory it should
 * not; valid calls in between show the handles still work after the refused ones. Prints one line per
 * failed expectation and exits 1 if there was any. */
#include <foliated.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;
static int checks = 0;

/* `got` must be `want` (or any error when want < 0) with a non-empty message containing `needle`. */
static void expect_error(int line, const char *call, foliated_status got, foliated_status want,
                         const char *needle)
{
    const char *msg = foliated_last_error();
    ++checks;
    if (got == FOLIATED_OK || (want >= 0 && got != want) || msg == NULL || msg[0] == '\0' ||
        (needle != NULL && strstr(msg, needle) == NULL))
    {
        fprintf(stderr, "capi_misuse.c:%d: %s returned %d (expected %d), message \"%s\" (expected \"%s\")\n",
                line, call, (int)got, (int)want, msg ? msg : "(null)", needle ? needle : "");
        ++failures;
    }
}

static void expect_ok(int line, const char *call, foliated_status got)
{
    ++checks;
    if (got != FOLIATED_OK)
    {
        fprintf(stderr, "capi_misuse.c:%d: %s returned %d: %s\n", line, call, (int)got, foliated_last_error());
        ++failures;
    }
}

static void expect_true(int line, const char *what, int ok)
{
    ++checks;
    if (!ok)
    {
        fprintf(stderr, "capi_misuse.c:%d: expected %s\n", line, what);
        ++failures;
    }
}

#define REJECTS(call, want, needle) expect_error(__LINE__, #call, (call), (want), (needle))
#define ANY_ERROR (-1)
#define OK(call) expect_ok(__LINE__, #call, (call))
#define TRUE(cond) expect_true(__LINE__, #cond, (cond))

static const double LO[2] = {-1.0, -1.0};
static const double HI[2] = {1.0, 1.0};
static const foliated_manifold A0 = {0, 0};
static const foliated_manifold B0 = {1, 0};

/* ---- Version and errors */
static void version_and_errors(void)
{
    TRUE(foliated_abi_version() == FOLIATED_ABI_VERSION);
    TRUE(foliated_version() != NULL && foliated_version()[0] != '\0');
    TRUE(foliated_last_error() != NULL);
}

/* ---- Problems */
static foliated_problem *problems(void)
{
    foliated_problem *p = NULL;
    double nan_lo[2] = {NAN, -1.0};
    double rev_lo[2] = {2.0, -1.0};
    REJECTS(foliated_problem_create(LO, HI, 2, NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_create(NULL, HI, 2, &p), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_create(LO, HI, 0, &p), ANY_ERROR, NULL);
    REJECTS(foliated_problem_create(LO, HI, SIZE_MAX, &p), FOLIATED_ERROR_RANGE, NULL);
    REJECTS(foliated_problem_create(nan_lo, HI, 2, &p), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_create(rev_lo, HI, 2, &p), FOLIATED_ERROR_INVALID, NULL);
    TRUE(p == NULL);

    REJECTS(foliated_problem_load(NULL, "slide_cup", 0, &p), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_load("fetch", NULL, 0, &p), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_load("fetch", "slide_cup", 0, NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_load("no-such-robot", "slide_cup", 0, &p), FOLIATED_ERROR_NOT_FOUND, NULL);
    REJECTS(foliated_problem_load("fetch", "no-such-task", 0, &p), FOLIATED_ERROR_NOT_FOUND, NULL);
    TRUE(p == NULL);

    OK(foliated_problem_create(LO, HI, 2, &p));
    size_t f = 99;
    const double bad_sim[4] = {1.0, 2.0, 2.0, 1.0}; /* outside [0, 1] */
    const double nan_sim[4] = {1.0, NAN, NAN, 1.0};
    REJECTS(foliated_problem_add_foliation(NULL, "a", 1, NULL, 0, &f), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_foliation(p, NULL, 1, NULL, 0, &f), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_foliation(p, "a", 0, NULL, 0, &f), ANY_ERROR, NULL);
    REJECTS(foliated_problem_add_foliation(p, "a", 100000, NULL, 0, &f), FOLIATED_ERROR_RANGE, NULL);
#if SIZE_MAX > 0xFFFFFFFFu
    /* 2^32 co-parameters: co_parameters^2 wraps to 0 in 64 bits. */
    REJECTS(foliated_problem_add_foliation(p, "a", (size_t)1 << 32, NULL, 0, &f), FOLIATED_ERROR_RANGE, NULL);
#endif
    REJECTS(foliated_problem_add_foliation(p, "a", 2, bad_sim, 3, &f), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_problem_add_foliation(p, "a", 2, NULL, 4, &f), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_foliation(p, "a", 2, bad_sim, 4, &f), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_add_foliation(p, "a", 2, nan_sim, 4, &f), FOLIATED_ERROR_INVALID, NULL);
    TRUE(f == 99);
    OK(foliated_problem_add_foliation(p, "a", 1, NULL, 0, &f));
    TRUE(f == 0);
    OK(foliated_problem_add_foliation(p, "b", 1, NULL, 0, NULL));
    REJECTS(foliated_problem_set_thin(NULL, 0, 1), FOLIATED_ERROR_NULL, "problem");
    REJECTS(foliated_problem_set_thin(p, 2, 1), FOLIATED_ERROR_INVALID, "2 foliation");
    REJECTS(foliated_problem_set_thin(p, SIZE_MAX, 0), FOLIATED_ERROR_INVALID, "foliation");
    REJECTS(foliated_problem_set_thin(p, 0, 2), FOLIATED_ERROR_INVALID, "thin");
    OK(foliated_problem_set_thin(p, 0, 1));
    OK(foliated_problem_set_thin(p, 0, -1));

    const double origin[2] = {0.0, 0.0};
    const double outside[2] = {0.0, 1.5};
    const double nan_q[2] = {0.0, NAN};
    const double inf_q[2] = {INFINITY, 0.0};
    const foliated_manifold nowhere = {7, 0};
    const foliated_manifold no_co = {0, 5};
    REJECTS(foliated_problem_add_intersection(NULL, A0, B0, origin, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_intersection(p, A0, B0, NULL, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_intersection(p, A0, B0, origin, 3), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_problem_add_intersection(p, A0, B0, origin, SIZE_MAX), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_problem_add_intersection(p, A0, A0, origin, 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_add_intersection(p, nowhere, B0, origin, 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_add_intersection(p, no_co, B0, origin, 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_add_intersection(p, A0, B0, outside, 2), FOLIATED_ERROR_INVALID, "joint bounds");
    REJECTS(foliated_problem_add_intersection(p, A0, B0, nan_q, 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_add_intersection(p, A0, B0, inf_q, 2), FOLIATED_ERROR_INVALID, NULL);
    OK(foliated_problem_add_intersection(p, A0, B0, origin, 2));

    const double start[2] = {-0.5, 0.0};
    const double goal[2] = {0.5, 0.0};
    size_t query = 99;
    REJECTS(foliated_problem_add_query(NULL, A0, start, B0, goal, 2, &query), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_query(p, A0, NULL, B0, goal, 2, &query), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_query(p, A0, start, B0, NULL, 2, &query), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_add_query(p, A0, start, B0, goal, 1, &query), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_problem_add_query(p, nowhere, start, B0, goal, 2, &query), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_add_query(p, A0, outside, B0, goal, 2, &query), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_add_query(p, A0, start, B0, nan_q, 2, &query), FOLIATED_ERROR_INVALID, NULL);
    TRUE(query == 99);
    OK(foliated_problem_add_query(p, A0, start, B0, goal, 2, &query));
    TRUE(query == 0);

    foliated_problem_info info;
    memset(&info, 0, sizeof info);
    REJECTS(foliated_problem_get_info(p, &info), FOLIATED_ERROR_SIZE, NULL); /* struct_size 0 */
    info.struct_size = sizeof info + 8;
    REJECTS(foliated_problem_get_info(p, &info), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_problem_get_info(NULL, &info), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_get_info(p, NULL), FOLIATED_ERROR_NULL, NULL);
    info.struct_size = sizeof info;
    OK(foliated_problem_get_info(p, &info));
    TRUE(info.dof == 2 && info.foliations == 2 && info.manifolds == 2 && info.intersections == 1 &&
         info.queries == 1 && info.has_world == 0);

    double lo[2], hi[2];
    REJECTS(foliated_problem_bounds(NULL, lo, hi, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_bounds(p, NULL, hi, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_bounds(p, lo, hi, 1), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_problem_bounds(p, lo, hi, SIZE_MAX), FOLIATED_ERROR_SIZE, NULL);
    OK(foliated_problem_bounds(p, lo, hi, 2));
    TRUE(lo[0] == -1.0 && hi[1] == 1.0);

    foliated_manifold a, b;
    double q[2];
    REJECTS(foliated_problem_intersection(NULL, 0, &a, &b, q, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_intersection(p, 1, &a, &b, q, 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_intersection(p, SIZE_MAX, &a, &b, q, 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_intersection(p, 0, &a, &b, q, 3), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_problem_intersection(p, 0, NULL, &b, q, 2), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_problem_intersection(p, 0, &a, &b, q, 2));
    TRUE(a.foliation == 0 && b.foliation == 1 && q[0] == 0.0);

    size_t size = 0;
    REJECTS(foliated_problem_foliation_size(NULL, 0, &size), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_problem_foliation_size(p, 2, &size), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_foliation_size(p, SIZE_MAX, &size), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_problem_foliation_size(p, 0, NULL), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_problem_foliation_size(p, 1, &size));
    TRUE(size == 1);

    foliated_problem_free(NULL);
    return p;
}

/* ---- GMMs */
static foliated_gmm *gmms(void)
{
    /* Two paths of 2-joint waypoints across q0 in [-0.6, 0.6] (joining the two components the fit finds):
       40 configurations. */
    enum
    {
        N = 40
    };
    double x[N * 2];
    for (int i = 0; i < N; ++i)
    {
        int j = i % (N / 2);
        x[2 * i] = -0.6 + 1.2 * j / (N / 2 - 1);
        x[2 * i + 1] = (i < N / 2 ? 0.03 : -0.03) + 0.01 * (j % 3);
    }
    const size_t lengths[2] = {N / 2, N / 2};
    const size_t wrapping[2] = {SIZE_MAX, 41}; /* sum wraps past SIZE_MAX to 40 */
    foliated_gmm *g = NULL;
    foliated_gmm_fit_options o;
    REJECTS(foliated_gmm_fit_options_default(NULL), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_gmm_fit_options_default(&o));
    o.components = 2;
    o.restarts = 1;
    REJECTS(foliated_gmm_fit_with(NULL, N, 2, lengths, 2, &o, &g), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_fit_with(x, N, 2, NULL, 2, &o, &g), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_fit_with(x, N, 2, lengths, 2, &o, NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_fit_with(x, N, 2, lengths, 2, NULL, &g), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_fit_with(x, N, 2, wrapping, 2, &o, &g), ANY_ERROR, NULL);
    REJECTS(foliated_gmm_fit_with(x, N + 1, 2, lengths, 2, &o, &g), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_gmm_fit_with(x, SIZE_MAX / 2 + 2, 2, lengths, 2, &o, &g), ANY_ERROR, NULL);
    REJECTS(foliated_gmm_fit_with(x, N, 0, lengths, 2, &o, &g), ANY_ERROR, NULL);
    REJECTS(foliated_gmm_fit_with(x, N, 1000, lengths, 2, &o, &g), FOLIATED_ERROR_RANGE, NULL);
    /* One field of the options out of range at a time. */
#define REJECTS_FIT_OPTION(field, value, want)                                                                 \
    do                                                                                                         \
    {                                                                                                          \
        foliated_gmm_fit_options bad = o;                                                                      \
        bad.field = (value);                                                                                   \
        expect_error(__LINE__, "foliated_gmm_fit_with with " #field " = " #value,                              \
                     foliated_gmm_fit_with(x, N, 2, lengths, 2, &bad, &g), (want), NULL);                      \
    } while (0)
    REJECTS_FIT_OPTION(struct_size, 3, FOLIATED_ERROR_SIZE);
    REJECTS_FIT_OPTION(method, 7, FOLIATED_ERROR_INVALID);
    REJECTS_FIT_OPTION(tolerance, NAN, FOLIATED_ERROR_INVALID);
    REJECTS_FIT_OPTION(components, 0, ANY_ERROR);
    REJECTS_FIT_OPTION(components, 1000000000, FOLIATED_ERROR_RANGE);
    REJECTS_FIT_OPTION(restarts, 0, ANY_ERROR);
    REJECTS_FIT_OPTION(max_iterations, SIZE_MAX, FOLIATED_ERROR_RANGE);
    double nan_x[N * 2];
    memcpy(nan_x, x, sizeof x);
    nan_x[17] = NAN;
    REJECTS(foliated_gmm_fit_with(nan_x, N, 2, lengths, 2, &o, &g), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_gmm_fit(x, N, 2, lengths, 2, 0, 0, &g), ANY_ERROR, NULL);
    REJECTS(foliated_gmm_fit(x, N, 2, lengths, 2, SIZE_MAX, 0, &g), FOLIATED_ERROR_RANGE, NULL);
    TRUE(g == NULL);
    OK(foliated_gmm_fit(x, N, 2, lengths, 2, 2, 0, &g));
    foliated_gmm_free(g);
    g = NULL;
    OK(foliated_gmm_fit_with(x, N, 2, lengths, 2, &o, &g));

    size_t k = 0, dof = 0, count = 0;
    REJECTS(foliated_gmm_size(NULL, &k, &dof), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_size(g, NULL, &dof), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_gmm_size(g, &k, &dof));
    TRUE(k == 2 && dof == 2);

    foliated_gmm_info gi;
    memset(&gi, 0, sizeof gi);
    REJECTS(foliated_gmm_get_info(g, &gi), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_gmm_get_info(NULL, &gi), FOLIATED_ERROR_NULL, NULL);
    gi.struct_size = sizeof gi;
    OK(foliated_gmm_get_info(g, &gi));
    TRUE(gi.components == 2 && gi.method == FOLIATED_GMM_DP);

    REJECTS(foliated_gmm_effective_components(NULL, 1e-3, &count), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_effective_components(g, NAN, &count), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_gmm_effective_components(g, 1.0, &count), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_gmm_effective_components(g, -0.5, &count), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_gmm_effective_components(g, 1e-3, NULL), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_gmm_effective_components(g, 1e-3, &count));
    TRUE(count >= 1 && count <= 2);

    double w[2], mu[4], cov[8];
    REJECTS(foliated_gmm_weights(NULL, w, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_weights(g, NULL, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_weights(g, w, 1), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_gmm_weights(g, w, SIZE_MAX), FOLIATED_ERROR_SIZE, NULL);
    OK(foliated_gmm_weights(g, w, 2));
    TRUE(fabs(w[0] + w[1] - 1.0) < 1e-9);
    REJECTS(foliated_gmm_means(g, mu, 3), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_gmm_means(NULL, mu, 4), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_gmm_means(g, mu, 4));
    REJECTS(foliated_gmm_covariances(g, cov, 7), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_gmm_covariances(g, NULL, 8), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_gmm_covariances(g, cov, 8));

    const double here[2] = {0.5, 0.0};
    const double nan_q[2] = {NAN, 0.0};
    size_t component = 99;
    REJECTS(foliated_gmm_predict(NULL, here, 2, &component), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_predict(g, NULL, 2, &component), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_predict(g, here, 3, &component), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_gmm_predict(g, nan_q, 2, &component), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_gmm_predict(g, here, 2, NULL), FOLIATED_ERROR_NULL, NULL);
    TRUE(component == 99);
    OK(foliated_gmm_predict(g, here, 2, &component));
    TRUE(component < 2);

    REJECTS(foliated_gmm_save(NULL, "x.json"), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_save(g, NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_save(g, "no-such-directory/sub/gmm.json"), FOLIATED_ERROR_NOT_FOUND, NULL);
    OK(foliated_gmm_save(g, "capi_misuse_gmm.json"));
    foliated_gmm *back = NULL;
    OK(foliated_gmm_load("capi_misuse_gmm.json", &back));
    size_t again = 99;
    OK(foliated_gmm_predict(back, here, 2, &again));
    TRUE(again == component);
    foliated_gmm_free(back);

    FILE *f = fopen("capi_misuse_bad.json", "w");
    if (f)
    {
        fputs("{\"format\": \"foliated-gmm\", \"version\": 1, \"components\": [", f);
        fclose(f);
    }
    back = NULL;
    REJECTS(foliated_gmm_load(NULL, &back), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_load("capi_misuse_gmm.json", NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_gmm_load("no-such-gmm", &back), FOLIATED_ERROR_NOT_FOUND, NULL);
    REJECTS(foliated_gmm_load("capi_misuse_bad.json", &back), FOLIATED_ERROR_INVALID, NULL);
    TRUE(back == NULL);
    remove("capi_misuse_gmm.json");
    remove("capi_misuse_bad.json");
    foliated_gmm_free(NULL);
    return g;
}

/* ---- Motion tasks, results and samplers, inside the callback */
typedef struct
{
    foliated_planner *planner;
    int calls;
} callback_state;

static foliated_status motion(void *user_data, const foliated_motion_task *task, foliated_motion_result *result)
{
    callback_state *st = (callback_state *)user_data;
    ++st->calls;
    foliated_motion_task_info info;
    memset(&info, 0, sizeof info);
    REJECTS(foliated_motion_task_get_info(task, &info), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_motion_task_get_info(NULL, &info), FOLIATED_ERROR_NULL, NULL);
    info.struct_size = sizeof info;
    OK(foliated_motion_task_get_info(task, &info));
    TRUE(info.dof == 2);

    double start[2], goal[2], origin[2], weight = 0.0;
    size_t goals = 0;
    REJECTS(foliated_motion_task_start(NULL, start, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_motion_task_start(task, NULL, 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_motion_task_start(task, start, 3), FOLIATED_ERROR_SIZE, NULL);
    OK(foliated_motion_task_start(task, start, 2));
    REJECTS(foliated_motion_task_goal(task, goal, 1), FOLIATED_ERROR_SIZE, NULL);
    OK(foliated_motion_task_goal(task, goal, 2));
    REJECTS(foliated_motion_task_goal_count(task, NULL), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_motion_task_goal_count(task, &goals));
    TRUE(goals >= 1);
    REJECTS(foliated_motion_task_goal_at(task, goals, goal, 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_motion_task_goal_at(task, SIZE_MAX, goal, 2), FOLIATED_ERROR_INVALID, NULL);
    OK(foliated_motion_task_goal_at(task, 0, goal, 2));
    REJECTS(foliated_motion_task_chart(task, info.charts, origin, 2, &weight), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_motion_task_chart(NULL, 0, origin, 2, &weight), FOLIATED_ERROR_NULL, NULL);

    /* Reentrant use of the planner that is solving: refused, nothing done. */
    double value = 0.0;
    foliated_solution *inner = NULL;
    REJECTS(foliated_planner_solve_with(st->planner, 0, NULL, motion, st, &inner), FOLIATED_ERROR_BUSY, NULL);
    REJECTS(foliated_planner_set_param(st->planner, "max_goals", 2.0), FOLIATED_ERROR_BUSY, NULL);
    REJECTS(foliated_planner_get_param(st->planner, "max_goals", &value), FOLIATED_ERROR_BUSY, NULL);
    TRUE(inner == NULL);

    foliated_sampler *s = NULL;
    REJECTS(foliated_sampler_create(NULL, &s), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_sampler_create(task, NULL), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_sampler_create(task, &s));
    const uint8_t usable[1] = {1};
    REJECTS(foliated_sampler_set_charts(NULL, usable, 0, 0.1), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_sampler_set_charts(s, usable, info.charts + 1, 0.1), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_sampler_set_charts(s, usable, info.charts, NAN), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_sampler_set_charts(s, usable, info.charts, -1.0), FOLIATED_ERROR_INVALID, NULL);
    double q[2], u[2];
    int64_t chart = 0;
    REJECTS(foliated_sampler_draw(NULL, q, 2, u, 0, &chart), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_sampler_draw(s, q, 3, u, 0, &chart), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_sampler_draw(s, NULL, 2, u, 0, &chart), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_sampler_draw(s, q, 2, u, 0, &chart));
    TRUE(chart == -1 && q[0] >= -1.0 && q[0] <= 1.0);
    foliated_sampler_free(s);
    foliated_sampler_free(NULL);

    const double nan_q[2] = {NAN, 0.0};
    REJECTS(foliated_motion_result_add_sample(NULL, q, 2, FOLIATED_STAGE_BEFORE, FOLIATED_SAMPLE_VALID),
            FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_motion_result_add_sample(result, NULL, 2, FOLIATED_STAGE_BEFORE, FOLIATED_SAMPLE_VALID),
            FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_motion_result_add_sample(result, q, 3, FOLIATED_STAGE_BEFORE, FOLIATED_SAMPLE_VALID),
            FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_motion_result_add_sample(result, nan_q, 2, FOLIATED_STAGE_BEFORE, FOLIATED_SAMPLE_VALID),
            FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_motion_result_add_sample(result, q, 2, 9, FOLIATED_SAMPLE_VALID), FOLIATED_ERROR_INVALID,
            NULL);
    REJECTS(foliated_motion_result_add_sample(result, q, 2, FOLIATED_STAGE_BEFORE, 77), FOLIATED_ERROR_INVALID,
            NULL);
    OK(foliated_motion_result_add_sample(result, q, 2, FOLIATED_STAGE_BEFORE, FOLIATED_SAMPLE_VALID));

    double path[4] = {start[0], start[1], goal[0], goal[1]};
    double nan_path[4] = {start[0], start[1], NAN, goal[1]};
    REJECTS(foliated_motion_result_set_path(NULL, path, 2, 4), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_motion_result_set_path(result, NULL, 2, 4), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_motion_result_set_path(result, path, 2, 3), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_motion_result_set_path(result, path, 0, 0), ANY_ERROR, NULL);
    /* waypoint_count * dof wraps: (SIZE_MAX / 2 + 3) * 2 = 4. */
    REJECTS(foliated_motion_result_set_path(result, path, SIZE_MAX / 2 + 3, 4), ANY_ERROR, NULL);
    REJECTS(foliated_motion_result_set_path(result, nan_path, 2, 4), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_motion_result_set_failure(NULL, "x"), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_motion_result_set_failure(result, NULL));
    OK(foliated_motion_result_set_path(result, path, 2, 4));
    return FOLIATED_OK;
}

/* ---- Planners and solutions */
static void planners(foliated_problem *p, foliated_gmm *g)
{
    foliated_planner *pl = NULL;
    foliated_gmm *wrong_dof = NULL;
    REJECTS(foliated_planner_create(NULL, p, NULL, &pl), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_create("mtg", NULL, NULL, &pl), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_create("mtg", p, NULL, NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_create("rrt", p, NULL, &pl), FOLIATED_ERROR_NOT_FOUND, NULL);
    REJECTS(foliated_planner_create("repmap", p, NULL, &pl), ANY_ERROR, NULL);
    OK(foliated_gmm_load("fetch-k91", &wrong_dof));
    REJECTS(foliated_planner_create("repmap", p, wrong_dof, &pl), ANY_ERROR, NULL);
    foliated_gmm_free(wrong_dof);
    TRUE(pl == NULL);
    OK(foliated_planner_create("repmap", p, g, &pl));

    double value = 0.0;
    REJECTS(foliated_planner_set_param(NULL, "max_goals", 1.0), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_set_param(pl, NULL, 1.0), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_set_param(pl, "no_such_param", 1.0), FOLIATED_ERROR_NOT_FOUND, NULL);
    REJECTS(foliated_planner_set_param(pl, "p_small", NAN), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_set_param(pl, "p_small", -1.0), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_set_param(pl, "max_goals", 1.5), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_set_param(pl, "sample_ratio", 2.0), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_set_param(pl, "branch_aware", 3.0), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_set_param(pl, "budget_start", 0.0), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_set_param(pl, "budget_start", 1.5), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_get_param(NULL, "max_goals", &value), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_get_param(pl, "max_goals", NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_get_param(pl, "nope", &value), FOLIATED_ERROR_NOT_FOUND, NULL);
    OK(foliated_planner_set_param(pl, "max_goals", 2.0));
    OK(foliated_planner_get_param(pl, "max_goals", &value));
    TRUE(value == 2.0);

    foliated_options o;
    REJECTS(foliated_options_default(NULL), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_options_default(&o));
    o.max_attempts = 5;
    foliated_solution *sol = NULL;
    callback_state st = {pl, 0};
    /* One field of the options out of range at a time. */
#define REJECTS_SOLVE_OPTION(field, value, want)                                                               \
    do                                                                                                         \
    {                                                                                                          \
        foliated_options bad = o;                                                                              \
        bad.field = (value);                                                                                   \
        expect_error(__LINE__, "foliated_planner_solve_with with " #field " = " #value,                        \
                     foliated_planner_solve_with(pl, 0, &bad, motion, &st, &sol), (want), NULL);               \
    } while (0)
    REJECTS_SOLVE_OPTION(struct_size, 1, FOLIATED_ERROR_SIZE);
    REJECTS_SOLVE_OPTION(motion_time, NAN, FOLIATED_ERROR_INVALID);
    REJECTS_SOLVE_OPTION(motion_time, -1.0, FOLIATED_ERROR_INVALID);
    REJECTS_SOLVE_OPTION(query_time, INFINITY, FOLIATED_ERROR_INVALID);
    REJECTS_SOLVE_OPTION(max_attempts, 0, ANY_ERROR);
    REJECTS_SOLVE_OPTION(max_attempts, UINT32_MAX, FOLIATED_ERROR_RANGE);
    REJECTS(foliated_planner_solve_with(NULL, 0, &o, motion, &st, &sol), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_solve_with(pl, 0, &o, NULL, &st, &sol), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_solve_with(pl, 0, &o, motion, &st, NULL), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_planner_solve_with(pl, 1, &o, motion, &st, &sol), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_solve_with(pl, SIZE_MAX, &o, motion, &st, &sol), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_solve(pl, 0, &o, &sol), FOLIATED_ERROR_UNSUPPORTED, NULL);
    REJECTS(foliated_planner_solve(NULL, 0, &o, &sol), FOLIATED_ERROR_NULL, NULL);
    TRUE(sol == NULL && st.calls == 0);

    const double start[2] = {-0.5, 0.0};
    const double goal[2] = {0.5, 0.0};
    const double outside[2] = {3.0, 0.0};
    const double nan_q[2] = {NAN, 0.0};
    REJECTS(foliated_planner_solve_between_with(pl, A0, outside, B0, goal, 2, &o, motion, &st, &sol),
            FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_solve_between_with(pl, A0, start, B0, nan_q, 2, &o, motion, &st, &sol),
            FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_planner_solve_between_with(pl, A0, start, B0, goal, 3, &o, motion, &st, &sol),
            FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_planner_solve_between_with(pl, A0, NULL, B0, goal, 2, &o, motion, &st, &sol),
            FOLIATED_ERROR_NULL, NULL);
    TRUE(sol == NULL && st.calls == 0);

    /* A valid solve: every motion task goes through the misuse callback above, then reports a path. */
    OK(foliated_planner_solve_with(pl, 0, &o, motion, &st, &sol));
    if (sol == NULL)
    {
        foliated_planner_free(pl);
        return;
    }
    TRUE(st.calls >= 2);
    if (st.calls < 2)
        fprintf(stderr, "  %d motion task(s); failure: %s\n", st.calls, foliated_solution_failure(sol));
    foliated_solution_info si;
    memset(&si, 0, sizeof si);
    REJECTS(foliated_solution_get_info(sol, &si), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_solution_get_info(NULL, &si), FOLIATED_ERROR_NULL, NULL);
    si.struct_size = sizeof si;
    OK(foliated_solution_get_info(sol, &si));
    TRUE(si.success == 1 && si.segments >= 2 && si.dof == 2);
    TRUE(strcmp(foliated_solution_failure(sol), "") == 0);
    TRUE(foliated_solution_failure(NULL) != NULL);
    foliated_manifold m;
    size_t n = 0;
    REJECTS(foliated_solution_segment(NULL, 0, &m, &n), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_solution_segment(sol, si.segments, &m, &n), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_solution_segment(sol, 0, NULL, &n), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_solution_segment(sol, 0, &m, &n));
    TRUE(n >= 2);
    if (n < 2)
        n = 2;
    double *w = (double *)calloc(n * 2, sizeof(double));
    if (w == NULL)
    {
        fprintf(stderr, "capi_misuse.c: out of memory\n");
        exit(1);
    }
    REJECTS(foliated_solution_waypoints(sol, 0, w, n * 2 - 1), FOLIATED_ERROR_SIZE, NULL);
    REJECTS(foliated_solution_waypoints(sol, si.segments, w, n * 2), FOLIATED_ERROR_INVALID, NULL);
    REJECTS(foliated_solution_waypoints(sol, 0, NULL, n * 2), FOLIATED_ERROR_NULL, NULL);
    REJECTS(foliated_solution_waypoints(NULL, 0, w, n * 2), FOLIATED_ERROR_NULL, NULL);
    OK(foliated_solution_waypoints(sol, 0, w, n * 2));
    TRUE(w[0] == start[0] && w[1] == start[1]);
    free(w);
    foliated_solution_free(sol);
    foliated_solution_free(NULL);

    /* The last error is never stale: a success clears it. */
    REJECTS(foliated_planner_set_param(pl, "nope", 1.0), FOLIATED_ERROR_NOT_FOUND, NULL);
    OK(foliated_planner_get_param(pl, "max_goals", &value));
    TRUE(foliated_last_error()[0] == '\0');
    foliated_planner_free(pl);
    foliated_planner_free(NULL);
}

int main(void)
{
    version_and_errors();
    foliated_problem *p = problems();
    foliated_gmm *g = gmms();
    if (p && g)
        planners(p, g);
    foliated_gmm_free(g);
    foliated_problem_free(p);
    if (failures)
    {
        fprintf(stderr, "capi_misuse: %d of %d checks failed\n", failures, checks);
        return 1;
    }
    printf("capi_misuse: %d checks passed\n", checks);
    return 0;
}
