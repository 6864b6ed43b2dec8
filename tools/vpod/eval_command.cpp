// vpod eval --scenes DIR | --manifest FILE --db db.vpod --out OUT [--threads N] [--resume]
// [--shard I/N]; vpod eval merge OUT... --out MERGED: the paper's ROC experiment (V, Fig. 7) as a
// batch job. Each scan's line in OUT/results.jsonl holds its clusters' records (evaluation.hpp),
// from which roc.csv, summary.json, roc.svg/png and report.md are made, so merging shards needs
// no rescan.

#include "commands.hpp"
#include "detection_json.hpp"
#include "detector_options.hpp"
#include "input_options.hpp"

#include "output_paths.hpp"
#include "sensor_options.hpp"
#include "vpod/batch.hpp"
#include "vpod/eval_record.hpp"
#include "vpod/json_reader.hpp"
#include "vpod/roc_plot.hpp"

#include "vpod/engine/database_file.hpp"
#include "vpod/engine/detector.hpp"
#include "vpod/engine/evaluation.hpp"
#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/json_text.hpp"
#include "vpod/scanner/scene.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
namespace fs = std::filesystem;

/// Exit status of a run in which some scans failed: this plus their number, at most 100.
constexpr int kFailedScansBase = 10;
constexpr int kMaxFailedScansStatus = 100;

struct EvalOptions {
    std::string scenes, manifest, db, out, shard;
    bool resume = false;
    bool overwrite = false;
    bool explain = false;
    DetectorOptions detector;
    InputOptions input;
    ReadOptions read;
    SensorChoice sensor;  ///< replaces the sensor of scene files
};

/// What a run was made with: written to OUT/config.json, and each results line carries the
/// fingerprint, so that --resume and merge never mix results of different runs.
struct RunConfig {
    std::string fingerprint;
    DecisionRule rule;         ///< the detector's, which the VPOD methods replay
    nlohmann::json document;  ///< config.json
};

constexpr const char* kConfigFile = "config.json";

struct MergeOptions {
    std::vector<std::string> shards;
    std::string out;
};

/// Heading symmetry of a builtin type (TruthObject::symmetry): round ones have no front, a
/// rectangular table has two; meshes and everything else one.
int symmetry_of(const std::string& type) {
    if (type == "round_table" || type == "stool") return 0;
    if (type == "four_leg_table") return 2;
    return 1;
}

/// TruthObject::type of a mesh: its file's name without the extension ("meshes/chair_02.obj": "chair_02").
std::string mesh_type(const std::string& mesh_path) { return fs::path(mesh_path).stem().string(); }

constexpr float kRadPerDeg = static_cast<float>(std::numbers::pi / 180);

/// A scan with its label field and its ground truth.
struct TruthScan {
    PointCloud cloud;
    std::vector<TruthObject> objects;
};

json read_json_file(const fs::path& path) { return vpod::read_json_file<json>(path); }

/// A scene file is scanned in memory by the synthetic scanner (deterministic: the scene's seed),
/// with the sensor the command line chose.
TruthScan scan_scene_file(const fs::path& path, const SensorChoice& sensor) {
    const scanner::LoadedScene loaded =
        scanner::load_scene(path, [&](const scanner::SensorModel& scene) { return chosen_sensor(sensor, scene); });
    TruthScan scan{scanner::scan(scanner::ScanWorld(loaded.world, loaded.scene.floor), loaded.scene.sensor).cloud, {}};
    for (std::size_t i = 0; i < loaded.scene.objects.size(); ++i) {
        const scanner::SceneObject& object = loaded.scene.objects[i];
        const auto* builtin = std::get_if<scanner::BuiltinSource>(&object.source);
        scan.objects.push_back({static_cast<std::uint32_t>(i + 1), std::string(scanner::class_name(object.object_class)),
                                {object.position, object.yaw_deg * kRadPerDeg}, builtin ? symmetry_of(builtin->type) : 1,
                                builtin ? builtin->type : mesh_type(std::get<scanner::MeshSource>(object.source).path)});
    }
    return scan;
}

}  // namespace

std::vector<TruthObject> read_truth_objects(const fs::path& truth_path) {
    return read_truth_objects(read_json_file(truth_path), truth_path);
}

std::vector<TruthObject> read_truth_objects(const json& truth, const fs::path& truth_path) {
    std::vector<TruthObject> objects;
    try {
        const Reader root;
        const Reader list = root.at("objects");
        const json& items = list.array(root.get(truth, "objects"));
        for (std::size_t i = 0; i < items.size(); ++i) {
            const Reader r = list.at(i);
            const json& object = items[i];
            const Reader position = r.at("position");
            const json& p = position.array(r.get(object, "position"));
            const std::string type = r.at("type").value<std::string>(r.get(object, "type"));
            objects.push_back({r.at("id").value<std::uint32_t>(r.get(object, "id")),
                               r.at("class").value<std::string>(r.get(object, "class")),
                               {{position.at(0).single(position.get(p, 0)), position.at(1).single(position.get(p, 1)),
                                 position.at(2).single(position.get(p, 2))},
                                r.at("yaw_deg").single(r.get(object, "yaw_deg")) * kRadPerDeg},
                               symmetry_of(type),
                               type == "mesh" ? mesh_type(r.at("mesh").value<std::string>(r.get(object, "mesh"))) : type});
        }
    } catch (const std::invalid_argument& error) {
        throw IoError(truth_path, std::string("not a vpod ground truth: ") + error.what());
    }
    return objects;
}

