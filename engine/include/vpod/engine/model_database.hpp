#pragma once
// The model database of paper IV-A: every full-model view, plus the partial models made from it
// by cutting slices off the bottom, the left and the right, so that a cluster of a partly hidden
// object can still match the piece of the model it shows; each described by its VFH and its ESF.
//
// Cuts (partial_models): along one axis the points beyond a plane are removed, the plane moved
// in steps of `step_m` from the model's extreme; the cuts go on while the remaining extent on
// that axis exceeds `max_extent_m`, and no cut leaves less than `min_extent_m` (the paper:
// s = 10 cm, t = 20-30 cm). Axes, for a view seen from `viewpoint`, world frame z up:
//   bottom: z; the lowest points go first (an object pushed under a table).
//   left / right: the horizontal axis perpendicular to the viewing direction d (viewpoint to
//   the points' centroid, z dropped); left = z x d, the sensor's left when it faces d; a left
//   cut removes the points farthest to that side (an object half behind a wall).
// Extents are measured on the points themselves; comparisons allow kExtentTolerance.

#include "vpod/engine/features.hpp"
#include "vpod/kernels/histogram_search.hpp"
#include "vpod/kernels/types.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vpod {

enum class CutKind : std::uint8_t { full = 0, bottom = 1, left = 2, right = 3 };
inline constexpr std::size_t kCutKinds = 4;

/// "full", "bottom", "left", "right".
std::string_view cut_kind_name(CutKind kind);

/// 1 mm: without it 1.0 m - 7 x 0.1 m would miss the 0.3 m bound by a rounding error.
inline constexpr float kExtentTolerance = 1e-3f;

struct PartialModelParams {
    float step_m = 0.10f;        ///< s: each further cut removes this much more; > 0
    float min_extent_m = 0.20f;  ///< t's lower end: no cut leaves less
    float max_extent_m = 0.30f;  ///< t's upper end: cutting stops once the rest is within it
};

/// One partial model of a view: which points remain after the cut.
struct PartialCut {
    CutKind kind = CutKind::bottom;
    float cut_m = 0;                 ///< how far the plane moved in: k x step_m
    float remaining_extent_m = 0;    ///< measured extent of the kept points on the cut axis
    /// The plane's place on the cut axis: the kept points are those with cut_coordinate >= plane.
    float plane = 0;
    Indices points;                  ///< kept columns of the view's points, ascending
};

/// Where `point` lies on the axis of a cut of `kind` (bottom, left or right), the axis
/// pointing into the object, so that a cut removes the smallest values first: z for bottom,
/// -left . p for left, left . p for right (`left` from left_axis). Not for CutKind::full.
float cut_coordinate(CutKind kind, const Eigen::Vector3f& left, const Eigen::Vector3f& point);

/// The horizontal unit vector to the left of a sensor at `viewpoint` looking at `points`
/// (z x d). Throws std::invalid_argument when the points have no finite column, or the
/// viewpoint is not finite or stands within 1 mm of their centroid's vertical.
Eigen::Vector3f left_axis(const Points& points, const Eigen::Vector3f& viewpoint);

/// Every cut of one view, in order bottom, left, right and by ascending cut_m within a kind.
/// NaN columns are in no cut. Throws std::invalid_argument for the cases of left_axis, a step
/// that is not > 0, or extents with min_extent_m > max_extent_m or negative.
std::vector<PartialCut> partial_models(const Points& points, const Eigen::Vector3f& viewpoint,
                                       const PartialModelParams& params = {});

/// Throws std::invalid_argument for a cut step that is not finite and > 0, or extents that are
/// not 0 <= min_extent_m <= max_extent_m, finite.
void validate_partial_model_params(const PartialModelParams& params);

