#include "vpod/engine/database_file.hpp"

#include "../support/box_surface.hpp"
#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod {
namespace {

using test::box_surface;

const ModelDatabase& small_database() {
    static const ModelDatabase db = [] {
        const std::vector<ModelView> views{
            {"table", "table_a", box_surface({0, -0.6f, 0}, {0.6f, 1.2f, 0.75f}), {-3, 0, 1.5f},
             Eigen::Translation3f(0.3f, 0, 0) * Eigen::AngleAxisf(0.5f, Eigen::Vector3f::UnitZ())},
            {"chair", "chair_a", box_surface({0, -0.2f, 0}, {0.45f, 0.45f, 0.9f}), {-2, 0.4f, 1.5f}}};
        return build_model_database(views);
    }();
    return db;
}

std::span<const std::byte> bytes_of(const std::string& text) { return std::as_bytes(std::span(text.data(), text.size())); }

std::uint64_t u64_at(const std::string& file, std::size_t offset) {
    std::uint64_t value;
    std::memcpy(&value, file.data() + offset, sizeof value);
    return value;
}

/// The IoError message decode_database gives for `file`, or "" when it accepts it.
std::string refusal(const std::string& file) {
    try {
        decode_database(bytes_of(file), "db.vpod");
    } catch (const IoError& error) {
        EXPECT_EQ(error.file(), "db.vpod");
        return error.problem();
    }
    return "";
}

TEST(DatabaseFile, RoundTripsBitForBit) {
    const ModelDatabase& db = small_database();
    const std::string file = encode_database(db);
    EXPECT_EQ(file.size() % 64, 0u);
    const ModelDatabase back = decode_database(bytes_of(file), "db.vpod");
    EXPECT_EQ(encode_database(back), file);

    EXPECT_EQ(back.classes, db.classes);
    ASSERT_EQ(back.full_models.size(), db.full_models.size());
    for (std::size_t f = 0; f < db.full_models.size(); ++f) {
        EXPECT_EQ(back.full_models[f].name, db.full_models[f].name);
        EXPECT_EQ(back.full_models[f].class_id, db.full_models[f].class_id);
        EXPECT_EQ(back.full_models[f].viewpoint, db.full_models[f].viewpoint);
        EXPECT_EQ(back.full_models[f].points, db.full_models[f].points);
        ASSERT_EQ(back.full_models[f].object_pose.has_value(), db.full_models[f].object_pose.has_value());
        if (db.full_models[f].object_pose) {
            EXPECT_EQ(back.full_models[f].object_pose->matrix(), db.full_models[f].object_pose->matrix());
        }
    }
    EXPECT_TRUE(db.full_models[0].object_pose.has_value());  // table_a's, kept in view order
    EXPECT_FALSE(db.full_models[1].object_pose.has_value());

    ASSERT_EQ(back.entries.size(), db.entries.size());
    for (std::size_t i = 0; i < db.entries.size(); ++i) {
        const ModelEntry &a = back.entries[i], &b = db.entries[i];
        EXPECT_EQ(a.kind, b.kind);
        EXPECT_EQ(a.cut_m, b.cut_m);
        EXPECT_EQ(a.remaining_extent_m, b.remaining_extent_m);
        EXPECT_EQ(a.points, b.points);
        EXPECT_EQ(a.centroid, b.centroid);
        EXPECT_EQ(a.full_model, b.full_model);
    }
    EXPECT_EQ(std::memcmp(back.vfh.data(), db.vfh.data(), db.vfh.rows() * db.vfh.stride() * sizeof(float)), 0);
    ASSERT_EQ(back.esf.rows(), db.entries.size());
    EXPECT_EQ(std::memcmp(back.esf.data(), db.esf.data(), db.esf.rows() * db.esf.stride() * sizeof(float)), 0);
    EXPECT_EQ(back.config.partial.step_m, db.config.partial.step_m);
    EXPECT_EQ(back.config.features, db.config.features);

    const std::filesystem::path path = std::filesystem::temp_directory_path() / "vpod_database_file_test.vpod";
    save_database(db, path);
    std::ifstream in(path, std::ios::binary);
    std::stringstream saved;
    saved << in.rdbuf();
    EXPECT_EQ(saved.str(), file);
    EXPECT_EQ(encode_database(load_database(path)), file);
    std::filesystem::remove(path);
    EXPECT_THROW(load_database(path), IoError);
}

TEST(DatabaseFile, KeepsTheAcquisitionSensorsTextAsItIs) {
    ModelDatabase db = small_database();
    for (const std::string& sensor : {std::string(R"({"profile":"ptu-hokuyo","sensor":{"position":[0,0,1.5]}})"),
                                     std::string("\"unknown\""), std::string(), std::string("not json \0 at all", 17)}) {
        db.acquisition_sensor = sensor;
        const std::string file = encode_database(db);
        EXPECT_EQ(decode_database(bytes_of(file), "db.vpod").acquisition_sensor, sensor);
    }
}

TEST(DatabaseFile, SectionChecksumSeesEveryWordAndTheLength) {
    std::string bytes(203, '\0');
    const std::uint64_t zero = section_checksum(bytes_of(bytes));
    EXPECT_NE(section_checksum(bytes_of(bytes.substr(0, 202))), zero);  // a zero byte less
    for (std::size_t i = 0; i < bytes.size(); i += 7) {
        std::string changed = bytes;
        changed[i] = 1;
        EXPECT_NE(section_checksum(bytes_of(changed)), zero) << i;
    }
    std::string swapped = bytes;
    swapped[0] = 1, swapped[8] = 2;
    std::string other = bytes;
    other[0] = 2, other[8] = 1;
    EXPECT_NE(section_checksum(bytes_of(swapped)), section_checksum(bytes_of(other)));
}

TEST(DatabaseFile, RefusesToEncodeANonRigidObjectPose) {
    ModelDatabase db = small_database();
    db.full_models[0].object_pose->linear() *= 2.0f;
    EXPECT_THROW(encode_database(db), std::invalid_argument);
}

TEST(DatabaseFile, RefusesTruncatedFiles) {
    const std::string file = encode_database(small_database());
    for (std::size_t size : {std::size_t{0}, std::size_t{7}, std::size_t{63}, std::size_t{64}, std::size_t{100},
                             std::size_t{287}, file.size() / 2, file.size() - 64, file.size() - 1}) {
        const std::string problem = refusal(file.substr(0, size));
        EXPECT_NE(problem.find("truncated"), std::string::npos) << size << ": " << problem;
    }
    EXPECT_NE(refusal(file + std::string(64, '\0')).find("trailing data"), std::string::npos);
}

TEST(DatabaseFile, RefusesACorruptedByteInEverySection) {
    const std::string file = encode_database(small_database());
    const std::vector<std::string> names = {"meta",        "full models", "points", "entries",       "point masks",
                                            "vfh",         "vfh group sums", "esf",  "esf group sums"};
    for (std::size_t s = 0; s < names.size(); ++s) {
        const std::size_t entry = 64 + 32 * s;
        const std::uint64_t offset = u64_at(file, entry + 8), size = u64_at(file, entry + 16);
        ASSERT_GT(size, 0u) << names[s];
        EXPECT_EQ(offset % 64, 0u);
        for (std::uint64_t at : {offset, offset + size / 2, offset + size - 1}) {
            std::string corrupted = file;
            corrupted[at] = static_cast<char>(corrupted[at] ^ 0x10);
            const std::string problem = refusal(corrupted);
            EXPECT_NE(problem.find(std::string("section '") + names[s] + "' is corrupted"), std::string::npos)
                << names[s] << " @" << at << ": " << problem;
        }
    }
    std::string header = file;
    header[20] ^= 1;  // the file size
    EXPECT_NE(refusal(header).find("corrupted header"), std::string::npos);
    std::string table = file;
    table[64 + 32 * 3 + 16] ^= 1;  // a section size
    EXPECT_NE(refusal(table).find("corrupted section table"), std::string::npos);
    std::string padding = file;
    padding[64 + names.size() * 32 + 4] = 1;  // between the table and the first section
    EXPECT_NE(refusal(padding).find("padding"), std::string::npos);
}

TEST(DatabaseFile, RecordsTheWholeFeatureRecipeAndItsContentId) {
    const std::vector<ModelView> views{{"chair", "chair_a", box_surface({0, -0.2f, 0}, {0.45f, 0.45f, 0.9f}), {-2, 0.4f, 1.5f}}};
    DatabaseConfig config;
    config.features.voxel_grid.reset();
    config.features.normal_k = 12;
    config.features.vfh = {false, true, true};
    config.features.esf = {500, 77};
    config.features.min_points = 60;
    const ModelDatabase db = build_model_database(views, config);
    const std::string file = encode_database(db);
    std::uint64_t id = 0;
    const ModelDatabase back = decode_database(bytes_of(file), "db.vpod", &id);
    EXPECT_EQ(back.config.features, config.features);
    EXPECT_FALSE(back.config.features.voxel_grid.has_value());
    // The content id is the section table's checksum: another recipe, another id.
    std::uint64_t small_id = 0;
    decode_database(bytes_of(encode_database(small_database())), "small.vpod", &small_id);
    EXPECT_NE(id, small_id);
    EXPECT_EQ(id, u64_at(file, 24));
}

TEST(DatabaseFile, RefusesOtherVersionsAndOtherFiles) {
    std::string file = encode_database(small_database());
    for (const int older : {1, 2, 3}) {
        file[8] = static_cast<char>(older);
        EXPECT_NE(refusal(file).find("format version " + std::to_string(older) + ", this build reads version " +
                                     std::to_string(kDatabaseFormatVersion)),
                  std::string::npos)
            << refusal(file);
    }
    EXPECT_NE(refusal(std::string(200, 'x')).find("not a vpod database"), std::string::npos);
    EXPECT_NE(refusal("# .PCD v0.7 - Point Cloud Data file format\n" + std::string(100, ' ')).find("bad magic"),
              std::string::npos);
}

// A forged file with a normal radius of 0 loaded, and then every scan failed.
TEST(DatabaseFile, RefusesBuildParametersTheDetectorCannotUse) {
    auto refusal_with = [](const std::function<void(DatabaseConfig&)>& forge) {
        ModelDatabase db = small_database();
        forge(db.config);
        return refusal(encode_database(db));
    };
    const float nan = std::numeric_limits<float>::quiet_NaN();
    EXPECT_NE(refusal_with([](DatabaseConfig& c) { c.features.normal_radius_m = 0; })
                  .find("section 'meta': feature recipe: the normal radius must be finite and > 0"),
              std::string::npos);
    EXPECT_NE(refusal_with([](DatabaseConfig& c) { c.features.normal_radius_m = -0.03f; }).find("normal radius"),
              std::string::npos);
    EXPECT_NE(refusal_with([&](DatabaseConfig& c) { c.features.normal_radius_m = nan; }).find("not finite"),
              std::string::npos);
    EXPECT_NE(refusal_with([](DatabaseConfig& c) { c.features.min_points = 1; }).find("min_points must be >= 2"),
              std::string::npos);
    EXPECT_NE(refusal_with([](DatabaseConfig& c) { c.features.voxel_grid->leaf_size = 0; }).find("voxel leaf"),
              std::string::npos);
    EXPECT_NE(refusal_with([](DatabaseConfig& c) { c.partial.step_m = -1; }).find("cut step"), std::string::npos);
    EXPECT_NE(refusal_with([](DatabaseConfig& c) { c.partial.min_extent_m = 0.5f; }).find("extents"), std::string::npos);
    EXPECT_NE(refusal_with([](DatabaseConfig& c) { c.partial.min_extent_m = -0.1f; }).find("extents"), std::string::npos);
    // Without a voxel grid the leaf is not used, and a cloud-sized extent range is fine.
    EXPECT_EQ(refusal_with([](DatabaseConfig& c) {
                  c.features.voxel_grid.reset();
                  c.partial.min_extent_m = c.partial.max_extent_m;
              }),
              "");
}

class DatabaseInput : public vpod::test::ScratchDirTest {};

// `--db` of a FIFO hung in open(), /dev/zero read until std::bad_alloc, a directory gave no name.
TEST_F(DatabaseInput, OnlyARegularFileIsRead) {
    const std::filesystem::path fifo = dir_ / "db.vpod";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    auto message = [](const std::filesystem::path& path) {
        try {
            load_database(path);
        } catch (const IoError& error) {
            EXPECT_EQ(error.file(), path);
            return std::string(error.what());
        }
        return std::string("accepted");
    };
    EXPECT_NE(message(fifo).find("not a regular file (a FIFO)"), std::string::npos);
    EXPECT_EQ(message("/dev/zero"), "/dev/zero: not a regular file (a device)");
    EXPECT_EQ(message(dir_), dir_.string() + ": is a directory");
}

// Whatever a damaged file holds, decoding ends in IoError, never a crash or a huge allocation.
TEST(DatabaseFile, RandomDamageIsAlwaysRefused) {
    const std::string file = encode_database(small_database());
    std::mt19937_64 random(20240605);
    for (int trial = 0; trial < 300; ++trial) {
        std::string damaged = file;
        const int flips = 1 + static_cast<int>(random() % 4);
        for (int f = 0; f < flips; ++f) damaged[random() % damaged.size()] = static_cast<char>(random());
        if (damaged == file) continue;
        if (trial % 3 == 0) damaged.resize(random() % damaged.size());
        EXPECT_NE(refusal(damaged), "") << "trial " << trial;
    }
}

struct AlignedFree {
    void operator()(std::byte* p) const { ::operator delete[](p, std::align_val_t{64}); }
};

TEST(DatabaseFile, VfhMatrixIsSearchableInPlace) {
    const ModelDatabase& db = small_database();
    const std::string file = encode_database(db);
    std::unique_ptr<std::byte[], AlignedFree> image(new (std::align_val_t{64}) std::byte[file.size() + 64]);
    std::memcpy(image.get(), file.data(), file.size());
    const HistogramMatrixView view = vfh_in_place({image.get(), file.size()}, "db.vpod");
    EXPECT_EQ(view.rows, db.entries.size());
    EXPECT_EQ(view.stride, 320u);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(view.data) % 64, 0u);
    EXPECT_GE(reinterpret_cast<const std::byte*>(view.data), image.get());
    EXPECT_LT(reinterpret_cast<const std::byte*>(view.data), image.get() + file.size());
    for (std::size_t q = 0; q < db.entries.size(); q += 3) {
        const std::vector<Match> in_place = top_k(view, db.vfh.row(q), 4);
        EXPECT_EQ(in_place, top_k(db.vfh.view(), db.vfh.row(q), 4));
        ASSERT_FALSE(in_place.empty());
        EXPECT_EQ(in_place[0].index, q);
        EXPECT_EQ(in_place[0].distance, 0.0f);
    }
    std::memmove(image.get() + 8, image.get(), file.size());
    EXPECT_THROW(vfh_in_place({image.get() + 8, file.size()}, "db.vpod"), std::invalid_argument);
}

