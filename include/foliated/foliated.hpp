/* C++ RAII layer over the C ABI of foliated.h (BSD-3-Clause, part of the `foliated` project). */

#ifndef FOLIATED_FOLIATED_HPP_
#define FOLIATED_FOLIATED_HPP_

#include <foliated.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

/** \brief Equality of manifolds (in the global namespace, where foliated_manifold is, so that lookup finds
 * it). */
inline bool operator==(const foliated_manifold &a, const foliated_manifold &b)
{
    return a.foliation == b.foliation && a.co_parameter == b.co_parameter;
}

namespace foliated
{
/** \brief A failed call into the library: its status and foliated_last_error(). */
class Error : public std::runtime_error
{
public:
    Error(foliated_status status, const std::string &message) : std::runtime_error(message), status_(status)
    {
    }

    /** \brief The FOLIATED_ERROR_* code. */
    foliated_status status() const { return status_; }

private:
    foliated_status status_;
};

/** \brief Throws Error unless \a status is FOLIATED_OK. */
inline void check(foliated_status status)
{
    if (status != FOLIATED_OK)
        throw Error(status, foliated_last_error());
}

namespace detail
{
template <typename T, void (*Free)(T *)>
struct Deleter
{
    void operator()(T *p) const { Free(p); }
};
template <typename T, void (*Free)(T *)>
using Handle = std::unique_ptr<T, Deleter<T, Free>>;
}  // namespace detail

/** \brief A foliated problem: loaded from a shipped task, or built by the application. */
class Problem
{
public:
    /** \brief Loads task \a task for robot \a robot (names or files), generated with \a seed. */
    static Problem load(const std::string &robot, const std::string &task, std::uint64_t seed = 0)
    {
        foliated_problem *p = nullptr;
        check(foliated_problem_load(robot.c_str(), task.c_str(), seed, &p));
        return Problem(p);
    }

    /** \brief An empty problem over joints bounded by \a lower and \a upper. */
    Problem(const std::vector<double> &lower, const std::vector<double> &upper)
    {
        if (lower.size() != upper.size())
            throw Error(FOLIATED_ERROR_SIZE, "Problem: lower and upper bounds differ in length");
        foliated_problem *p = nullptr;
        check(foliated_problem_create(lower.data(), upper.data(), lower.size(), &p));
        handle_.reset(p);
    }

    /** \brief Adds a foliation of \a co_parameters manifolds; \a similarity is row-major (empty = identity).
     */
    std::size_t addFoliation(const std::string &name, std::size_t co_parameters,
                             const std::vector<double> &similarity = {})
    {
        std::size_t id = 0;
        check(foliated_problem_add_foliation(handle_.get(), name.c_str(), co_parameters,
                                             similarity.empty() ? nullptr : similarity.data(),
                                             similarity.size(), &id));
        return id;
    }

    /** \brief Declares the manifolds of foliation \a foliation thin (or not): the Atlas variants then plan
        their motion tasks on an AtlasStateSpace (foliated_problem_set_thin). */
    void setThin(std::size_t foliation, bool thin = true)
    {
        check(foliated_problem_set_thin(handle_.get(), foliation, thin ? 1 : 0));
    }

    /** \brief Adds an intersection of manifolds \a a and \a b at \a q. */
    void addIntersection(foliated_manifold a, foliated_manifold b, const std::vector<double> &q)
    {
        check(foliated_problem_add_intersection(handle_.get(), a, b, q.data(), q.size()));
    }

    /** \brief Adds a query; returns its index. */
    std::size_t addQuery(foliated_manifold start_manifold, const std::vector<double> &start,
                         foliated_manifold goal_manifold, const std::vector<double> &goal)
    {
        if (start.size() != goal.size())
            throw Error(FOLIATED_ERROR_SIZE, "Problem::addQuery: start and goal differ in length");
        std::size_t id = 0;
        check(foliated_problem_add_query(handle_.get(), start_manifold, start.data(), goal_manifold,
                                         goal.data(), start.size(), &id));
        return id;
    }

    /** \brief Facts about the problem. */
    foliated_problem_info info() const
    {
        foliated_problem_info i{};
        i.struct_size = sizeof i;
        check(foliated_problem_get_info(handle_.get(), &i));
        return i;
    }

