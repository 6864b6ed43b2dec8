#include "vpod/roc_plot.hpp"

#include "vpod/io/atomic_file.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

// Panel layout in figure units (points in the SVG, pixels in the PNG), chosen for 11-pt labels.
constexpr double kMarginLeft = 58;
constexpr double kMarginRight = 14;
constexpr double kMarginTop = 30;
constexpr double kMarginBottom = 46;
constexpr double kLabelSize = 11;
constexpr double kTitleSize = 13;
constexpr std::uint32_t kGridRgb = 0xdddddd;
constexpr std::uint32_t kReferenceRgb = 0x555555;
constexpr CurveStyle kReferenceStyle{kReferenceRgb, Dash::dashed, 1.5};

using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using ContextPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

void check(cairo_status_t status, const char* what) {
    if (status != CAIRO_STATUS_SUCCESS)
        throw std::runtime_error(std::string("cannot draw the ROC figure (") + what + "): " +
                                 cairo_status_to_string(status));
}

cairo_status_t append_to_string(void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
}

void set_rgb(cairo_t* cr, std::uint32_t rgb) {
    cairo_set_source_rgb(cr, ((rgb >> 16) & 0xff) / 255.0, ((rgb >> 8) & 0xff) / 255.0, (rgb & 0xff) / 255.0);
}

void set_stroke(cairo_t* cr, const CurveStyle& style) {
    set_rgb(cr, style.rgb);
    cairo_set_line_width(cr, style.width);
    cairo_set_line_cap(cr, style.dash == Dash::solid ? CAIRO_LINE_CAP_BUTT : CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    // Dash lengths grow with the line width so thick and thin lines read alike.
    const double w = style.width;
    const std::vector<double> pattern = [&]() -> std::vector<double> {
        switch (style.dash) {
            case Dash::dashed: return {4 * w, 2.5 * w};
            case Dash::dotted: return {0, 2 * w};  // zero-length dashes with round caps are dots
            case Dash::dash_dot: return {4 * w, 2 * w, 0, 2 * w};
            case Dash::solid: break;
        }
        return {};
    }();
    cairo_set_dash(cr, pattern.data(), static_cast<int>(pattern.size()), 0);
}

enum class Align { start, center, end };

/// Draws `text` as a filled outline: one path per label, identical with or without the font.
void draw_text(cairo_t* cr, const std::string& text, double x, double y, Align align, double size,
               bool bold = false, double angle = 0) {
    cairo_save(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, text.c_str(), &extents);
    const double shift = align == Align::start ? 0 : align == Align::center ? extents.x_advance / 2 : extents.x_advance;
    cairo_translate(cr, x, y);
    cairo_rotate(cr, angle);
    cairo_move_to(cr, -shift, 0);
    cairo_text_path(cr, text.c_str());
    set_rgb(cr, 0x000000);
    cairo_fill(cr);
    cairo_restore(cr);
}

double text_width(cairo_t* cr, const std::string& text) {
    cairo_save(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, kLabelSize);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, text.c_str(), &extents);
    cairo_restore(cr);
    return extents.x_advance;
}

/// The plot area of one panel and the map from rates to figure coordinates.
struct PlotArea {
    double left, right, top, bottom;
    double x(double fpr) const { return left + fpr * (right - left); }
    double y(double tpr) const { return bottom - tpr * (bottom - top); }
};

std::string tick_text(int tenths) {
    if (tenths == 0) return "0";
    if (tenths == 10) return "1";
    return "0." + std::to_string(tenths);
}

