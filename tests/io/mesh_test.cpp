#include "vpod/io/error.hpp"
#include "vpod/io/mesh.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace vpod {
namespace {

/// What the test itself reads from an OBJ's text, independently of the loader.
struct ObjFacts {
    std::size_t vertices = 0;
    std::size_t triangles = 0;
    Eigen::Vector3f min = Eigen::Vector3f::Constant(1e30f);
    Eigen::Vector3f max = Eigen::Vector3f::Constant(-1e30f);
};

ObjFacts scan_obj(const std::filesystem::path& path) {
    std::ifstream in(path);
    ObjFacts facts;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream words(line);
        std::string keyword;
        words >> keyword;
        if (keyword == "v") {
            Eigen::Vector3f v;
            words >> v.x() >> v.y() >> v.z();
            facts.min = facts.min.cwiseMin(v);
            facts.max = facts.max.cwiseMax(v);
            ++facts.vertices;
        } else if (keyword == "f") {
            std::size_t corners = 0;
            for (std::string corner; words >> corner;) ++corners;
            facts.triangles += corners - 2;
        }
    }
    return facts;
}

class TempDir : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = std::filesystem::temp_directory_path() /
               ("vpod_mesh_test_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }

    std::filesystem::path write(const std::string& name, const std::string& contents) const {
        const std::filesystem::path path = dir_ / name;
        std::ofstream(path, std::ios::binary) << contents;
        return path;
    }

    void expect_refused(const std::filesystem::path& path, const std::string& problem) const {
        try {
            read_mesh(path);
            ADD_FAILURE() << path << " accepted; expected an error about '" << problem << "'";
        } catch (const IoError& error) {
            const std::string what = error.what();
            EXPECT_NE(what.find(path.filename().string()), std::string::npos) << what;
            EXPECT_NE(what.find(problem), std::string::npos) << "expected '" << problem << "' in: " << what;
        }
    }

    std::filesystem::path dir_;
};

struct SharedMesh {
    const char* file;
    std::size_t documented_triangles;
    Eigen::Vector3f documented_size;
};

class MeshShared : public ::testing::TestWithParam<SharedMesh> {};

TEST_P(MeshShared, MatchesTheObjTextAndItsDocumentation) {
    const std::filesystem::path path = std::filesystem::path(VPOD_DATA_DIR) / "meshes" / GetParam().file;
    const ObjFacts facts = scan_obj(path);
    const TriangleMesh mesh = read_mesh(path);
    EXPECT_EQ(mesh.vertex_count(), facts.vertices);
    EXPECT_EQ(mesh.triangle_count(), facts.triangles);
    EXPECT_EQ(mesh.triangle_count(), GetParam().documented_triangles);
    ASSERT_GT(mesh.vertex_count(), 0u);
    EXPECT_EQ(mesh.vertices.rowwise().minCoeff(), facts.min);
    EXPECT_EQ(mesh.vertices.rowwise().maxCoeff(), facts.max);
    const Eigen::Vector3f size = facts.max - facts.min;
    EXPECT_TRUE(size.isApprox(GetParam().documented_size, 0.02f)) << size.transpose();
    EXPECT_LT(mesh.triangles.maxCoeff(), mesh.vertex_count());
}

INSTANTIATE_TEST_SUITE_P(MeshData, MeshShared,
                         ::testing::Values(SharedMesh{"aws_ChairA_01.obj", 2416, {0.44f, 0.47f, 0.91f}},
                                           SharedMesh{"aws_KitchenTable_01.obj", 756, {0.70f, 1.80f, 0.80f}}),
                         [](const auto& test) { return test.index == 0 ? "ChairA" : "KitchenTable"; });

using MeshIo = TempDir;

TEST_F(MeshIo, WritePlyThenReadGivesTheSameMesh) {
    const TriangleMesh chair =
        read_mesh(std::filesystem::path(VPOD_DATA_DIR) / "meshes" / "aws_ChairA_01.obj");
    const std::filesystem::path path = dir_ / "chair.ply";
    write_ply_mesh(path, chair);
    const TriangleMesh read = read_mesh(path);
    EXPECT_EQ(read.vertices, chair.vertices);
    EXPECT_EQ(read.triangles, chair.triangles);

    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_TRUE(text.starts_with("ply\nformat binary_little_endian 1.0\n"));
    EXPECT_NE(text.find("element face 2416\nproperty list uchar int vertex_indices\nend_header\n"),
              std::string::npos);
}

TEST_F(MeshIo, WriteRefusesIndicesOutsideTheVertexList) {
    TriangleMesh mesh;
    mesh.vertices = Eigen::Matrix3Xf::Zero(3, 3);
    mesh.triangles.resize(3, 1);
    mesh.triangles << 0, 1, 3;
    EXPECT_THROW(write_ply_mesh(dir_ / "bad.ply", mesh), IoError);
    EXPECT_FALSE(std::filesystem::exists(dir_ / "bad.ply"));
}

