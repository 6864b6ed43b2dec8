#include "vpod/engine/database_file.hpp"

#include "vpod/io/atomic_file.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/input_file.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <vector>

namespace vpod {
namespace {

static_assert(std::endian::native == std::endian::little, "the .vpod format is little-endian");

constexpr std::string_view kMagic{"VPODDB\r\n", 8};  // \r\n: a text-mode copy breaks the magic
constexpr std::size_t kHeaderBytes = 64;
constexpr std::size_t kTableEntryBytes = 32;
constexpr std::size_t kAlignment = 64;

enum Section : std::uint32_t { kMeta = 1, kFull, kPoints, kEntries, kMasks, kVfh, kGroupSums, kEsf, kEsfGroupSums };
constexpr std::uint32_t kSectionCount = 9;
constexpr std::array<std::string_view, kSectionCount + 1> kSectionNames{
    "", "meta", "full models", "points", "entries", "point masks", "vfh", "vfh group sums", "esf", "esf group sums"};

/// A histogram matrix's two sections: its rows and their group sums.
struct HistogramSections {
    Section rows;
    Section group_sums;
    std::size_t dimension;
};
constexpr HistogramSections kVfhSections{kVfh, kGroupSums, kVfhBins};
constexpr HistogramSections kEsfSections{kEsf, kEsfGroupSums, kEsfBins};

// u32 class, 3 f32 viewpoint, u64 offset, u64 count, u32 has object pose, 12 f32 object pose
// (3 x 4 row-major; zero when it has none)
constexpr std::size_t kFullRecordBytes = 84;
constexpr std::size_t kEntryRecordBytes = 48;  // u32 class, u32 full, u8 kind + 3 zero, 5 f32, u64 x2

std::size_t mask_words(Eigen::Index points) { return (static_cast<std::size_t>(points) + 63) / 64; }

/// What is wrong with a point mask for a full model of `points` points, or nullptr.
const char* mask_problem(std::span<const std::uint64_t> words, std::size_t count, Eigen::Index points) {
    if (words.size() != mask_words(points)) return "point mask does not have one word per 64 full-model points";
    const auto tail = static_cast<unsigned>(points % 64);
    if (tail != 0 && (words.back() >> tail) != 0) return "point mask has a bit past its full model's points";
    std::size_t set = 0;
    for (const std::uint64_t word : words) set += static_cast<std::size_t>(std::popcount(word));
    return set == count ? nullptr : "point mask does not hold its entry's point count";
}

std::span<const std::byte> as_bytes(std::string_view text) { return std::as_bytes(std::span(text.data(), text.size())); }

// ---- writing ----

template <class T>
void put(std::string& out, T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&value);
    out.append(p, sizeof value);
}

void put_string(std::string& out, const std::string& text) {
    put(out, static_cast<std::uint32_t>(text.size()));
    out += text;
}

void put_vector(std::string& out, const Eigen::Vector3f& v) {
    put(out, v.x()), put(out, v.y()), put(out, v.z());
}

constexpr std::uint32_t kNormalizeBins = 1, kNormalizeDistances = 2, kFillSizeComponent = 4;
constexpr std::uint32_t kVfhSwitchMask = kNormalizeBins | kNormalizeDistances | kFillSizeComponent;

std::uint32_t vfh_switch_bits(const VfhSwitches& vfh) {
    return (vfh.normalize_bins ? kNormalizeBins : 0) | (vfh.normalize_distances ? kNormalizeDistances : 0) |
           (vfh.fill_size_component ? kFillSizeComponent : 0);
}

std::string meta_section(const ModelDatabase& db) {
    std::string out;
    const DatabaseConfig& c = db.config;
    put(out, c.partial.step_m), put(out, c.partial.min_extent_m), put(out, c.partial.max_extent_m);
    const FeatureRecipe& f = c.features;
    put(out, f.normal_radius_m);
    put(out, static_cast<std::uint64_t>(f.min_points));
    put(out, static_cast<std::uint32_t>(f.voxel_grid.has_value()));
    put(out, f.voxel_grid ? f.voxel_grid->leaf_size : 0.0f);
    put(out, f.voxel_grid ? f.voxel_grid->min_points_per_voxel : 0u);
    put(out, static_cast<std::uint64_t>(f.normal_k));
    put(out, vfh_switch_bits(f.vfh));
    put(out, f.esf.samples), put(out, f.esf.seed);
    put(out, static_cast<std::uint32_t>(db.classes.size()));
    for (const std::string& name : db.classes) put_string(out, name);
    put(out, static_cast<std::uint32_t>(db.full_models.size()));
    for (const FullModel& full : db.full_models) put_string(out, full.name);
    put_string(out, db.acquisition_sensor);
    return out;
}

void check_consistent(const ModelDatabase& db) {
    auto fail = [](const std::string& problem) { throw std::invalid_argument("encode_database: " + problem); };
    if (db.vfh.rows() != db.entries.size() || db.vfh.dimension() != kVfhBins) fail("VFH rows do not match the entries");
    if (db.esf.rows() != db.entries.size() || db.esf.dimension() != kEsfBins) fail("ESF rows do not match the entries");
    for (const FullModel& full : db.full_models) {
        if (full.class_id >= db.classes.size()) fail("a full model's class is out of range");
        if (full.object_pose && (!full.object_pose->matrix().allFinite() ||
                                 !full.object_pose->linear().isUnitary(1e-3f) || full.object_pose->linear().determinant() < 0))
            fail("a full model's object pose is not a rigid transform");
    }
    for (const ModelEntry& e : db.entries) {
        if (e.full_model >= db.full_models.size() || e.class_id >= db.classes.size() ||
            static_cast<std::size_t>(e.kind) >= kCutKinds)
            fail("an entry's full model, class or kind is out of range");
        const Eigen::Index n = db.full_models[e.full_model].points.cols();
        if (const char* problem = mask_problem(e.points.words, e.points.count, n)) fail(std::string("an entry's ") + problem);
    }
}

// ---- reading ----

/// Bounds-checked little-endian reads from one section; errors name the file and section.
class Reader {
public:
    Reader(std::span<const std::byte> bytes, const std::filesystem::path& name, std::string_view section)
        : bytes_(bytes), name_(name), section_(section) {}