// ---- the command line ----

using vpod::test::slurp;

class DbCommand : public vpod::test::ScratchDirTest {
protected:
    int run(const std::string& arguments, std::string* out = nullptr, std::string* err = nullptr) const {
        const vpod::test::RunResult result = vpod::test::run_vpod(arguments, dir_);
        if (out) *out = result.out;
        if (err) *err = result.err;
        return result.status;
    }

    /// A models folder as `vpod acquire` writes it: PCDs with VIEWPOINT, listed in manifest.json.
    void write_object(const std::string& name, const std::string& object_class, const Eigen::Vector3f& size,
                      int views) const {
        const std::filesystem::path folder = dir_ / "models" / name;
        std::filesystem::create_directories(folder);
        nlohmann::json scans = nlohmann::json::array();
        for (int v = 0; v < views; ++v) {
            PointCloud cloud;
            // Centred on y = 0 and off the 1 cm voxel boundaries (odd widths in cm): one point
            // per voxel, so the extents stay exact.
            cloud.points = box_surface({0.005f, -size.y() / 2, 0.005f}, size);
            cloud.width = static_cast<std::uint32_t>(cloud.points.cols());
            cloud.viewpoint.origin = Eigen::Vector3d(-2.0 - v, 0.3 * v, 1.5);
            const std::string file = name + "_" + std::to_string(v) + ".pcd";
            write_cloud(folder / file, cloud, CloudFormat::PcdBinary);
            scans.push_back({{"file", file}, {"class", object_class}, {"object", name}});
        }
        std::ofstream(folder / "manifest.json") << nlohmann::json{{"object", name}, {"class", object_class}, {"scans", scans}};
    }

};

