#pragma once
// The one nanoflann k-d tree every neighbourhood kernel uses (outlier removal, clustering,
// normals, ICP, scoring). Invalid (non-finite) points are left out of the tree, as PCL does, and
// results are reported as indices into the original Points.

#include "vpod/kernels/types.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

namespace vpod::detail {

/// One neighbour: index into the indexed Points and squared Euclidean distance.
struct Neighbor {
    std::uint32_t index;
    float squared_distance;
};

/// Buffers a query reuses; one per thread, so that a tree can be queried from many threads.
struct SearchScratch {
    std::vector<std::uint32_t> positions;
    std::vector<float> distances;
    std::vector<std::pair<std::uint32_t, float>> matches;
};

class PointKdTree {
public:
    static constexpr std::size_t kLeafSize = 15;  // FLANN's, as PCL uses it

    /// Indexes (copies) the valid points of `points`. With `subset`, only those columns are
    /// indexed. Leaves hold up to `leaf_size` points (FLANN's 15 by default, as PCL uses it).
    explicit PointKdTree(const Points& points, const Indices* subset = nullptr, std::size_t leaf_size = kLeafSize) {
        auto add = [&](std::uint32_t i) {
            if (!points.col(i).allFinite()) return;
            cloud_.ids.push_back(i);
            cloud_.xyz.insert(cloud_.xyz.end(), points.col(i).data(), points.col(i).data() + 3);
        };
        if (subset != nullptr) {
            for (std::uint32_t i : *subset) add(i);
        } else {
            cloud_.ids.reserve(static_cast<std::size_t>(points.cols()));
            cloud_.xyz.reserve(3 * static_cast<std::size_t>(points.cols()));
            for (Eigen::Index i = 0; i < points.cols(); ++i) add(static_cast<std::uint32_t>(i));
        }
        tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size));
    }

    // The tree refers to cloud_: a moved or copied tree would point into another object.
    PointKdTree(const PointKdTree&) = delete;
    PointKdTree& operator=(const PointKdTree&) = delete;

    std::size_t size() const noexcept { return cloud_.ids.size(); }

    /// The indexed columns, in the order they were added.
    const std::vector<std::uint32_t>& indexed() const noexcept { return cloud_.ids; }

    /// The indexed points in the tree's leaf order: neighbouring entries are neighbours in
    /// space, so querying in this order keeps the tree's nodes in cache.
    Indices spatial_order() const {
        Indices order(tree_->vAcc.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = cloud_.ids[tree_->vAcc[i]];
        return order;
    }

    /// The k nearest indexed points (fewer if the tree is smaller), ascending by distance and,
    /// for equal distances, by index, so that results never depend on the tree's layout.
    void nearest(const Eigen::Vector3f& query, std::size_t k, std::vector<Neighbor>& out,
                 SearchScratch& scratch) const {
        out.clear();
        if (k == 0 || size() == 0) return;
        scratch.positions.resize(k);
        scratch.distances.resize(k);
        const std::size_t found =
            tree_->knnSearch(query.data(), k, scratch.positions.data(), scratch.distances.data());
        for (std::size_t i = 0; i < found; ++i) {
            out.push_back({cloud_.ids[scratch.positions[i]], scratch.distances[i]});
            // nanoflann returns ascending distances; only runs of equal distances need ordering.
            for (std::size_t j = out.size() - 1;
                 j > 0 && out[j - 1].squared_distance == out[j].squared_distance && out[j - 1].index > out[j].index; --j)
                std::swap(out[j - 1], out[j]);
        }
    }

    /// The squared distances to the k nearest indexed points (fewer if the tree is smaller),
    /// ascending; the same values as `nearest`. `bound` is a guess of the k-th squared distance:
    /// a tight guess prunes the search from its start, one that is too small costs a second search.
    void nearest_squared_distances(const Eigen::Vector3f& query, std::size_t k, float bound, std::vector<float>& out,
                                   SearchScratch& scratch) const {
        out.clear();
        if (k == 0 || size() == 0) return;
        k = std::min(k, size());
        out.resize(k);
        scratch.positions.resize(k);
        nanoflann::KNNResultSet<float, std::uint32_t> result(k);
        result.init(scratch.positions.data(), out.data());
        // The result set's last slot is its pruning distance until it is full.
        out.back() = bound;
        tree_->findNeighbors(result, query.data(), nanoflann::SearchParams());
        if (!result.full()) {
            result.init(scratch.positions.data(), out.data());
            tree_->findNeighbors(result, query.data(), nanoflann::SearchParams());
        }
    }

    /// The nearest indexed point strictly closer than max_distance, with its coordinates;
    /// nullopt when there is none. The bound prunes the search from its start, and no second
    /// search runs when nothing lies inside (ICP's correspondences).
    struct Nearest {
        std::uint32_t index;
        float squared_distance;
        Eigen::Vector3f point;
    };
    std::optional<Nearest> nearest_within(const Eigen::Vector3f& query, float max_distance) const {
        if (size() == 0) return std::nullopt;
        std::uint32_t position = 0;
        float squared = 0;
        nanoflann::KNNResultSet<float, std::uint32_t> result(1);
        result.init(&position, &squared);
        // The tree adds only points strictly below the result's worst distance: the bound.
        squared = max_distance * max_distance;
        tree_->findNeighbors(result, query.data(), nanoflann::SearchParams());
        if (result.size() == 0) return std::nullopt;
        return Nearest{cloud_.ids[position], squared, Eigen::Map<const Eigen::Vector3f>(cloud_.xyz.data() + 3 * position)};
    }

    /// Every indexed point with squared distance strictly below radius² (PCL's rule), sorted
    /// by index when `sort_by_index`, otherwise in tree order.
    void within(const Eigen::Vector3f& query, float radius, std::vector<Neighbor>& out, SearchScratch& scratch,
                bool sort_by_index = true) const {
        tree_->radiusSearch(query.data(), radius * radius, scratch.matches, nanoflann::SearchParams(32, 0.f, false));
        out.clear();
        for (const auto& [position, squared] : scratch.matches) out.push_back({cloud_.ids[position], squared});
        if (sort_by_index)
            std::sort(out.begin(), out.end(), [](const Neighbor& a, const Neighbor& b) { return a.index < b.index; });
    }

private:
    // A compact copy of the valid points: the tree reads coordinates without going through ids.
    struct Adaptor {
        std::vector<float> xyz;
        std::vector<std::uint32_t> ids;
        std::size_t kdtree_get_point_count() const { return ids.size(); }
        float kdtree_get_pt(std::size_t position, std::size_t dim) const { return xyz[3 * position + dim]; }
        template <class Box>
        bool kdtree_get_bbox(Box&) const {
            return false;
        }
    };
    using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3,
                                                     std::uint32_t>;

    Adaptor cloud_;
    std::unique_ptr<Tree> tree_;
};

}  // namespace vpod::detail
