#include "vpod/eval_record.hpp"

#include "vpod/json_reader.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace vpod::cli {
namespace {

using nlohmann::json;

json nearest_json(const std::optional<NearestModel>& nearest) {
    return nearest ? json::array({nearest->distance, nearest->object_class}) : json(nullptr);
}

std::optional<NearestModel> nearest_from(const Reader& r, const json& value) {
    if (value.is_null()) return std::nullopt;
    return NearestModel{r.at(0).distance(r.get(value, 0)), r.at(1).value<std::string>(r.get(value, 1))};
}

FloorPose pose_from(const Reader& r, const json& position, const json& yaw) {
    FloorPose pose;
    for (std::size_t a = 0; a < 3; ++a) pose.position[static_cast<Eigen::Index>(a)] = r.at(a).single(r.get(position, a));
    pose.yaw_rad = r.single(yaw);
    return pose;
}

}  // namespace

json scan_record_json(const ScanRecord& record) {
    json clusters = json::array();
    for (const ClusterRecord& c : record.clusters) {
        json candidates = json::array();
        for (const CandidateRecord& k : c.candidates) {
            const json pose = k.object_pose ? json::array({k.object_pose->position.x(), k.object_pose->position.y(),
                                                           k.object_pose->position.z(), k.object_pose->yaw_rad})
                                            : json(nullptr);
            candidates.push_back({k.retrieval_distance, k.object_class, alignment_verdict_name(k.alignment), k.score,
                                  k.two_way_score, k.unoccluded_points, pose});
        }
        clusters.push_back({{"cluster", c.cluster},
                            {"points", c.points},
                            {"object", c.truth.object},
                            {"share", c.truth.share},
                            {"truth", c.truth.furniture_class ? json(*c.truth.furniture_class) : json(nullptr)},
                            {"type", c.truth.object_type},
                            {"kept", c.kept},
                            {"full", nearest_json(c.nearest_full)},
                            {"any", nearest_json(c.nearest_any)},
                            {"class_rank", c.class_rank ? json(*c.class_rank) : json(nullptr)},
                            {"candidates", std::move(candidates)}});
    }
    json furniture = json::array();
    for (const TruthFurniture& f : record.furniture) {
        const FloorPose& pose = f.object.pose;
        furniture.push_back({{"id", f.object.label},
                             {"class", f.object.object_class},
                             {"type", f.object.type},
                             {"position", {pose.position.x(), pose.position.y(), pose.position.z()}},
                             {"yaw_rad", pose.yaw_rad},
                             {"symmetry", f.object.symmetry},
                             {"seen", f.seen},
                             {"own_cluster", f.own_cluster},
                             {"own_segmented_cluster", f.own_segmented_cluster}});
    }
    return {{"record", kScanRecordFormat}, {"clusters", std::move(clusters)}, {"furniture", std::move(furniture)}};
}