TEST_F(DbCommand, BuildsFromAModelsFolderAndReportsIt) {
    write_object("box_chair", "chair", {0.45f, 0.45f, 0.9f}, 2);
    write_object("box_table", "table", {0.61f, 1.19f, 0.75f}, 1);
    std::string out, err;
    const std::string db = (dir_ / "db.vpod").string();
    ASSERT_EQ(run("db build --models " + (dir_ / "models").string() + " --out " + db, &out, &err), 0) << err;
    EXPECT_NE(out.find("3 full"), std::string::npos) << out;

    ASSERT_EQ(run("db info --json " + db, &out, &err), 0) << err;
    const nlohmann::json info = nlohmann::json::parse(out);
    EXPECT_EQ(info["full_models"], 3);
    EXPECT_EQ(info["bytes"], std::filesystem::file_size(db));
    EXPECT_EQ(info["format_version"], kDatabaseFormatVersion);
    ASSERT_EQ(info["classes"].size(), 2u);
    EXPECT_EQ(info["classes"][0]["class"], "chair");
    EXPECT_EQ(info["classes"][0]["full"], 2);
    EXPECT_EQ(info["classes"][0]["bottom"], 12);  // 0.9 m tall: 6 bottom cuts per view
    EXPECT_EQ(info["classes"][1]["class"], "table");
    EXPECT_EQ(info["classes"][1]["full"], 1);
    EXPECT_EQ(info["classes"][1]["bottom"], 5);  // 0.75 m: 0.65 ... 0.25
    EXPECT_EQ(info["classes"][1]["left"], 9);    // 1.19 m across: 1.09 ... 0.29
    EXPECT_EQ(info["classes"][1]["right"], 9);
    int partial = 0;
    for (const auto& c : info["classes"]) partial += c["bottom"].get<int>() + c["left"].get<int>() + c["right"].get<int>();
    EXPECT_EQ(info["partial_models"], partial);
    EXPECT_EQ(info["entries"], partial + 3);
    EXPECT_DOUBLE_EQ(info["parameters"]["step_m"].get<double>(), 0.1f);

    ASSERT_EQ(run("db info " + db, &out, &err), 0) << err;
    EXPECT_NE(out.find("chair"), std::string::npos) << out;
    EXPECT_NE(out.find("table"), std::string::npos) << out;
}