    template <class T>
    T get() {
        T value;
        std::memcpy(&value, take(sizeof value).data(), sizeof value);
        return value;
    }
    float get_finite() {
        const auto value = get<float>();
        if (!std::isfinite(value)) fail("a value is not finite");
        return value;
    }
    Eigen::Vector3f get_vector() {
        const float x = get_finite(), y = get_finite(), z = get_finite();
        return {x, y, z};
    }
    std::string get_string() {
        const auto size = get<std::uint32_t>();
        const std::span<const std::byte> text = take(size);
        return {reinterpret_cast<const char*>(text.data()), text.size()};
    }
    /// A count of items that each take at least `min_bytes` of what is left: never trusted
    /// beyond the section's size, so no allocation follows a forged count.
    std::size_t get_count(std::size_t min_bytes) {
        const auto count = get<std::uint32_t>();
        if (count > remaining() / min_bytes) fail("a count exceeds the section's size");
        return count;
    }
    std::size_t remaining() const { return bytes_.size() - position_; }
    [[noreturn]] void fail(const std::string& problem) const {
        throw IoError(name_, "section '" + std::string(section_) + "': " + problem);
    }

private:
    std::span<const std::byte> take(std::size_t size) {
        if (size > remaining()) fail("ends early");
        const std::span<const std::byte> out = bytes_.subspan(position_, size);
        position_ += size;
        return out;
    }

