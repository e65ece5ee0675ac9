#include "endo/host/plot.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include "endo/core/angles.h"

namespace endo::host {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr char kFont[] = "DejaVu Sans";
constexpr int kMinWidthPx = 400;
constexpr int kMinHeightPx = 350;

/// Sizes in pixels at the reference 1600 x 1400 image; everything scales with the image.
struct Metrics {
  double f = 1;  ///< scale factor relative to the reference size
  double title_band() const { return 64 * f; }
  double footer_band() const { return 34 * f; }
  double colour_bar_band() const { return 120 * f; }
  double outer() const { return 18 * f; }
  double panel_title() const { return 34 * f; }
  double margin_left() const { return 78 * f; }
  double margin_bottom() const { return 62 * f; }
  double margin_right() const { return 22 * f; }
};

Metrics metricsFor(int width_px, int height_px) {
  Metrics m;
  m.f = std::min(width_px / 1600.0, height_px / 1400.0);
  return m;
}

/// Inside a cell: the area within the axes (room for the title, tick labels and axis names).
PixelRect plotAreaOf(const PixelRect& cell, const Metrics& m) {
  return {cell.x + m.margin_left(), cell.y + m.panel_title(),
          cell.width - m.margin_left() - m.margin_right(),
          cell.height - m.panel_title() - m.margin_bottom()};
}

// --- colours --------------------------------------------------------------------------------

constexpr std::array<double, 3> kPlainPoint{0.12, 0.40, 0.70};
constexpr std::array<double, 3> kAxisInk{0.15, 0.15, 0.15};
constexpr std::array<double, 3> kGrid{0.88, 0.88, 0.88};
constexpr std::array<double, 3> kBase{0.35, 0.25, 0.15};
constexpr std::array<double, 3> kBaseFill{0.95, 0.94, 0.92};

// --- cairo helpers --------------------------------------------------------------------------

struct CairoSurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct CairoDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};

void setRgb(cairo_t* cr, const std::array<double, 3>& rgb, double alpha = 1.0) {
  cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], alpha);
}

/// Draws text anchored at (x, y): ax, ay in [0, 1] pick the anchor within the text's box
/// (0 = left/top, 0.5 = centre, 1 = right/bottom); angle rotates around the anchor.
void drawText(cairo_t* cr, const std::string& text, double x, double y, double size_px, double ax,
              double ay, bool bold = false, double angle_rad = 0.0,
              const std::array<double, 3>& rgb = kAxisInk) {
  if (text.empty()) return;
  cairo_save(cr);
  cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_px);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, text.c_str(), &ext);
  // Vertical anchoring on the font's ascent rather than the string's ink, so labels with and
  // without descenders or digits line up.
  cairo_font_extents_t fext;
  cairo_font_extents(cr, &fext);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle_rad);
  cairo_move_to(cr, -ext.x_bearing - ax * ext.width, fext.ascent * (1 - ay) - 0.12 * size_px);
  cairo_show_text(cr, text.c_str());
  cairo_restore(cr);
}

double textWidth(cairo_t* cr, const std::string& text, double size_px, bool bold = false) {
  cairo_save(cr);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_px);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, text.c_str(), &ext);
  cairo_restore(cr);
  return ext.x_advance;
}

void line(cairo_t* cr, double x0, double y0, double x1, double y1) {
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
  cairo_stroke(cr);
}

/// 1 px lines look crisp only on pixel centres; snaps a coordinate for a 1 px wide line.
double crisp(double v) { return std::floor(v) + 0.5; }

// --- ticks ----------------------------------------------------------------------------------

/// The smallest of 1, 2, 5 x 10^k that is at least raw: tick steps people read easily.
double niceStep(double raw) {
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade >= raw * (1 - 1e-9)) return m * decade;
  }
  return 10 * decade;
}

std::string tickLabel(double value, double step) {
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  char buf[32];
  // Avoid "-0" for a tick at zero that rounding left slightly negative.
  if (std::abs(value) < step * 1e-6) value = 0;
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::vector<double> ticksIn(double lo, double hi, double step) {
  std::vector<double> out;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; k += 1) {
    out.push_back(k * step);
  }
  return out;
}

// --- colour ---------------------------------------------------------------------------------

struct ValueRange {
  double lo = 0;
  double hi = 1;
  double t(double v) const { return hi > lo ? (v - lo) / (hi - lo) : 0.5; }
};

// --- projections ----------------------------------------------------------------------------