TEST_F(DbCommand, RecordsTheSensorOfTheManifests) {
    write_object("box_chair", "chair", {0.45f, 0.45f, 0.9f}, 1);
    std::string out, err;
    const std::string models = (dir_ / "models").string(), db = (dir_ / "db.vpod").string();
    ASSERT_EQ(run("db build --models " + models + " --out " + db, &out, &err), 0) << err;
    ASSERT_EQ(run("db info --json " + db, &out, &err), 0) << err;
    EXPECT_EQ(nlohmann::json::parse(out)["sensor"], "unknown");  // a manifest without a sensor
    ASSERT_EQ(run("db info " + db, &out, &err), 0) << err;
    EXPECT_NE(out.find("sensor: unknown"), std::string::npos) << out;

    const std::filesystem::path manifest = dir_ / "models" / "box_chair" / "manifest.json";
    nlohmann::json json = nlohmann::json::parse(slurp(manifest));
    const nlohmann::json sensor{{"position", {0, 0, 1.27}}, {"seed", 7}};
    json["sensor"] = sensor;
    json["profile"] = "ptu-hokuyo";
    std::ofstream(manifest) << json;
    ASSERT_EQ(run("db build --models " + models + " --out " + db, &out, &err), 0) << err;
    ASSERT_EQ(run("db info --json " + db, &out, &err), 0) << err;
    EXPECT_EQ(nlohmann::json::parse(out)["sensor"], (nlohmann::json{{"sensor", sensor}, {"profile", "ptu-hokuyo"}}));

    // Two objects acquired with different sensors: both are recorded.
    write_object("box_table", "table", {0.61f, 1.19f, 0.75f}, 1);
    const std::filesystem::path other = dir_ / "models" / "box_table" / "manifest.json";
    json = nlohmann::json::parse(slurp(other));
    json["sensor"] = {{"position", {0, 0, 1.5}}};
    std::ofstream(other) << json;
    ASSERT_EQ(run("db build --models " + models + " --out " + db, &out, &err), 0) << err;
    ASSERT_EQ(run("db info --json " + db, &out, &err), 0) << err;
    const nlohmann::json both = nlohmann::json::parse(out)["sensor"];
    ASSERT_TRUE(both.is_array()) << both;
    EXPECT_EQ(both.size(), 2u);
}