void move_truth_to_world(std::vector<TruthObject>& objects, const Eigen::Isometry3f& input_to_world) {
    for (TruthObject& object : objects)
        object.pose = floor_pose(input_to_world * Eigen::Translation3f(object.pose.position) *
                                 Eigen::AngleAxisf(object.pose.yaw_rad, Eigen::Vector3f::UnitZ()));
}

namespace {

/// A PCD or PLY with a label field, and the .gt.json `vpod scan` wrote beside it.
TruthScan read_scan_file(const fs::path& path, const ReadOptions& read) {
    TruthScan scan{read_cloud(path, read), {}};
    if (!scan.cloud.has_label()) throw IoError(path, "no label field (`vpod scan` writes one)");
    scan.objects = read_truth_objects(ground_truth_path(path));
    return scan;
}

// ---- the configuration of a run ----

RunConfig run_config(const DetectorConfig& config, const fs::path& database, std::uint64_t database_id) {
    RunConfig run;
    run.fingerprint = evaluation_fingerprint(config, database_id);
    run.rule = config.decision;
    char id[17];
    std::snprintf(id, sizeof id, "%016llx", static_cast<unsigned long long>(database_id));
    run.document = {{"fingerprint", run.fingerprint},
                    {"database", database.string()},
                    {"database_id", id},
                    {"configuration", detector_config_json(config)}};
    return run;
}

/// The run configuration a folder's config.json holds. Throws IoError naming the file.
RunConfig read_run_config(const fs::path& folder) {
    const fs::path file = folder / kConfigFile;
    std::error_code error;
    if (!fs::exists(file, error))
        throw IoError(file, "missing: the folder holds no vpod eval run of this version (run the evaluation again)");
    const json document = read_json_file(file);
    RunConfig run;
    try {
        run.fingerprint = document.at("fingerprint").get<std::string>();
        const json& decision = document.at("configuration").at("decision");
        run.rule.min_evidence = Reader{"/configuration/decision/min_evidence"}.value<std::uint32_t>(decision.at("min_evidence"));
        run.rule.min_score = decision.at("min_score").get<double>();
        run.rule.use_two_way_score = decision.at("use_two_way_score").get<bool>();
        run.rule.min_two_way_score = decision.at("min_two_way_score").get<double>();
        validate_decision_rule(run.rule);
    } catch (const std::exception& e) {
        throw IoError(file, std::string("not a vpod eval configuration: ") + e.what());
    }
    run.document = document;
    return run;
}

/// A results line made by another configuration or database would mix two experiments. An
/// error line holds no results (a scan that could not be read), so it may come from any run.
void check_fingerprint(const fs::path& file, const json& line, const RunConfig& run) {
    if (line.contains("error")) return;
    const auto config = line.find("config");
    if (config == line.end() || !config->is_string() || config->get<std::string>() != run.fingerprint)
        throw IoError(file, "item '" + line.value("item", std::string()) + "' was made with configuration " +
                                (config != line.end() ? config->dump() : std::string("(none)")) + ", not this run's \"" +
                                run.fingerprint +
                                "\" (another database, other detector options or another --sensor: use another --out)");
}

// ---- the report ----

struct Outcome {
    EvaluationSummary summary;
    std::vector<std::string> failed;  ///< "item: error", sorted
};

/// Streams the results files into one summary. An item in two files (overlapping shards) is an
/// error: its scan would count twice.
Outcome read_results(const std::vector<fs::path>& files, const RunConfig& run) {
    RocAccumulator accumulator(run.rule);
    Outcome outcome;
    std::set<std::string> seen;
    for (const fs::path& file : files)
        for_each_result(file, [&](const json& line) {
            const std::string item = line.value("item", std::string());
            check_fingerprint(file, line, run);
            if (!seen.insert(item).second) throw IoError(file, "item '" + item + "' is in an earlier results file too");
            if (line.contains("error")) {
                outcome.failed.push_back(item + ": " + line["error"].get<std::string>());
                return;
            }
            try {
                accumulator.add(scan_record_from_json(line));
            } catch (const std::invalid_argument& error) {
                throw IoError(file, "item '" + item + "': not an evaluation record: " + error.what());
            }
        });
    std::sort(outcome.failed.begin(), outcome.failed.end());
    outcome.summary = accumulator.summary();
    return outcome;
}

std::string format(const char* pattern, double a, double b = 0, double c = 0, double d = 0) {
    char text[256];
    std::snprintf(text, sizeof text, pattern, a, b, c, d);
    return text;
}

std::string roc_csv(const EvaluationSummary& summary) {
    std::string csv = "method,threshold,true_positives,false_positives,positives,negatives,tpr,fpr\n";
    for (std::size_t m = 0; m < kMethods; ++m)
        for (const vpod::RocPoint& p : summary.methods[m].roc) {
            char line[256];
            std::snprintf(line, sizeof line, "%s,%.9g,%zu,%zu,%zu,%zu,%.6f,%.6f\n",
                          std::string(method_name(static_cast<Method>(m))).c_str(), static_cast<double>(p.threshold),
                          p.true_positives, p.false_positives, summary.furniture_clusters, summary.other_clusters, p.tpr,
                          p.fpr);
            csv += line;
        }
    return csv;
}

/// A rate, or null when its denominator is 0 (nothing to measure, not a rate of 0).
ordered_json rate_json(std::size_t count, std::size_t total) {
    return total == 0 ? ordered_json(nullptr) : ordered_json(static_cast<double>(count) / static_cast<double>(total));
}

ordered_json object_counts_json(const ObjectCounts& counts) {
    return {{"recall", rate_json(counts.found, counts.seen)},
            {"found", counts.found},
            {"seen", counts.seen},
            {"total", counts.total}};
}

ordered_json detection_counts_json(const DetectionCounts& counts, std::size_t scans) {
    return {{"false_furniture_per_scan", rate_json(counts.false_furniture(), scans)},
            {"false_furniture", counts.false_furniture()},
            {"detections", counts.detections},
            {"false_furniture_kinds",
             {{"duplicate", counts.duplicates},
              {"not_furniture", counts.not_furniture},
              {"wrong_class", counts.wrong_class},
              {"wrong_pose", counts.wrong_pose}}}};
}

/// What holds most of a false detection's cluster, by ObjectLevel::false_furniture_on's key.
std::string truth_type_name(const std::string& type) { return type.empty() ? "(no object)" : type; }

/// A chair's or table's TruthObject::type, as the report and summary name it.
std::string object_type_name(const std::string& type) { return type.empty() ? "(unknown)" : type; }

/// The counts of `key` in one of ObjectLevel's maps; zeros when it has none.
template <class Key, class Counts>
const Counts& counts_of(const std::map<Key, Counts>& counts, const Key& key) {
    static const Counts none{};
    const auto found = counts.find(key);
    return found == counts.end() ? none : found->second;
}

ordered_json object_level_json(const ObjectLevel& level) {
    ordered_json result = object_counts_json(level.objects);
    result.update(detection_counts_json(level.detections, level.scans));
    result["scans"] = level.scans;
    ordered_json by_class = ordered_json::object();
    for (const std::string object_class : {"chair", "table"}) {
        ordered_json entry = object_counts_json(counts_of(level.objects_by_class, object_class));
        entry.update(detection_counts_json(counts_of(level.detections_by_class, object_class), level.scans));
        by_class[object_class] = std::move(entry);
    }
    result["by_class"] = std::move(by_class);
    ordered_json by_type = ordered_json::array();
    for (const auto& [key, counts] : level.objects_by_type) {
        ordered_json entry = {{"class", key.first}, {"type", key.second}};
        entry.update(object_counts_json(counts));
        by_type.push_back(std::move(entry));
    }
    result["by_type"] = std::move(by_type);
    ordered_json on = ordered_json::object();
    for (const auto& [type, count] : level.false_furniture_on) on[truth_type_name(type)] = count;
    result["false_furniture_on"] = std::move(on);
    return result;
}

ordered_json recall_counts_json(const RecallCounts& counts) {
    ordered_json at = ordered_json::object();
    for (std::size_t i = 0; i < kRecallDepths.size(); ++i)
        at[std::to_string(kRecallDepths[i])] = rate_json(counts.within[i], counts.clusters);
    return {{"clusters", counts.clusters}, {"no_descriptor", counts.no_descriptor}, {"at", std::move(at)}};
}

ordered_json candidate_recall_json(const CandidateRecall& recall) {
    ordered_json result = {{"depth", kRankDepth}};
    result.update(recall_counts_json(recall.overall));
    ordered_json by_type = ordered_json::object();
    for (const auto& [type, counts] : recall.by_type) by_type[object_type_name(type)] = recall_counts_json(counts);
    result["by_type"] = std::move(by_type);
    return result;
}

/// Object level first (what a user of the detector sees), then candidate recall and the paper's cluster ROC.
ordered_json summary_json(const Outcome& outcome, const RunConfig& run) {
    const EvaluationSummary& s = outcome.summary;
    ordered_json objects = ordered_json::object();
    for (const Method m : kObjectLevelMethods)
        objects[std::string(method_name(m))] = object_level_json(s.objects[static_cast<std::size_t>(m)]);
    ordered_json methods = ordered_json::object();
    for (std::size_t m = 0; m < kMethods; ++m) {
        const MethodSummary& x = s.methods[m];
        methods[std::string(method_name(static_cast<Method>(m)))] = {{"best_tpr", x.best_tpr},
                                                                      {"fpr_at_best_tpr", x.fpr_at_best_tpr},
                                                                      {"threshold_at_best_tpr", x.threshold_at_best_tpr},
                                                                      {"tpr_at_fpr_5", x.tpr_at_fpr_5},
                                                                      {"auc", x.auc}};
    }
    return {{"objects", std::move(objects)},
            {"candidate_recall", candidate_recall_json(s.candidate_recall)},
            {"scans", s.scans},
            {"failed_scans", outcome.failed.size()},
            {"furniture_objects",
             {{"total", s.furniture_total},
              {"seen", s.furniture_seen},
              {"with_own_cluster", s.furniture_with_own_cluster},
              {"with_own_segmented_cluster", s.furniture_with_own_segmented_cluster}}},
            {"methods", std::move(methods)},
            {"max_possible_tpr", s.max_possible_tpr},
            {"max_possible_tpr_segmented", s.max_possible_tpr_segmented},
            {"clusters", {{"furniture", s.furniture_clusters}, {"other", s.other_clusters}}},
            {"fingerprint", run.fingerprint},
            {"configuration", ordered_json(run.document.at("configuration"))}};
}

void write_figure(const EvaluationSummary& s, const fs::path& out) {
    const auto curve = [&](Method m, const char* label, std::uint32_t rgb, Dash dash) {
        RocCurve c{label, {rgb, dash, 2.0}, {{0, 0}}};
        for (const vpod::RocPoint& p : s.methods[static_cast<std::size_t>(m)].roc) c.points.push_back({p.fpr, p.tpr});
        return c;
    };
    const std::optional<double> line = s.furniture_seen ? std::optional<double>(s.max_possible_tpr) : std::nullopt;
    const std::vector<RocPanel> panels{
        {"(a) VFH: full models, with and without prefilter",
         {curve(Method::vfh_full, "VFH full models", 0x1f77b4, Dash::solid),
          curve(Method::vfh_full_prefilter, "VFH full + prefilter", 0xff7f0e, Dash::dash_dot)},
         line, "best possible"},
        {"(b) VFH: partial models vs full (both prefiltered)",
         {curve(Method::vfh_full_prefilter, "VFH full + prefilter", 0xff7f0e, Dash::dash_dot),
          curve(Method::vfh_partial, "VFH full + partial", 0x2ca02c, Dash::solid)},
         line, "best possible"},
        {"(c) VPOD vs VFH full models",
         {curve(Method::vfh_full, "VFH full models", 0x1f77b4, Dash::solid),
          curve(Method::vpod, "VPOD one-way", 0xd62728, Dash::solid),
          curve(Method::vpod_two_way, "VPOD two-way", 0x9467bd, Dash::dotted)},
         line, "best possible"}};
    write_roc_figure(panels, out / "roc.svg", out / "roc.png");
}

std::string percent(double rate) { return format("%.1f %%", 100 * rate); }

std::string count_of(std::size_t count, std::size_t total) { return std::to_string(count) + " / " + std::to_string(total); }

/// "0.13": a count per scan; "-" for no scan.
std::string per_scan(std::size_t count, std::size_t scans) {
    return scans == 0 ? "-" : format("%.2f", static_cast<double>(count) / static_cast<double>(scans));
}

/// "3 / 12 (25.0 %)", or "0 / 0" when none was seen.
std::string found_text(const ObjectCounts& counts) {
    return count_of(counts.found, counts.seen) + (counts.seen ? " (" + percent(counts.recall()) + ")" : "");
}

/// The report's first section: object recall and false furniture per scan, per class and type.
void report_objects(std::ostringstream& r, const EvaluationSummary& s) {
    const ObjectLevel& headline = s.objects[static_cast<std::size_t>(Method::vpod_two_way)];
    r << "## Objects found\n\n";
    if (headline.scans == 0) {
        r << "Object recall: not available (the database's full models carry no object pose: rebuild it with this "
             "version).\n\n";
        return;
    }
    r << "**Object recall " << percent(headline.objects.recall()) << "** (" << headline.objects.found << " of "
      << headline.objects.seen << " chairs and tables seen), **" << per_scan(headline.detections.false_furniture(), headline.scans)
      << " false furniture per scan** (" << headline.detections.false_furniture() << " in " << headline.scans
      << " scans): vpod_two_way, the detector's default, at its operating point.\n\n"
      << "A chair or table is found when a detection of its class puts it within "
      << format("%.0f", 100 * kFoundPositionM) << " cm (3-D) and " << format("%.0f", kFoundYawDeg)
      << " deg of yaw (modulo its symmetry), each by one detection. Seen: with points in some cluster ("
      << s.furniture_seen << " of the " << s.furniture_total << " in the ground truth). False furniture: every "
      << "other detection of a chair or table, a second one of a found object (duplicate), or one that matches no "
         "object: on a cluster that is not furniture, of the other class, or of its class with the pose off (a "
         "true positive of the cluster ROC below, which judges the class alone).\n\n";
    if (headline.scans < s.scans)
        r << "Scored on " << headline.scans << " of the " << s.scans << " scans: the others' candidates carry no object "
          << "pose.\n\n";

    r << "| method | recall | found / seen | false furniture per scan | false furniture | duplicate | not furniture | "
         "wrong class | wrong pose |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const Method m : kObjectLevelMethods) {
        const ObjectLevel& level = s.objects[static_cast<std::size_t>(m)];
        const DetectionCounts& d = level.detections;
        r << "| " << method_name(m) << " | " << percent(level.objects.recall()) << " | "
          << count_of(level.objects.found, level.objects.seen) << " | " << per_scan(d.false_furniture(), level.scans)
          << " | " << d.false_furniture() << " | " << d.duplicates << " | " << d.not_furniture << " | " << d.wrong_class
          << " | " << d.wrong_pose << " |\n";
    }

