#pragma once
// A fixture giving each test a fresh folder of its own, named after the suite and the test,
// removed again when the test ends.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace vpod::test {

class ScratchDirTest : public ::testing::Test {
protected:
    void SetUp() override {
        const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = std::filesystem::temp_directory_path() /
               ("vpod_" + std::string(test->test_suite_name()) + "_" + std::string(test->name()));
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }

    std::filesystem::path dir_;
};

}  // namespace vpod::test