ScanRecord scan_record_from_json(const json& line) {
    const Reader root;
    ScanRecord record;
    const Reader clusters = root.at("clusters");
    const json& cluster_list = clusters.array(root.get(line, "clusters"));
    const json format = line.is_object() ? line.value("record", json(1)) : json(nullptr);
    if (!format.is_number_unsigned() || format.get<std::uint64_t>() != kScanRecordFormat)
        root.at("record").fail("record format " + format.dump() + ", this build reads " + std::to_string(kScanRecordFormat) +
                               " (results of another vpod version: run the evaluation again)");
    for (std::size_t i = 0; i < cluster_list.size(); ++i) {
        const Reader r = clusters.at(i);
        const json& c = cluster_list[i];
        ClusterRecord cluster;
        cluster.cluster = r.at("cluster").value<std::uint32_t>(r.get(c, "cluster"));
        cluster.points = r.at("points").value<std::uint32_t>(r.get(c, "points"));
        cluster.truth.object = r.at("object").value<std::uint32_t>(r.get(c, "object"));
        cluster.truth.share = r.at("share").fraction(r.get(c, "share"));
        if (const json& truth = r.get(c, "truth"); !truth.is_null())
            cluster.truth.furniture_class = r.at("truth").value<std::string>(truth);
        cluster.truth.object_type = r.at("type").value<std::string>(r.get(c, "type"));
        cluster.kept = r.at("kept").value<bool>(r.get(c, "kept"));
        cluster.nearest_full = nearest_from(r.at("full"), r.get(c, "full"));
        cluster.nearest_any = nearest_from(r.at("any"), r.get(c, "any"));
        if (const json& rank = r.get(c, "class_rank"); !rank.is_null()) {
            cluster.class_rank = r.at("class_rank").value<std::uint32_t>(rank);
            if (*cluster.class_rank < 1 || *cluster.class_rank > kRankDepth)
                r.at("class_rank").fail("not in [1, " + std::to_string(kRankDepth) + "]");
            if (!cluster.truth.furniture_class) r.at("class_rank").fail("a rank for a cluster that is not furniture");
        }
        const Reader candidates = r.at("candidates");
        const json& candidate_list = candidates.array(r.get(c, "candidates"));
        for (std::size_t j = 0; j < candidate_list.size(); ++j) {
            const Reader k = candidates.at(j);
            const json& item = candidate_list[j];
            CandidateRecord candidate;
            candidate.retrieval_distance = k.at(0).distance(k.get(item, 0));
            candidate.object_class = k.at(1).value<std::string>(k.get(item, 1));
            const std::optional<AlignmentVerdict> alignment =
                alignment_verdict_from_name(k.at(2).value<std::string>(k.get(item, 2)));
            if (!alignment) k.at(2).fail("not an alignment verdict");
            candidate.alignment = *alignment;
            candidate.score = k.at(3).fraction(k.get(item, 3));
            candidate.two_way_score = k.at(4).fraction(k.get(item, 4));
            candidate.unoccluded_points = k.at(5).value<std::uint32_t>(k.get(item, 5));
            if (const json& pose = k.get(item, 6); !pose.is_null())
                candidate.object_pose = pose_from(k.at(6), k.at(6).array(pose), k.at(6).get(pose, 3));
            cluster.candidates.push_back(std::move(candidate));
        }
        record.clusters.push_back(std::move(cluster));
    }
    const Reader furniture = root.at("furniture");
    const json& furniture_list = furniture.array(root.get(line, "furniture"));
    for (std::size_t i = 0; i < furniture_list.size(); ++i) {
        const Reader r = furniture.at(i);
        const json& f = furniture_list[i];
        TruthFurniture furniture_object;
        TruthObject& object = furniture_object.object;
        object.label = r.at("id").value<std::uint32_t>(r.get(f, "id"));
        object.object_class = r.at("class").value<std::string>(r.get(f, "class"));
        if (!is_furniture_class(object.object_class)) r.at("class").fail("not chair or table");
        object.type = r.at("type").value<std::string>(r.get(f, "type"));
        object.pose = pose_from(r.at("position"), r.at("position").array(r.get(f, "position")), r.get(f, "yaw_rad"));
        object.symmetry = r.at("symmetry").value<int>(r.get(f, "symmetry"));
        if (object.symmetry < 0) r.at("symmetry").fail("negative");
        furniture_object.seen = r.at("seen").value<bool>(r.get(f, "seen"));
        furniture_object.own_cluster = r.at("own_cluster").value<bool>(r.get(f, "own_cluster"));
        if (furniture_object.own_cluster && !furniture_object.seen) r.at("own_cluster").fail("true for an object not seen");
        furniture_object.own_segmented_cluster =
            r.at("own_segmented_cluster").value<bool>(r.get(f, "own_segmented_cluster"));
        if (furniture_object.own_segmented_cluster && !furniture_object.seen)
            r.at("own_segmented_cluster").fail("true for an object not seen");
        record.furniture.push_back(std::move(furniture_object));
    }
    return record;
}

}  // namespace vpod::cli
