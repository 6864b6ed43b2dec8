#pragma once
// ROC figures in the layout of the paper's Fig. 7: panels side by side, each with false
// positive rate on x and true positive rate on y, both 0..1. Drawn with Cairo, as SVG and PNG.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vpod::cli {

/// One operating point of a classifier: both rates in [0, 1].
struct RocPoint {
    double fpr = 0;
    double tpr = 0;
};

enum class Dash { solid, dashed, dotted, dash_dot };

/// How a curve is stroked. Colours are 0xRRGGBB.
struct CurveStyle {
    std::uint32_t rgb = 0x1f77b4;
    Dash dash = Dash::solid;
    double width = 2.0;  ///< in points (SVG) or pixels (PNG)
};

/// One classifier swept over its threshold.
struct RocCurve {
    std::string label;  ///< its legend entry
    CurveStyle style;
    std::vector<RocPoint> points;  ///< joined in this order (sweep order): nothing is sorted
};

/// One panel: the curves to compare, and optionally the paper's dashed horizontal line (the
/// best TPR any classifier could reach given the clustering), drawn grey with a legend entry.
struct RocPanel {
    std::string title;
    std::vector<RocCurve> curves;
    std::optional<double> reference_tpr;
    std::string reference_label;
};

/// The figure's size: the SVG's in points and the PNG's in pixels, shared evenly by the panels.
struct RocFigureSize {
    int width = 1200;
    int height = 420;
};

/// Draws `panels` left to right, each with its title, axes, ticks every 0.2, a grid every 0.1
/// and a legend in the lower right, and writes the figure to `svg_path` and `png_path`. Text is
/// drawn as outlines (one filled path per label), so the SVG looks the same without the fonts.
/// Both images are rendered before either file is touched; each is written to a temporary file
/// beside it and renamed over it. Throws std::invalid_argument for no panels, a size under
/// 100 x 100 per panel, or a point or reference outside [0, 1] (naming the curve), and IoError
/// naming the file that cannot be written.
void write_roc_figure(std::span<const RocPanel> panels, const std::filesystem::path& svg_path,
                      const std::filesystem::path& png_path, RocFigureSize size = {});

}  // namespace vpod::cli
