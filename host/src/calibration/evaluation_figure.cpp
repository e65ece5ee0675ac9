// The evaluation figures: four views (plot.hpp's workspace figure) of measured tips and their
// predictions, and a chart of the error distribution and the error along the recording.
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "endo/host/calibration/evaluation.hpp"
#include "endo/host/plot.hpp"

namespace endo::host::calibration {

namespace {

const std::array<double, 3> kModelColours[3] = {
    {0.12, 0.47, 0.71}, {1.0, 0.5, 0.05}, {0.17, 0.63, 0.17}};

std::string errorsPath(const std::string& png_path) {
  const size_t dot = png_path.rfind('.');
  const size_t slash = png_path.rfind('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return png_path + "-errors.png";
  return png_path.substr(0, dot) + "-errors" + png_path.substr(dot);
}

void text(cairo_t* cr, const std::string& s, double x, double y, double size, double anchor_x = 0) {
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, s.c_str(), &ext);
  cairo_move_to(cr, x - anchor_x * ext.x_advance, y);
  cairo_show_text(cr, s.c_str());
}

// Axes box with ticks from 0..x_max and 0..y_max, returns the transform into the box.
struct Chart {
  double x0, y0, w, h, x_max, y_max;
  double px(double x) const { return x0 + w * x / x_max; }
  double py(double y) const { return y0 + h - h * y / y_max; }
};

double niceMax(double v) {
  if (v <= 0) return 1;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= v) return m * p;
  return 10 * p;
}

void drawAxes(cairo_t* cr, const Chart& c, const std::string& x_label, const std::string& y_label,
              const std::string& title) {
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1.5);
  cairo_rectangle(cr, c.x0, c.y0, c.w, c.h);
  cairo_stroke(cr);
  for (int i = 0; i <= 5; ++i) {
    const double xv = c.x_max * i / 5, yv = c.y_max * i / 5;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", xv);
    text(cr, buf, c.px(xv), c.y0 + c.h + 22, 16, 0.5);
    std::snprintf(buf, sizeof buf, "%g", yv);
    text(cr, buf, c.x0 - 8, c.py(yv) + 5, 16, 1.0);
  }
  text(cr, x_label, c.x0 + c.w / 2, c.y0 + c.h + 48, 18, 0.5);
  text(cr, y_label, c.x0, c.y0 - 10, 18, 0.0);
  text(cr, title, c.x0 + c.w / 2, c.y0 - 34, 20, 0.5);
}