    std::span<const std::byte> bytes_;
    const std::filesystem::path& name_;
    std::string_view section_;
    std::size_t position_ = 0;
};

/// The verified header and table: every section's bytes, checksums checked.
struct Layout {
    std::array<std::span<const std::byte>, kSectionCount + 1> sections;
    std::uint64_t table_hash = 0;  ///< covers every section's checksum: the content's identity
};

Layout parse_layout(std::span<const std::byte> image, const std::filesystem::path& name) {
    auto fail = [&](const std::string& problem) -> void { throw IoError(name, problem); };
    if (image.size() < kHeaderBytes)
        fail("truncated: " + std::to_string(image.size()) + " bytes, a .vpod header alone takes 64");
    Reader header(image.first(kHeaderBytes), name, "header");
    std::array<char, 8> magic;
    for (char& c : magic) c = header.get<char>();
    if (std::string_view(magic.data(), magic.size()) != kMagic) fail("not a vpod database (bad magic)");
    // The version comes before the checksums: a later format may lay out the rest differently.
    const auto version = header.get<std::uint32_t>();
    if (version != kDatabaseFormatVersion)
        fail("format version " + std::to_string(version) + ", this build reads version " +
             std::to_string(kDatabaseFormatVersion) + " (rebuild the database with vpod db build)");
    const auto section_count = header.get<std::uint32_t>();
    const auto file_size = header.get<std::uint64_t>();
    const auto table_hash = header.get<std::uint64_t>();
    const auto header_hash = header.get<std::uint64_t>();
    if (header_hash != fnv1a_64(image.first(32))) fail("corrupted header (checksum mismatch)");
    for (std::size_t i = 40; i < kHeaderBytes; ++i)
        if (image[i] != std::byte{0}) fail("corrupted header (non-zero padding)");
    if (file_size > image.size())
        fail("truncated: " + std::to_string(image.size()) + " bytes of " + std::to_string(file_size));
    if (file_size < image.size())
        fail(std::to_string(image.size()) + " bytes, the header says " + std::to_string(file_size) + " (trailing data)");
    if (section_count != kSectionCount)
        fail(std::to_string(section_count) + " sections, version " + std::to_string(kDatabaseFormatVersion) + " has " + std::to_string(kSectionCount));
    const std::size_t table_end = kHeaderBytes + kSectionCount * kTableEntryBytes;
    if (table_end > image.size()) fail("truncated in the section table");
    const std::span<const std::byte> table_bytes = image.subspan(kHeaderBytes, table_end - kHeaderBytes);
    if (fnv1a_64(table_bytes) != table_hash) fail("corrupted section table (checksum mismatch)");

    Layout layout;
    layout.table_hash = table_hash;
    Reader table(table_bytes, name, "table");
    std::size_t end_of_previous = table_end;
    for (std::uint32_t s = 1; s <= kSectionCount; ++s) {
        const auto id = table.get<std::uint32_t>();
        const auto zero = table.get<std::uint32_t>();
        const auto offset = table.get<std::uint64_t>();
        const auto size = table.get<std::uint64_t>();
        const auto hash = table.get<std::uint64_t>();
        if (id != s || zero != 0) fail("corrupted section table (unexpected section id)");
        if (offset % kAlignment != 0 || offset < end_of_previous || offset > image.size() ||
            size > image.size() - offset)
            fail("section '" + std::string(kSectionNames[s]) + "' lies outside the file (truncated or corrupted)");
        for (std::size_t i = end_of_previous; i < offset; ++i)
            if (image[i] != std::byte{0}) fail("corrupted padding before section '" + std::string(kSectionNames[s]) + "'");
        layout.sections[s] = image.subspan(offset, size);
        if (section_checksum(layout.sections[s]) != hash)
            fail("section '" + std::string(kSectionNames[s]) + "' is corrupted (checksum mismatch)");
        end_of_previous = offset + size;
    }
    for (std::size_t i = end_of_previous; i < image.size(); ++i)
        if (image[i] != std::byte{0}) fail("corrupted padding at the end");
    return layout;
}

std::size_t rows_of(const Layout& layout) {
    return layout.sections[kVfh].size() / (histogram_stride(kVfhBins) * sizeof(float));
}

/// Checks a matrix's row and group-sum section sizes against the row count.
void check_histogram_sizes(const Layout& layout, const HistogramSections& matrix, std::size_t rows,
                           const std::filesystem::path& name) {
    const std::size_t row_bytes = histogram_stride(matrix.dimension) * sizeof(float);
    const std::string_view section = kSectionNames[matrix.rows];
    if (layout.sections[matrix.rows].size() != rows * row_bytes)
        throw IoError(name, "section '" + std::string(section) + "': " + std::to_string(layout.sections[matrix.rows].size()) +
                                " bytes, not one row of " + std::to_string(row_bytes) + " per entry");
    if (layout.sections[matrix.group_sums].size() != rows * histogram_group_stride(matrix.dimension) * sizeof(float))
        throw IoError(name, "section '" + std::string(kSectionNames[matrix.group_sums]) + "': its size does not match the " +
                                std::string(section) + " rows");
}

/// The rows as an owning matrix (which recomputes their group sums), bins checked, and the
/// stored group sums checked against those: they are derived data that search trusts.
HistogramMatrix read_histograms(const Layout& layout, const HistogramSections& matrix, std::size_t rows,
                                const std::filesystem::path& name) {
    check_histogram_sizes(layout, matrix, rows, name);
    const std::span<const std::byte> bytes = layout.sections[matrix.rows];
    const std::string section(kSectionNames[matrix.rows]);
    HistogramMatrix out(matrix.dimension);
    out.reserve(rows);
    std::vector<float> row(matrix.dimension);
    const std::size_t row_bytes = histogram_stride(matrix.dimension) * sizeof(float);
    try {
        for (std::size_t i = 0; i < rows; ++i) {
            std::memcpy(row.data(), bytes.data() + i * row_bytes, row.size() * sizeof(float));
            out.append(row);
        }
    } catch (const std::invalid_argument& error) {
        throw IoError(name, "section '" + section + "': " + error.what());
    }
    const std::span<const std::byte> stored = layout.sections[matrix.group_sums];
    if (out.rows() > 0 && std::memcmp(out.view().group_sums, stored.data(), stored.size()) != 0)
        throw IoError(name, "section '" + std::string(kSectionNames[matrix.group_sums]) + "': not the sums of the " +
                                section + " rows");
    return out;
}

void put_histograms(std::array<std::string, kSectionCount + 1>& sections, const HistogramSections& matrix,
                    const HistogramMatrix& histograms) {
    const HistogramMatrixView view = histograms.view();
    if (view.rows == 0) return;
    sections[matrix.rows].assign(reinterpret_cast<const char*>(view.data), view.rows * view.stride * sizeof(float));
    sections[matrix.group_sums].assign(reinterpret_cast<const char*>(view.group_sums),
                                       view.rows * histogram_group_stride(matrix.dimension) * sizeof(float));
}

/// body(i) for i in [0, count) in parallel; what the first failing record (in file order,
/// whatever the thread count) threw is rethrown, so a bad file gets the same message on any
/// machine.
template <class Body>
void for_each_record(std::size_t count, const Body& body) {
    std::vector<std::exception_ptr> errors(count);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64), [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) try {
                body(i);
            } catch (...) {
                errors[i] = std::current_exception();
            }
    });
    for (const std::exception_ptr& error : errors)
        if (error) std::rethrow_exception(error);
}

}  // namespace