    /** \brief The C handle. */
    const foliated_problem *get() const { return handle_.get(); }

private:
    explicit Problem(foliated_problem *p) : handle_(p) {}
    detail::Handle<foliated_problem, foliated_problem_free> handle_;
};

/** \brief The defaults of foliated_gmm_fit_options (Dirichlet process, K = 91, 4 restarts, tolerance 1e-3 on
 * the total lower bound, 500 iterations, seed 0). */
inline foliated_gmm_fit_options defaultGmmFitOptions()
{
    foliated_gmm_fit_options o{};
    check(foliated_gmm_fit_options_default(&o));
    return o;
}

/** \brief A GMM of the repetition roadmap: shipped, loaded from a file or fitted to the application's paths.
 *
 * Components are indexed 0 .. size() - 1 in every accessor; components the Dirichlet process switched off
 * have weights near 0 (effectiveComponents() counts the others). */
class Gmm
{
public:
    /** \brief Loads a shipped GMM (`fetch-k91`, ...) or a GMM file written by `foliated gmm fit` or save().
     */
    static Gmm load(const std::string &name_or_path)
    {
        foliated_gmm *g = nullptr;
        check(foliated_gmm_load(name_or_path.c_str(), &g));
        return Gmm(g);
    }

    /** \brief Fits a GMM to \a paths (each a list of configurations of one dof) as \a options says
     * (start from defaultGmmFitOptions()). */
    static Gmm fit(const std::vector<std::vector<std::vector<double>>> &paths,
                   const foliated_gmm_fit_options &options)
    {
        std::vector<double> data;
        std::vector<std::size_t> lengths;
        std::size_t dof = 0;
        for (const auto &path : paths)
        {
            lengths.push_back(path.size());
            for (const auto &q : path)
            {
                if (dof == 0)
                    dof = q.size();
                if (q.size() != dof)
                    throw Error(FOLIATED_ERROR_SIZE, "Gmm::fit: configurations differ in length");
                data.insert(data.end(), q.begin(), q.end());
            }
        }
        foliated_gmm *g = nullptr;
        check(foliated_gmm_fit_with(data.data(), dof == 0 ? 0 : data.size() / dof, dof, lengths.data(),
                                    lengths.size(), &options, &g));
        return Gmm(g);
    }

    /** \brief Fits \a components components (Dirichlet process, the other options at their defaults) to
     * \a paths. */
    static Gmm fit(const std::vector<std::vector<std::vector<double>>> &paths, std::size_t components,
                   std::uint64_t seed = 0)
    {
        foliated_gmm_fit_options options = defaultGmmFitOptions();
        options.components = components;
        options.seed = seed;
        return fit(paths, options);
    }

    /** \brief Writes the GMM to \a path (JSON; load() reads it back with identical predictions). */
    void save(const std::string &path) const { check(foliated_gmm_save(handle_.get(), path.c_str())); }

    /** \brief Facts about the GMM and its fit (components, dof, edges, method, iterations, ...). */
    foliated_gmm_info info() const
    {
        foliated_gmm_info i{};
        i.struct_size = sizeof i;
        check(foliated_gmm_get_info(handle_.get(), &i));
        return i;
    }

    /** \brief Number of components K, switched-off ones included. */
    std::size_t size() const { return info().components; }

    /** \brief Number of joints. */
    std::size_t dof() const { return info().dof; }

    /** \brief Number of components whose weight exceeds \a threshold (in [0, 1)). */
    std::size_t effectiveComponents(double threshold = 1e-3) const
    {
        std::size_t n = 0;
        check(foliated_gmm_effective_components(handle_.get(), threshold, &n));
        return n;
    }

    /** \brief The K mixture weights. */
    std::vector<double> weights() const
    {
        std::vector<double> w(size());
        check(foliated_gmm_weights(handle_.get(), w.data(), w.size()));
        return w;
    }

    /** \brief The K means, each of dof() values. */
    std::vector<std::vector<double>> means() const
    {
        const auto i = info();
        std::vector<double> flat(i.components * i.dof);
        check(foliated_gmm_means(handle_.get(), flat.data(), flat.size()));
        return rows(flat, i.components, i.dof);
    }

    /** \brief The K covariances, each a row-major dof() x dof() matrix. */
    std::vector<std::vector<double>> covariances() const
    {
        const auto i = info();
        std::vector<double> flat(i.components * i.dof * i.dof);
        check(foliated_gmm_covariances(handle_.get(), flat.data(), flat.size()));
        return rows(flat, i.components, i.dof * i.dof);
    }