void draw_axes(cairo_t* cr, const PlotArea& area) {
    // Grid every 0.1, one path.
    for (int i = 1; i < 10; ++i) {
        cairo_move_to(cr, area.x(i / 10.0), area.top);
        cairo_line_to(cr, area.x(i / 10.0), area.bottom);
        cairo_move_to(cr, area.left, area.y(i / 10.0));
        cairo_line_to(cr, area.right, area.y(i / 10.0));
    }
    set_stroke(cr, {kGridRgb, Dash::solid, 0.6});
    cairo_stroke(cr);

    // Frame and outward ticks every 0.2, one path.
    constexpr double kTick = 4;
    cairo_rectangle(cr, area.left, area.top, area.right - area.left, area.bottom - area.top);
    for (int i = 0; i <= 10; i += 2) {
        cairo_move_to(cr, area.x(i / 10.0), area.bottom);
        cairo_line_to(cr, area.x(i / 10.0), area.bottom + kTick);
        cairo_move_to(cr, area.left, area.y(i / 10.0));
        cairo_line_to(cr, area.left - kTick, area.y(i / 10.0));
    }
    set_stroke(cr, {0x000000, Dash::solid, 1.0});
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_SQUARE);
    cairo_stroke(cr);

    for (int i = 0; i <= 10; i += 2) {
        draw_text(cr, tick_text(i), area.x(i / 10.0), area.bottom + kTick + kLabelSize + 1, Align::center, kLabelSize);
        draw_text(cr, tick_text(i), area.left - kTick - 3, area.y(i / 10.0) + kLabelSize * 0.35, Align::end,
                  kLabelSize);
    }
    draw_text(cr, "False positive rate", (area.left + area.right) / 2, area.bottom + kTick + 2.4 * kLabelSize + 4,
              Align::center, kLabelSize);
    draw_text(cr, "True positive rate", area.left - kTick - 3 - 2.2 * kLabelSize, (area.top + area.bottom) / 2,
              Align::center, kLabelSize, false, -std::numbers::pi / 2);
}

void draw_curve(cairo_t* cr, const PlotArea& area, const RocCurve& curve) {
    if (curve.points.empty()) return;
    cairo_move_to(cr, area.x(curve.points.front().fpr), area.y(curve.points.front().tpr));
    // A one-point curve becomes a zero-length segment, which a round cap draws as a dot.
    for (const RocPoint& p : curve.points) cairo_line_to(cr, area.x(p.fpr), area.y(p.tpr));
    set_stroke(cr, curve.style);
    if (curve.points.size() == 1) {
        // A lone operating point (a method with one threshold) is a marker: undashed and larger.
        cairo_set_dash(cr, nullptr, 0, 0);
        cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
        cairo_set_line_width(cr, 3 * curve.style.width);
    }
    cairo_stroke(cr);
}

void draw_legend(cairo_t* cr, const PlotArea& area, const RocPanel& panel) {
    std::vector<std::pair<const std::string*, CurveStyle>> entries;
    for (const RocCurve& curve : panel.curves) entries.emplace_back(&curve.label, curve.style);
    if (panel.reference_tpr) entries.emplace_back(&panel.reference_label, kReferenceStyle);
    if (entries.empty()) return;

    constexpr double kPad = 6, kRow = 16, kSample = 26, kGap = 6;
    double widest = 0;
    for (const auto& entry : entries) widest = std::max(widest, text_width(cr, *entry.first));
    const double width = kPad + kSample + kGap + widest + kPad;
    const double height = kPad + kRow * static_cast<double>(entries.size()) + kPad - 4;
    const double left = area.right - kPad - width;
    const double top = area.bottom - kPad - height;

    cairo_rectangle(cr, left, top, width, height);
    set_rgb(cr, 0xffffff);
    cairo_fill_preserve(cr);
    set_stroke(cr, {0x999999, Dash::solid, 0.8});
    cairo_stroke(cr);
    for (std::size_t i = 0; i < entries.size(); ++i) {
        const double baseline = top + kPad + kRow * static_cast<double>(i) + kLabelSize - 1;
        const double middle = baseline - kLabelSize * 0.35;
        cairo_move_to(cr, left + kPad, middle);
        cairo_line_to(cr, left + kPad + kSample, middle);
        set_stroke(cr, entries[i].second);
        cairo_stroke(cr);
        draw_text(cr, *entries[i].first, left + kPad + kSample + kGap, baseline, Align::start, kLabelSize);
    }
}

