#include "vpod/batch.hpp"

#include "vpod/io/error.hpp"
#include "vpod/io/input_file.hpp"
#include "vpod/io/json_text.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iostream>
#include <new>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace vpod::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string lower(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return text;
}

bool ends_with_any(const std::string& name, const std::vector<std::string>& suffixes) {
    return std::any_of(suffixes.begin(), suffixes.end(),
                       [&](const std::string& suffix) { return name.ends_with(lower(suffix)); });
}

std::string_view trim(std::string_view text) {
    const auto first = text.find_first_not_of(" \t\r");
    if (first == std::string_view::npos) return {};
    return text.substr(first, text.find_last_not_of(" \t\r") - first + 1);
}

std::string errno_text() { return std::strerror(errno); }

/// Keeps a quoted line short enough for an error message.
std::string excerpt(const std::string& line) {
    constexpr std::size_t kMax = 80;
    return line.size() <= kMax ? line : line.substr(0, kMax) + "...";
}

/// Cuts a torn last line (no newline) off a results file, so appended lines start on a line of
/// their own. Reads backwards from the end in blocks until it finds a newline.
void drop_torn_tail(int fd, const fs::path& path) {
    struct stat info {};
    if (::fstat(fd, &info) != 0) throw IoError(path, errno_text());
    off_t end = info.st_size;
    char block[4096];
    while (end > 0) {
        const off_t begin = std::max<off_t>(0, end - static_cast<off_t>(sizeof block));
        const auto want = static_cast<std::size_t>(end - begin);
        if (::pread(fd, block, want, begin) != static_cast<ssize_t>(want)) throw IoError(path, "cannot read: " + errno_text());
        for (std::size_t i = want; i-- > 0;)
            if (block[i] == '\n') {
                const off_t keep = begin + static_cast<off_t>(i) + 1;
                if (keep != info.st_size && ::ftruncate(fd, keep) != 0) throw IoError(path, errno_text());
                return;
            }
        end = begin;
    }
    if (info.st_size != 0 && ::ftruncate(fd, 0) != 0) throw IoError(path, errno_text());
}

std::string duration_text(double seconds) {
    const auto s = static_cast<long long>(seconds + 0.5);
    std::ostringstream out;
    if (s >= 3600)
        out << s / 3600 << 'h' << (s % 3600) / 60 << 'm';
    else if (s >= 60)
        out << s / 60 << 'm' << s % 60 << 's';
    else
        out << s << 's';
    return out.str();
}

/// The progress of one run_batch call, reported from the worker threads under one mutex.
class Progress {
public:
    Progress(const ProgressSink& sink, std::size_t total) : sink_(sink), total_(total) {}

    void start(std::size_t skipped, int threads) {
        if (!sink_.out || sink_.terminal) return;
        *sink_.out << total_ << ' ' << sink_.noun << " to run";
        if (skipped) *sink_.out << " (" << skipped << " already done)";
        *sink_.out << ", threads: " << threads << std::endl;
    }

    void advance(bool item_failed) {
        if (!sink_.out) return;
        const std::lock_guard lock(mutex_);
        ++processed_;
        failed_ += item_failed ? 1 : 0;
        const Clock::time_point now = Clock::now();
        if (sink_.terminal) {
            // Redrawing for every item would flood a terminal with thousands of fast items.
            if (now - last_report_ < std::chrono::milliseconds(100) && processed_ != total_) return;
            *sink_.out << '\r' << bar() << status(now) << "   " << std::flush;
        } else {
            // A line per 10 % keeps short runs readable; the 10 s rule keeps long ones alive in a log.
            const std::size_t step = processed_ * 10 / total_;
            if (step == last_step_ && now - last_report_ < std::chrono::seconds(10)) return;
            last_step_ = step;
            *sink_.out << status(now) << std::endl;
        }
        last_report_ = now;
    }

    void finish() {
        if (sink_.out && sink_.terminal && processed_ > 0) *sink_.out << '\n' << std::flush;
    }

private:
    std::string bar() const {
        constexpr std::size_t kWidth = 30;
        const std::size_t filled = processed_ * kWidth / total_;
        return '[' + std::string(filled, '#') + std::string(kWidth - filled, '.') + "] ";
    }

