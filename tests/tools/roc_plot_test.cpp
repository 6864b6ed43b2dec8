// The ROC figure: what the SVG holds, the PNG's header, and errors naming the file.

#include "vpod/roc_plot.hpp"

#include "../support/scratch_dir.hpp"

#include "vpod/io/error.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using vpod::cli::Dash;
using vpod::cli::RocCurve;
using vpod::cli::RocPanel;

class RocPlot : public vpod::test::ScratchDirTest {
protected:
    std::string read(const fs::path& path) const {
        std::ifstream in(dir_ / path, std::ios::binary);
        std::stringstream text;
        text << in.rdbuf();
        return text.str();
    }

};

std::size_t count(const std::string& text, const std::string& needle) {
    std::size_t n = 0;
    for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++n;
    return n;
}

/// Three panels as in the paper's Fig. 7: 2 + 2 + 3 curves, a reference line in all but (b).
std::vector<RocPanel> figure_seven() {
    const std::vector<vpod::cli::RocPoint> sweep{{0, 0}, {0.02, 0.4}, {0.1, 0.7}, {0.5, 0.8}, {1, 1}};
    return {
        {"(a) VFH", {{"full", {0xd62728, Dash::solid, 2}, sweep}, {"full + prefilter", {0x1f77b4, Dash::dashed, 2}, sweep}},
         0.9, "best possible"},
        {"(b) partial", {{"partial", {0x2ca02c, Dash::dotted, 2}, sweep}, {"full", {0xd62728, Dash::solid, 2}, sweep}},
         std::nullopt, ""},
        {"(c) VPOD",
         {{"one-way", {0x9467bd, Dash::solid, 2}, sweep},
          {"two-way", {0x8c564b, Dash::dash_dot, 2}, sweep},
          {"a point", {0x17becf, Dash::solid, 2}, {{0.013, 0.9}}}},
         0.9, "best possible"},
    };
}

TEST_F(RocPlot, SvgHoldsOnePathPerLabelAndTwoPerCurve) {
    vpod::cli::write_roc_figure(figure_seven(), dir_ / "roc.svg", dir_ / "roc.png");
    const std::string svg = read("roc.svg");
    EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
    EXPECT_NE(svg.find("width=\"1200pt\" height=\"420pt\""), std::string::npos);
    EXPECT_EQ(count(svg, "<svg"), 1u);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);

    // Text is filled black outlines: per panel a title, 6 + 6 tick labels, 2 axis labels, and a
    // legend entry per curve and reference line.
    const std::size_t labels = (1 + 12 + 2 + 3) + (1 + 12 + 2 + 2) + (1 + 12 + 2 + 4);
    EXPECT_EQ(count(svg, "stroke:none;fill-rule:nonzero;fill:rgb(0%,0%,0%)"), labels);
    // Each curve's colour strokes the curve and its legend sample; the full model is in two panels.
    EXPECT_EQ(count(svg, "stroke:rgb(83.921569%,15.294118%,15.686275%)"), 4u);
    EXPECT_EQ(count(svg, "stroke:rgb(12.156863%,46.666667%,70.588235%)"), 2u);
    EXPECT_EQ(count(svg, "stroke:rgb(9.019608%,74.509804%,81.176471%)"), 2u);
    // Reference lines (dashed grey): line plus legend sample in panels (a) and (c).
    EXPECT_EQ(count(svg, "stroke:rgb(33.333333%,33.333333%,33.333333%)"), 4u);
    EXPECT_EQ(count(svg, "stroke-dasharray"), 2u + 2u + 2u + 4u);
}

TEST_F(RocPlot, PngHasTheSignatureAndTheRequestedSize) {
    vpod::cli::write_roc_figure(figure_seven(), dir_ / "roc.svg", dir_ / "roc.png", {900, 330});
    const std::string png = read("roc.png");
    ASSERT_GT(png.size(), 33u);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(png.substr(12, 4), "IHDR");
    const auto be32 = [&](std::size_t at) {
        std::uint32_t value = 0;
        for (std::size_t i = 0; i < 4; ++i) value = value << 8 | static_cast<unsigned char>(png[at + i]);
        return value;
    };
    EXPECT_EQ(be32(16), 900u);
    EXPECT_EQ(be32(20), 330u);
    // Written under a temporary name and renamed: only the two figures are left.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

TEST_F(RocPlot, RewritingReplacesTheFigure) {
    vpod::cli::write_roc_figure(figure_seven(), dir_ / "roc.svg", dir_ / "roc.png");
    const std::vector<RocPanel> one{figure_seven()[1]};
    vpod::cli::write_roc_figure(one, dir_ / "roc.svg", dir_ / "roc.png", {400, 400});
    EXPECT_EQ(count(read("roc.svg"), "stroke:none;fill-rule:nonzero;fill:rgb(0%,0%,0%)"), 1u + 12u + 2u + 2u);
}

TEST_F(RocPlot, AnUnwritablePathIsNamed) {
    for (const auto& [svg, png] : {std::pair{dir_ / "no" / "roc.svg", dir_ / "roc.png"},
                                   std::pair{dir_ / "roc.svg", dir_ / "no" / "roc.png"}}) {
        try {
            vpod::cli::write_roc_figure(figure_seven(), svg, png);
            ADD_FAILURE() << "no error";
        } catch (const vpod::IoError& e) {
            EXPECT_NE(std::string(e.what()).find((dir_ / "no").string()), std::string::npos) << e.what();
        }
    }
}

TEST_F(RocPlot, BadInputIsRejectedNamingTheCurve) {
    std::vector<RocPanel> panels = figure_seven();
    panels[1].curves[0].points.push_back({1.5, 0.2});
    try {
        vpod::cli::write_roc_figure(panels, dir_ / "roc.svg", dir_ / "roc.png");
        FAIL() << "no error";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("panel \"(b) partial\", curve \"partial\": point 5"), std::string::npos)
            << e.what();
    }
    EXPECT_THROW(vpod::cli::write_roc_figure({}, dir_ / "roc.svg", dir_ / "roc.png"), std::invalid_argument);
    EXPECT_THROW(vpod::cli::write_roc_figure(figure_seven(), dir_ / "roc.svg", dir_ / "roc.png", {250, 400}),
                 std::invalid_argument);
    panels = figure_seven();
    panels[0].reference_tpr = -0.1;
    EXPECT_THROW(vpod::cli::write_roc_figure(panels, dir_ / "roc.svg", dir_ / "roc.png"), std::invalid_argument);
    EXPECT_FALSE(fs::exists(dir_ / "roc.svg"));
}

}  // namespace
