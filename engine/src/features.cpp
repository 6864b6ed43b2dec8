#include "vpod/engine/features.hpp"

#include "vpod/kernels/normals.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace vpod {

void validate_feature_recipe(const FeatureRecipe& recipe) {
    const auto fail = [](const char* what) { throw std::invalid_argument(std::string("feature recipe: ") + what); };
    if (recipe.voxel_grid && !(recipe.voxel_grid->leaf_size > 0 && std::isfinite(recipe.voxel_grid->leaf_size)))
        fail("the voxel leaf must be finite and > 0");
    if (recipe.normal_k == 0 && !(recipe.normal_radius_m > 0 && std::isfinite(recipe.normal_radius_m)))
        fail("the normal radius must be finite and > 0");
    if (recipe.normal_k > kMaxNormalNeighbors) fail("normal_k must be at most kMaxNormalNeighbors");
    if (recipe.min_points < 2) fail("min_points must be >= 2");
    if (recipe.esf.samples == 0) fail("ESF needs at least one sample");
}

std::optional<VfhHistogram> describe_points(const Points& points, const Indices& indices,
                                            const Eigen::Vector3f& viewpoint, const FeatureRecipe& recipe) {
    return describe_points(points, indices,
                           estimate_cluster_normals(points, indices, {recipe.normal_k, recipe.normal_radius_m, viewpoint}),
                           viewpoint, recipe);
}

std::optional<VfhHistogram> describe_points(const Points& points, const Indices& indices, const SurfaceNormals& normals,
                                            const Eigen::Vector3f& viewpoint, const FeatureRecipe& recipe) {
    if (normals.size() != indices.size())
        throw std::invalid_argument("describe_points: " + std::to_string(normals.size()) + " normals for " +
                                    std::to_string(indices.size()) + " points");
    const auto valid = static_cast<std::size_t>(std::count(normals.valid.begin(), normals.valid.end(), 1));
    if (valid < recipe.min_points) return std::nullopt;
    VfhParams params;
    params.viewpoint = viewpoint;
    params.normalize_bins = recipe.vfh.normalize_bins;
    params.normalize_distances = recipe.vfh.normalize_distances;
    params.fill_size_component = recipe.vfh.fill_size_component;
    return compute_vfh(select_points(points, indices), normals.normals, params);
}

std::optional<EsfHistogram> describe_shape(const Points& points, const Indices& indices, const FeatureRecipe& recipe) {
    if (indices.size() < recipe.min_points) return std::nullopt;
    EsfParams params;
    params.samples = recipe.esf.samples;
    params.seed = recipe.esf.seed;
    return compute_esf(points, indices, params);
}

}  // namespace vpod
