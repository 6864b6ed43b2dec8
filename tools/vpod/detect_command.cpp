// vpod detect SCAN --db db.vpod --out detections.json [--cloud-out labeled.ply]
// [--sensor-pose X Y Z [QW QX QY QZ]] [--truth SCAN.gt.json] [INPUT FRAME OPTIONS]: the VPOD
// detector on one scan, brought into the world frame (z up, floor at z = 0) first, with an
// optional table of the detections against a scan's ground truth (`vpod scan` writes both).

#include "commands.hpp"
#include "detection_json.hpp"
#include "detector_options.hpp"
#include "input_options.hpp"
#include "option_checks.hpp"
#include "output_paths.hpp"

#include "vpod/engine/database_file.hpp"
#include "vpod/engine/detector.hpp"
#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/json_text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vpod::cli {
namespace {

using nlohmann::json;

struct DetectOptions {
    std::string scan;
    std::string db;
    std::string out;
    std::string cloud_out;
    std::string truth;
    std::vector<double> sensor_pose;
    InputOptions input;
    DetectorOptions detector;
    ReadOptions read;
    bool explain = false;
};

/// --sensor-pose, else the VIEWPOINT's position (viewpoint_pose says why not its rotation).
Eigen::Isometry3f sensor_pose(const DetectOptions& options, const PointCloud& scan) {
    const std::vector<double>& v = options.sensor_pose;
    if (v.empty()) return viewpoint_pose(scan);
    if (v.size() != 3 && v.size() != 7) throw CLI::ValidationError("--sensor-pose", "expected 3 or 7 numbers (x y z [qw qx qy qz])");
    // Given in the file's coordinates; the points were recentred by origin_offset on reading.
    const Eigen::Vector3d origin = Eigen::Vector3d(v[0], v[1], v[2]) - scan.origin_offset;
    const Eigen::Quaterniond orientation =
        v.size() == 7 ? Eigen::Quaterniond(v[3], v[4], v[5], v[6]) : Eigen::Quaterniond::Identity();
    if (!(orientation.norm() > 0)) throw CLI::ValidationError("--sensor-pose", "the orientation quaternion is zero");
    return Eigen::Translation3f(origin.cast<float>()) * orientation.normalized().cast<float>();
}

/// The mapped full model of a detection's chosen candidate.
Points mapped_model(const Detector& detector, const Candidate& candidate) {
    const Points& points = detector.database().full_models[candidate.full_model].points;
    return (candidate.pose.topLeftCorner<3, 3>() * points).colwise() + candidate.pose.topRightCorner<3, 1>();
}

/// Poses, positions and sensor_pose are in the world frame (z up, floor at z = 0:
/// prepared.input_to_world of the scan's frame); pose_in_input gives each best pose in the
/// scan's own frame. The scan's frame is less `scan_offset` (PointCloud::origin_offset, zero
/// unless the reader recentred far double coordinates): float keeps millimetres there.
json detections_json(const DetectOptions& options, const Detector& detector, const DetectionResult& result,
                     const PreparedScan& prepared, const Eigen::Vector3d& scan_offset) {
    json detections = json::array();
    const Eigen::Matrix4f world_to_input = prepared.input_to_world.inverse().matrix();
    for (const Detection& detection : result.detections) {
        json item = detection_json(detector.database(), detection, options.explain);
        const Candidate* best = detection.best_candidate();
        item["pose_in_input"] = best ? matrix_json(world_to_input * best->pose) : json(nullptr);
        detections.push_back(std::move(item));
    }
    const DetectionTimings& t = result.timing;
    return {{"scan", options.scan},
            {"database", options.db},
            {"sensor_pose", matrix_json(prepared.sensor_pose.matrix())},
            {"origin_offset", {scan_offset.x(), scan_offset.y(), scan_offset.z()}},
            {"frame", options.input.frame == CloudFrame::camera ? "camera" : "world"},
            {"input", prepared_scan_json(prepared)},
            {"configuration", detector_config_json(detector.config())},
            {"clusters_found", result.clusters_found},
            {"segmented_points", result.segmented_points},
            {"far_points", result.far_points},
            {"detections", std::move(detections)},
            {"timing_ms",
             {{"segmentation", t.segmentation_ms},
              {"features", t.features_ms},
              {"world", t.world_ms},
              {"verification", t.verification_ms},
              {"icp_sum", t.icp_ms},
              {"occlusion_sum", t.occlusion_ms},
              {"scoring_sum", t.scoring_ms},
              {"split", t.split_ms},
              {"total", t.total_ms}}}};
}

std::uint32_t pack_rgb(int r, int g, int b) {
    return 0xFF000000u | static_cast<std::uint32_t>(r) << 16 | static_cast<std::uint32_t>(g) << 8 | static_cast<std::uint32_t>(b);
}

/// The scan (grey), its clusters (one muted colour each, label = cluster id) and every verified
/// model in place (chairs orange, tables blue, others green; label = its cluster's id).
PointCloud labeled_cloud(const Detector& detector, const PointCloud& scan, const Points& world_points,
                         const Eigen::Vector3f& sensor_position, const DetectionResult& result) {
    std::vector<Points> models;
    std::vector<std::uint32_t> model_labels, model_colours;
    for (const Detection& detection : result.detections)
        if (detection.object_class) {
            models.push_back(mapped_model(detector, *detection.best_candidate()));
            model_labels.push_back(detection.cluster);
            const std::string& name = *detection.object_class;
            model_colours.push_back(name == "chair" ? pack_rgb(255, 140, 0) : name == "table" ? pack_rgb(30, 110, 255) : pack_rgb(40, 200, 60));
        }
    Eigen::Index total = world_points.cols();
    for (const Points& model : models) total += model.cols();
    PointCloud cloud = PointCloud::unorganized(static_cast<std::size_t>(total));
    cloud.points.leftCols(world_points.cols()) = world_points;
    cloud.rgba.assign(cloud.size(), pack_rgb(150, 150, 150));
    cloud.label.assign(cloud.size(), 0);
    static constexpr int kPalette[][3] = {{166, 206, 227}, {178, 223, 138}, {251, 154, 153}, {253, 191, 111},
                                          {202, 178, 214}, {255, 255, 153}, {141, 211, 199}, {190, 186, 218}};
    for (const Detection& detection : result.detections) {
        const int* c = kPalette[detection.cluster % std::size(kPalette)];
        for (std::uint32_t i : detection.points) {
            cloud.rgba[i] = pack_rgb(c[0], c[1], c[2]);
            cloud.label[i] = detection.cluster;
        }
    }
    Eigen::Index at = world_points.cols();
    for (std::size_t m = 0; m < models.size(); ++m) {
        cloud.points.middleCols(at, models[m].cols()) = models[m];
        for (Eigen::Index i = 0; i < models[m].cols(); ++i) {
            cloud.rgba[static_cast<std::size_t>(at + i)] = model_colours[m];
            cloud.label[static_cast<std::size_t>(at + i)] = model_labels[m];
        }
        at += models[m].cols();
    }
    // In the world frame: the sensor's position there; the offset still names where the
    // recentred coordinates came from.
    cloud.viewpoint.origin = sensor_position.cast<double>();
    cloud.origin_offset = scan.origin_offset;
    return cloud;
}

/// The object labelled `label` in `objects` (one the truth file lists).
const TruthObject& truth_of(const std::vector<TruthObject>& objects, std::uint32_t label) {
    const auto found = std::find_if(objects.begin(), objects.end(), [&](const TruthObject& o) { return o.label == label; });
    if (found == objects.end()) throw std::logic_error("truth_of: no object labelled " + std::to_string(label));
    return *found;
}

/// The table of detections against `vpod scan`'s ground truth, by evaluation's rule
/// (cluster_truth: furniture when a chair or table holds more than half of the cluster).
void print_truth_table(const DetectOptions& options, const json& truth, const Detector& detector, const PointCloud& scan,
                       const PreparedScan& prepared, const DetectionResult& result) {
    if (!scan.has_label()) throw IoError(options.scan, "--truth needs the scan's label field (as `vpod scan` writes it)");
    // The truth is in the scan's frame, the models in the world's.
    std::vector<TruthObject> truth_objects = read_truth_objects(truth, options.truth);
    std::map<std::uint32_t, json> objects;
    for (std::size_t i = 0; i < truth_objects.size(); ++i) objects[truth_objects[i].label] = truth.at("objects")[i];
    move_truth_to_world(truth_objects, prepared.input_to_world);
    std::printf("%-7s %6s  %-24s %5s  %-6s %-36s %5s %5s %6s %6s %7s  %s\n", "cluster", "points", "truth", "seen", "found",
                "model (cut)", "score", "2-way", "dist", "xy err", "yaw err", "outcome");
    std::map<std::uint32_t, bool> found;  // furniture truth id -> detected with its class
    int true_positives = 0, false_positives = 0, wrong_class = 0, right_poses = 0;
    for (const Detection& detection : result.detections) {
        const ClusterTruth truth_of_cluster = cluster_truth(detection.points, scan.label, truth_objects);
        const std::uint32_t label = truth_of_cluster.object;
        const auto object = objects.find(label);
        std::string truth_name = "floor";
        std::string truth_class = "other";
        double seen = 1.0;
        if (object != objects.end()) {
            truth_class = object->second.at("class").get<std::string>();
            truth_name = std::to_string(label) + " " + object->second.at("type").get<std::string>() + " (" + truth_class + ")";
            seen = object->second.value("visible_fraction", json(1.0)).is_number() ? object->second["visible_fraction"].get<double>() : 1.0;
        }
        const Candidate* best = detection.best_candidate();
        std::string model = "-";
        char score[16] = "-", two_way[16] = "-", distance[16] = "-", error[16] = "-", yaw_error[16] = "-";
        if (best) {
            const ModelEntry& entry = detector.database().entries[best->entry];
            model = detector.database().full_models[best->full_model].name;
            if (entry.kind != CutKind::full) model += " " + std::string(cut_kind_name(entry.kind));
            std::snprintf(score, sizeof score, "%.2f", best->score);
            std::snprintf(two_way, sizeof two_way, "%.2f", best->two_way_score);
            // The fused distance is about 1 (the VFH's alone about 100): two decimals serve both.
            std::snprintf(distance, sizeof distance, "%.2f", static_cast<double>(best->retrieval_distance));
        }
        const std::string found_class = detection.object_class.value_or("-");
        const ClusterOutcome outcome = cluster_outcome(truth_of_cluster, detection.object_class);
        switch (outcome) {
            case ClusterOutcome::true_positive: {
                ++true_positives;
                found[label] = true;
                const TruthObject& truth_object = truth_of(truth_objects, label);
                if (const std::optional<Eigen::Isometry3f>& object_pose = detector.database().full_models[best->full_model].object_pose) {
                    // The object's floor pose, as evaluation judges it.
                    const FloorPose estimate = floor_pose(Eigen::Isometry3f(best->pose) * *object_pose);
                    std::snprintf(error, sizeof error, "%.2f",
                                  static_cast<double>((estimate.position - truth_object.pose.position).head<2>().norm()));
                    std::snprintf(yaw_error, sizeof yaw_error, "%.0f", yaw_error_deg(estimate, truth_object));
                    if (pose_found(estimate, truth_object)) ++right_poses;
                } else {
                    // Without object frames (hand-written manifests): the mapped view's footprint centre.
                    const Points m = mapped_model(detector, *best);
                    const Eigen::Vector2f centre = (m.rowwise().minCoeff() + m.rowwise().maxCoeff()).head<2>() / 2;
                    std::snprintf(error, sizeof error, "%.2f", static_cast<double>((centre - truth_object.pose.position.head<2>()).norm()));
                }
                break;
            }
            case ClusterOutcome::wrong_class: ++wrong_class; break;
            case ClusterOutcome::false_positive: ++false_positives; break;
            case ClusterOutcome::missed:
            case ClusterOutcome::true_negative: break;
        }
        std::string cluster = std::to_string(detection.cluster);
        for (const std::uint32_t other : detection.merged_clusters) cluster += "+" + std::to_string(other);
        if (detection.split_from) cluster += "<" + std::to_string(*detection.split_from);
        std::printf("%-7s %6zu  %-24s %4.0f%%  %-6s %-36s %5s %5s %6s %6s %7s  %s\n", cluster.c_str(), detection.points.size(),
                    truth_name.c_str(), 100 * seen, found_class.c_str(), model.c_str(), score, two_way, distance, error,
                    yaw_error, std::string(cluster_outcome_text(outcome)).c_str());
    }
    int furniture_count = 0;
    for (const auto& [id, object] : objects) {
        if (!is_furniture_class(object.at("class").get<std::string>())) continue;
        ++furniture_count;
        if (!found.count(id))
            std::printf("  not found: %u %s (%s), %.0f%% visible\n", id, object.at("type").get<std::string>().c_str(),
                        object.at("class").get<std::string>().c_str(),
                        object["visible_fraction"].is_number() ? 100 * object["visible_fraction"].get<double>() : 0.0);
    }
    std::printf("furniture found: %d of %d; wrong class: %d; false positives: %d; found within %.0f cm and %.0f deg of its "
                "pose: %d\n",
                true_positives, furniture_count, wrong_class, false_positives, 100 * kFoundPositionM, kFoundYawDeg, right_poses);
}

/// What a user needs to hear about the input before trusting an empty or odd answer: no floor
/// found, or not at z = 0 (floor_warnings), a sensor inside a cluster (a wrong pose), a --truth
/// written for another scan.
std::vector<std::string> input_warnings(const DetectOptions& options, const json* truth, const PointCloud& scan,
                                        const PreparedScan& prepared, const DetectionResult& result) {
    std::vector<std::string> warnings = floor_warnings(prepared);
    const Points& world_points = prepared.points;
    const Eigen::Vector3f sensor = prepared.sensor_pose.translation();
    for (const Detection& detection : result.detections) {
        Eigen::AlignedBox3f box;
        for (std::uint32_t i : detection.points) box.extend(world_points.col(i));
        if (!box.isEmpty() && box.contains(sensor))
            warnings.push_back("the sensor position lies inside cluster " + std::to_string(detection.cluster) +
                               "'s bounding box: is the sensor pose (VIEWPOINT or --sensor-pose) right?");
    }
    if (truth) {
        // vpod scan's truth counts the scan's points and each object's labelled points.
        const json points = truth->value("points", json());
        bool same = !points.is_number_unsigned() || points.get<std::size_t>() == scan.size();
        if (same && scan.has_label() && truth->value("objects", json()).is_array()) {
            std::map<std::uint32_t, std::size_t> labelled;
            for (std::uint32_t label : scan.label) ++labelled[label];
            for (const json& object : (*truth)["objects"]) {
                if (!object.is_object()) continue;  // read_truth_objects refuses it with its place
                const json id = object.value("id", json()), count = object.value("points", json());
                if (id.is_number_unsigned() && count.is_number_unsigned() &&
                    std::in_range<std::uint32_t>(id.get<std::uint64_t>()))
                    same = same && labelled[static_cast<std::uint32_t>(id.get<std::uint64_t>())] == count.get<std::uint64_t>();
            }
        }
        if (!same)
            warnings.push_back(options.truth + " does not count the points of " + options.scan +
                               " (in all or per object): is it this scan's ground truth?");
    }
    return warnings;
}

void run_detect(DetectOptions& options) {
    check_output_paths({{"SCAN", options.scan}, {"--db", options.db}, {"--truth", options.truth}},
                       {{"--out", options.out}, {"--cloud-out", options.cloud_out}});
    const PointCloud scan = read_cloud(options.scan, options.read);
    const Eigen::Isometry3f pose = sensor_pose(options, scan);
    const std::string pose_source = options.sensor_pose.empty() ? options.scan : "--sensor-pose";
    const PreparedScan prepared = prepare_input(options.input, scan, pose, pose_source);
    ModelDatabase database = load_database(options.db);
    const DetectorConfig config = detector_config(options.detector, database);
    std::unique_ptr<Detector> detector;
    DetectionResult result;
    try {
        detector = std::make_unique<Detector>(std::move(database), config);
    } catch (const std::invalid_argument& error) {
        throw IoError(options.db, error.what());
    }
    // Prepared once: detect, the warnings and the coloured cloud all read the world frame.
    try {
        result = detector->detect(prepared.points, prepared.sensor_pose, CloudFrame::world);
    } catch (const std::invalid_argument& error) {
        // The options were checked: what is left is the scan's (its pose or its coordinates).
        throw IoError(pose_source, error.what());
    }
    // Every output is made, and --truth read, before any file is written: a failure leaves them all as they were.
    // File names need not be UTF-8: replace what JSON cannot hold rather than fail after the work.
    const std::string json_text =
        detections_json(options, *detector, result, prepared, scan.origin_offset).dump(1, ' ', false, json::error_handler_t::replace) + "\n";
    std::vector<FileContents> outputs{{options.out, json_text}};
    std::string cloud_bytes;
    if (!options.cloud_out.empty()) {
        const std::optional<CloudFormat> format = format_for_extension(options.cloud_out);
        cloud_bytes = encode_cloud(labeled_cloud(*detector, scan, prepared.points, prepared.sensor_pose.translation(), result), format.value_or(CloudFormat::PlyBinary));
        outputs.push_back({options.cloud_out, cloud_bytes});
    }
    const std::optional<json> truth =
        options.truth.empty() ? std::nullopt : std::optional<json>(read_json_file<json>(options.truth));
    for (const std::string& warning : input_warnings(options, truth ? &*truth : nullptr, scan, prepared, result))
        std::fprintf(stderr, "vpod: warning: %s\n", warning.c_str());
    if (truth) print_truth_table(options, *truth, *detector, scan, prepared, result);
    write_files_atomically(outputs);
    std::size_t classified = 0;
    for (const Detection& detection : result.detections) classified += detection.object_class.has_value();
    const DetectionTimings& t = result.timing;
    std::printf("%s\n", prepared_scan_summary(prepared).c_str());
    std::printf("%zu clusters, %zu kept, %zu classified in %.1f ms (segmentation %.1f, features %.1f, world %.1f, "
                "verification %.1f); wrote %s\n",
                result.clusters_found, result.detections.size(), classified, t.total_ms, t.segmentation_ms,
                t.features_ms, t.world_ms, t.verification_ms, options.out.c_str());
}

}  // namespace

