// The furniture library that `vpod db build --default` acquires (data/library): one object
// spec per builtin chair and table type, plus the shipped meshes; and its variants
// (data/library-variants): a smaller and a larger instance of each builtin type.

#include "vpod/io/json_text.hpp"
#include "vpod/scanner/furniture.hpp"
#include "vpod/scanner/scene.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <variant>

namespace vpod {
namespace {

const std::filesystem::path kLibrary = std::filesystem::path(VPOD_DATA_DIR) / "library";

TEST(FurnitureLibrary, HoldsASpecForEveryBuiltinChairAndTableType) {
    for (const scanner::BuiltinType& type : scanner::builtin_types()) {
        if (type.object_class == scanner::ObjectClass::other) continue;
        const std::filesystem::path file = kLibrary / (type.name + ".json");
        ASSERT_TRUE(std::filesystem::exists(file)) << type.name << ": add " << file << " (the default database's library)";
        const scanner::SceneObject object = scanner::parse_object_spec(read_json_file<nlohmann::json>(file), file);
        const auto* builtin = std::get_if<scanner::BuiltinSource>(&object.source);
        ASSERT_NE(builtin, nullptr) << file;
        EXPECT_EQ(builtin->type, type.name);
        EXPECT_EQ(object.object_class, type.object_class) << file;
    }
}

TEST(FurnitureLibrary, EverySpecParsesAndBuildsAChairOrATable) {
    std::set<std::string> meshes;
    std::size_t specs = 0;
    for (const auto& item : std::filesystem::directory_iterator(kLibrary)) {
        if (item.path().extension() != ".json") continue;
        ++specs;
        const scanner::SceneObject object =
            scanner::parse_object_spec(read_json_file<nlohmann::json>(item.path()), item.path());
        EXPECT_NE(object.object_class, scanner::ObjectClass::other) << item.path();
        EXPECT_GT(scanner::object_mesh(object, item.path(), "").triangle_count(), 0u) << item.path();
        if (const auto* mesh = std::get_if<scanner::MeshSource>(&object.source))
            meshes.insert(mesh->resolved.filename().string());
    }
    EXPECT_EQ(meshes, (std::set<std::string>{"aws_ChairA_01.obj", "aws_KitchenTable_01.obj"}));
    std::size_t furniture_types = 0;
    for (const scanner::BuiltinType& type : scanner::builtin_types())
        furniture_types += type.object_class != scanner::ObjectClass::other;
    EXPECT_EQ(specs, furniture_types + meshes.size());  // nothing else in the library
}

const std::filesystem::path kVariants = std::filesystem::path(VPOD_DATA_DIR) / "library-variants";

TEST(FurnitureLibraryVariants, HoldASmallAndALargeInstanceOfEveryBuiltinTypeWithinItsRanges) {
    std::set<std::string> names;
    for (const auto& item : std::filesystem::directory_iterator(kVariants)) {
        ASSERT_EQ(item.path().extension(), ".json") << item.path();
        const scanner::SceneObject object =
            scanner::parse_object_spec(read_json_file<nlohmann::json>(item.path()), item.path());
        const auto* builtin = std::get_if<scanner::BuiltinSource>(&object.source);
        ASSERT_NE(builtin, nullptr) << item.path();
        names.insert(item.path().stem().string());
        const scanner::BuiltinType* type = scanner::find_builtin(builtin->type);
        ASSERT_NE(type, nullptr) << item.path();
        EXPECT_EQ(object.object_class, type->object_class) << item.path();
        EXPECT_FALSE(builtin->params.empty()) << item.path() << ": a variant differs from the library's defaults";
        for (const auto& param : builtin->params) {
            const auto spec = std::find_if(type->params.begin(), type->params.end(),
                                           [&](const scanner::ParamSpec& p) { return p.name == param.first; });
            ASSERT_NE(spec, type->params.end()) << item.path() << ": " << param.first;
            EXPECT_GE(param.second, spec->min) << item.path() << ": " << param.first;
            EXPECT_LE(param.second, spec->max) << item.path() << ": " << param.first;
        }
        EXPECT_GT(scanner::object_mesh(object, item.path(), "").triangle_count(), 0u) << item.path();
    }
    std::set<std::string> expected;
    for (const scanner::BuiltinType& type : scanner::builtin_types())
        if (type.object_class != scanner::ObjectClass::other)
            for (const char* size : {"_small", "_large"}) expected.insert(type.name + size);
    EXPECT_EQ(names, expected);
}

}  // namespace
}  // namespace vpod
