// vpod: the command-line front end of the Verified Partial Object Detector.

#include "commands.hpp"

#include "vpod/io/error.hpp"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
    CLI::App app{"vpod: finds furniture in 3D laser scans, even when most of each object is hidden"};
    app.require_subcommand(1);
    vpod::cli::add_info_command(app);
    vpod::cli::add_convert_command(app);
    vpod::cli::add_segment_command(app);
    vpod::cli::add_vfh_command(app);
    vpod::cli::add_scan_command(app);
    vpod::cli::add_synth_command(app);
    vpod::cli::add_acquire_command(app);
    vpod::cli::add_db_command(app);
    vpod::cli::add_detect_command(app);
    vpod::cli::add_eval_command(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::RuntimeError& error) {
        return error.get_exit_code();  // a command's own status (vpod eval: failed scans)
    } catch (const CLI::ParseError& error) {
        const int status = app.exit(error);
        return status == 0 ? vpod::cli::kSuccess : vpod::cli::kUsageError;
    } catch (const vpod::IoError& error) {
        std::fprintf(stderr, "vpod: %s\n", error.what());
        return vpod::cli::kInputError;
    } catch (const std::exception& error) {
        std::fprintf(stderr, "vpod: error: %s\n", error.what());
        return vpod::cli::kInputError;
    }
    return vpod::cli::kSuccess;
}
