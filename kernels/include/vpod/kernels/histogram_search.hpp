#pragma once
// Exact chi-squared nearest-neighbour search over fixed-size histograms (VFH matching,
// pcl-algorithms.md §10): a SIMD-friendly database matrix, the distance, and top-k search.
//
// Distance: D(a, b) = Σ (a_i − b_i)² / (a_i + b_i) over bins with a_i + b_i > 0, no ½ factor
// (FLANN's ChiSquareDistance and PCL's CS_Norm). Float arithmetic in one fixed order that depends
// only on the bin count, never on threads or CPU flags: bin i adds to partial sum i mod 8, the
// eight partial sums are combined as ((s0+s4)+(s2+s6)) + ((s1+s5)+(s3+s7)). FLANN adds the bins
// sequentially, so the two agree to about 1e-6 relative, not bit for bit.
//
// Bin values: HistogramMatrix::append, check_histograms and every query refuse negative,
// NaN or infinite bins (std::invalid_argument). Values that bypass those checks (a view never
// given to check_histograms, chi_squared_distance itself) behave as in FLANN: bins whose sum is
// not > 0 are skipped; a distance that comes out NaN is never a match.
//
// Search skips rows by a lower bound: for bins grouped 8 by 8 with group sums A_G and B_G,
// Σ (a_i − b_i)²/(a_i + b_i) >= Σ_G (A_G − B_G)²/(A_G + B_G) (Cauchy–Schwarz), evaluated with a
// margin that covers its own rounding and the distance's. A row is skipped only when its float
// distance provably exceeds the current k-th best, so results are those of a full scan, bit for bit.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <span>
#include <vector>

namespace vpod {

/// Rows of a histogram matrix start on this boundary and span a multiple of it.
inline constexpr std::size_t histogram_alignment_bytes = 64;
inline constexpr std::size_t histogram_stride_multiple = histogram_alignment_bytes / sizeof(float);

/// The row stride (in floats) HistogramMatrix uses for `dimension` bins: rounded up to 16.
constexpr std::size_t histogram_stride(std::size_t dimension) {
    return (dimension + histogram_stride_multiple - 1) / histogram_stride_multiple *
           histogram_stride_multiple;
}

/// Bins per group of the search's lower bound; the last group of a row may be shorter.
inline constexpr std::size_t histogram_bins_per_group = 8;

/// Floats per row of a group-sum table: ceil(dimension / 8) groups rounded up to 4 (padding 0).
constexpr std::size_t histogram_group_stride(std::size_t dimension) {
    return ((dimension + histogram_bins_per_group - 1) / histogram_bins_per_group + 3) / 4 * 4;
}

/// Row-major histograms in memory owned elsewhere (a HistogramMatrix, a memory-mapped file).
/// Row i is data[i * stride, i * stride + dimension); the padding after it is never read.
struct HistogramMatrixView {
    const float* data = nullptr;
    std::size_t rows = 0;
    std::size_t dimension = 0;
    std::size_t stride = 0;  ///< floats from one row to the next: >= dimension, a multiple of 16
    /// Optional group-sum table (HistogramMatrix::view() sets it): row i's groups at
    /// group_sums[i * histogram_group_stride(dimension)], group g = float sum of bins 8g .. 8g+7 in
    /// order. It must describe `data`: wrong sums give wrong results. Null: search computes it.
    const float* group_sums = nullptr;

    std::span<const float> row(std::size_t i) const { return {data + i * stride, dimension}; }
};

/// Throws std::invalid_argument unless `view` is well formed: dimension > 0, stride >= dimension
/// and a multiple of 16, data 64-byte aligned (non-null when rows > 0). O(1); search calls it.
void check_histogram_layout(const HistogramMatrixView& view);

/// check_histogram_layout plus every bin finite and >= 0. O(rows x dimension): call it once on
/// a database loaded from outside (search checks queries, not the database).
void check_histograms(const HistogramMatrixView& view);

/// Owning, growable histogram database with the layout above; padding bins are zero. Keeps the
/// group-sum table beside the bins (12 % more memory for 308 bins) so search need not compute it.
class HistogramMatrix {
public:
    /// Throws std::invalid_argument when dimension == 0.
    explicit HistogramMatrix(std::size_t dimension);

    /// Appends one histogram; throws std::invalid_argument (and appends nothing) when its size
    /// is not dimension() or a bin is negative, NaN or infinite.
    void append(std::span<const float> histogram);
    void reserve(std::size_t rows);

    std::span<const float> row(std::size_t i) const { return view().row(i); }
    std::size_t rows() const { return rows_; }
    std::size_t dimension() const { return dimension_; }
    std::size_t stride() const { return stride_; }
    const float* data() const { return storage_.data(); }
    HistogramMatrixView view() const {
        return {storage_.data(), rows_, dimension_, stride_, group_sums_.data()};
    }

private:
    template <class T>
    struct AlignedAllocator {
        using value_type = T;
        AlignedAllocator() = default;
        template <class U>
        AlignedAllocator(const AlignedAllocator<U>&) {}
        T* allocate(std::size_t n) {
            return static_cast<T*>(::operator new(n * sizeof(T), alignment));
        }
        void deallocate(T* p, std::size_t) { ::operator delete(p, alignment); }
        static constexpr std::align_val_t alignment{histogram_alignment_bytes};
        bool operator==(const AlignedAllocator&) const = default;
    };

    std::size_t dimension_;
    std::size_t stride_;
    std::size_t rows_ = 0;
    std::vector<float, AlignedAllocator<float>> storage_;
    std::vector<float> group_sums_;
};

/// The chi-squared distance above. Throws std::invalid_argument when the sizes differ.
float chi_squared_distance(std::span<const float> a, std::span<const float> b);

/// One search result: a database row and its distance to the query.
struct Match {
    std::uint32_t index;
    float distance;
    bool operator==(const Match&) const = default;
};

/// The k database rows nearest to `query` (exact), by ascending distance, equal distances by
/// ascending index; fewer when the database has fewer rows. The same answer for any thread count.
/// Throws std::invalid_argument when k == 0, the layout is bad, query.size() != dimension, the
/// database has 2^32 rows or more, or a query bin is negative, NaN or infinite.
std::vector<Match> top_k(const HistogramMatrixView& database, std::span<const float> query, std::size_t k);

/// top_k for every row of `queries` (same dimension as the database), keeping only matches with
/// distance <= max_distance. Parallel over queries and over fixed blocks of database rows.
/// With `row_labels` (one per database row), rows of one label count once: the answer is the k
/// labels whose nearest row is nearest, each by that row (equal distances: the lower index), in
/// the order above; a model's views and their cuts, say, so that k candidates are k models.
/// Throws as top_k, when max_distance is NaN or negative, and when row_labels is neither empty
/// nor one per row.
std::vector<std::vector<Match>> top_k_batch(const HistogramMatrixView& database,
                                            const HistogramMatrixView& queries, std::size_t k,
                                            float max_distance = std::numeric_limits<float>::infinity(),
                                            std::span<const std::uint32_t> row_labels = {});

}  // namespace vpod