std::string encode_database(const ModelDatabase& db) {
    check_consistent(db);
    std::array<std::string, kSectionCount + 1> sections;
    sections[kMeta] = meta_section(db);
    std::uint64_t point_offset = 0;
    for (const FullModel& full : db.full_models) {
        std::string& out = sections[kFull];
        put(out, full.class_id);
        put_vector(out, full.viewpoint);
        put(out, point_offset);
        put(out, static_cast<std::uint64_t>(full.points.cols()));
        put(out, static_cast<std::uint32_t>(full.object_pose.has_value()));
        Eigen::Matrix<float, 3, 4> pose = Eigen::Matrix<float, 3, 4>::Zero();
        if (full.object_pose) pose = full.object_pose->affine();
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) put(out, pose(r, c));
        point_offset += static_cast<std::uint64_t>(full.points.cols());
        sections[kPoints].append(reinterpret_cast<const char*>(full.points.data()),
                                 static_cast<std::size_t>(full.points.size()) * sizeof(float));
    }
    std::uint64_t mask_offset = 0;
    for (const ModelEntry& e : db.entries) {
        std::string& out = sections[kEntries];
        put(out, e.class_id), put(out, e.full_model);
        put(out, static_cast<std::uint32_t>(e.kind));
        put(out, e.cut_m), put(out, e.remaining_extent_m);
        put_vector(out, e.centroid);
        put(out, mask_offset), put(out, static_cast<std::uint64_t>(e.points.size()));
        // A bit per full-model point (bit i of word i / 64): 32 times smaller than the indices.
        const std::vector<std::uint64_t>& mask = e.points.words;
        mask_offset += mask.size();
        sections[kMasks].append(reinterpret_cast<const char*>(mask.data()), mask.size() * sizeof(std::uint64_t));
    }
    put_histograms(sections, kVfhSections, db.vfh);
    put_histograms(sections, kEsfSections, db.esf);

    auto align = [](std::size_t offset) { return (offset + kAlignment - 1) / kAlignment * kAlignment; };
    std::string table;
    std::size_t offset = kHeaderBytes + kSectionCount * kTableEntryBytes;
    std::array<std::size_t, kSectionCount + 1> offsets{};
    for (std::uint32_t s = 1; s <= kSectionCount; ++s) {
        offset = align(offset);
        offsets[s] = offset;
        put(table, s), put(table, 0u);
        put(table, static_cast<std::uint64_t>(offset)), put(table, static_cast<std::uint64_t>(sections[s].size()));
        put(table, section_checksum(as_bytes(sections[s])));
        offset += sections[s].size();
    }
    const std::size_t file_size = align(offset);
    std::string file;
    file.reserve(file_size);
    file += kMagic;
    put(file, kDatabaseFormatVersion), put(file, kSectionCount);
    put(file, static_cast<std::uint64_t>(file_size)), put(file, fnv1a_64(as_bytes(table)));
    put(file, fnv1a_64(as_bytes(file)));
    file.resize(kHeaderBytes, '\0');
    file += table;
    for (std::uint32_t s = 1; s <= kSectionCount; ++s) {
        file.resize(offsets[s], '\0');
        file += sections[s];
    }
    file.resize(file_size, '\0');
    return file;
}