    std::string status(Clock::time_point now) const {
        const double elapsed = std::chrono::duration<double>(now - start_).count();
        std::ostringstream out;
        out << processed_ << '/' << total_ << ' ' << sink_.noun << " (" << processed_ * 100 / total_ << " %)";
        if (failed_) out << ", " << failed_ << " failed";
        if (elapsed > 0) {
            const double rate = static_cast<double>(processed_) / elapsed;
            out.precision(rate < 10 ? 2 : 0);
            out << std::fixed << ", " << rate << ' ' << sink_.noun << "/s, ETA "
                << duration_text(static_cast<double>(total_ - processed_) / rate);
        }
        return out.str();
    }

    const ProgressSink& sink_;
    const std::size_t total_;
    const Clock::time_point start_ = Clock::now();
    std::mutex mutex_;
    std::size_t processed_ = 0;
    std::size_t failed_ = 0;
    std::size_t last_step_ = 0;
    Clock::time_point last_report_ = start_;
};

}  // namespace

bool BatchItem::is_scene_file() const { return lower(path.extension().string()) == ".json"; }

std::vector<BatchItem> list_directory(const fs::path& dir, const std::vector<std::string>& suffixes,
                                      const std::vector<std::string>& excluded_suffixes) {
    std::error_code error;
    if (!fs::is_directory(dir, error)) throw IoError(dir, fs::exists(dir, error) ? "not a directory" : "no such directory");
    std::vector<BatchItem> items;
    fs::directory_iterator it(dir, error);
    for (; !error && it != fs::directory_iterator(); it.increment(error)) {
        // A broken link or a vanished file is not a scan; only a failing listing is an error.
        std::error_code ignored;
        if (!it->is_regular_file(ignored)) continue;
        const std::string name = lower(it->path().filename().string());
        if (ends_with_any(name, suffixes) && !ends_with_any(name, excluded_suffixes))
            items.push_back({it->path().filename().generic_string(), it->path()});
    }
    if (error) throw IoError(dir, "cannot list: " + error.message());
    std::sort(items.begin(), items.end(), [](const BatchItem& a, const BatchItem& b) { return a.key < b.key; });
    return items;
}

namespace {

/// Calls `visit(line, number)` for each line of `text` ('\n' ends a line, a '\r' before it is
/// dropped), numbered from 1. The last one is passed only when it is complete (ends in '\n') or
/// `keep_unterminated` says so.
template <class Visit>
void for_each_line(std::string_view text, bool keep_unterminated, Visit visit) {
    std::size_t number = 1;
    for (std::size_t start = 0; start < text.size(); ++number) {
        const std::size_t end = text.find('\n', start);
        if (end == std::string_view::npos && !keep_unterminated) return;
        std::string_view line = text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
        if (line.ends_with('\r')) line.remove_suffix(1);
        visit(line, number);
        start = end == std::string_view::npos ? text.size() : end + 1;
    }
}

/// What makes two manifest entries one scan whatever their spelling (a/../b.pcd and b.pcd, a
/// relative and an absolute path, a link): the file's device and inode, or for a file that does
/// not exist (its item will fail) its weakly canonical path.
std::string file_identity(const fs::path& path) {
    struct stat info {};
    if (::stat(path.c_str(), &info) == 0)
        return "inode " + std::to_string(info.st_dev) + ":" + std::to_string(info.st_ino);
    std::error_code error;
    const fs::path canonical = fs::weakly_canonical(path, error);
    return "path " + (error ? fs::absolute(path, error) : canonical).lexically_normal().string();
}

// PATH_MAX: a longer line is not a path (a binary file given as a manifest, say).
constexpr std::size_t kMaxManifestLine = 4096;

}  // namespace

std::vector<BatchItem> read_manifest(const fs::path& manifest) {
    const InputFile file(manifest);
    std::vector<BatchItem> items;
    std::unordered_map<std::string, std::pair<std::size_t, std::string>> seen;  // identity -> line, key
    for_each_line(file.text(), true, [&](std::string_view line, std::size_t number) {
        const std::string where = "line " + std::to_string(number);
        if (line.size() > kMaxManifestLine)
            throw IoError(manifest, where + " is longer than " + std::to_string(kMaxManifestLine) +
                                        " bytes: not a path (is this a manifest?)");
        if (line.find('\0') != std::string_view::npos)
            throw IoError(manifest, where + " holds a NUL byte, which no path can");
        const std::string_view entry = trim(line);
        if (entry.empty() || entry.front() == '#') return;
        const fs::path path(entry);
        std::string key = path.lexically_normal().generic_string();
        fs::path resolved = path.is_absolute() ? path : manifest.parent_path() / path;
        const auto [earlier, inserted] = seen.try_emplace(file_identity(resolved), number, key);
        if (!inserted)
            throw IoError(manifest, where + ": " + key + " is listed twice (line " + std::to_string(earlier->second.first) +
                                        ": " + earlier->second.second + ")");
        items.push_back({std::move(key), std::move(resolved)});
    });
    if (items.empty()) throw IoError(manifest, "lists no scans or scene files");
    return items;
}

