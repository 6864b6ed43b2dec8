#pragma once
// Runs the vpod program as a user would (VPOD_EXE, set by the test build) and captures what it
// printed and its exit status.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vpod::test {

inline std::string slurp(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

struct RunResult {
    int status = -1;  ///< the exit status, -1 when killed by a signal
    std::string out;
    std::string err;
};

/// `vpod ARGUMENTS`, its output kept in `scratch` (a folder that exists) as out.txt / err.txt.
inline RunResult run_vpod(const std::string& arguments, const std::filesystem::path& scratch) {
    const std::string command = std::string(VPOD_EXE) + " " + arguments + " > " + (scratch / "out.txt").string() +
                                " 2> " + (scratch / "err.txt").string();
    const int raw = std::system(command.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(scratch / "out.txt"), slurp(scratch / "err.txt")};
}

}  // namespace vpod::test
