#include "workspace_figure.hpp"

#include <cstdio>

#include "endo/host/kinematics.hpp"
#include "endo/host/plot.hpp"

namespace endo::tool {

void drawWorkspaceFigure(const host::RobotDescription& robot,
                         const std::vector<host::WorkspaceSample>& kept,
                         const host::WorkspaceStats& stats, const std::string& model_text,
                         const std::string& png_path) {
  host::WorkspaceFigure figure;
  figure.title = "Workspace of " + robot.name + " (" + model_text + ")";
  for (const host::WorkspaceSample& s : kept) {
    figure.points_mm.push_back(s.tip_mm);
    figure.point_values.push_back(s.tip_mm.z());
  }
  figure.value_label = "tip height z (mm)";
  // The spine at rest, drawn for scale as in the paper's figure.
  host::Polyline3 spine;
  spine.points = host::backbonePolyline(robot.core, straightPose(), 1);
  spine.width_px = 6;
  spine.rgb = {0.85, 0.25, 0.15};
  spine.label = "spine at rest";
  figure.overlays.push_back(spine);
  char footer[256];
  std::snprintf(footer, sizeof footer,
                "%d of %d motions reached, %d skipped below the base plane; max reach %.1f mm; "
                "convex hull %.1f cm^3",
                stats.reached, stats.composed, stats.skipped_below_base, stats.max_reach_mm,
                stats.hull_volume_mm3 / 1000.0);
  figure.footer = footer;
  host::writeWorkspaceFigure(figure, png_path);
}

}  // namespace endo::tool
