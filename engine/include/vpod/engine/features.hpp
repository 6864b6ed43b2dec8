#pragma once
// The describe stage: how a set of points becomes the descriptors that retrieval compares, its
// VFH (the paper's) and its ESF (the shape of the points alone, for clusters too sparse for
// normals and for views VFH confuses). The model database and the detector must compute them
// the same way, or cluster and model descriptors do not compare like with like; so there is one
// recipe, the database records it (`.vpod`), and the detector takes it from the database it is
// given.

#include "vpod/kernels/esf.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/types.hpp"
#include "vpod/kernels/vfh.hpp"
#include "vpod/kernels/voxel_grid.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>

namespace vpod {

/// The switches of compute_vfh that change the histogram (VfhParams, PCL's defaults).
struct VfhSwitches {
    bool normalize_bins = true;
    bool normalize_distances = false;
    bool fill_size_component = false;

    bool operator==(const VfhSwitches&) const = default;
};

/// The ESF sampler (EsfParams). 2,000 triples, a tenth of PCL's: on the tuning scenes the
/// right class's rank in the fused retrieval moves by one or two clusters in 66 against 8,000
/// (retrieval.hpp), and each entry of a library database costs 1 ms instead of 10.
struct EsfRecipe {
    std::uint32_t samples = 2000;
    std::uint64_t seed = EsfParams{}.seed;

    bool operator==(const EsfRecipe&) const = default;
};

struct FeatureRecipe {
    /// Applied to a model view before anything else, and by the detector's segmentation to a
    /// scan: both downsample on the same grid. nullopt keeps every point.
    std::optional<VoxelGridParams> voxel_grid = VoxelGridParams{};
    /// Normals for the VFH from the neighbours among the described points only (a cut model's
    /// edge sees what an occluded cluster's edge sees), oriented to the viewpoint: the k nearest
    /// when normal_k > 0, else those within normal_radius_m (NormalParams' rule).
    float normal_radius_m = 0.03f;
    std::size_t normal_k = 0;
    VfhSwitches vfh;
    EsfRecipe esf;
    /// Fewer points with a normal than this (>= 2): no VFH; fewer points: no ESF either. A VFH
    /// over a handful of normals says little, and the database leaves such cuts out.
    std::size_t min_points = 50;

    bool operator==(const FeatureRecipe&) const = default;
};

/// Throws std::invalid_argument naming the field: a leaf that is not finite and > 0, a radius
/// that is not finite and > 0 (when normal_k is 0), normal_k above kMaxNormalNeighbors,
/// min_points < 2, no ESF samples.
void validate_feature_recipe(const FeatureRecipe& recipe);

/// The VFH of points.col(i) for i in `indices`, seen from `viewpoint`, or nullopt when fewer
/// than recipe.min_points of them get a normal. The points are taken as they are: downsampling
/// (recipe.voxel_grid) is the caller's, done once for a whole scan or view.
std::optional<VfhHistogram> describe_points(const Points& points, const Indices& indices,
                                            const Eigen::Vector3f& viewpoint, const FeatureRecipe& recipe);

/// The same from normals the caller already has, estimated as the recipe says: entry i of
/// `normals` belongs to points.col(indices[i]). The model database reuses a full model's
/// normals for the points of a cut whose neighbourhood the cut leaves whole.
std::optional<VfhHistogram> describe_points(const Points& points, const Indices& indices, const SurfaceNormals& normals,
                                            const Eigen::Vector3f& viewpoint, const FeatureRecipe& recipe);

/// The ESF of points.col(i) for i in `indices`, or nullopt when they are fewer than
/// recipe.min_points or compute_esf finds no triangle among them. Taken as they are, like
/// describe_points.
std::optional<EsfHistogram> describe_shape(const Points& points, const Indices& indices, const FeatureRecipe& recipe);

}  // namespace vpod
