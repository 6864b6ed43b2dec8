#pragma once
// Random office scenes like the paper's 30 test scans (section V): a walled room with a door,
// up to four chairs of different types and up to two tables, clutter, chairs pushed under and
// standing behind tables, and at least one piece of furniture more than half hidden.

#include "vpod/scanner/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vpod::scanner {

struct OfficeConfig {
    /// Defaults avoid the reference types of data/reference (four_leg_chair, four_leg_table),
    /// so the benchmark tests furniture the model database has never seen.
    std::vector<std::string> chair_types{"office_chair", "stool", "armchair"};
    std::vector<std::string> table_types{"desk", "round_table"};
    std::vector<std::string> clutter_types{"box", "waste_bin", "board", "shelf", "person", "plant_pot"};
    int max_chairs = 4, max_tables = 2;
    int min_clutter = 3, max_clutter = 6;
    /// Room floor in metres, drawn in [min, max] per side.
    float room_min = 5.0f, room_max = 7.5f;
    /// A layout is kept once some chair or table shows at most this fraction of the points it
    /// shows alone (object_visibility); otherwise it is redrawn, up to max_attempts times.
    double max_visible_fraction = 0.5;
    int max_attempts = 24;
    /// The scanner; its seed is replaced by one derived from the scene's seed.
    SensorModel sensor;
};

/// A room around config.sensor (which stands near one wall, looking in), deterministic for a
/// seed: every choice is a counter-based hash of (seed, item), never a shared generator.
/// Objects never overlap: each is voxelised (3 cm cells, surface samples of every triangle)
/// and must not touch any cell of the walls' inside, the sensor's mast or an earlier object;
/// a chair slides under a table as far as that allows. The result passes build_world.
/// Throws std::invalid_argument for an unknown type or empty type lists in `config`.
Scene random_office(std::uint64_t seed, const OfficeConfig& config = {});

/// Seed of scene `index` of a `vpod synth office --seed seed` set.
std::uint64_t office_scene_seed(std::uint64_t seed, std::uint64_t index);

}  // namespace vpod::scanner
