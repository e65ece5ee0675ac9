// cairo is a private dependency of endo_host, so its include directory is not ours: the
// headers sit in /usr/include/cairo and include each other with quotes.
#include <cairo/cairo.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>

#include "endo/host/plot.hpp"

namespace endo::host {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

/// A fresh directory under the test temp dir, removed at the end of the test.
class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("endo_plot_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    // Keep the images for a look when asked to (ENDO_KEEP_PLOTS=1).
    if (std::getenv("ENDO_KEEP_PLOTS") == nullptr) fs::remove_all(dir_);
  }
  fs::path dir_;
};

/// Frees cairo's font caches after the last test, so LeakSanitizer (ENDO_SANITIZE builds) does
/// not report fontconfig patterns that cairo keeps for the process lifetime.
class CairoCacheReset : public ::testing::Environment {
 public:
  void TearDown() override { cairo_debug_reset_static_data(); }
};
const ::testing::Environment* const kCairoCacheReset =
    ::testing::AddGlobalTestEnvironment(new CairoCacheReset);

/// A workspace-like cloud: a hemispherical shell (60..110 mm) above the base plane, slightly
/// skewed towards -Y like the paper's measurement, with the spine at rest along +Z.
WorkspaceFigure syntheticHemisphere(int n = 1728) {
  std::mt19937 rng(2024);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  WorkspaceFigure fig;
  fig.title = "ENDO workspace (synthetic hemisphere)";
  for (int i = 0; i < n; ++i) {
    Vector3d d(g(rng), g(rng), g(rng));
    d.normalize();
    d.z() = std::abs(d.z());
    const double r = 60.0 + 50.0 * std::cbrt(u(rng));
    Vector3d p = r * d;
    p.y() -= 8.0 * d.z();
    fig.points_mm.push_back(p);
    fig.point_values.push_back(p.z());
  }
  fig.value_label = "z (mm)";
  Polyline3 spine;
  for (int k = 0; k <= 10; ++k) spine.points.emplace_back(0, 0, 11.0 * k);
  spine.width_px = 4;
  spine.rgb = {0.85, 0.2, 0.1};
  spine.label = "spine at rest";
  fig.overlays.push_back(spine);
  fig.footer = std::to_string(n) + " synthetic points";
  return fig;
}

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
using Image = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;

Image readPng(const fs::path& path) {
  Image img(cairo_image_surface_create_from_png(path.c_str()));
  EXPECT_EQ(cairo_surface_status(img.get()), CAIRO_STATUS_SUCCESS) << path;
  cairo_surface_flush(img.get());  // before reading its pixels directly
  return img;
}

/// RGB of one pixel of an ARGB32 or RGB24 image.
std::array<int, 3> pixel(cairo_surface_t* img, int x, int y) {
  const unsigned char* row = cairo_image_surface_get_data(img) +
                             static_cast<ptrdiff_t>(y) * cairo_image_surface_get_stride(img);
  uint32_t v;
  std::memcpy(&v, row + 4 * x, 4);
  return {static_cast<int>((v >> 16) & 0xff), static_cast<int>((v >> 8) & 0xff),
          static_cast<int>(v & 0xff)};
}

/// Pixels in the rectangle whose colour is clearly saturated (max - min channel > 60): the
/// axes, grid, text and base plane are grey or brown-grey, only the points (and the colour
/// bar, which is outside the panels) are strongly coloured.
int saturatedPixels(cairo_surface_t* img, const PixelRect& r) {
  int count = 0;
  for (int y = static_cast<int>(r.y) + 2; y < static_cast<int>(r.y + r.height) - 2; ++y) {
    for (int x = static_cast<int>(r.x) + 2; x < static_cast<int>(r.x + r.width) - 2; ++x) {
      const auto c = pixel(img, x, y);
      const int hi = std::max({c[0], c[1], c[2]}), lo = std::min({c[0], c[1], c[2]});
      if (hi - lo > 60) ++count;
    }
  }
  return count;
}

/// Bounding box of pixels close to pure red in the rectangle; width/height -1 if none.
PixelRect redBox(cairo_surface_t* img, const PixelRect& r) {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  for (int y = static_cast<int>(r.y); y < static_cast<int>(r.y + r.height); ++y) {
    for (int x = static_cast<int>(r.x); x < static_cast<int>(r.x + r.width); ++x) {
      const auto c = pixel(img, x, y);
      if (c[0] > 200 && c[1] < 60 && c[2] < 60) {
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
      }
    }
  }
  if (x1 < 0) return {0, 0, -1, -1};
  return {static_cast<double>(x0), static_cast<double>(y0), static_cast<double>(x1 - x0),
          static_cast<double>(y1 - y0)};
}

TEST_F(PlotTest, HemisphereFigureIsAPngOfTheRequestedSizeWithPointsInEveryPanel) {
  const WorkspaceFigure fig = syntheticHemisphere();
  const fs::path png = dir_ / "workspace.png";
  writeWorkspaceFigure(fig, png.string());
  ASSERT_TRUE(fs::exists(png));
  // PNG signature, then read back with cairo.
  std::ifstream in(png, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const Image img = readPng(png);
  ASSERT_EQ(cairo_image_surface_get_width(img.get()), 1600);
  ASSERT_EQ(cairo_image_surface_get_height(img.get()), 1400);
  const auto areas = workspacePanelAreas(fig, 1600, 1400);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_GT(saturatedPixels(img.get(), areas[i]), 2000) << "panel " << i;
  }
}

