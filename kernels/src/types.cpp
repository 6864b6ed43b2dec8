#include "vpod/kernels/types.hpp"

namespace vpod {

Points select_points(const Points& points, const Indices& indices) {
    Points selected(3, static_cast<Eigen::Index>(indices.size()));
    for (std::size_t i = 0; i < indices.size(); ++i)
        selected.col(static_cast<Eigen::Index>(i)) = points.col(indices[i]);
    return selected;
}

}  // namespace vpod