    r << "\n| class | seen / total";
    for (const Method m : kObjectLevelMethods) r << " | " << method_name(m) << " found";
    for (const Method m : kObjectLevelMethods) r << " | " << method_name(m) << " false per scan";
    r << " |\n|---|---|---|---|---|---|\n";
    for (const std::string object_class : {"chair", "table"}) {
        const ObjectCounts& counts = counts_of(headline.objects_by_class, object_class);
        r << "| " << object_class << " | " << count_of(counts.seen, counts.total);
        for (const Method m : kObjectLevelMethods)
            r << " | " << found_text(counts_of(s.objects[static_cast<std::size_t>(m)].objects_by_class, object_class));
        for (const Method m : kObjectLevelMethods) {
            const ObjectLevel& level = s.objects[static_cast<std::size_t>(m)];
            r << " | " << per_scan(counts_of(level.detections_by_class, object_class).false_furniture(), level.scans);
        }
        r << " |\n";
    }

    r << "\n| class | type | seen / total";
    for (const Method m : kObjectLevelMethods) r << " | " << method_name(m) << " found";
    r << " |\n|---|---|---|---|---|\n";
    for (const auto& [key, counts] : headline.objects_by_type) {
        r << "| " << key.first << " | " << object_type_name(key.second) << " | "
          << count_of(counts.seen, counts.total);
        for (const Method m : kObjectLevelMethods)
            r << " | " << found_text(counts_of(s.objects[static_cast<std::size_t>(m)].objects_by_type, key));
        r << " |\n";
    }

