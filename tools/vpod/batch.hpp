#pragma once
// Running one job over many input files: listing them, slicing the list for many machines,
// appending a JSON line per item as it finishes, and resuming a run that was stopped.
// Nothing here knows what an item is; the work function does.

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

namespace vpod::cli {

/// One input of a batch.
struct BatchItem {
    /// The path as listed, relative to the directory or manifest, with '/' separators: the
    /// "item" of its results line, so a results file can be resumed or merged from another
    /// machine whose files sit elsewhere.
    std::string key;
    /// Where to read it.
    std::filesystem::path path;

    /// A scene file (.json, any case) to scan in memory, rather than a scan to read.
    bool is_scene_file() const;
};

/// The regular files directly in `dir` whose name ends with one of `suffixes` (".pcd", ".ply",
/// ".json"; compared case-insensitively) and with none of `excluded_suffixes` (".gt.json", so
/// that a folder of scene files beside their ground truth lists only the scenes). Sorted by
/// key. Throws IoError when `dir` is not a readable directory; an empty result is not an error.
std::vector<BatchItem> list_directory(const std::filesystem::path& dir, const std::vector<std::string>& suffixes,
                                      const std::vector<std::string>& excluded_suffixes = {});

/// The items of a manifest: one path per line, relative to the manifest's folder unless
/// absolute; blank lines and lines starting with '#' are skipped, surrounding spaces trimmed.
/// Kept in the manifest's order (the shard slice depends on it). The files are not opened here:
/// one that is missing fails as its item does. Throws IoError ("<manifest>: line 3: ...") for an
/// unreadable manifest, one that lists nothing, a line with a NUL byte or longer than 4096 bytes,
/// or one file listed twice, under any spelling (compared by inode, or canonical path).
std::vector<BatchItem> read_manifest(const std::filesystem::path& manifest);

/// One slice of a batch, 0-based like Slurm's SLURM_ARRAY_TASK_ID and Kubernetes'
/// JOB_COMPLETION_INDEX, so `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT` works as is.
struct Shard {
    std::size_t index = 0;
    std::size_t count = 1;
};

/// "I/N" with 0 <= I < N, e.g. "2/8". Throws std::invalid_argument quoting `text` otherwise.
Shard parse_shard(std::string_view text);

/// The items of `shard`: item k (in list order) goes to shard k mod N. The slice depends only
/// on the list, so a resumed or rerun shard gets the same items, and the N slices partition it.
std::vector<BatchItem> shard_slice(std::span<const BatchItem> items, Shard shard);

/// Appends results lines to a JSON-lines file, safely from many threads. Each line is one
/// write(2) of the whole line under a mutex, straight to the file with no user-space buffer, so
/// a killed process leaves only whole lines (at worst a torn last one, which the readers below
/// ignore and `append` mode cuts off before writing).
class ResultsWriter {
public:
    enum class Mode {
        replace,  ///< start an empty file
        append    ///< keep the whole lines already there (for --resume)
    };

    /// Opens `path`, creating it. Throws IoError naming it.
    ResultsWriter(const std::filesystem::path& path, Mode mode);
    ~ResultsWriter();
    ResultsWriter(const ResultsWriter&) = delete;
    ResultsWriter& operator=(const ResultsWriter&) = delete;

    /// Writes `line` (an object) as one compact line. Thread-safe. Throws IoError on a failed
    /// write (a full disk).
    void write(const nlohmann::json& line);

private:
    std::filesystem::path path_;
    int fd_ = -1;
    std::mutex mutex_;
};

/// Exclusive use of an output folder by one run: an advisory lock (flock(2)) on the file
/// `.vpod.lock` in it, which holds the pid of the run that has it. The lock goes with the
/// process, so a killed run leaves none behind; the file stays (removing it would let a third
/// run lock a new file while the second still holds the old one).
class FolderLock {
public:
    /// Creates `dir` if need be and takes its lock without waiting. Throws IoError naming the
    /// folder, and the pid of the run that holds it, when another run has it.
    explicit FolderLock(const std::filesystem::path& dir);
    ~FolderLock();
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;

private:
    int fd_ = -1;
};

/// The output folder of a batch run, held (FolderLock) from before its first results line to
/// after its last output, so that no other run truncates or mixes in results it owns.
class RunFolder {
public:
    /// What to do with the outputs of an earlier run found in the folder.
    enum class Existing {
        refuse,     ///< an error: the folder holds results nobody asked to replace
        resume,     ///< keep results and append to them (--resume)
        overwrite,  ///< write new results beside them, renamed over them by commit() (--overwrite)
    };

