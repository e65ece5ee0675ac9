/**
 * @file hull.hpp
 * @brief 3D convex hull of a point cloud (Qhull), for workspace volume statistics.
 *
 * The hull is Qhull's (reentrant libqhull_r, default options): it merges coplanar and
 * near-coplanar facets to its own roundoff (about 1e-14 of the coordinates), so duplicates,
 * points inside a face and points on an edge are never vertices, only the extreme corners are.
 * The result is triangulated: `facets` counts triangles, and a planar face of the hull (a cube
 * side) is made of several triangles. `planar_faces` merges adjacent triangles that lie in one
 * plane to within 1e-11 S (S: the cloud's size plus its largest coordinate magnitude), so a
 * cube gives facets = 12 and planar_faces = 6.
 *
 * Degenerate input (fewer than 4 points, all the same point, collinear or coplanar to
 * Qhull's precision) has no volume: an empty mesh and `degenerate = true`, never an error.
 */
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace endo::host {

/// Size and shape statistics of a convex hull. All zero for degenerate input.
struct HullStats {
  double volume_mm3 = 0;        ///< enclosed volume
  int facets = 0;               ///< triangles of the hull's triangulation
  int vertices = 0;             ///< input points that are corners of the hull
  int planar_faces = 0;         ///< facets after merging adjacent coplanar triangles
  double surface_area_mm2 = 0;  ///< area of the hull's boundary
  bool degenerate = false;      ///< true when the points span no volume (< 4 non-coplanar)
};

/// A triangulated convex hull: triangles index into `vertices`, counter-clockwise seen from
/// outside, so (b - a) x (c - a) is the outward normal.
struct HullMesh {
  std::vector<Eigen::Vector3d> vertices;      ///< hull corners, in no particular order
  std::vector<int> input_index;               ///< for each vertex, its index in the input points
  std::vector<std::array<int, 3>> triangles;  ///< outward-oriented facets
};

/**
 * Triangulated convex hull of the points (Qhull).
 * @param points_mm any number of points; duplicates and coplanar points are allowed
 * @return the hull, or an empty mesh when the points span no volume
 * @throws std::invalid_argument if a coordinate is NaN or infinite
 * @throws std::runtime_error if Qhull fails for another reason (its message included)
 */
HullMesh convexHullMesh(const std::vector<Eigen::Vector3d>& points_mm);

/**
 * Volume, facet and vertex counts of the convex hull of the points.
 * Degenerate input (fewer than 4 non-coplanar points, within tolerance) gives volume 0, zero
 * counts and `degenerate = true`.
 * @throws std::invalid_argument if a coordinate is NaN or infinite
 */
HullStats convexHull(const std::vector<Eigen::Vector3d>& points_mm);

/// Statistics of an already computed hull mesh (volume, area, counts, coplanar merging).
HullStats hullStats(const HullMesh& mesh);

}  // namespace endo::host