/// One orthographic view: which coordinates go right and up, and the mapping to pixels.
struct OrthoView {
  int h = 0;              ///< coordinate index drawn to the right
  int v = 0;              ///< coordinate index drawn upwards
  int depth = 0;          ///< coordinate towards the viewer (for draw order)
  double depth_sign = 1;  ///< +1 if larger depth is nearer
  std::string h_name, v_name, title;
  PixelRect area;
  double centre_h = 0, centre_v = 0, px_per_mm = 1;
  Vector2d toPx(const Vector3d& p) const {
    return {area.x + area.width / 2 + (p[h] - centre_h) * px_per_mm,
            area.y + area.height / 2 - (p[v] - centre_v) * px_per_mm};
  }
  double nearness(const Vector3d& p) const { return depth_sign * p[depth]; }
  double hAt(double px) const { return centre_h + (px - area.x - area.width / 2) / px_per_mm; }
  double vAt(double py) const { return centre_v - (py - area.y - area.height / 2) / px_per_mm; }
};

/// Orthographic projection along (1, 1, 1): right = (-1, 1, 0)/sqrt 2, up = (-1, -1, 2)/sqrt 6.
Vector2d isoProject(const Vector3d& p) {
  return {(p.y() - p.x()) / std::sqrt(2.0), (2 * p.z() - p.x() - p.y()) / std::sqrt(6.0)};
}
double isoNearness(const Vector3d& p) { return p.x() + p.y() + p.z(); }

struct IsoView {
  PixelRect area;
  Vector2d centre = Vector2d::Zero();
  double px_per_mm = 1;
  Vector2d toPx(const Vector3d& p) const {
    const Vector2d q = isoProject(p);
    return {area.x + area.width / 2 + (q.x() - centre.x()) * px_per_mm,
            area.y + area.height / 2 - (q.y() - centre.y()) * px_per_mm};
  }
};

/// Axis-aligned bounds of everything drawn, always including the origin (the spine's base).
struct Bounds {
  Vector3d lo = Vector3d::Zero();
  Vector3d hi = Vector3d::Zero();
  void add(const Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  /// Ranges shown in the orthographic views: the extent plus a margin, and for a flat or empty
  /// cloud at least a tenth of the largest extent and 1 mm, so no axis collapses.
  Vector3d shownSpan() const {
    const Vector3d extent = hi - lo;
    const double floor_mm = std::max(1.0, 0.1 * extent.maxCoeff());
    return (extent.array().max(floor_mm) * 1.08).matrix();
  }
};

Bounds boundsOf(const WorkspaceFigure& fig) {
  Bounds b;
  for (const Vector3d& p : fig.points_mm) {
    if (p.allFinite()) b.add(p);
  }
  for (const Polyline3& pl : fig.overlays) {
    for (const Vector3d& p : pl.points) {
      if (p.allFinite()) b.add(p);
    }
  }
  return b;
}

/// Where the panels go. The two rows get heights in proportion to what they show (Z in the
/// top row, Y in the bottom row) so that the common orthographic scale is as large as possible:
/// a hemisphere is twice as wide as it is high, and equal rows would waste the top row.
struct Layout {
  std::array<PixelRect, 4> cells;  ///< panel cells (title, axes and labels included)
  std::array<PixelRect, 4> areas;  ///< plotting areas inside the axes
  double px_per_mm = 1;            ///< scale of the three orthographic views
};

Layout layoutFor(const Bounds& bounds, int width_px, int height_px, bool with_colour_bar) {
  const Metrics m = metricsFor(width_px, height_px);
  const double left = m.outer();
  const double top = m.title_band();
  const double right = width_px - m.outer() - (with_colour_bar ? m.colour_bar_band() : 0.0);
  const double bottom = height_px - m.footer_band();
  const double cell_w = (right - left) / 2;
  const double plot_w = cell_w - m.margin_left() - m.margin_right();
  const double overhead = m.panel_title() + m.margin_bottom();
  const double avail = std::max(bottom - top - 2 * overhead, 10.0);
  const Vector3d span = bounds.shownSpan();
  Layout out;
  out.px_per_mm = std::min({plot_w / span.y(), plot_w / span.x(), avail / (span.z() + span.y())});
  // Rows at their needed heights, then each raised to at least 30 % of the room if possible
  // (the isometric view lives in the bottom row and needs height too), then the rest shared.
  std::array<double, 2> rows{out.px_per_mm * span.z(), out.px_per_mm * span.y()};
  double spare = avail - rows[0] - rows[1];
  for (double& r : rows) {
    const double add = std::min(std::max(0.3 * avail - r, 0.0), spare);
    r += add;
    spare -= add;
  }
  for (double& r : rows) r += spare / 2;
  const std::array<double, 2> row_y{top, top + overhead + rows[0]};
  for (size_t i = 0; i < 4; ++i) {
    out.cells[i] = {left + static_cast<double>(i % 2) * cell_w, row_y[i / 2], cell_w,
                    overhead + rows[i / 2]};
  }
  for (size_t i = 0; i < 3; ++i) out.areas[i] = plotAreaOf(out.cells[i], m);
  const PixelRect& c = out.cells[3];
  out.areas[3] = {c.x + 10 * m.f, c.y + m.panel_title(), c.width - 20 * m.f,
                  c.height - m.panel_title() - 10 * m.f};
  return out;
}

// --- drawing --------------------------------------------------------------------------------

class FigurePainter {
 public:
  FigurePainter(const WorkspaceFigure& fig, cairo_t* cr, int w, int h)
      : fig_(fig), cr_(cr), w_(w), h_(h), m_(metricsFor(w, h)) {
    has_values_ = !fig.point_values.empty();
    for (size_t i = 0; i < fig.points_mm.size(); ++i) {
      if (fig.points_mm[i].allFinite()) visible_.push_back(i);
    }
    bounds_ = boundsOf(fig);
    if (has_values_) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (size_t i : visible_) {
        const double v = fig.point_values[i];
        if (!std::isfinite(v)) continue;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      if (lo <= hi) values_ = {lo, hi};
    }
  }