    /// Locks `dir` (creating it) and looks for `outputs` in it: the names of every file the run
    /// writes there, its results file first. Throws IoError naming the folder when it is locked,
    /// or when `existing` is refuse and one of `outputs` is there.
    RunFolder(const std::filesystem::path& dir, std::vector<std::string> outputs, Existing existing);
    ~RunFolder();
    RunFolder(const RunFolder&) = delete;
    RunFolder& operator=(const RunFolder&) = delete;

    /// Where the run writes its results lines (run_batch's `results`): the results file, or with
    /// overwrite a temporary beside it that a run ending without commit() removes again.
    const std::filesystem::path& results() const noexcept { return writing_; }
    /// With overwrite, renames the new results over the old (once the run is complete). Throws
    /// IoError.
    void commit();

private:
    FolderLock lock_;
    std::filesystem::path results_, writing_;
};

/// Calls `visit` on each line of a results file, parsed, in file order, holding one line at a
/// time. A last line with no newline is a killed run's torn write and is skipped, and so are
/// blank lines. Throws IoError ("<file>: line 3: ...") when the file is missing or unreadable or
/// a whole line is not a JSON object or nests deeper than kMaxJsonDepth.
void for_each_result(const std::filesystem::path& results, const std::function<void(const nlohmann::json&)>& visit);

/// The "item" keys of a results file's lines, failed ones included (a failure is an outcome:
/// delete its line to retry it). A missing file has none. Throws IoError as for_each_result
/// does, and for a line whose "item" is not a string.
std::unordered_set<std::string> done_items(const std::filesystem::path& results);

/// Where progress goes, and how.
struct ProgressSink {
    std::ostream* out = nullptr;  ///< nullptr: no progress at all
    /// true: one line rewritten with '\r' (done/total, failures, rate, ETA), ~10 times a second;
    /// false: a plain line every ~10 s or every 10 % of the items, for logs.
    bool terminal = false;
    std::string noun = "items";  ///< what the lines count: "scans"
};

/// std::cerr, drawn as a bar when standard error is a terminal (isatty(2)).
ProgressSink stderr_progress(std::string noun);

struct BatchOptions {
    int threads = 0;      ///< worker threads; 0: all cores
    bool resume = false;  ///< keep the results file's lines and skip their items
    ProgressSink progress = {};  ///< none by default
};

/// What run_batch did; done + failed + skipped = the number of items.
struct BatchCounts {
    std::size_t done = 0;     ///< items whose work returned a line
    std::size_t failed = 0;   ///< items with an "error" line (thrown, or returned)
    std::size_t skipped = 0;  ///< items already in the results file (resume)
};

/// Turns one item into its results line: a JSON object (run_batch sets its "item" key). A line
/// with an "error" key counts as failed, like one from a throw. Called concurrently from several
/// threads on different items.
using WorkFunction = std::function<nlohmann::json(const BatchItem&)>;

/// Runs `work` on each item, in parallel over items (oneTBB, `options.threads` workers, one item
/// per task), appending each item's line to `results` as it finishes: the lines' order varies
/// from run to run, their contents do not (sort by "item" to compare). A std::exception from one
/// item becomes the line {"item": key, "error": what()} and the run goes on; so does a work
/// result that is not an object. Memory stays flat: nothing is kept per item but the counters
/// (and, for resume, the set of done keys). Throws IoError when `results` cannot be opened or
/// written, std::invalid_argument for threads < 0.
BatchCounts run_batch(std::span<const BatchItem> items, const WorkFunction& work,
                      const std::filesystem::path& results, const BatchOptions& options);

}  // namespace vpod::cli