    std::set<std::string> under_false;
    for (const Method m : kObjectLevelMethods)
        for (const auto& [type, count] : s.objects[static_cast<std::size_t>(m)].false_furniture_on) under_false.insert(type);
    if (!under_false.empty()) {
        r << "\nFalse furniture by what holds most of its cluster:\n\n| object type";
        for (const Method m : kObjectLevelMethods) r << " | " << method_name(m);
        r << " |\n|---|---|---|\n";
        for (const std::string& type : under_false) {
            r << "| " << truth_type_name(type);
            for (const Method m : kObjectLevelMethods)
                r << " | " << counts_of(s.objects[static_cast<std::size_t>(m)].false_furniture_on, type);
            r << " |\n";
        }
    }
    r << "\n";
}

/// "41.0 %" of candidate recall at kRecallDepths[depth]; "-" for no cluster.
std::string recall_text(const RecallCounts& counts, std::size_t depth) {
    return counts.clusters == 0 ? "-" : percent(counts.recall(depth));
}

/// Retrieval on its own: verification can only accept a class that retrieval proposes.
void report_candidate_recall(std::ostringstream& r, const CandidateRecall& recall) {
    r << "## Candidate recall\n\n"
      << "Of the " << recall.overall.clusters << " furniture clusters the prefilter kept, the share with an entry of "
      << "their class among the first k candidates of the detector's retrieval (its pool, no distance limit); a "
      << "cluster without a VFH (" << recall.overall.no_descriptor << " here) is a miss.\n\n"
      << "| k | all (" << recall.overall.clusters << ")";
    for (const auto& [type, counts] : recall.by_type)
        r << " | " << object_type_name(type) << " (" << counts.clusters << ")";
    r << " |\n|---|---|";
    for (std::size_t t = 0; t < recall.by_type.size(); ++t) r << "---|";
    r << "\n";
    for (std::size_t i = 0; i < kRecallDepths.size(); ++i) {
        r << "| " << kRecallDepths[i] << " | " << recall_text(recall.overall, i);
        for (const auto& [type, counts] : recall.by_type) r << " | " << recall_text(counts, i);
        r << " |\n";
    }
    r << "\n";
}