void draw_panel(cairo_t* cr, const RocPanel& panel, double x_offset, double width, double height) {
    const PlotArea area{x_offset + kMarginLeft, x_offset + width - kMarginRight, kMarginTop, height - kMarginBottom};
    draw_axes(cr, area);
    draw_text(cr, panel.title, (area.left + area.right) / 2, kMarginTop - 10, Align::center, kTitleSize, true);

    cairo_save(cr);
    // Lines at rate 0 or 1 would otherwise spill half their width over the frame.
    cairo_rectangle(cr, area.left, area.top, area.right - area.left, area.bottom - area.top);
    cairo_clip(cr);
    if (panel.reference_tpr) {
        cairo_move_to(cr, area.left, area.y(*panel.reference_tpr));
        cairo_line_to(cr, area.right, area.y(*panel.reference_tpr));
        set_stroke(cr, kReferenceStyle);
        cairo_stroke(cr);
    }
    for (const RocCurve& curve : panel.curves) draw_curve(cr, area, curve);
    cairo_restore(cr);
    draw_legend(cr, area, panel);
}

void draw_figure(cairo_t* cr, std::span<const RocPanel> panels, RocFigureSize size) {
    set_rgb(cr, 0xffffff);
    cairo_paint(cr);
    const double panel_width = static_cast<double>(size.width) / static_cast<double>(panels.size());
    for (std::size_t i = 0; i < panels.size(); ++i)
        draw_panel(cr, panels[i], panel_width * static_cast<double>(i), panel_width, size.height);
    check(cairo_status(cr), "drawing");
}

bool is_rate(double value) { return std::isfinite(value) && value >= 0 && value <= 1; }

void validate(std::span<const RocPanel> panels, RocFigureSize size) {
    if (panels.empty()) throw std::invalid_argument("ROC figure: no panels to draw");
    if (size.width < 100 * static_cast<int>(panels.size()) || size.height < 100)
        throw std::invalid_argument("ROC figure: " + std::to_string(size.width) + " x " + std::to_string(size.height) +
                                    " is too small for " + std::to_string(panels.size()) +
                                    " panels (100 x 100 each at least)");
    for (const RocPanel& panel : panels) {
        if (panel.reference_tpr && !is_rate(*panel.reference_tpr))
            throw std::invalid_argument("ROC figure, panel \"" + panel.title + "\": reference TPR outside [0, 1]");
        for (const RocCurve& curve : panel.curves)
            for (std::size_t i = 0; i < curve.points.size(); ++i)
                if (!is_rate(curve.points[i].fpr) || !is_rate(curve.points[i].tpr)) {
                    std::ostringstream message;
                    message << "ROC figure, panel \"" << panel.title << "\", curve \"" << curve.label << "\": point "
                            << i << " (FPR " << curve.points[i].fpr << ", TPR " << curve.points[i].tpr
                            << ") outside [0, 1]";
                    throw std::invalid_argument(message.str());
                }
    }
}

std::string render_svg(std::span<const RocPanel> panels, RocFigureSize size) {
    std::string svg;
    const SurfacePtr surface(cairo_svg_surface_create_for_stream(append_to_string, &svg, size.width, size.height),
                             cairo_surface_destroy);
    check(cairo_surface_status(surface.get()), "SVG surface");
    {
        const ContextPtr cr(cairo_create(surface.get()), cairo_destroy);
        draw_figure(cr.get(), panels, size);
    }
    // Finishing the surface is what writes the SVG out to the stream.
    cairo_surface_finish(surface.get());
    check(cairo_surface_status(surface.get()), "SVG output");
    return svg;
}

std::string render_png(std::span<const RocPanel> panels, RocFigureSize size) {
    const SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, size.width, size.height),
                             cairo_surface_destroy);
    check(cairo_surface_status(surface.get()), "image surface");
    {
        const ContextPtr cr(cairo_create(surface.get()), cairo_destroy);
        draw_figure(cr.get(), panels, size);
    }
    std::string png;
    check(cairo_surface_write_to_png_stream(surface.get(), append_to_string, &png), "PNG output");
    return png;
}

}  // namespace

void write_roc_figure(std::span<const RocPanel> panels, const std::filesystem::path& svg_path,
                      const std::filesystem::path& png_path, RocFigureSize size) {
    validate(panels, size);
    const std::string svg = render_svg(panels, size);
    const std::string png = render_png(panels, size);
    write_file_atomically(svg_path, svg);
    write_file_atomically(png_path, png);
}

}  // namespace vpod::cli