TEST_F(MeshIo, FanTriangulatesObjPolygonsAndResolvesRelativeIndices) {
    const TriangleMesh mesh =
        read_mesh(write("polygons.obj",
                        "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\nusemtl nothing\n"
                        "f 1/1/1 2 3 4 5\nf -1 -2 -3\n"));
    ASSERT_EQ(mesh.vertex_count(), 5u);
    Eigen::Matrix<std::uint32_t, 3, Eigen::Dynamic> expected(3, 4);
    expected << 0, 0, 0, 4, 1, 2, 3, 3, 2, 3, 4, 2;
    EXPECT_EQ(mesh.triangles, expected);
}

TEST_F(MeshIo, ReadsPlyMeshesWithFacesFirstAndPolygons) {
    const TriangleMesh mesh = read_mesh(
        write("quad.ply",
              "ply\nformat ascii 1.0\nelement face 2\nproperty list uchar uint vertex_index\n"
              "element vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
              "property uchar red\nend_header\n4 0 1 2 3\n3 3 2 1\n0 0 0 9\n1 0 0 9\n1 1 0 9\n0 1 0.5 9\n"));
    ASSERT_EQ(mesh.vertex_count(), 4u);
    EXPECT_EQ(mesh.vertices.col(3), Eigen::Vector3f(0, 1, 0.5f));
    Eigen::Matrix<std::uint32_t, 3, Eigen::Dynamic> expected(3, 3);
    expected << 0, 0, 3, 1, 2, 2, 2, 3, 1;
    EXPECT_EQ(mesh.triangles, expected);
}

TEST_F(MeshIo, RefusesOutOfRangeIndices) {
    expect_refused(write("high.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"), "refers to vertex 3");
    expect_refused(write("pentagon.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 1 9\n"), "refers to vertex 8");
    expect_refused(write("relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"), "refers to vertex -1");
    expect_refused(write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), "OBJ");
    expect_refused(write("high.ply",
                         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                         "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                   "refers to vertex 3");
    expect_refused(write("negative.ply",
                         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                         "property float y\nproperty float z\nelement face 1\n"
                         "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                         "3 0 1 -2\n"),
                   "refers to vertex -2");
}

TEST_F(MeshIo, RefusesMeshesWithoutTriangles) {
    expect_refused(write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "no triangles");
    expect_refused(write("cloud.ply",
                         "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                         "property float z\nend_header\n0 0 0\n"),
                   "no face element");
    expect_refused(write("empty.ply",
                         "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 0\nproperty list uchar int vertex_indices\n"
                         "end_header\n"),
                   "no triangles");
    expect_refused(write("edge.ply",
                         "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                         "end_header\n0 0 0\n1 0 0\n2 0 1\n"),
                   "at least 3");
}

// tinyobjloader reads "nan" (or any coordinate it cannot parse) as 0.
TEST_F(MeshIo, RefusesObjVerticesThatAreNotFiniteNumbers) {
    const std::string rest = "v 1 0 0\nv 0 1 0\nf 1 2 3\n";
    expect_refused(write("nan.obj", "v nan 0 0\n" + rest), "OBJ line 1: vertex x 'nan' is not a finite number");
    expect_refused(write("inf.obj", "# a box\nv 0 0 0\n  v 0 -inf 0\nv 0 1 0\nf 1 2 3\n"),
                   "OBJ line 3: vertex y '-inf' is not a finite number");
    expect_refused(write("comma.obj", "v 0 0 0,5\n" + rest), "vertex z '0,5' is not a finite number");
    expect_refused(write("short.obj", "v 0 0\n" + rest), "OBJ line 1: vertex z is missing");
    // Texture and normal lines are not vertices.
    EXPECT_EQ(read_mesh(write("ok.obj", "vt 0.5 nan\nvn 0 0 1\nv 0 0 0\n" + rest)).vertex_count(), 3u);
}

TEST_F(MeshIo, RefusesBrokenFiles) {
    expect_refused(dir_ / "absent.obj", "cannot open");
    expect_refused(write("text.ply", "v 0 0 0\n"), "not a PLY file");
    expect_refused(write("nonfinite.obj", "v 0 0 0\nv 1 0 1e40\nv 0 1 0\nf 1 2 3\n"),
                   "vertex 1 has a non-finite");
    expect_refused(write("truncated.ply",
                         "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                         "property float y\nproperty float z\nelement face 1\n"
                         "property list uchar int vertex_indices\nend_header\n0123"),
                   "truncated");
    expect_refused(write("float_faces.ply",
                         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                         "property float y\nproperty float z\nelement face 1\n"
                         "property list uchar float vertex_indices\nend_header\n"
                         "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                   "floating-point");
}

}  // namespace
}  // namespace vpod