std::string report_md(const Outcome& outcome, const RunConfig& run) {
    const EvaluationSummary& s = outcome.summary;
    const auto& m = s.methods;
    const MethodSummary& full = m[static_cast<std::size_t>(Method::vfh_full)];
    const MethodSummary& partial = m[static_cast<std::size_t>(Method::vfh_partial)];
    const MethodSummary& vpod1 = m[static_cast<std::size_t>(Method::vpod)];
    const MethodSummary& vpod2 = m[static_cast<std::size_t>(Method::vpod_two_way)];
    const double best = s.max_possible_tpr;
    std::ostringstream r;
    r << "# VPOD evaluation\n\n" << s.scans << " scans (" << outcome.failed.size() << " failed).\n\n";
    report_objects(r, s);
    report_candidate_recall(r, s.candidate_recall);
    r << "## Clusters: the paper's ROC (V, Fig. 7)\n\n"
      << s.furniture_clusters << " furniture and " << s.other_clusters << " other clusters; " << s.furniture_seen
      << " chairs and tables seen, " << s.furniture_with_own_cluster
      << " with a cluster of their own: the best possible TPR (dashed line) is " << percent(s.max_possible_tpr)
      << " (the plain clustering's, before the detector merges and splits clusters: "
      << percent(s.max_possible_tpr_segmented) << ").\n\n"
      << "![ROC](roc.svg)\n\n"
      << "| method | best TPR | FPR at best TPR | TPR at 5 % FPR | AUC |\n|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < kMethods; ++i)
        r << "| " << method_name(static_cast<Method>(i)) << " | " << percent(m[i].best_tpr) << " | "
          << percent(m[i].fpr_at_best_tpr) << " | " << percent(m[i].tpr_at_fpr_5) << " | " << format("%.3f", m[i].auc)
          << " |\n";

    const MethodSummary& prefiltered = m[static_cast<std::size_t>(Method::vfh_full_prefilter)];
    r << "\n## Ours beside the paper's (V-A, Fig. 7)\n\n| claim | paper | ours |\n|---|---|---|\n"
      << "| VPOD: best TPR, and the FPR there | every classifiable cluster (the dashed line) at 1.3 % | "
      << percent(vpod1.best_tpr) << " at " << percent(vpod1.fpr_at_best_tpr) << " (two-way: " << percent(vpod2.best_tpr)
      << " at " << percent(vpod2.fpr_at_best_tpr) << "); dashed line " << percent(best) << " |\n"
      << "| VFH full models, TPR at 5 % FPR | about 70 % | " << percent(full.tpr_at_fpr_5) << " |\n"
      << "| VFH full models short of the best TPR even above 40 % FPR | yes | best " << percent(full.best_tpr)
      << " at " << percent(full.fpr_at_best_tpr) << " |\n"
      << "| VFH partial models: best TPR, FPR there below full-model VFH's by | every cluster, 23 points | "
      << percent(partial.best_tpr) << ", " << format("%+.1f", 100 * (full.fpr_at_best_tpr - partial.fpr_at_best_tpr))
      << " points (" << format("%+.1f", 100 * (prefiltered.fpr_at_best_tpr - partial.fpr_at_best_tpr))
      << " against prefiltered full models) |\n";

    r << "\n## Where ours differ, and why\n\n";
    if (vpod1.best_tpr + 0.05 < best || vpod2.best_tpr + 0.05 < best)
        r << "- **VPOD stays far below the dashed line.** A candidate is verified only when the mapped full model "
             "explains the scan (the one-way and two-way scores and the evidence count): furniture of a type or "
             "proportions the database does not hold rarely is, so VPOD keeps its low FPR and loses recall. "
             "(data/office30's chairs and tables take random parameters of the builtin types: the library database "
             "holds each type once, at its default proportions, and the reference database, data/reference, none "
             "of them; the paper's scenes held its modelled chair and table among other types.)\n";
    if (vpod1.fpr_at_best_tpr == 0 && vpod1.best_tpr > 0)
        r << "- VPOD's curves run up the TPR axis of panel (c): no non-furniture cluster is verified at any "
             "threshold.\n";
    if (full.best_tpr + 0.05 < best)
        r << "- **Plain VFH never reaches the dashed line either**, at any threshold: for the other furniture "
             "clusters the nearest entry is of the other class (a chair nearest a table model, or a table nearest a "
             "chair model) or the cluster is too sparse for a VFH. Partial models cannot help there, so "
             "they do not classify every cluster as the paper's did.\n";
    if (full.tpr_at_fpr_5 + 0.1 < 0.70)
        r << "- **Full-model VFH is weaker than the paper's at 5 % FPR.** Where the furniture is not of a modelled "
             "type (all of data/office30's, against the default database), the distances of true furniture overlap "
             "those of clutter (boxes, shelves, bins, boards) far more than a chair's distance to scans of itself "
             "would.\n";
    if (best < 1)
        r << "- **The dashed line is below 100 %**: " << s.furniture_seen - s.furniture_with_own_cluster
          << " chairs and tables have no cluster of their own (merged with a neighbour, a chair pushed under a "
             "table, or with a wall). TPR counts clusters and the dashed line objects, so a table split into top "
             "and legs counts twice in the TPR and once in the line.\n";
    r << "- Every method is scored on the same clusters: all the segmentation found, the prefilter's drops "
         "included (unclassified for the prefiltered methods).\n";
    if (!outcome.failed.empty()) {
        r << "\n## Failed scans\n\n";
        for (const std::string& failure : outcome.failed) r << "- " << failure << "\n";
    }
    r << "\n## Configuration\n\nFingerprint `" << run.fingerprint << "` (database and detector options; "
      << "`--resume` and `vpod eval merge` accept only results with it).\n\n```json\n"
      << run.document.at("configuration").dump(2) << "\n```\n";
    return r.str();
}

