// A C++ application fitting, inspecting, saving and reloading a GMM through the C ABI (include/foliated.h)
// and the C++ layer (include/foliated/foliated.hpp):
//
//   1. the GMM functions reject NULL handles, wrong struct sizes, wrong lengths and bad options with an error
//      status and a message;
//   2. a Dirichlet-process fit with explicit options to paths around 4 known centres keeps 4 components at
//      K = 12, and its weights, means and covariances are readable;
//   3. save + load round-trips the model: the same weights, means, covariances and predictions.
//
// Exits non-zero on the first failed check.

#include <foliated.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <foliated/foliated.hpp>
#include <random>
#include <string>
#include <vector>

#include "check.h"

namespace
{
using check::expect;
using check::rejects;

// 40 paths of 25 waypoints scattered around one of 4 centres in R^3, then around the next one.
std::vector<std::vector<std::vector<double>>> clustered_paths()
{
    const double centres[4][3] = {{0, 0, 0}, {3, 0, 0}, {0, 3, 0}, {0, 0, 3}};
    std::mt19937 rng(18);
    std::uniform_real_distribution<double> u(-0.4, 0.4);
    std::vector<std::vector<std::vector<double>>> paths;
    for (int p = 0; p < 40; ++p)
    {
        std::vector<std::vector<double>> path;
        for (int i = 0; i < 25; ++i)
        {
            const double *c = centres[(p + i / 13) % 4];
            path.push_back({c[0] + u(rng), c[1] + u(rng), c[2] + u(rng)});
        }
        paths.push_back(path);
    }
    return paths;
}

void misuse_is_rejected(const foliated::Gmm &gmm)
{
    const foliated_gmm *g = gmm.get();
    const double q[3] = {0, 0, 0};
    const size_t lengths[1] = {1};
    foliated_gmm_fit_options o = foliated::defaultGmmFitOptions();
    foliated_gmm *out = nullptr;
    rejects(foliated_gmm_fit_with(q, 1, 3, lengths, 1, nullptr, &out), FOLIATED_ERROR_NULL,
            "fit without options");
    o.struct_size = 4;
    rejects(foliated_gmm_fit_with(q, 1, 3, lengths, 1, &o, &out), FOLIATED_ERROR_SIZE, "options struct_size");
    o = foliated::defaultGmmFitOptions();
    o.components = 1;
    o.method = 9;
    rejects(foliated_gmm_fit_with(q, 1, 3, lengths, 1, &o, &out), FOLIATED_ERROR_INVALID, "unknown method");
    o.method = FOLIATED_GMM_DP;
    o.tolerance = -1;
    rejects(foliated_gmm_fit_with(q, 1, 3, lengths, 1, &o, &out), FOLIATED_ERROR_INVALID,
            "negative tolerance");
    o.tolerance = 1e-3;
    o.max_iterations = 0;
    rejects(foliated_gmm_fit_with(q, 1, 3, lengths, 1, &o, &out), FOLIATED_ERROR_INVALID, "no iterations");
    o.max_iterations = 10;
    o.restarts = 0;
    rejects(foliated_gmm_fit_with(q, 1, 3, lengths, 1, &o, &out), FOLIATED_ERROR_INVALID, "no restarts");
    expect(out == nullptr, "out stays NULL after a failed fit");
    rejects(foliated_gmm_fit_options_default(nullptr), FOLIATED_ERROR_NULL, "default options into NULL");

    foliated_gmm_info info{};
    rejects(foliated_gmm_get_info(g, &info), FOLIATED_ERROR_SIZE, "info without struct_size");
    info.struct_size = sizeof info;
    rejects(foliated_gmm_get_info(nullptr, &info), FOLIATED_ERROR_NULL, "info on NULL");
    size_t n = 0;
    rejects(foliated_gmm_effective_components(nullptr, 1e-3, &n), FOLIATED_ERROR_NULL, "effective on NULL");
    rejects(foliated_gmm_effective_components(g, 1.5, &n), FOLIATED_ERROR_INVALID, "threshold above 1");
    rejects(foliated_gmm_effective_components(g, std::nan(""), &n), FOLIATED_ERROR_INVALID, "NaN threshold");
    const size_t k = gmm.size();
    std::vector<double> buf(k * 9 + 1);
    rejects(foliated_gmm_weights(g, buf.data(), k - 1), FOLIATED_ERROR_SIZE, "weights too short");
    rejects(foliated_gmm_weights(g, nullptr, k), FOLIATED_ERROR_NULL, "weights into NULL");
    rejects(foliated_gmm_means(g, buf.data(), k * 3 + 1), FOLIATED_ERROR_SIZE, "means too long");
    rejects(foliated_gmm_covariances(g, buf.data(), k * 3), FOLIATED_ERROR_SIZE,
            "covariances of the wrong size");
    rejects(foliated_gmm_covariances(nullptr, buf.data(), k * 9), FOLIATED_ERROR_NULL, "covariances on NULL");
    rejects(foliated_gmm_predict(g, q, 2, &n), FOLIATED_ERROR_SIZE, "predict with the wrong dof");
    rejects(foliated_gmm_predict(g, nullptr, 3, &n), FOLIATED_ERROR_NULL, "predict without q");
    const double nan[3] = {0, std::nan(""), 0};
    rejects(foliated_gmm_predict(g, nan, 3, &n), FOLIATED_ERROR_INVALID, "predict a NaN");
    rejects(foliated_gmm_save(g, nullptr), FOLIATED_ERROR_NULL, "save without a path");
    rejects(foliated_gmm_save(g, "/nonexistent-dir-foliated/x/gmm.json"), FOLIATED_ERROR_NOT_FOUND,
            "save into a missing folder");
    rejects(foliated_gmm_save(nullptr, "gmm.json"), FOLIATED_ERROR_NULL, "save NULL");
    try
    {
        gmm.predict({1.0, 2.0});
        expect(false, "Gmm::predict with the wrong dof did not throw");
    }
    catch (const foliated::Error &e)
    {
        expect(e.status() == FOLIATED_ERROR_SIZE, "Gmm::predict: the Error carries FOLIATED_ERROR_SIZE");
    }
}

void fit_inspect_save_load(const std::vector<std::vector<std::vector<double>>> &paths)
{
    foliated_gmm_fit_options options = foliated::defaultGmmFitOptions();
    expect(options.method == FOLIATED_GMM_DP && options.max_iterations == 500 && options.tolerance == 1e-3,
           "default fit options");
    options.components = 12;
    options.restarts = 2;
    options.seed = 5;
    const foliated::Gmm gmm = foliated::Gmm::fit(paths, options);
    const foliated_gmm_info info = gmm.info();
    std::printf("fit: K = %zu, %zu effective, %zu iterations (converged %d), %zu edges\n", info.components,
                gmm.effectiveComponents(), info.iterations, info.converged, info.edges);
    expect(info.components == 12 && info.dof == 3 && info.method == FOLIATED_GMM_DP, "info");
    expect(info.converged == 1 && info.iterations <= 500, "converged within the iteration limit");
    expect(gmm.effectiveComponents(1e-3) == 4, "the Dirichlet process keeps the 4 centres");
    const std::vector<double> w = gmm.weights();
    double sum = 0;
    for (double x : w) sum += x;
    expect(w.size() == 12 && std::fabs(sum - 1) < 1e-9, "12 weights summing to 1");
    const auto means = gmm.means();
    const auto covariances = gmm.covariances();
    expect(means.size() == 12 && means[0].size() == 3, "12 means of 3 values");
    expect(covariances.size() == 12 && covariances[0].size() == 9, "12 covariances of 3 x 3");
    // The heaviest component sits at one of the centres and contains its own mean.
    size_t heavy = 0;
    for (size_t k = 1; k < w.size(); ++k)
        if (w[k] > w[heavy])
            heavy = k;
    expect(gmm.predict(means[heavy]) == heavy, "a heavy component's mean is predicted to it");
    misuse_is_rejected(gmm);

    const std::string path = (std::filesystem::temp_directory_path() /
                              ("foliated-gmm-roundtrip-" + std::to_string(std::random_device{}()) + ".json"))
                                 .string();
    gmm.save(path);
    const foliated::Gmm back = foliated::Gmm::load(path);
    std::filesystem::remove(path);
    expect(back.weights() == w, "weights after the round trip");
    expect(back.means() == means, "means after the round trip");
    expect(back.covariances() == covariances, "covariances after the round trip");
    expect(back.info().edges == info.edges && back.info().iterations == info.iterations,
           "info after the round trip");
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 4.0);
    int differ = 0;
    for (int i = 0; i < 5000; ++i)
    {
        const std::vector<double> q{u(rng), u(rng), u(rng)};
        differ += gmm.predict(q) != back.predict(q);
    }
    expect(differ == 0, std::to_string(differ) + " of 5000 predictions differ after the round trip");
}
}  // namespace

int main() { return check::run([] { fit_inspect_save_load(clustered_paths()); }); }