TEST_F(DbCommand, DefaultBuildsTheChosenLibraryObjectsAndRecordsItsSensor) {
    std::string out, err;
    const std::string db = (dir_ / "db.vpod").string();
    EXPECT_EQ(run("db build --default --types stool,sofa --out " + db, &out, &err), 1);
    EXPECT_NE(err.find("no object 'sofa'"), std::string::npos) << err;
    EXPECT_NE(err.find("known: armchair, aws_chair_a, aws_kitchen_table, desk, four_leg_chair"), std::string::npos) << err;
    EXPECT_EQ(run("db build --default --reference --objects " + dir_.string() + " --out " + db, &out, &err), 1);
    write_object("box_chair", "chair", {0.45f, 0.45f, 0.9f}, 1);
    EXPECT_EQ(run("db build --models " + (dir_ / "models").string() + " --types stool --out " + db, &out, &err), 1);
    EXPECT_NE(err.find("choose the objects of --default"), std::string::npos) << err;
    EXPECT_EQ(run("db build --models " + (dir_ / "models").string() + " --sensor kinect --out " + db, &out, &err), 1);
    EXPECT_NE(err.find("acquisition sensor of --default"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(db));

    ASSERT_EQ(run("db build --default --types stool --seed 3 --out " + db, &out, &err), 0) << err;
    const ModelDatabase built = load_database(db);
    ASSERT_EQ(built.classes, std::vector<std::string>{"chair"});
    ASSERT_EQ(built.full_models.size(), 112u);
    EXPECT_EQ(built.full_models[0].name, "stool_d086_r0000");
    EXPECT_EQ(built.full_models[17].name, "stool_d109_r0225");
    ASSERT_EQ(run("db info --json " + db, &out, &err), 0) << err;
    const nlohmann::json sensor = nlohmann::json::parse(out)["sensor"];
    EXPECT_EQ(sensor["sensor"]["tilt_min_deg"], -85) << sensor;  // vpod acquire's sensor
    EXPECT_EQ(sensor["sensor"]["seed"], 3) << sensor;
    EXPECT_EQ(sensor["profile"], "ptu-hokuyo") << sensor;
    ASSERT_EQ(run("db info " + db, &out, &err), 0) << err;
    EXPECT_NE(out.find("sensor: {\"profile\":\"ptu-hokuyo\",\"sensor\":{"), std::string::npos) << out;

    // Another profile and height acquire other views, and the database says which.
    const std::string sparse = (dir_ / "sparse.vpod").string();
    ASSERT_EQ(run("db build --default --types stool --sensor sparse-360 --sensor-height 1.1 --out " + sparse, &out, &err), 0)
        << err;
    // 1 deg steps leave too few points on a stool far away: those views are skipped, counted per
    // object with their distances.
    EXPECT_NE(err.find("too sparse for the feature recipe: stool: "), std::string::npos) << err;
    EXPECT_NE(err.find(" views at "), std::string::npos) << err;
    EXPECT_EQ(err.find("stool_d"), std::string::npos) << err;
    ASSERT_EQ(run("db info --json " + sparse, &out, &err), 0) << err;
    const nlohmann::json sparse_sensor = nlohmann::json::parse(out)["sensor"];
    EXPECT_EQ(sparse_sensor["profile"], "sparse-360") << sparse_sensor;
    EXPECT_EQ(sparse_sensor["sensor"]["projection"], "spherical") << sparse_sensor;
    EXPECT_FLOAT_EQ(sparse_sensor["sensor"]["position"][2].get<float>(), 1.1f) << sparse_sensor;
    EXPECT_NE(load_database(sparse).full_models[0].points.cols(), built.full_models[0].points.cols());
}

TEST_F(DbCommand, DetectWritesOneEntryPerKeptClusterWithTheDocumentedFields) {
    write_object("box_chair", "chair", {0.45f, 0.45f, 0.9f}, 2);
    const std::string db = (dir_ / "db.vpod").string();
    std::string out, err;
    ASSERT_EQ(run("db build --models " + (dir_ / "models").string() + " --out " + db, &out, &err), 0) << err;
    // Two chair-sized boxes standing on the floor 2 m and 3 m ahead of a sensor 1.5 m high.
    PointCloud scan;
    const Points near = box_surface({2.005f, -1.0f, 0.005f}, {0.45f, 0.45f, 0.9f});
    const Points far = box_surface({3.005f, 1.0f, 0.005f}, {0.45f, 0.45f, 0.9f});
    scan.points.resize(3, near.cols() + far.cols());
    scan.points << near, far;
    scan.width = static_cast<std::uint32_t>(scan.points.cols());
    scan.viewpoint.origin = Eigen::Vector3d(0, 0, 1.5);
    const std::filesystem::path scan_path = dir_ / "scan.pcd", json_path = dir_ / "detections.json";
    write_cloud(scan_path, scan, CloudFormat::PcdBinary);

    ASSERT_EQ(run("detect " + scan_path.string() + " --db " + db + " --out " + json_path.string(), &out, &err), 0) << err;
    const nlohmann::json result = nlohmann::json::parse(slurp(json_path));
    EXPECT_EQ(result["scan"], scan_path.string());
    ASSERT_EQ(result["sensor_pose"].size(), 16u);
    EXPECT_DOUBLE_EQ(result["sensor_pose"][11].get<double>(), 1.5);  // row-major: z of the translation
    ASSERT_EQ(result["detections"].size(), 2u);
    std::vector<bool> claimed(static_cast<std::size_t>(scan.points.cols()), false);
    for (const nlohmann::json& detection : result["detections"]) {
        for (const char* key : {"cluster", "class", "model", "pose", "score", "two_way_score", "retrieval_distance",
                                "unoccluded_points", "points"})
            EXPECT_TRUE(detection.contains(key)) << key;
        EXPECT_TRUE(detection["class"].is_null() || detection["class"] == "chair") << detection["class"];
        ASSERT_EQ(detection["pose"].size(), 16u);
        EXPECT_GT(detection["points"].size(), 100u);
        for (const nlohmann::json& index : detection["points"]) {
            const auto i = index.get<std::size_t>();
            ASSERT_LT(i, claimed.size());
            EXPECT_FALSE(claimed[i]) << "point " << i << " in two clusters";
            claimed[i] = true;
        }
    }
    for (const char* stage : {"segmentation", "features", "world", "verification", "total"})
        EXPECT_GE(result["timing_ms"][stage].get<double>(), 0.0) << stage;

    // A missing database or scan exits 2, names the file and leaves no output behind.
    std::filesystem::remove(json_path);
    EXPECT_EQ(run("detect " + scan_path.string() + " --db " + (dir_ / "absent.vpod").string() + " --out " + json_path.string(), &out, &err), 2);
    EXPECT_NE(err.find("absent.vpod"), std::string::npos) << err;
    EXPECT_EQ(run("detect " + (dir_ / "absent.pcd").string() + " --db " + db + " --out " + json_path.string(), &out, &err), 2);
    EXPECT_NE(err.find("absent.pcd"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(json_path));
}

TEST_F(DbCommand, BadInputExitsWithStatusTwoAndSaysWhy) {
    std::string out, err;
    std::ofstream(dir_ / "junk.vpod") << "not a database at all, but long enough to hold a header. 0123456789";
    EXPECT_EQ(run("db info " + (dir_ / "junk.vpod").string(), &out, &err), 2);
    EXPECT_NE(err.find("not a vpod database"), std::string::npos) << err;
    std::filesystem::create_directories(dir_ / "empty");
    EXPECT_EQ(run("db build --models " + (dir_ / "empty").string() + " --out " + (dir_ / "x.vpod").string(), &out, &err), 2);
    EXPECT_NE(err.find("manifest.json"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "x.vpod"));
    EXPECT_EQ(run("db build --out " + (dir_ / "x.vpod").string(), &out, &err), 1);  // neither --models nor --default
}

}  // namespace
}  // namespace vpod