void writeErrorChart(const Dataset& data, const std::vector<ModelScore>& scores,
                     const std::string& path) {
  const int width = 1600, height = 1100;
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), &cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> owner(cairo_create(surface.get()),
                                                           &cairo_destroy);
  cairo_t* cr = owner.get();
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  // Offset-removed error per row (each row against its own set's mean offset: "all").
  std::vector<std::vector<double>> errors(scores.size());
  double e_max = 0;
  for (size_t m = 0; m < scores.size(); ++m) {
    const SetScore* all = scores[m].set("all");
    const Eigen::Vector3d off = all ? all->mean_offset_mm : Eigen::Vector3d::Zero();
    for (size_t i = 0; i < data.rows.size(); ++i) {
      const TipPrediction& p = scores[m].predictions[i];
      errors[m].push_back(p.ok ? (data.rows[i].tip_mm - p.point_mm - off).norm() : NAN);
      if (p.ok) e_max = std::max(e_max, errors[m].back());
    }
  }
  e_max = niceMax(e_max);
  // Histogram.
  const int bins = 40;
  std::vector<std::vector<int>> counts(scores.size(), std::vector<int>(bins, 0));
  int c_max = 1;
  for (size_t m = 0; m < scores.size(); ++m) {
    for (double e : errors[m]) {
      if (!std::isfinite(e)) continue;
      const int b = std::min(bins - 1, static_cast<int>(e / e_max * bins));
      c_max = std::max(c_max, ++counts[m][static_cast<size_t>(b)]);
    }
  }
  const Chart hist{110, 90, 1380, 380, e_max, niceMax(c_max)};
  drawAxes(cr, hist, "tip error after removing the mean offset (mm)", "rows",
           "Error histogram (" + std::to_string(data.rows.size()) + " rows)");
  for (size_t m = 0; m < scores.size(); ++m) {
    const auto& rgb = kModelColours[m % 3];
    cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], 0.9);
    cairo_set_line_width(cr, 2.5);
    cairo_move_to(cr, hist.px(0), hist.py(0));
    for (int b = 0; b < bins; ++b) {
      const double xa = e_max * b / bins, xb = e_max * (b + 1) / bins;
      cairo_line_to(cr, hist.px(xa), hist.py(counts[m][static_cast<size_t>(b)]));
      cairo_line_to(cr, hist.px(xb), hist.py(counts[m][static_cast<size_t>(b)]));
    }
    cairo_line_to(cr, hist.px(e_max), hist.py(0));
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, 1120, 110 + 26.0 * static_cast<double>(m), 18, 18);
    cairo_fill(cr);
    const SetScore* all = scores[m].set("all");
    char label[128];
    std::snprintf(label, sizeof label, "%s: RMSE %.2f mm, %d failed",
                  shapeModelName(scores[m].model), all ? all->offset.rmse_mm : 0.0,
                  all ? all->failed : 0);
    text(cr, label, 1145, 125 + 26.0 * static_cast<double>(m), 16);
  }
  // Error over the recording (row order), held-out rows shaded.
  const Chart time{110, 620, 1380, 380, niceMax(static_cast<double>(data.rows.size())), e_max};
  for (size_t i = 0; i < data.rows.size(); ++i) {
    if (data.rows[i].split == Split::kTrain) continue;
    cairo_set_source_rgb(cr, 0.92, 0.92, 0.92);
    cairo_rectangle(cr, time.px(static_cast<double>(i)), time.y0,
                    std::max(1.0, time.w / time.x_max), time.h);
    cairo_fill(cr);
  }
  drawAxes(cr, time, "row (grey: held-out rows)", "error (mm)", "Error along the recording");
  for (size_t m = 0; m < scores.size(); ++m) {
    const auto& rgb = kModelColours[m % 3];
    cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], 0.8);
    cairo_set_line_width(cr, 1.2);
    bool open = false;
    for (size_t i = 0; i < errors[m].size(); ++i) {
      if (!std::isfinite(errors[m][i])) {
        open = false;
        continue;
      }
      const double x = time.px(static_cast<double>(i)), y = time.py(errors[m][i]);
      if (open)
        cairo_line_to(cr, x, y);
      else
        cairo_move_to(cr, x, y);
      open = true;
    }
    cairo_stroke(cr);
  }
  if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) throw std::runtime_error(path + ": drawing failed");
  if (cairo_surface_write_to_png(surface.get(), path.c_str()) != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error(path + ": cannot write");
  }
}

}  // namespace

void writeEvaluationFigures(const RobotDescription& robot, const Dataset& data,
                            const std::vector<ModelScore>& scores, const std::string& png_path) {
  WorkspaceFigure fig;
  fig.title = robot.name + ": measured tips (coloured by error) and predictions";
  const ModelScore* first = scores.empty() ? nullptr : &scores.front();
  std::string legend;
  for (size_t m = 0; m < scores.size(); ++m) {
    legend += (m ? ", " : "") + std::string(shapeModelName(scores[m].model));
  }
  for (size_t i = 0; i < data.rows.size(); ++i) {
    fig.points_mm.push_back(data.rows[i].tip_mm);
    if (first) {
      const TipPrediction& p = first->predictions[i];
      fig.point_values.push_back(
          p.ok ? (data.rows[i].tip_mm - first->registration.apply(p.point_mm)).norm() : 0.0);
    }
  }
  fig.points_label = "measured tips";
  fig.value_label =
      first ? std::string(shapeModelName(first->model)) + " error after rigid registration (mm)"
            : "";
  // One short line from every measured tip to each model's registered prediction (thinned to
  // at most 400 rows so the views stay readable).
  const size_t step = std::max<size_t>(1, data.rows.size() / 400);
  for (size_t m = 0; m < scores.size(); ++m) {
    for (size_t i = 0; i < data.rows.size(); i += step) {
      const TipPrediction& p = scores[m].predictions[i];
      if (!p.ok) continue;
      Polyline3 l;
      l.points = {data.rows[i].tip_mm, scores[m].registration.apply(p.point_mm)};
      l.width_px = 1;
      l.rgb = kModelColours[m % 3];
      if (i == 0) l.label = std::string(shapeModelName(scores[m].model)) + " prediction";
      fig.overlays.push_back(std::move(l));
    }
  }
  fig.footer = data.source + ": " + std::to_string(data.rows.size()) + " rows; models " + legend +
               "; lines join each measured tip to its prediction";
  writeWorkspaceFigure(fig, png_path);
  writeErrorChart(data, scores, errorsPath(png_path));
}

}  // namespace endo::host::calibration