  void paint() {
    cairo_set_source_rgb(cr_, 1, 1, 1);
    cairo_paint(cr_);
    const Layout layout = layoutFor(bounds_, w_, h_, has_values_);
    const auto& cells = layout.cells;
    for (const OrthoView& view : orthoViews(layout)) drawOrtho(view);
    drawIso(cells[3], layout.areas[3]);
    drawHeader();
    if (has_values_) drawColourBar(cells);
    drawText(cr_, fig_.footer, m_.outer(), h_ - m_.footer_band() / 2, 15 * m_.f, 0, 0.5);
  }

 private:
  /// The three orthographic views, sharing the layout's px/mm, each centred on the data.
  std::array<OrthoView, 3> orthoViews(const Layout& layout) const {
    std::array<OrthoView, 3> views;
    views[0] = {1, 2, 0, +1, "Y (mm)", "Z (mm)", "(a) Y-Z plane", {}, 0, 0, 1};
    views[1] = {0, 2, 1, -1, "X (mm)", "Z (mm)", "(b) X-Z plane", {}, 0, 0, 1};
    views[2] = {0, 1, 2, +1, "X (mm)", "Y (mm)", "(c) X-Y plane", {}, 0, 0, 1};
    for (size_t i = 0; i < 3; ++i) {
      OrthoView& v = views[i];
      v.area = layout.areas[i];
      v.px_per_mm = layout.px_per_mm;
      v.centre_h = 0.5 * (bounds_.lo[v.h] + bounds_.hi[v.h]);
      v.centre_v = 0.5 * (bounds_.lo[v.v] + bounds_.hi[v.v]);
    }
    return views;
  }

  std::array<double, 3> colourOf(size_t i) const {
    if (!has_values_) return kPlainPoint;
    const double v = fig_.point_values[i];
    if (!std::isfinite(v)) return {0.6, 0.6, 0.6};
    return viridis(values_.t(v));
  }

