#pragma once
// Each subcommand of the vpod program registers itself on the top-level app.

#include <CLI/CLI.hpp>

namespace vpod::cli {

/// Exit statuses shared by every subcommand.
enum ExitStatus : int { kSuccess = 0, kUsageError = 1, kInputError = 2 };

void add_info_command(CLI::App& app);
void add_convert_command(CLI::App& app);
void add_segment_command(CLI::App& app);
void add_vfh_command(CLI::App& app);

}  // namespace vpod::cli