void save_database(const ModelDatabase& database, const std::filesystem::path& path) {
    write_file_atomically(path, encode_database(database));
}

std::uint64_t fnv1a_64(std::span<const std::byte> bytes) {
    std::uint64_t hash = 0xcbf29ce484222325ull;
    for (std::byte b : bytes) hash = (hash ^ static_cast<std::uint64_t>(b)) * 0x100000001b3ull;
    return hash;
}

std::uint64_t section_checksum(std::span<const std::byte> bytes) {
    constexpr std::uint64_t kBasis = 0xcbf29ce484222325ull, kPrime = 0x100000001b3ull;
    std::array<std::uint64_t, 4> lanes{kBasis, kBasis + 1, kBasis + 2, kBasis + 3};
    const std::size_t words = bytes.size() / sizeof(std::uint64_t);
    std::size_t w = 0;
    for (; w + lanes.size() <= words; w += lanes.size())
        for (std::size_t lane = 0; lane < lanes.size(); ++lane) {
            std::uint64_t word;
            std::memcpy(&word, bytes.data() + (w + lane) * sizeof word, sizeof word);
            lanes[lane] = (lanes[lane] ^ word) * kPrime;
        }
    for (std::size_t lane = 0; w < words; ++w, ++lane) {
        std::uint64_t word;
        std::memcpy(&word, bytes.data() + w * sizeof word, sizeof word);
        lanes[lane] = (lanes[lane] ^ word) * kPrime;
    }
    std::array<std::byte, sizeof lanes + sizeof(std::uint64_t)> folded{};
    std::memcpy(folded.data(), lanes.data(), sizeof lanes);
    const std::span<const std::byte> tail = bytes.subspan(words * sizeof(std::uint64_t));
    std::memcpy(folded.data() + sizeof lanes, tail.data(), tail.size());
    // The length tells a tail of zero bytes from none.
    return fnv1a_64(folded) ^ (static_cast<std::uint64_t>(bytes.size()) * kPrime);
}

