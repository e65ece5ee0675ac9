/**
 * @file workspace_figure.hpp
 * @brief The paper's four-view workspace figure for `endo workspace`.
 */
#pragma once

#include <string>
#include <vector>

#include "endo/host/workspace.hpp"

namespace endo::tool {

/// Draws tips coloured by height, with the spine at rest for scale, in four views.
void drawWorkspaceFigure(const host::RobotDescription& robot,
                         const std::vector<host::WorkspaceSample>& kept,
                         const host::WorkspaceStats& stats, const std::string& model_text,
                         const std::string& png_path);

}  // namespace endo::tool