  /// Points far to near so the nearer ones sit on top, as semi-transparent dots.
  template <typename ToPx, typename Near>
  void drawPoints(ToPx to_px, Near nearness) {
    std::vector<size_t> order = visible_;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return nearness(fig_.points_mm[a]) < nearness(fig_.points_mm[b]);
    });
    // Smaller dots for dense clouds, so 20,000 points do not become one blob.
    const double radius = (order.size() > 5000 ? 2.0 : 2.8) * m_.f;
    for (size_t i : order) {
      const Vector2d q = to_px(fig_.points_mm[i]);
      setRgb(cr_, colourOf(i), 0.6);
      cairo_arc(cr_, q.x(), q.y(), radius, 0, 2 * kPi);
      cairo_fill(cr_);
    }
  }

  /// Overlays on top, each over a white halo so it stays visible inside the cloud.
  template <typename ToPx>
  void drawOverlays(ToPx to_px) {
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
    for (int pass = 0; pass < 2; ++pass) {
      for (const Polyline3& pl : fig_.overlays) {
        bool started = false;
        for (const Vector3d& p : pl.points) {
          if (!p.allFinite()) continue;
          const Vector2d q = to_px(p);
          if (started) {
            cairo_line_to(cr_, q.x(), q.y());
          } else {
            cairo_move_to(cr_, q.x(), q.y());
            started = true;
          }
        }
        if (pass == 0) {
          cairo_set_source_rgba(cr_, 1, 1, 1, 0.85);
          cairo_set_line_width(cr_, (pl.width_px + 3) * m_.f);
        } else {
          setRgb(cr_, pl.rgb);
          cairo_set_line_width(cr_, pl.width_px * m_.f);
        }
        cairo_stroke(cr_);
      }
    }
  }

  void drawOrtho(const OrthoView& v) {
    const PixelRect& a = v.area;
    const double step = niceStep(70 * m_.f / v.px_per_mm);
    const auto h_ticks = ticksIn(v.hAt(a.x), v.hAt(a.x + a.width), step);
    const auto v_ticks = ticksIn(v.vAt(a.y + a.height), v.vAt(a.y), step);
    const auto px = [&v](double hh, double vv) {
      Vector3d p = Vector3d::Zero();
      p[v.h] = hh;
      p[v.v] = vv;
      return v.toPx(p);
    };

    cairo_save(cr_);
    cairo_rectangle(cr_, a.x, a.y, a.width, a.height);
    cairo_clip(cr_);
    // Below the base plane (z < 0) nothing can be reached: shade and hatch it, as a drawing
    // of a mounting surface.
    if (v.v == 2) {
      const double y0 = px(0, 0).y();
      if (y0 < a.y + a.height) {
        setRgb(cr_, kBaseFill);
        cairo_rectangle(cr_, a.x, y0, a.width, a.y + a.height - y0);
        cairo_fill(cr_);
        cairo_set_source_rgb(cr_, 0.82, 0.79, 0.75);
        cairo_set_line_width(cr_, 1.0 * m_.f);
        const double gap = 14 * m_.f;
        for (double x = a.x - a.height; x < a.x + a.width; x += gap) {
          line(cr_, x, a.y + a.height + 1, x + (a.y + a.height + 1 - y0), y0);
        }
      }
    }
    // Light grid at every tick.
    setRgb(cr_, kGrid);
    cairo_set_line_width(cr_, 1);
    for (double t : h_ticks)
      line(cr_, crisp(px(t, 0).x()), a.y, crisp(px(t, 0).x()), a.y + a.height);
    for (double t : v_ticks)
      line(cr_, a.x, crisp(px(0, t).y()), a.x + a.width, crisp(px(0, t).y()));
    // Axes through the origin, slightly darker than the grid.
    cairo_set_source_rgb(cr_, 0.7, 0.7, 0.7);
    line(cr_, crisp(px(0, 0).x()), a.y, crisp(px(0, 0).x()), a.y + a.height);
    if (v.v != 2) line(cr_, a.x, crisp(px(0, 0).y()), a.x + a.width, crisp(px(0, 0).y()));

    drawPoints([&v](const Vector3d& p) { return v.toPx(p); },
               [&v](const Vector3d& p) { return v.nearness(p); });
    if (v.v == 2) {
      const double y0 = px(0, 0).y();
      setRgb(cr_, kBase);
      cairo_set_line_width(cr_, 2.0 * m_.f);
      line(cr_, a.x, y0, a.x + a.width, y0);
      // Under the line in the hatched band, unless the band is too thin to hold the text.
      const bool below = y0 + 24 * m_.f < a.y + a.height;
      drawText(cr_, "base plane z = 0", a.x + a.width - 8 * m_.f,
               below ? y0 + 6 * m_.f : y0 - 6 * m_.f, 14 * m_.f, 1, below ? 0 : 1, false, 0, kBase);
    } else {
      // Looking down on the base plane: mark its origin, where the spine is mounted.
      const Vector2d o = px(0, 0);
      setRgb(cr_, kBase);
      cairo_set_line_width(cr_, 2.0 * m_.f);
      cairo_arc(cr_, o.x(), o.y(), 6 * m_.f, 0, 2 * kPi);
      cairo_stroke(cr_);
      drawText(cr_, "view from +Z onto the base plane", a.x + a.width - 8 * m_.f,
               a.y + a.height - 8 * m_.f, 13 * m_.f, 1, 1, false, 0, kBase);
    }
    drawOverlays([&v](const Vector3d& p) { return v.toPx(p); });
    cairo_restore(cr_);

    // Frame, ticks, tick labels, axis names and title.
    setRgb(cr_, kAxisInk);
    cairo_set_line_width(cr_, 1);
    cairo_rectangle(cr_, crisp(a.x), crisp(a.y), std::round(a.width), std::round(a.height));
    cairo_stroke(cr_);
    const double tick = 6 * m_.f;
    const double label_px = 15 * m_.f;
    for (double t : h_ticks) {
      const double x = crisp(px(t, 0).x());
      line(cr_, x, a.y + a.height, x, a.y + a.height + tick);
      drawText(cr_, tickLabel(t, step), x, a.y + a.height + tick + 3 * m_.f, label_px, 0.5, 0);
    }
    for (double t : v_ticks) {
      const double y = crisp(px(0, t).y());
      line(cr_, a.x - tick, y, a.x, y);
      drawText(cr_, tickLabel(t, step), a.x - tick - 4 * m_.f, y, label_px, 1, 0.5);
    }
    drawText(cr_, v.h_name, a.x + a.width / 2, a.y + a.height + 34 * m_.f, 17 * m_.f, 0.5, 0);
    drawText(cr_, v.v_name, a.x - 62 * m_.f, a.y + a.height / 2, 17 * m_.f, 0.5, 0, false,
             -kPi / 2);
    drawText(cr_, v.title, a.x, a.y - 10 * m_.f, 20 * m_.f, 0, 1, true);
  }

  // The ISO panel's projection: scale and centre that fit the data box, the base disc and
  // the axes, with the axis length, disc radius and tick step they are drawn with.
  struct IsoLayout : IsoView {
    double axis_len = 1;
    double disc_r = 1;
    double step = 1;
  };

  static Vector3d onDisc(double r, double a) {
    return Vector3d(r * std::cos(a), r * std::sin(a), 0);
  }

  IsoLayout fitIso(const PixelRect& area) const {
    IsoLayout iv;
    iv.area = area;
    // Axes run from the origin to beyond the data, the same length for all three. The outline
    // of a dome of radius R is a circle of radius R on screen, while an axis is foreshortened
    // to sqrt(2/3) = 0.82 of its length: 1.3 R gets the arrow heads out of the cloud.
    double reach = 1.0;
    for (size_t i : visible_) reach = std::max(reach, fig_.points_mm[i].norm());
    for (const Polyline3& pl : fig_.overlays) {
      for (const Vector3d& p : pl.points) {
        if (p.allFinite()) reach = std::max(reach, p.norm());
      }
    }
    iv.axis_len = 1.3 * reach;
    // The base plane z = 0 as a disc under the data, a little wider than its footprint: round
    // like the workspace, and narrower on screen than a square would be.
    double footprint = 1.0;
    for (size_t i : visible_) footprint = std::max(footprint, fig_.points_mm[i].head<2>().norm());
    for (const Polyline3& pl : fig_.overlays) {
      for (const Vector3d& p : pl.points) {
        if (p.allFinite()) footprint = std::max(footprint, p.head<2>().norm());
      }
    }
    iv.disc_r = 1.06 * footprint;
    // Fit everything projected: corners of the data box, the base square and the axis tips.
    Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    auto grow = [&](const Vector3d& p) {
      const Vector2d q = isoProject(p);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    };
    for (int c = 0; c < 8; ++c) {
      grow(Vector3d(c & 1 ? bounds_.hi.x() : bounds_.lo.x(),
                    c & 2 ? bounds_.hi.y() : bounds_.lo.y(),
                    c & 4 ? bounds_.hi.z() : bounds_.lo.z()));
    }
    for (int k = 0; k < 3; ++k) grow(iv.axis_len * Vector3d::Unit(k));
    for (int k = 0; k < 72; ++k) grow(onDisc(iv.disc_r, k * kPi / 36));
    const double margin = 30 * m_.f;
    iv.px_per_mm = std::min((iv.area.width - 2 * margin) / std::max(hi.x() - lo.x(), 1e-9),
                            (iv.area.height - 2 * margin) / std::max(hi.y() - lo.y(), 1e-9));
    iv.centre = 0.5 * (lo + hi);
    // Ticks about 60 px apart along the foreshortened axes (sqrt(2/3) of their length).
    iv.step = niceStep(60 * m_.f / (iv.px_per_mm * std::sqrt(2.0 / 3.0)));

    return iv;
  }

  // The base plane z = 0 as a disc with rings every tick step and spokes every 30 degrees.
  void drawIsoBase(const IsoLayout& iv) {
    const auto to_px = [&iv](const Vector3d& p) { return iv.toPx(p); };
    const double disc_r = iv.disc_r, step = iv.step;
    const auto disc_path = [&](double r) {
      for (int k = 0; k <= 144; ++k) {
        const Vector2d q = to_px(onDisc(r, k * kPi / 72));
        k == 0 ? cairo_move_to(cr_, q.x(), q.y()) : cairo_line_to(cr_, q.x(), q.y());
      }
      cairo_close_path(cr_);
    };
    disc_path(disc_r);
    setRgb(cr_, kBaseFill);
    cairo_fill_preserve(cr_);
    setRgb(cr_, {0.72, 0.68, 0.63});
    cairo_set_line_width(cr_, 1.2 * m_.f);
    cairo_stroke(cr_);
    setRgb(cr_, {0.84, 0.82, 0.79});
    cairo_set_line_width(cr_, 1);
    for (double r = step; r < disc_r - 0.2 * step; r += step) {
      disc_path(r);
      cairo_stroke(cr_);
    }
    for (int k = 0; k < 12; ++k) {
      const Vector2d q = to_px(onDisc(disc_r, k * kPi / 6));
      line(cr_, to_px(Vector3d::Zero()).x(), to_px(Vector3d::Zero()).y(), q.x(), q.y());
    }
    {
      // Label under the disc's front edge (the point nearest the viewer), between X and Y.
      const Vector2d front = to_px(onDisc(disc_r, kPi / 4));
      drawText(cr_, "base plane z = 0", front.x(), front.y() + 6 * m_.f, 14 * m_.f, 0.5, 0, false,
               0, kBase);
    }
  }

  // Axes from the origin with arrow heads, tick marks and labels.
  void drawIsoAxes(const IsoLayout& iv) {
    const auto to_px = [&iv](const Vector3d& p) { return iv.toPx(p); };
    const double axis_len = iv.axis_len, step = iv.step;
    const Vector2d o = to_px(Vector3d::Zero());
    const std::array<const char*, 3> names{"X", "Y", "Z"};
    const double label_px = 13 * m_.f;
    for (int k = 0; k < 3; ++k) {
      const Vector2d t = to_px(axis_len * Vector3d::Unit(k));
      setRgb(cr_, kAxisInk);
      cairo_set_line_width(cr_, 1.6 * m_.f);
      line(cr_, o.x(), o.y(), t.x(), t.y());
      const Vector2d d = (t - o).normalized();
      const Vector2d n(-d.y(), d.x());
      const double head = 12 * m_.f;
      const Vector2d b = t - head * d;
      cairo_move_to(cr_, t.x(), t.y());
      cairo_line_to(cr_, b.x() + 0.4 * head * n.x(), b.y() + 0.4 * head * n.y());
      cairo_line_to(cr_, b.x() - 0.4 * head * n.x(), b.y() - 0.4 * head * n.y());
      cairo_close_path(cr_);
      cairo_fill(cr_);
      const Vector2d lp = t + 16 * m_.f * d;
      drawText(cr_, names[static_cast<size_t>(k)], lp.x(), lp.y(), 18 * m_.f, 0.5, 0.5, true);
      // Ticks perpendicular on screen; labels beside them, skipping the origin.
      cairo_set_line_width(cr_, 1.2 * m_.f);
      for (double s = step; s < axis_len - 0.5 * step; s += step) {
        Vector3d p = Vector3d::Zero();
        p[k] = s;
        const Vector2d q = to_px(p);
        const Vector2d side = k == 2 ? Vector2d(1, 0) : n;
        line(cr_, q.x() - 4 * m_.f * side.x(), q.y() - 4 * m_.f * side.y(),
             q.x() + 4 * m_.f * side.x(), q.y() + 4 * m_.f * side.y());
        // Label on the outer side of the axis: left of Z, below X and Y.
        Vector2d away = k == 2 ? Vector2d(-1, 0) : (n.y() > 0 ? n : Vector2d(-n));
        const Vector2d lq = q + 10 * m_.f * away;
        drawText(cr_, tickLabel(s, step), lq.x(), lq.y(), label_px, k == 2 ? 1.0 : 0.5,
                 k == 2 ? 0.5 : 0.0);
      }
    }
  }

  void drawIso(const PixelRect& cell, const PixelRect& area) {
    const IsoLayout iv = fitIso(area);
    const auto to_px = [&iv](const Vector3d& p) { return iv.toPx(p); };
    cairo_save(cr_);
    cairo_rectangle(cr_, cell.x, cell.y + m_.panel_title(), cell.width,
                    cell.height - m_.panel_title());
    cairo_clip(cr_);
    drawIsoBase(iv);
    drawPoints(to_px, isoNearness);
    drawIsoAxes(iv);
    drawOverlays(to_px);
    cairo_restore(cr_);
    drawText(cr_, "(d) ISO view", cell.x + m_.margin_left(), cell.y + m_.panel_title() - 10 * m_.f,
             20 * m_.f, 0, 1, true);
    drawText(cr_, "ticks in mm, view along (1, 1, 1)", cell.x + cell.width - m_.margin_right(),
             cell.y + m_.panel_title() - 10 * m_.f, 13 * m_.f, 1, 1);
  }

  void drawHeader() {
    drawText(cr_, fig_.title, w_ / 2.0, 10 * m_.f, 26 * m_.f, 0.5, 0, true);
    // Legend line: the points and every labelled overlay, centred under the title.
    struct Entry {
      std::string text;
      const Polyline3* overlay;
    };
    std::vector<Entry> entries;
    entries.push_back({fig_.points_label + " (" + std::to_string(visible_.size()) + ")", nullptr});
    for (const Polyline3& pl : fig_.overlays) {
      if (!pl.label.empty()) entries.push_back({pl.label, &pl});
    }
    const double size = 15 * m_.f, sample = 28 * m_.f, gap = 30 * m_.f;
    double total = 0;
    for (const Entry& e : entries) total += sample + 6 * m_.f + textWidth(cr_, e.text, size) + gap;
    total -= gap;
    double x = w_ / 2.0 - total / 2;
    const double y = 48 * m_.f;
    for (const Entry& e : entries) {
      if (e.overlay == nullptr) {
        for (int k = 0; k < 3; ++k) {
          setRgb(cr_, has_values_ ? viridis(0.2 + 0.3 * k) : kPlainPoint, 0.8);
          cairo_arc(cr_, x + sample * (0.2 + 0.3 * k), y, 3 * m_.f, 0, 2 * kPi);
          cairo_fill(cr_);
        }
      } else {
        setRgb(cr_, e.overlay->rgb);
        cairo_set_line_width(cr_, e.overlay->width_px * m_.f);
        line(cr_, x, y, x + sample, y);
      }
      x += sample + 6 * m_.f;
      setRgb(cr_, kAxisInk);
      drawText(cr_, e.text, x, y, size, 0, 0.5);
      x += textWidth(cr_, e.text, size) + gap;
    }
  }

  void drawColourBar(const std::array<PixelRect, 4>& cells) {
    const double top = cells[0].y + m_.panel_title() + cells[0].height * 0.2;
    const double bottom = cells[2].y + cells[2].height - m_.margin_bottom() - cells[2].height * 0.2;
    const double x = cells[1].x + cells[1].width + 16 * m_.f;
    const double bar_w = 22 * m_.f;
    cairo_pattern_t* grad = cairo_pattern_create_linear(0, bottom, 0, top);
    for (int k = 0; k <= 20; ++k) {
      const auto c = viridis(k / 20.0);
      cairo_pattern_add_color_stop_rgb(grad, k / 20.0, c[0], c[1], c[2]);
    }
    cairo_rectangle(cr_, x, top, bar_w, bottom - top);
    cairo_set_source(cr_, grad);
    cairo_fill(cr_);
    cairo_pattern_destroy(grad);
    setRgb(cr_, kAxisInk);
    cairo_set_line_width(cr_, 1);
    cairo_rectangle(cr_, crisp(x), crisp(top), std::round(bar_w), std::round(bottom - top));
    cairo_stroke(cr_);
    const double span = values_.hi - values_.lo;
    const double step = niceStep(span > 0 ? span / 8 : 1.0);  // 5 to 8 labelled ticks
    const double lo = span > 0 ? values_.lo : values_.lo - 0.5;
    const double hi = span > 0 ? values_.hi : values_.hi + 0.5;
    for (double t : ticksIn(lo, hi, step)) {
      const double y = crisp(bottom - (t - lo) / (hi - lo) * (bottom - top));
      line(cr_, x + bar_w, y, x + bar_w + 5 * m_.f, y);
      drawText(cr_, tickLabel(t, step), x + bar_w + 8 * m_.f, y, 14 * m_.f, 0, 0.5);
    }
    // Centred over the bar, but shifted left if a long label would leave the image.
    const double label_w = textWidth(cr_, fig_.value_label, 16 * m_.f);
    const double label_x = std::min(x + bar_w / 2, w_ - m_.outer() / 2 - label_w / 2);
    drawText(cr_, fig_.value_label, label_x, top - 12 * m_.f, 16 * m_.f, 0.5, 1);
  }

  const WorkspaceFigure& fig_;
  cairo_t* cr_;
  int w_, h_;
  Metrics m_;
  bool has_values_ = false;
  std::vector<size_t> visible_;
  Bounds bounds_;
  ValueRange values_;
};

}  // namespace