TEST_F(PlotTest, PanelsWithoutPointsHaveNoColouredPixels) {
  // The counterpart of the test above: it shows the saturated pixels come from the points.
  WorkspaceFigure fig = syntheticHemisphere();
  fig.points_mm.clear();
  fig.point_values.clear();
  fig.overlays.clear();
  const fs::path png = dir_ / "empty.png";
  writeWorkspaceFigure(fig, png.string(), 1000, 900);
  const Image img = readPng(png);
  EXPECT_EQ(cairo_image_surface_get_width(img.get()), 1000);
  EXPECT_EQ(cairo_image_surface_get_height(img.get()), 900);
  for (const PixelRect& r : workspacePanelAreas(fig, 1000, 900)) {
    EXPECT_EQ(saturatedPixels(img.get(), r), 0);
  }
}

TEST_F(PlotTest, PlainPointsWithoutValuesAndOtherSizes) {
  WorkspaceFigure fig = syntheticHemisphere(20000);
  fig.point_values.clear();
  const fs::path png = dir_ / "plain.png";
  writeWorkspaceFigure(fig, png.string(), 800, 700);
  const Image img = readPng(png);
  EXPECT_EQ(cairo_image_surface_get_width(img.get()), 800);
  EXPECT_EQ(cairo_image_surface_get_height(img.get()), 700);
  for (const PixelRect& r : workspacePanelAreas(fig, 800, 700)) {
    EXPECT_GT(saturatedPixels(img.get(), r), 1000);
  }
}

TEST_F(PlotTest, EqualAspectAndOneScaleInTheOrthographicPanels) {
  // A red cube-like frame, 100 mm in X, Y and Z: every orthographic view shows a square of the
  // same size in pixels.
  WorkspaceFigure fig;
  Polyline3 box;
  box.rgb = {1, 0, 0};
  box.width_px = 2;
  for (const Vector3d& p :
       {Vector3d(-50, -50, 0), Vector3d(50, -50, 0), Vector3d(50, 50, 0), Vector3d(-50, 50, 0),
        Vector3d(-50, -50, 0), Vector3d(-50, -50, 100), Vector3d(50, 50, 100)}) {
    box.points.push_back(p);
  }
  fig.overlays.push_back(box);
  // Unequal extents elsewhere, so the panels are not simply all fitted to the same range.
  fig.points_mm = {Vector3d(-140, 0, 0), Vector3d(0, 30, 20), Vector3d(10, -20, 120)};
  const fs::path png = dir_ / "aspect.png";
  writeWorkspaceFigure(fig, png.string());
  const Image img = readPng(png);
  const auto areas = workspacePanelAreas(fig, 1600, 1400);
  std::array<PixelRect, 3> boxes;
  for (size_t i = 0; i < 3; ++i) {
    boxes[i] = redBox(img.get(), areas[i]);
    ASSERT_GT(boxes[i].width, 50) << "panel " << i;
    EXPECT_NEAR(boxes[i].width, boxes[i].height, 2.0) << "panel " << i;
    EXPECT_NEAR(boxes[i].width, boxes[0].width, 2.0) << "panel " << i;
  }
}

TEST_F(PlotTest, UnwritablePathThrowsWithThePath) {
  const std::string bad = (dir_ / "no_such_dir" / "figure.png").string();
  try {
    writeWorkspaceFigure(syntheticHemisphere(50), bad);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(bad));
}

TEST_F(PlotTest, RejectsMismatchedValuesAndTinyImages) {
  WorkspaceFigure fig = syntheticHemisphere(50);
  fig.point_values.pop_back();
  EXPECT_THROW(writeWorkspaceFigure(fig, (dir_ / "a.png").string()), std::invalid_argument);
  EXPECT_THROW(writeWorkspaceFigure(syntheticHemisphere(50), (dir_ / "b.png").string(), 100, 100),
               std::invalid_argument);
}

TEST_F(PlotTest, NonFinitePointsAreSkipped) {
  WorkspaceFigure fig = syntheticHemisphere(200);
  fig.points_mm[3] = Vector3d(NAN, 0, 0);
  fig.point_values[5] = INFINITY;
  const fs::path png = dir_ / "nan.png";
  EXPECT_NO_THROW(writeWorkspaceFigure(fig, png.string(), 800, 700));
  EXPECT_TRUE(fs::exists(png));
}

TEST(Viridis, EndsAndMonotoneLightness) {
  const auto lo = viridis(0), hi = viridis(1);
  EXPECT_NEAR(lo[0], 0.267, 1e-3);
  EXPECT_NEAR(hi[1], 0.906, 1e-3);
  EXPECT_EQ(viridis(-3), lo);
  EXPECT_EQ(viridis(7), hi);
  // Perceived brightness rises along the map: what makes it readable in greyscale.
  double previous = -1;
  for (int k = 0; k <= 50; ++k) {
    const auto c = viridis(k / 50.0);
    const double luma = 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    EXPECT_GT(luma, previous) << k;
    previous = luma;
  }
}

}  // namespace
}  // namespace endo::host
