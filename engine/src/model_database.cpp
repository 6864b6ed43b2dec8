#include "vpod/engine/model_database.hpp"

#include "vpod/kernels/normals.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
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

/// One view's full model and its entries (full_model still unset), or why it failed.
struct ViewModels {
    FullModel full;
    std::vector<ModelEntry> entries;
    std::vector<VfhHistogram> vfh;
    std::vector<EsfHistogram> esf;
    std::string error;
    bool too_sparse = false;  ///< error says why; the view is skipped, not fatal
};

/// The normals of a cut's points (entry i for cut.points[i]), from the neighbours among the
/// cut's points only, as describe_points would estimate them, but at a fraction of the cost:
/// a point farther than the radius above the plane on the cut axis keeps its whole
/// neighbourhood, hence its full-model normal, so only the points near the plane are estimated
/// again, among the cut's points near enough to be their neighbours. The margin covers the
/// rounding of the projections.
SurfaceNormals cut_normals(const Points& points, const PartialCut& cut, const Eigen::Vector3f& left,
                           const SurfaceNormals& full, const NormalParams& params) {
    constexpr float kMargin = 1e-4f;
    const float redo_below = cut.plane + params.radius + kMargin;
    const float near_below = redo_below + params.radius + kMargin;
    std::vector<float> coordinate(cut.points.size());
    Indices near;
    for (std::size_t i = 0; i < cut.points.size(); ++i) {
        coordinate[i] = cut_coordinate(cut.kind, left, points.col(cut.points[i]));
        if (coordinate[i] < near_below) near.push_back(cut.points[i]);
    }
    const SurfaceNormals near_normals = estimate_cluster_normals(points, near, params);
    SurfaceNormals normals;
    normals.normals.resize(3, static_cast<Eigen::Index>(cut.points.size()));
    normals.curvature.resize(cut.points.size());
    normals.valid.resize(cut.points.size());
    for (std::size_t i = 0, j = 0; i < cut.points.size(); ++i) {
        const bool is_near = coordinate[i] < near_below;
        const SurfaceNormals& from = is_near && coordinate[i] < redo_below ? near_normals : full;
        const std::size_t k = &from == &full ? cut.points[i] : j;
        normals.normals.col(static_cast<Eigen::Index>(i)) = from.normals.col(static_cast<Eigen::Index>(k));
        normals.curvature[i] = from.curvature[k];
        normals.valid[i] = from.valid[k];
        j += is_near;
    }
    return normals;
}

/// The full model of one view and its entries, as build_model_database documents.
ViewModels view_models(const ModelView& view, const std::vector<std::string>& classes, const DatabaseConfig& config) {
    const std::string what = "build_model_database: view '" + view.name + "'";
    ViewModels out;
    FullModel& full = out.full;
    full.class_id = static_cast<std::uint32_t>(std::lower_bound(classes.begin(), classes.end(), view.object_class) -
                                               classes.begin());
    full.name = view.name;
    full.viewpoint = view.viewpoint;
    full.object_pose = view.object_pose;
    full.points = model_points(view.points, config.features);
    if (static_cast<std::size_t>(full.points.cols()) < config.features.min_points) {
        out.too_sparse = true;
        out.error = what + ": " + std::to_string(full.points.cols()) + " points, fewer than " +
                    std::to_string(config.features.min_points);
        return out;
    }
    if (static_cast<std::size_t>(full.points.cols()) > kMaxCount) throw std::invalid_argument(what + ": too many points");
    std::vector<PartialCut> cuts;
    Eigen::Vector3f left;
    try {
        cuts = partial_models(full.points, full.viewpoint, config.partial);
        left = left_axis(full.points, full.viewpoint);
    } catch (const std::invalid_argument& error) {
        throw std::invalid_argument(what + ": " + error.what());
    }
    PartialCut whole{CutKind::full, 0, 0, 0, Indices(static_cast<std::size_t>(full.points.cols()))};
    std::iota(whole.points.begin(), whole.points.end(), 0u);
    const NormalParams normal_params{config.features.normal_k, config.features.normal_radius_m, full.viewpoint};
    const SurfaceNormals full_normals = estimate_cluster_normals(full.points, whole.points, normal_params);
    cuts.insert(cuts.begin(), std::move(whole));
    for (PartialCut& cut : cuts) {
        if (cut.points.size() < config.features.min_points) continue;
        std::optional<VfhHistogram> vfh;
        if (cut.kind == CutKind::full)
            vfh = describe_points(full.points, cut.points, full_normals, full.viewpoint, config.features);
        else if (config.features.normal_k > 0)  // a k-nearest neighbourhood has no bound a cut could leave whole
            vfh = describe_points(full.points, cut.points, full.viewpoint, config.features);
        else
            vfh = describe_points(full.points, cut.points, cut_normals(full.points, cut, left, full_normals, normal_params),
                                  full.viewpoint, config.features);
        const std::optional<EsfHistogram> esf = vfh ? describe_shape(full.points, cut.points, config.features) : std::nullopt;
        if (!vfh || !esf) {
            if (cut.kind == CutKind::full) {
                out.too_sparse = true;
                out.error = what + (vfh ? ": its points make no triangle for the ESF"
                                        : ": fewer than " + std::to_string(config.features.min_points) +
                                              " points with a normal (normal_radius_m too small?)");
                return out;
            }
            continue;
        }
        ModelEntry entry;
        entry.class_id = full.class_id;
        entry.kind = cut.kind;
        entry.cut_m = cut.cut_m;
        entry.remaining_extent_m = cut.remaining_extent_m;
        entry.centroid = mean_of(full.points, cut.points);
        entry.points = PointMask::of(cut.points, static_cast<std::size_t>(full.points.cols()));
        out.entries.push_back(std::move(entry));
        out.vfh.push_back(*vfh);
        out.esf.push_back(*esf);
    }
    return out;
}