/// Writes every output of OUT from the results files; returns the number of failed scans.
std::size_t write_outputs(const std::vector<fs::path>& results, const fs::path& out, const RunConfig& run) {
    const Outcome outcome = read_results(results, run);
    write_file_atomically(out / kConfigFile, run.document.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
    write_file_atomically(out / "roc.csv", roc_csv(outcome.summary));
    write_file_atomically(out / "summary.json", summary_json(outcome, run).dump(2) + "\n");
    write_figure(outcome.summary, out);
    write_file_atomically(out / "report.md", report_md(outcome, run));
    const EvaluationSummary& s = outcome.summary;
    for (const Method m : kObjectLevelMethods) {
        const ObjectLevel& level = s.objects[static_cast<std::size_t>(m)];
        if (level.scans == 0) continue;
        std::printf("%-12s object recall %.3f (%zu of %zu chairs and tables seen), %s false furniture per scan\n",
                    std::string(method_name(m)).c_str(), level.objects.recall(), level.objects.found, level.objects.seen,
                    per_scan(level.detections.false_furniture(), level.scans).c_str());
    }
    std::string depths, rates;
    for (std::size_t i = 0; i < kRecallDepths.size(); ++i) {
        depths += (i ? "/" : "") + std::to_string(kRecallDepths[i]);
        rates += (i ? " / " : "") + recall_text(s.candidate_recall.overall, i);
    }
    std::printf("candidate recall@%s: %s of %zu furniture clusters (%zu without a VFH)\n", depths.c_str(),
                rates.c_str(), s.candidate_recall.overall.clusters, s.candidate_recall.overall.no_descriptor);
    std::printf("%zu scans (%zu failed), %zu furniture / %zu other clusters, best possible TPR %.3f\n", s.scans,
                outcome.failed.size(), s.furniture_clusters, s.other_clusters, s.max_possible_tpr);
    for (std::size_t m = 0; m < kMethods; ++m)
        std::printf("  %-19s best TPR %.3f at FPR %.3f, TPR at 5%% FPR %.3f, AUC %.3f\n",
                    std::string(method_name(static_cast<Method>(m))).c_str(), s.methods[m].best_tpr,
                    s.methods[m].fpr_at_best_tpr, s.methods[m].tpr_at_fpr_5, s.methods[m].auc);
    std::printf("wrote %s/{config.json,roc.csv,summary.json,roc.svg,roc.png,report.md}\n", out.string().c_str());
    for (const std::string& failure : outcome.failed) std::fprintf(stderr, "vpod: failed: %s\n", failure.c_str());
    return outcome.failed.size();
}

/// Ends the command with kFailedScansBase + the number of failed scans (capped), once everything
/// is written: main() returns a CLI::RuntimeError's code as the exit status.
void exit_for_failures(std::size_t failed) {
    if (failed == 0) return;
    throw CLI::RuntimeError(kFailedScansBase + static_cast<int>(std::min<std::size_t>(failed, kMaxFailedScansStatus)));
}

void run_eval(const EvalOptions& options) {
    if (options.scenes.empty() == options.manifest.empty())
        throw CLI::ValidationError("eval", "give exactly one of --scenes DIR and --manifest FILE");
    scan_frame_config(options.input, Eigen::Vector3d::Zero());  // bad input options fail the run, not each scan
    std::vector<BatchItem> items;
    if (!options.manifest.empty()) {
        items = read_manifest(options.manifest);
    } else {
        // Scans when the folder has any (a .pcd/.ply beside its .gt.json), else scene files.
        items = list_directory(options.scenes, {".pcd", ".ply"});
        if (items.empty()) items = list_directory(options.scenes, {".json"}, {".gt.json"});
        if (items.empty()) throw IoError(options.scenes, "no scans (.pcd, .ply) or scene files (.json) here");
    }
    Shard shard;
    try {
        if (!options.shard.empty()) shard = parse_shard(options.shard);
    } catch (const std::invalid_argument& error) {
        throw CLI::ValidationError("--shard", error.what());
    }
    items = shard_slice(items, shard);
    if (options.sensor.chosen())
        for (const BatchItem& item : items)
            if (!item.is_scene_file())
                throw CLI::ValidationError("--sensor", "applies to scene files only, and " + item.path.string() +
                                                           " is a scan");

    std::uint64_t database_id = 0;
    ModelDatabase database = load_database(options.db, &database_id);
    if (const std::string mismatch = sensor_mismatch(options.sensor, database.acquisition_sensor); !mismatch.empty())
        std::fprintf(stderr, "vpod: warning: %s\n", mismatch.c_str());
    DetectorConfig config = detector_config(options.detector, database);
    config.report_prefiltered = true;
    const std::size_t threads = config.threads;  // the batch's workers; each detect runs in their arena
    config.threads = 0;
    RunConfig run = run_config(config, options.db, database_id);
    if (options.sensor.chosen()) {
        // Another sensor makes other scans: its results must not mix with these on --resume or
        // merge, so the sensor's hash goes into the fingerprint with the database's id.
        run.document["sensor"] = sensor_choice_json(options.sensor);
        const std::string sensor = run.document["sensor"].dump();
        run.fingerprint = evaluation_fingerprint(config, database_id ^ fnv1a_64(std::as_bytes(std::span(sensor))));
        run.document["fingerprint"] = run.fingerprint;
    }
    if (const json input = input_options_json(options.input); !input.is_null()) {
        run.fingerprint = input_fingerprint(run.fingerprint, options.input);
        run.document["fingerprint"] = run.fingerprint;
        run.document["input"] = input;
    }
    std::unique_ptr<Detector> detector;
    try {
        detector = std::make_unique<Detector>(std::move(database), config);
    } catch (const std::invalid_argument& error) {
        throw IoError(options.db, error.what());
    }
    const fs::path out = options.out;
    const std::vector<std::string> outputs = {"results.jsonl", kConfigFile, "roc.csv", "summary.json",
                                              "roc.svg",       "roc.png",   "report.md"};
    std::vector<NamedPath> inputs{{"--db", options.db}, {"--manifest", options.manifest}}, written;
    for (const BatchItem& item : items) {
        inputs.push_back({"scan", item.path});
        if (!item.is_scene_file()) inputs.push_back({"ground truth", ground_truth_path(item.path)});
    }
    for (const std::string& name : outputs) written.push_back({"--out", out / name});
    check_output_paths(inputs, written);
    RunFolder folder(out, outputs,
                     options.resume      ? RunFolder::Existing::resume
                     : options.overwrite ? RunFolder::Existing::overwrite
                                         : RunFolder::Existing::refuse);
    const fs::path results = out / "results.jsonl";
    if (options.resume) {
        std::error_code missing;
        if (fs::exists(out / kConfigFile, missing))
            if (const std::string earlier = read_run_config(out).fingerprint; earlier != run.fingerprint)
                throw IoError(out / kConfigFile, "the run in this folder was made with configuration " + earlier +
                                                     ", not this run's " + run.fingerprint +
                                                     " (another database, other detector options or another --sensor: use another --out)");
        if (fs::exists(results, missing)) for_each_result(results, [&](const json& line) { check_fingerprint(results, line, run); });
    }
    // Written first so that a killed run can be resumed and merged; an overwriting run leaves
    // the old one's until it completes (write_outputs).
    if (!options.overwrite) write_file_atomically(out / kConfigFile, run.document.dump(2, ' ', false, json::error_handler_t::replace) + "\n");

    const auto start = std::chrono::steady_clock::now();
    const WorkFunction work = [&](const BatchItem& item) {
        TruthScan scan = item.is_scene_file() ? scan_scene_file(item.path, options.sensor)
                                              : read_scan_file(item.path, options.read);
        const PreparedScan prepared = prepare_input(options.input, scan.cloud, viewpoint_pose(scan.cloud), item.path.string());
        move_truth_to_world(scan.objects, prepared.input_to_world);
        const DetectionResult result = detector->detect(prepared.points, prepared.sensor_pose);
        json line = scan_record_json(make_scan_record(*detector, result, scan.cloud.label, scan.objects));
        line["config"] = run.fingerprint;
        line["clusters_found"] = result.clusters_found;
        line["segmented_points"] = result.segmented_points;
        if (options.explain) {
            json explained = json::array();
            for (const Detection& detection : result.detections)
                explained.push_back(detection_json(detector->database(), detection, true));
            for (json& detection : explained) detection.erase("points");
            line["explain"] = std::move(explained);
        }
        return line;
    };
    BatchOptions batch;
    batch.threads = static_cast<int>(threads);
    batch.resume = options.resume;
    batch.progress = stderr_progress("scans");
    const BatchCounts counts = run_batch(items, work, folder.results(), batch);
    folder.commit();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("shard %zu/%zu: %zu scans done, %zu failed, %zu skipped (resume) in %.1f s (%.2f scans/s)\n", shard.index,
                shard.count, counts.done, counts.failed, counts.skipped, seconds,
                seconds > 0 ? static_cast<double>(counts.done + counts.failed) / seconds : 0.0);
    exit_for_failures(write_outputs({results}, out, run));
}

void run_merge(const MergeOptions& options) {
    std::vector<fs::path> results;
    std::optional<RunConfig> run;
    for (const std::string& shard : options.shards) {
        results.push_back(fs::path(shard) / "results.jsonl");
        RunConfig shard_run = read_run_config(shard);
        if (run && shard_run.fingerprint != run->fingerprint)
            throw IoError(fs::path(shard) / kConfigFile, "configuration " + shard_run.fingerprint + " differs from " +
                                                              run->fingerprint + " of " + options.shards.front() +
                                                              ": the shards are of different runs");
        if (!run) run = std::move(shard_run);
    }
    const FolderLock lock(options.out);
    exit_for_failures(write_outputs(results, options.out, *run));
}

}  // namespace