void add_detect_command(CLI::App& app) {
    auto options = std::make_shared<DetectOptions>();
    CLI::App* command = app.add_subcommand("detect", "Detect chairs and tables in a scan against a model database (VPOD)");
    command->add_option("SCAN", options->scan, "Scan (PCD, PLY or XYZ)")->required();
    command->add_option("--db", options->db, "Model database (.vpod, from `vpod db build`)")->required();
    command->add_option("--out", options->out, "Detections as JSON")->required();
    command->add_option("--cloud-out", options->cloud_out,
                        "Coloured cloud: the scan, its clusters and the verified models in place (.ply, .pcd)");
    command->add_option("--sensor-pose", options->sensor_pose,
                        "Sensor pose: x y z [qw qx qy qz] (default: the scan's VIEWPOINT position, level)")
        ->expected(3, 7)
        ->check(kFinite);
    command->add_option("--truth", options->truth, "Ground truth of the scan (`vpod scan`'s .gt.json): print a table");
    command->add_flag("--explain", options->explain,
                      "List every candidate of every cluster with its model, cut, distance, tilt, floor offset, "
                      "scores, evidence and verdict");
    add_input_options(*command, options->input, true);
    add_detector_options(*command, options->detector);
    add_max_points_option(*command, options->read);
    command->callback([options] { run_detect(*options); });
}

}  // namespace vpod::cli