ModelDatabase decode_database(std::span<const std::byte> image, const std::filesystem::path& name,
                              std::uint64_t* content_id) {
    const Layout layout = parse_layout(image, name);
    if (content_id) *content_id = layout.table_hash;
    ModelDatabase db;

    Reader meta(layout.sections[kMeta], name, kSectionNames[kMeta]);
    db.config.partial.step_m = meta.get_finite();
    db.config.partial.min_extent_m = meta.get_finite();
    db.config.partial.max_extent_m = meta.get_finite();
    FeatureRecipe& features = db.config.features;
    features.normal_radius_m = meta.get_finite();
    features.min_points = meta.get<std::uint64_t>();
    const auto has_voxel = meta.get<std::uint32_t>();
    const float leaf = meta.get_finite();
    const auto per_voxel = meta.get<std::uint32_t>();
    if (has_voxel > 1) meta.fail("bad voxel-grid flag");
    features.voxel_grid = has_voxel ? std::optional<VoxelGridParams>(VoxelGridParams{leaf, per_voxel}) : std::nullopt;
    features.normal_k = meta.get<std::uint64_t>();
    const auto switches = meta.get<std::uint32_t>();
    if (switches & ~kVfhSwitchMask) meta.fail("unknown VFH switches");
    features.vfh = {(switches & kNormalizeBins) != 0, (switches & kNormalizeDistances) != 0, (switches & kFillSizeComponent) != 0};
    features.esf.samples = meta.get<std::uint32_t>();
    features.esf.seed = meta.get<std::uint64_t>();
    // The detector uses these as they are: a forged value would fail every scan, not this file.
    try {
        validate_partial_model_params(db.config.partial);
        validate_feature_recipe(features);
    } catch (const std::invalid_argument& error) {
        meta.fail(error.what());
    }
    db.classes.resize(meta.get_count(4));
    for (std::string& c : db.classes) c = meta.get_string();
    const std::size_t full_count = meta.get_count(4);
    std::vector<std::string> names(full_count);
    for (std::string& n : names) n = meta.get_string();
    db.acquisition_sensor = meta.get_string();
    if (meta.remaining() != 0) meta.fail("trailing bytes");

    if (layout.sections[kFull].size() != full_count * kFullRecordBytes)
        Reader(layout.sections[kFull], name, kSectionNames[kFull]).fail("size is not one record per full model");
    const std::span<const std::byte> points = layout.sections[kPoints];
    if (points.size() % (3 * sizeof(float)) != 0) Reader(points, name, kSectionNames[kPoints]).fail("not whole points");
    const std::size_t point_total = points.size() / (3 * sizeof(float));
    db.full_models.resize(full_count);
    for_each_record(full_count, [&](std::size_t f) {
        Reader full(layout.sections[kFull].subspan(f * kFullRecordBytes, kFullRecordBytes), name, kSectionNames[kFull]);
        FullModel& model = db.full_models[f];
        model.name = std::move(names[f]);
        model.class_id = full.get<std::uint32_t>();
        model.viewpoint = full.get_vector();
        const auto offset = full.get<std::uint64_t>();
        const auto count = full.get<std::uint64_t>();
        const auto has_pose = full.get<std::uint32_t>();
        Eigen::Matrix<float, 3, 4> pose;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) pose(r, c) = full.get_finite();
        if (has_pose > 1) full.fail("an object pose flag is neither 0 nor 1");
        if (has_pose == 0 && !pose.isZero(0)) full.fail("a missing object pose has non-zero bytes");
        if (has_pose == 1) {
            const Eigen::Matrix3f rotation = pose.leftCols<3>();
            if (!(rotation.transpose() * rotation).isIdentity(1e-3f) || rotation.determinant() < 0)
                full.fail("an object pose is not a rigid transform");
            model.object_pose = Eigen::Isometry3f::Identity();
            model.object_pose->affine() = pose;
        }
        if (model.class_id >= db.classes.size()) full.fail("a class id is out of range");
        if (offset > point_total || count > point_total - offset) full.fail("a point range lies outside the points");
        model.points.resize(3, static_cast<Eigen::Index>(count));
        if (count > 0) std::memcpy(model.points.data(), points.data() + offset * 3 * sizeof(float), count * 3 * sizeof(float));
        if (!model.points.allFinite()) Reader(points, name, kSectionNames[kPoints]).fail("a point is not finite");
    });

    const std::span<const std::byte> entry_bytes = layout.sections[kEntries];
    if (entry_bytes.size() % kEntryRecordBytes != 0) Reader(entry_bytes, name, kSectionNames[kEntries]).fail("not whole records");
    const std::size_t entry_count = entry_bytes.size() / kEntryRecordBytes;
    const std::span<const std::byte> masks = layout.sections[kMasks];
    Reader mask_reader(masks, name, kSectionNames[kMasks]);
    if (masks.size() % sizeof(std::uint64_t) != 0) mask_reader.fail("not whole words");
    const std::size_t word_total = masks.size() / sizeof(std::uint64_t);
    db.entries.resize(entry_count);
    for_each_record(entry_count, [&](std::size_t index) {
        Reader entries(entry_bytes.subspan(index * kEntryRecordBytes, kEntryRecordBytes), name, kSectionNames[kEntries]);
        ModelEntry& e = db.entries[index];
        e.class_id = entries.get<std::uint32_t>();
        e.full_model = entries.get<std::uint32_t>();
        const auto kind = entries.get<std::uint32_t>();
        e.cut_m = entries.get_finite();
        e.remaining_extent_m = entries.get_finite();
        e.centroid = entries.get_vector();
        const auto offset = entries.get<std::uint64_t>();
        const auto count = entries.get<std::uint64_t>();
        if (e.full_model >= full_count || e.class_id != db.full_models[e.full_model].class_id || kind >= kCutKinds)
            entries.fail("a full model, class or kind is out of range");
        e.kind = static_cast<CutKind>(kind);
        const Eigen::Index n = db.full_models[e.full_model].points.cols();
        const std::size_t words = mask_words(n);
        if (offset > word_total || words > word_total - offset) entries.fail("a point mask lies outside the masks");
        if (count > static_cast<std::uint64_t>(n)) entries.fail("more points than its full model");
        e.points.words.resize(words);
        if (words > 0) std::memcpy(e.points.words.data(), masks.data() + offset * sizeof(std::uint64_t), words * sizeof(std::uint64_t));
        e.points.count = count;
        if (const char* problem = mask_problem(e.points.words, e.points.count, n)) mask_reader.fail(std::string("an entry's ") + problem);
    });

    // The rows are copied out, so the image need not be aligned here.
    const std::size_t rows = rows_of(layout);
    if (rows != entry_count)
        throw IoError(name, "section 'vfh': " + std::to_string(rows) + " rows for " + std::to_string(entry_count) + " entries");
    db.vfh = read_histograms(layout, kVfhSections, rows, name);
    db.esf = read_histograms(layout, kEsfSections, rows, name);
    return db;
}

ModelDatabase load_database(const std::filesystem::path& path, std::uint64_t* content_id) {
    const InputFile file(path);
    try {
        return decode_database(file.bytes(), path, content_id);
    } catch (const std::bad_alloc&) {
        throw IoError(path, "not enough memory to load its " + std::to_string(file.bytes().size()) + " bytes");
    }
}

HistogramMatrixView vfh_in_place(std::span<const std::byte> image, const std::filesystem::path& name) {
    if (reinterpret_cast<std::uintptr_t>(image.data()) % kAlignment != 0)
        throw std::invalid_argument("vfh_in_place: the image must start on a 64-byte boundary");
    const Layout layout = parse_layout(image, name);
    const std::size_t rows = rows_of(layout);
    read_histograms(layout, kVfhSections, rows, name);
    return {reinterpret_cast<const float*>(layout.sections[kVfh].data()), rows, kVfhBins, histogram_stride(kVfhBins),
            reinterpret_cast<const float*>(layout.sections[kGroupSums].data())};
}

}  // namespace vpod