void add_eval_command(CLI::App& app) {
    auto options = std::make_shared<EvalOptions>();
    CLI::App* eval = app.add_subcommand(
        "eval", "The paper's ROC experiment over many scans: VFH, VFH + partial models and VPOD against ground truth");
    eval->add_option("--scenes", options->scenes,
                     "Folder of scans (.pcd/.ply, each with its .gt.json) or, when it has none, scene files (.json), "
                     "scanned in memory");
    eval->add_option("--manifest", options->manifest,
                     "Instead of --scenes: a file listing scans or scene files, one per line, relative to it");
    eval->add_option("--db", options->db, "Model database (.vpod, from `vpod db build`)");
    eval->add_option("--out", options->out, "Folder for results.jsonl, roc.csv, summary.json, roc.svg/png, report.md");
    CLI::Option* resume =
        eval->add_flag("--resume", options->resume, "Keep results.jsonl and skip the scans it already has");
    eval->add_flag("--overwrite", options->overwrite,
                   "Replace the outputs of an earlier run in --out, once this run has completed")
        ->excludes(resume);
    eval->add_option("--shard", options->shard, "Run slice I of N (0-based: I/N, as SLURM_ARRAY_TASK_ID)");
    eval->add_flag("--explain", options->explain,
                   "Add every candidate of every cluster (model, cut, distance, tilt, scores, verdict) to each results line");
    add_input_options(*eval, options->input, false);
    add_detector_options(*eval, options->detector);
    add_max_points_option(*eval, options->read);
    add_sensor_options(*eval, options->sensor);
    eval->footer("Exit status: 0, 1 usage error, 2 input error, 10 + the number of scans that failed (at most 110).");

    auto merge = std::make_shared<MergeOptions>();
    CLI::App* m = eval->add_subcommand("merge", "Combine the results of shard folders into one report");
    m->add_option("SHARDS", merge->shards, "Output folders of `vpod eval --shard`")->required();
    m->add_option("--out", merge->out, "Folder for the combined roc.csv, summary.json, roc.svg/png, report.md")
        ->required();
    m->callback([merge] { run_merge(*merge); });

    eval->callback([options, m] {
        if (m->parsed()) return;
        if (options->db.empty() || options->out.empty())
            throw CLI::ValidationError("eval", "--db and --out are required");
        run_eval(*options);
    });
}

}  // namespace vpod::cli