std::array<double, 3> viridis(double t) {
  // Eleven evenly spaced samples of matplotlib's viridis, interpolated linearly: close enough
  // to the perceptually uniform original for a figure, and readable in greyscale.
  static constexpr std::array<std::array<double, 3>, 11> kStops{{{0.267, 0.005, 0.329},
                                                                 {0.283, 0.141, 0.458},
                                                                 {0.254, 0.265, 0.530},
                                                                 {0.207, 0.372, 0.553},
                                                                 {0.164, 0.471, 0.558},
                                                                 {0.128, 0.567, 0.551},
                                                                 {0.135, 0.659, 0.518},
                                                                 {0.267, 0.749, 0.441},
                                                                 {0.478, 0.821, 0.318},
                                                                 {0.741, 0.873, 0.150},
                                                                 {0.993, 0.906, 0.144}}};
  if (!(t > 0)) t = 0;  // also maps NaN to the low end
  if (t > 1) t = 1;
  const double x = t * 10;
  const size_t i = std::min<size_t>(static_cast<size_t>(x), 9);
  const double a = x - static_cast<double>(i);
  std::array<double, 3> c{};
  for (size_t k = 0; k < 3; ++k) c[k] = (1 - a) * kStops[i][k] + a * kStops[i + 1][k];
  return c;
}