    /** \brief The component \a q belongs to (argmax of log weight + log density). */
    std::size_t predict(const std::vector<double> &q) const
    {
        std::size_t k = 0;
        check(foliated_gmm_predict(handle_.get(), q.data(), q.size(), &k));
        return k;
    }

    /** \brief The C handle. */
    const foliated_gmm *get() const { return handle_.get(); }

private:
    explicit Gmm(foliated_gmm *g) : handle_(g) {}

    static std::vector<std::vector<double>> rows(const std::vector<double> &flat, std::size_t count,
                                                 std::size_t width)
    {
        std::vector<std::vector<double>> out;
        out.reserve(count);
        for (std::size_t r = 0; r < count; ++r)
            out.emplace_back(flat.begin() + static_cast<std::ptrdiff_t>(r * width),
                             flat.begin() + static_cast<std::ptrdiff_t>((r + 1) * width));
        return out;
    }

    detail::Handle<foliated_gmm, foliated_gmm_free> handle_;
};

/** \brief One segment of a solution: a path inside one manifold. */
struct Segment
{
    foliated_manifold manifold{};
    std::vector<std::vector<double>> waypoints;
};

/** \brief What a query found. */
class Solution
{
public:
    explicit Solution(foliated_solution *s) : handle_(s) {}

    /** \brief Figures of the query. */
    foliated_solution_info info() const
    {
        foliated_solution_info i{};
        i.struct_size = sizeof i;
        check(foliated_solution_get_info(handle_.get(), &i));
        return i;
    }

    /** \brief Whether a solution was found. */
    bool success() const { return info().success != 0; }

    /** \brief Why the query failed ("" on success). */
    std::string failure() const { return foliated_solution_failure(handle_.get()); }

    /** \brief The segments, in order. */
    std::vector<Segment> segments() const
    {
        const auto i = info();
        std::vector<Segment> out(i.segments);
        for (std::size_t s = 0; s < i.segments; ++s)
        {
            std::size_t count = 0;
            check(foliated_solution_segment(handle_.get(), s, &out[s].manifold, &count));
            std::vector<double> flat(count * i.dof);
            check(foliated_solution_waypoints(handle_.get(), s, flat.data(), flat.size()));
            for (std::size_t w = 0; w < count; ++w)
                out[s].waypoints.emplace_back(flat.begin() + static_cast<std::ptrdiff_t>(w * i.dof),
                                              flat.begin() + static_cast<std::ptrdiff_t>((w + 1) * i.dof));
        }
        return out;
    }

private:
    detail::Handle<foliated_solution, foliated_solution_free> handle_;
};

/** \brief The defaults of foliated_options. */
inline foliated_options defaultOptions()
{
    foliated_options o{};
    check(foliated_options_default(&o));
    return o;
}

/** \brief A task planner (`mtg`, `alef`, `repmap`, `repmap-dynamic`, `repmap-atlas`, `repmap-atlas-dynamic`).
 */
class Planner
{
public:
    /** \brief Planner \a name for \a problem; the `repmap*` planners need \a gmm. */
    Planner(const std::string &name, const Problem &problem, const Gmm *gmm = nullptr)
    {
        foliated_planner *p = nullptr;
        check(foliated_planner_create(name.c_str(), problem.get(), gmm ? gmm->get() : nullptr, &p));
        handle_.reset(p);
    }

    /** \brief Solves query \a query of a problem loaded from a task (our robot, scene, OMPL and FCL). */
    Solution solve(std::size_t query, const foliated_options &options = defaultOptions())
    {
        foliated_solution *s = nullptr;
        check(foliated_planner_solve(handle_.get(), query, &options, &s));
        return Solution(s);
    }

    /** \brief Solves query \a query, planning each motion task with \a motion (see foliated_motion_fn). */
    Solution solveWith(std::size_t query, foliated_motion_fn motion, void *user_data,
                       const foliated_options &options = defaultOptions())
    {
        foliated_solution *s = nullptr;
        check(foliated_planner_solve_with(handle_.get(), query, &options, motion, user_data, &s));
        return Solution(s);
    }

    /** \brief The C handle. */
    foliated_planner *get() { return handle_.get(); }
    const foliated_planner *get() const { return handle_.get(); }

private:
    detail::Handle<foliated_planner, foliated_planner_free> handle_;
};
}  // namespace foliated

#endif