Shard parse_shard(std::string_view text) {
    const auto invalid = [&] {
        return std::invalid_argument("shard \"" + std::string(text) +
                                     "\": expected I/N with 0 <= I < N (0-based), e.g. 0/8");
    };
    const auto slash = text.find('/');
    if (slash == std::string_view::npos) throw invalid();
    const auto number = [&](std::string_view digits) {
        std::size_t value = 0;
        const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
        if (digits.empty() || error != std::errc() || end != digits.data() + digits.size()) throw invalid();
        return value;
    };
    const Shard shard{number(text.substr(0, slash)), number(text.substr(slash + 1))};
    if (shard.index >= shard.count) throw invalid();
    return shard;
}

std::vector<BatchItem> shard_slice(std::span<const BatchItem> items, Shard shard) {
    if (shard.index >= shard.count) throw std::invalid_argument("shard_slice: index must be below count");
    std::vector<BatchItem> slice;
    for (std::size_t k = shard.index; k < items.size(); k += shard.count) slice.push_back(items[k]);
    return slice;
}

ResultsWriter::ResultsWriter(const fs::path& path, Mode mode) : path_(path) {
    const int flags = O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC | (mode == Mode::replace ? O_TRUNC : 0);
    fd_ = ::open(path.c_str(), flags, 0644);
    if (fd_ < 0) throw IoError(path, "cannot open for writing: " + errno_text());
    if (mode == Mode::append) {
        try {
            drop_torn_tail(fd_, path);
        } catch (...) {
            ::close(fd_);
            throw;
        }
    }
}

ResultsWriter::~ResultsWriter() { ::close(fd_); }

void ResultsWriter::write(const json& line) {
    // Error messages may quote file names that are not UTF-8; replace rather than throw.
    const std::string text = line.dump(-1, ' ', false, json::error_handler_t::replace) + '\n';
    const std::lock_guard lock(mutex_);
    // One write(2) in the normal case; a partial write (a signal, a full disk) continues here.
    for (std::size_t written = 0; written < text.size();) {
        const ssize_t n = ::write(fd_, text.data() + written, text.size() - written);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) throw IoError(path_, "cannot write: " + errno_text());
        written += static_cast<std::size_t>(n);
    }
}

FolderLock::FolderLock(const fs::path& dir) {
    std::error_code error;
    fs::create_directories(dir, error);
    if (error) throw IoError(dir, "cannot create the folder: " + error.message());
    const fs::path file = dir / ".vpod.lock";
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw IoError(file, "cannot open for locking: " + errno_text());
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        const int code = errno;
        char text[32] = {};
        const ssize_t got = ::pread(fd_, text, sizeof text - 1, 0);
        ::close(fd_);
        if (code != EWOULDBLOCK) throw IoError(file, std::string("cannot lock: ") + std::strerror(code));
        // The holder may not have written its pid yet (it writes it just after locking).
        std::string pid(text, static_cast<std::size_t>(std::max<ssize_t>(got, 0)));
        pid = std::string(trim(pid.substr(0, pid.find('\n'))));
        const bool number = !pid.empty() && std::all_of(pid.begin(), pid.end(), [](unsigned char c) { return std::isdigit(c); });
        throw IoError(dir, "in use by another vpod run (" + (number ? "pid " + pid : std::string("pid unknown")) +
                               "); wait for it to end, or give another output folder");
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
        const std::string problem = errno_text();
        ::close(fd_);
        throw IoError(file, "cannot write: " + problem);
    }
}

FolderLock::~FolderLock() { ::close(fd_); }

RunFolder::RunFolder(const fs::path& dir, std::vector<std::string> outputs, Existing existing)
    : lock_(dir), results_(dir / outputs.at(0)), writing_(results_) {
    std::error_code error;
    // Under the lock nobody else writes here: a temporary left by a killed run is stale.
    const fs::path temporary = dir / ("." + outputs[0] + ".new");
    fs::remove(temporary, error);
    if (error) throw IoError(temporary, "cannot remove: " + error.message());
    if (existing == Existing::overwrite) writing_ = temporary;
    if (existing != Existing::refuse) return;
    std::string found;
    for (const std::string& name : outputs)
        if (fs::exists(dir / name, error)) found += (found.empty() ? "" : ", ") + name;
    if (!found.empty())
        throw IoError(dir, "holds an earlier run's outputs (" + found +
                               "): give --resume to go on with it, or --overwrite to replace them when this run ends");
}