std::array<PixelRect, 4> workspacePanelAreas(const WorkspaceFigure& figure, int width_px,
                                             int height_px) {
  return layoutFor(boundsOf(figure), width_px, height_px, !figure.point_values.empty()).areas;
}

void writeWorkspaceFigure(const WorkspaceFigure& figure, const std::string& png_path, int width_px,
                          int height_px) {
  if (width_px < kMinWidthPx || height_px < kMinHeightPx) {
    throw std::invalid_argument("writeWorkspaceFigure: image size " + std::to_string(width_px) +
                                "x" + std::to_string(height_px) + " below the minimum " +
                                std::to_string(kMinWidthPx) + "x" + std::to_string(kMinHeightPx));
  }
  if (!figure.point_values.empty() && figure.point_values.size() != figure.points_mm.size()) {
    throw std::invalid_argument(
        "writeWorkspaceFigure: " + std::to_string(figure.point_values.size()) +
        " point values for " + std::to_string(figure.points_mm.size()) + " points");
  }
  std::unique_ptr<cairo_surface_t, CairoSurfaceDeleter> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_px, height_px));
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("writeWorkspaceFigure: cannot create the image for " + png_path +
                             ": " + cairo_status_to_string(cairo_surface_status(surface.get())));
  }
  {
    std::unique_ptr<cairo_t, CairoDeleter> cr(cairo_create(surface.get()));
    cairo_set_antialias(cr.get(), CAIRO_ANTIALIAS_BEST);
    FigurePainter(figure, cr.get(), width_px, height_px).paint();
    if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS) {
      throw std::runtime_error("writeWorkspaceFigure: drawing failed for " + png_path + ": " +
                               cairo_status_to_string(cairo_status(cr.get())));
    }
  }
  const cairo_status_t status = cairo_surface_write_to_png(surface.get(), png_path.c_str());
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("writeWorkspaceFigure: cannot write " + png_path + ": " +
                             cairo_status_to_string(status));
  }
}

}  // namespace endo::host
