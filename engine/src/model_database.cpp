#include "vpod/engine/model_database.hpp"


#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

constexpr std::size_t kMaxCount = std::numeric_limits<std::uint32_t>::max();

/// The view's points as the database keeps them: downsampled, or with NaN columns dropped.
Points model_points(const Points& points, const FeatureRecipe& recipe) {
    if (recipe.voxel_grid) return voxel_grid(points, *recipe.voxel_grid);
    Indices finite;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (points.col(i).allFinite()) finite.push_back(static_cast<std::uint32_t>(i));
    return select_points(points, finite);
}

Eigen::Vector3f mean_of(const Points& points, const Indices& indices) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::uint32_t i : indices) sum += points.col(i).cast<double>();
    return (sum / static_cast<double>(indices.size())).cast<float>();
}

void validate(const DatabaseConfig& config) {
    try {
        validate_feature_recipe(config.features);
    } catch (const std::invalid_argument& error) {
        throw std::invalid_argument(std::string("build_model_database: ") + error.what());
    }
}

}  // namespace

Points ModelDatabase::entry_points(std::size_t entry) const {
    const ModelEntry& e = entries.at(entry);
    return select_points(full_models.at(e.full_model).points, e.points);
}

std::size_t ModelDatabase::count(std::uint32_t class_id, CutKind kind) const {
    return static_cast<std::size_t>(std::count_if(entries.begin(), entries.end(), [&](const ModelEntry& e) {
        return e.class_id == class_id && e.kind == kind;
    }));
}

ModelDatabase build_model_database(std::span<const ModelView> views, const DatabaseConfig& config) {
    validate(config);
    ModelDatabase database;
    database.config = config;
    for (const ModelView& view : views) {
        if (view.object_class.empty()) throw std::invalid_argument("build_model_database: view '" + view.name + "' has no class");
        database.classes.push_back(view.object_class);
    }
    std::sort(database.classes.begin(), database.classes.end());
    database.classes.erase(std::unique(database.classes.begin(), database.classes.end()), database.classes.end());
    if (views.size() > kMaxCount) throw std::invalid_argument("build_model_database: too many views");

    // Serial over views: the kernels below run in parallel themselves and give the same
    // result for any thread count, so the database does too.
    for (const ModelView& view : views) {
        const std::string what = "build_model_database: view '" + view.name + "'";
        FullModel full;
        full.class_id = static_cast<std::uint32_t>(
            std::lower_bound(database.classes.begin(), database.classes.end(), view.object_class) -
            database.classes.begin());
        full.name = view.name;
        full.viewpoint = view.viewpoint;
        full.object_pose = view.object_pose;
        full.points = model_points(view.points, config.features);
        if (static_cast<std::size_t>(full.points.cols()) < config.features.min_points)
            throw std::invalid_argument(what + ": " + std::to_string(full.points.cols()) + " points, fewer than " +
                                        std::to_string(config.features.min_points));
        if (static_cast<std::size_t>(full.points.cols()) > kMaxCount) throw std::invalid_argument(what + ": too many points");
        std::vector<PartialCut> cuts;
        try {
            cuts = partial_models(full.points, full.viewpoint, config.partial);
        } catch (const std::invalid_argument& error) {
            throw std::invalid_argument(what + ": " + error.what());
        }
        const auto full_id = static_cast<std::uint32_t>(database.full_models.size());

        PartialCut whole{CutKind::full, 0, 0, Indices(static_cast<std::size_t>(full.points.cols()))};
        std::iota(whole.points.begin(), whole.points.end(), 0u);
        cuts.insert(cuts.begin(), std::move(whole));
        for (PartialCut& cut : cuts) {
            if (cut.points.size() < config.features.min_points) continue;
            const std::optional<VfhHistogram> vfh = describe_points(full.points, cut.points, full.viewpoint, config.features);
            if (!vfh) {
                if (cut.kind == CutKind::full)
                    throw std::invalid_argument(what + ": fewer than " + std::to_string(config.features.min_points) +
                                                " points with a normal (normal_radius_m too small?)");
                continue;
            }
            if (database.entries.size() == kMaxCount) throw std::invalid_argument("build_model_database: too many entries");
            ModelEntry entry;
            entry.class_id = full.class_id;
            entry.full_model = full_id;
            entry.kind = cut.kind;
            entry.cut_m = cut.cut_m;
            entry.remaining_extent_m = cut.remaining_extent_m;
            entry.centroid = mean_of(full.points, cut.points);
            entry.points = std::move(cut.points);
            database.entries.push_back(std::move(entry));
            database.vfh.append(*vfh);
        }
        database.full_models.push_back(std::move(full));
    }
    return database;
}

}  // namespace vpod