RunFolder::~RunFolder() {
    if (writing_ != results_) ::unlink(writing_.c_str());
}

void RunFolder::commit() {
    if (writing_ == results_) return;
    if (::rename(writing_.c_str(), results_.c_str()) != 0)
        throw IoError(results_, "cannot rename the new results onto it: " + errno_text());
    writing_ = results_;
}

void for_each_result(const fs::path& results, const std::function<void(const json&)>& visit) {
    const InputFile file(results);
    // A last line without its newline is a killed run's torn write.
    for_each_line(file.text(), false, [&](std::string_view line, std::size_t number) {
        if (trim(line).empty()) return;
        const std::string where = "line " + std::to_string(number);
        if (json_nests_deeper_than(line, kMaxJsonDepth))
            throw IoError(results, where + ": nests deeper than " + std::to_string(kMaxJsonDepth) + " arrays and objects");
        json value;
        try {
            value = json::parse(line.begin(), line.end(), nullptr, false);
        } catch (const std::bad_alloc&) {
            throw IoError(results, where + ": not enough memory to parse its " + std::to_string(line.size()) + " bytes");
        }
        if (!value.is_object()) throw IoError(results, where + ": not a JSON object");
        visit(value);
    });
}

std::unordered_set<std::string> done_items(const fs::path& results) {
    std::unordered_set<std::string> done;
    std::error_code error;
    if (!fs::exists(results, error)) return done;
    for_each_result(results, [&](const json& line) {
        const auto item = line.find("item");
        if (item == line.end() || !item->is_string())
            throw IoError(results, "a line has no \"item\" string: " +
                                       excerpt(line.dump(-1, ' ', false, json::error_handler_t::replace)));
        done.insert(item->get<std::string>());
    });
    return done;
}

ProgressSink stderr_progress(std::string noun) { return {&std::cerr, ::isatty(2) == 1, std::move(noun)}; }

BatchCounts run_batch(std::span<const BatchItem> items, const WorkFunction& work, const fs::path& results,
                      const BatchOptions& options) {
    if (options.threads < 0) throw std::invalid_argument("run_batch: threads must be 0 (all cores) or more");
    const std::unordered_set<std::string> done =
        options.resume ? done_items(results) : std::unordered_set<std::string>{};
    ResultsWriter writer(results, options.resume ? ResultsWriter::Mode::append : ResultsWriter::Mode::replace);

    BatchCounts counts;
    counts.skipped = static_cast<std::size_t>(
        std::count_if(items.begin(), items.end(), [&](const BatchItem& item) { return done.contains(item.key); }));
    tbb::task_arena arena(options.threads == 0 ? tbb::task_arena::automatic : options.threads);
    Progress progress(options.progress, items.size() - counts.skipped);
    progress.start(counts.skipped, arena.max_concurrency());

    std::atomic<std::size_t> succeeded = 0;
    std::atomic<std::size_t> failed = 0;
    const auto run_one = [&](const BatchItem& item) {
        json line;
        try {
            line = work(item);
            if (!line.is_object())
                line = {{"error", std::string("the work function returned ") + line.type_name() + ", not an object"}};
        } catch (const std::exception& e) {
            line = {{"error", e.what()}};
        }
        line["item"] = item.key;
        // Outside the try: a results file that cannot be written stops the run.
        writer.write(line);
        const bool item_failed = line.contains("error");
        (item_failed ? failed : succeeded).fetch_add(1, std::memory_order_relaxed);
        progress.advance(item_failed);
    };
    arena.execute([&] {
        // Items (scans) take milliseconds to seconds each and vary a lot, so one item per task
        // balances best and the task overhead is negligible.
        tbb::parallel_for(
            tbb::blocked_range<std::size_t>(0, items.size(), 1),
            [&](const tbb::blocked_range<std::size_t>& range) {
                for (std::size_t k = range.begin(); k != range.end(); ++k)
                    if (!done.contains(items[k].key)) run_one(items[k]);
            },
            tbb::simple_partitioner());
    });
    progress.finish();
    counts.done = succeeded;
    counts.failed = failed;
    return counts;
}

}  // namespace vpod::cli