/// A full model as acquired: one view of one object, world frame (z up, floor z = 0).
struct ModelView {
    std::string object_class;   ///< e.g. "chair"; non-empty
    std::string name;           ///< the view's id, e.g. its file stem
    Points points;              ///< the object's points alone
    Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  ///< the sensor position
    /// Object frame (front +x, floor z = 0) -> the view's frame, when known (`vpod db build
    /// --default`): what turns a detection's model pose into the object's pose (evaluation).
    std::optional<Eigen::Isometry3f> object_pose = std::nullopt;
};

struct DatabaseConfig {
    PartialModelParams partial;
    /// How each view is downsampled and each entry described (the detector takes the same
    /// recipe from the database: features.hpp).
    FeatureRecipe features;
};

/// A full model kept for verification: its downsampled points, where it was seen from.
struct FullModel {
    std::uint32_t class_id = 0;  ///< index into ModelDatabase::classes
    std::string name;
    Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
    Points points;
    std::optional<Eigen::Isometry3f> object_pose = std::nullopt;  ///< ModelView::object_pose
};

/// Which columns of a full model's points an entry keeps: bit i % 64 of word i / 64 for column
/// i, one word per 64 columns. Kept as bits, as the file stores them, so loading a database
/// copies them rather than expanding them (a library database's entries hold 60 million points).
struct PointMask {
    std::vector<std::uint64_t> words;
    std::size_t count = 0;  ///< bits set

    /// The mask of ascending columns of a full model of `total` points. Throws
    /// std::invalid_argument for a column that is not ascending or not below `total`.
    static PointMask of(const Indices& columns, std::size_t total);
    /// The columns, ascending.
    Indices indices() const;
    std::size_t size() const noexcept { return count; }
    bool operator==(const PointMask&) const = default;
};

/// One searchable model: a full model (kind full, every point) or one of its cuts.
struct ModelEntry {
    std::uint32_t class_id = 0;
    std::uint32_t full_model = 0;    ///< index into ModelDatabase::full_models
    CutKind kind = CutKind::full;
    float cut_m = 0;                 ///< 0 for a full model
    float remaining_extent_m = 0;    ///< 0 for a full model
    PointMask points;                ///< columns of the full model's points
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  ///< mean of those points
};

/// The database: row i of `vfh` is the VFH (config.features, the full model's viewpoint) of
/// entries[i], row i of `esf` its ESF. Entries come view by view, each full model before its cuts.
struct ModelDatabase {
    std::vector<std::string> classes;  ///< sorted, unique
    std::vector<FullModel> full_models;
    std::vector<ModelEntry> entries;
    HistogramMatrix vfh{kVfhBins};
    HistogramMatrix esf{kEsfBins};
    DatabaseConfig config;             ///< what it was built with
    /// The sensor the views were acquired with, as JSON text that the engine keeps but never
    /// reads (the scanner's sensor_to_json and a profile name; `vpod db build` writes the JSON
    /// string "unknown" when it does not know). Shown by `vpod db info`.
    std::string acquisition_sensor;
    /// Names of the views build_model_database skipped as too sparse for the feature recipe, in
    /// view order (a sparse sensor's far views of a small object). What the build reports; the
    /// .vpod file does not keep it.
    std::vector<std::string> skipped_views;

    /// The entry's points as a 3 x N matrix (a copy).
    Points entry_points(std::size_t entry) const;
    /// Entries of one class and kind.
    std::size_t count(std::uint32_t class_id, CutKind kind) const;
};

/// Builds the database from full-model views, in order. Deterministic for any thread count.
/// A view with fewer than config.features.min_points points (or points with a normal) after
/// downsampling, or no ESF, is skipped and named in skipped_views; a cut without both
/// descriptors makes no entry. Throws std::invalid_argument for a view
/// without a class, a class all of whose views are skipped, bad parameters (as partial_models,
/// validate_feature_recipe), or more than 2^32 - 1 points or entries.
ModelDatabase build_model_database(std::span<const ModelView> views, const DatabaseConfig& config = {});

}  // namespace vpod