void validate(const DatabaseConfig& config) {
    try {
        validate_feature_recipe(config.features);
    } catch (const std::invalid_argument& error) {
        throw std::invalid_argument(std::string("build_model_database: ") + error.what());
    }
}

}  // namespace

PointMask PointMask::of(const Indices& columns, std::size_t total) {
    PointMask mask;
    mask.words.assign((total + 63) / 64, 0);
    for (std::size_t i = 0; i < columns.size(); ++i) {
        if (columns[i] >= total || (i > 0 && columns[i] <= columns[i - 1]))
            throw std::invalid_argument("PointMask: the columns are not ascending below " + std::to_string(total));
        mask.words[columns[i] / 64] |= std::uint64_t{1} << (columns[i] % 64);
    }
    mask.count = columns.size();
    return mask;
}

Indices PointMask::indices() const {
    Indices columns;
    columns.reserve(count);
    for (std::size_t w = 0; w < words.size(); ++w)
        for (std::uint64_t bits = words[w]; bits != 0; bits &= bits - 1)
            columns.push_back(static_cast<std::uint32_t>(w * 64 + static_cast<std::size_t>(std::countr_zero(bits))));
    return columns;
}

Points ModelDatabase::entry_points(std::size_t entry) const {
    const ModelEntry& e = entries.at(entry);
    return select_points(full_models.at(e.full_model).points, e.points.indices());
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

    // Views in parallel, each into its own slot, joined in view order: the kernels give the
    // same result for any thread count, so the database does too. The first failing view (in
    // view order, not the first to fail in time) names the error.
    std::vector<ViewModels> built(views.size());
    std::string sparse_error;  // the first skipped view's reason
    tbb::parallel_for(std::size_t{0}, views.size(), [&](std::size_t v) {
        try {
            built[v] = view_models(views[v], database.classes, config);
        } catch (const std::invalid_argument& error) {
            built[v].error = error.what();
        }
    });
    for (ViewModels& view : built) {
        if (view.too_sparse) {
            database.skipped_views.push_back(view.full.name);
            sparse_error = sparse_error.empty() ? view.error : sparse_error;
            continue;
        }
        if (!view.error.empty()) throw std::invalid_argument(view.error);
        if (view.entries.size() > kMaxCount - database.entries.size())
            throw std::invalid_argument("build_model_database: too many entries");
        const auto full_id = static_cast<std::uint32_t>(database.full_models.size());
        for (std::size_t e = 0; e < view.entries.size(); ++e) {
            view.entries[e].full_model = full_id;
            database.entries.push_back(std::move(view.entries[e]));
            database.vfh.append(view.vfh[e]);
            database.esf.append(view.esf[e]);
        }
        database.full_models.push_back(std::move(view.full));
        view = ViewModels{};
    }
    for (std::uint32_t c = 0; c < database.classes.size(); ++c)
        if (std::none_of(database.full_models.begin(), database.full_models.end(),
                         [&](const FullModel& full) { return full.class_id == c; }))
            throw std::invalid_argument("build_model_database: every view of class '" + database.classes[c] +
                                        "' is too sparse for the feature recipe (" + sparse_error + ")");
    return database;
}

}  // namespace vpod
