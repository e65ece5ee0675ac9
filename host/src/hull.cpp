// Convex hulls by Qhull (reentrant libqhull_r, Debian libqhull-dev): the hull itself is
// Qhull's, with its own precision handling (merged facets for coplanar and near-coplanar
// points, duplicates never vertices); this file only turns its facets into a triangle mesh
// and sums volume, area and planar faces.
#include "endo/host/hull.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace endo::host {
namespace {

using Eigen::Vector3d;

/// Distance below which a point counts as on a plane: relative to both the size of the cloud
/// and the magnitude of its coordinates, because rounding in the plane tests grows with the
/// latter (a small cloud far from the origin). Negative for an empty cloud.
double toleranceFor(const std::vector<Vector3d>& points) {
  if (points.empty()) return -1;
  Vector3d lo = points[0], hi = points[0];
  double max_abs = 0;
  for (const Vector3d& q : points) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
    max_abs = std::max(max_abs, q.cwiseAbs().maxCoeff());
  }
  return 1e-11 * ((hi - lo).maxCoeff() + max_abs);
}

/// Plane of a mesh triangle: unit outward normal and offset.
struct Plane {
  Vector3d normal;
  double offset;
};

Plane planeOf(const HullMesh& mesh, const std::array<int, 3>& t) {
  const Vector3d& a = mesh.vertices[static_cast<size_t>(t[0])];
  const Vector3d& b = mesh.vertices[static_cast<size_t>(t[1])];
  const Vector3d& c = mesh.vertices[static_cast<size_t>(t[2])];
  const Vector3d n = (b - a).cross(c - a).normalized();
  return {n, n.dot((a + b + c) / 3.0)};
}

/// Whether triangle t lies in plane p (same side facing out), to the hull's own tolerance.
/// A distance test rather than an angle between normals: for a large, very flat hull a small
/// angle still means a real fold of many tolerances.
bool inPlane(const HullMesh& mesh, const Plane& p, const std::array<int, 3>& t, double eps) {
  if (planeOf(mesh, t).normal.dot(p.normal) <= 0) return false;
  for (int v : t) {
    if (std::abs(p.normal.dot(mesh.vertices[static_cast<size_t>(v)]) - p.offset) > eps) {
      return false;
    }
  }
  return true;
}

/// Qhull's messages go to a memory stream, so that an error is reported in the exception
/// (and nothing is printed on stderr).
class MessageStream {
 public:
  MessageStream() : file_(open_memstream(&text_, &size_)) {}
  ~MessageStream() {
    if (file_) std::fclose(file_);
    std::free(text_);
  }
  MessageStream(const MessageStream&) = delete;
  MessageStream& operator=(const MessageStream&) = delete;
  FILE* file() const { return file_; }
  std::string text() {
    if (!file_) return "";
    std::fflush(file_);
    return std::string(text_, size_);
  }

 private:
  char* text_ = nullptr;
  size_t size_ = 0;
  FILE* file_;
};

/// One Qhull run; frees Qhull's memory whatever happens.
class Qhull {
 public:
  explicit Qhull(FILE* err) { qh_zero(&qh_, err); }
  ~Qhull() {
    int curlong = 0, totlong = 0;
    qh_freeqhull(&qh_, !qh_ALL);
    qh_memfreeshort(&qh_, &curlong, &totlong);
  }
  Qhull(const Qhull&) = delete;
  Qhull& operator=(const Qhull&) = delete;
  qhT* get() { return &qh_; }

 private:
  qhT qh_;
};

/// The triangles of Qhull's hull, outward-oriented, with the vertices they use.
HullMesh meshOf(qhT* qh) {
  HullMesh mesh;
  std::unordered_map<int, int> index_of_point;  // Qhull point id -> mesh vertex
  vertexT *vertex, **vertexp;
  // Qhull's FORALLfacets, written out (cppcheck cannot see through the macro).
  for (facetT* facet = qh->facet_list; facet && facet->next; facet = facet->next) {
    if (facet->visible || qh_setsize(qh, facet->vertices) != 3) continue;
    std::array<int, 3> t{};
    int n = 0;
    FOREACHvertex_(facet->vertices) {
      // cppcheck-suppress legacyUninitvar ; vertex is set by Qhull's FOREACHvertex_ macro
      const int id = qh_pointid(qh, vertex->point);
      auto [it, added] = index_of_point.emplace(id, static_cast<int>(mesh.vertices.size()));
      if (added) {
        mesh.vertices.emplace_back(vertex->point[0], vertex->point[1], vertex->point[2]);
        mesh.input_index.push_back(id);
      }
      t[static_cast<size_t>(n++)] = it->second;
    }
    // Qhull's vertex order follows its own orientation flag; the facet normal says which way
    // is out, so orient by it.
    const Vector3d& a = mesh.vertices[static_cast<size_t>(t[0])];
    const Vector3d cross = (mesh.vertices[static_cast<size_t>(t[1])] - a)
                               .cross(mesh.vertices[static_cast<size_t>(t[2])] - a);
    if (cross.dot(Vector3d(facet->normal[0], facet->normal[1], facet->normal[2])) < 0) {
      std::swap(t[1], t[2]);
    }
    mesh.triangles.push_back(t);
  }
  return mesh;
}

}  // namespace

HullMesh convexHullMesh(const std::vector<Eigen::Vector3d>& points_mm) {
  for (const Eigen::Vector3d& q : points_mm) {
    if (!q.allFinite()) throw std::invalid_argument("convexHull: non-finite point coordinate");
  }
  if (points_mm.size() < 4) return {};  // no volume: the defined answer for degenerate input
  std::vector<coordT> xyz;
  xyz.reserve(3 * points_mm.size());
  for (const Vector3d& q : points_mm) xyz.insert(xyz.end(), {q.x(), q.y(), q.z()});
  MessageStream messages;
  Qhull qhull(messages.file());
  qhT* qh = qhull.get();
  // Every point the same: Qhull needs a width to scale its precision by, so answer here.
  Vector3d lo = points_mm.front(), hi = lo;
  for (const Vector3d& q : points_mm) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  if ((hi - lo).maxCoeff() <= 0) return {};
  // Default options: Qhull merges coplanar and near-coplanar facets ('C-0', 'Qx' in 3-d), so
  // duplicates and points inside a face or on an edge (to its roundoff, about 1e-14 of the
  // coordinates) are not vertices; the merged facets are then triangulated for the mesh.
  char options[] = "qhull";
  const int status = qh_new_qhull(qh, 3, static_cast<int>(points_mm.size()), xyz.data(), False,
                                  options, nullptr, messages.file());
  if (status == qh_ERRsingular) return {};  // flat, collinear or one point: no volume
  if (status != qh_ERRnone) {
    throw std::runtime_error("convexHull: Qhull failed (" + std::to_string(status) +
                             "): " + messages.text());
  }
  qh_triangulate(qh);
  return meshOf(qh);
}

HullStats hullStats(const HullMesh& mesh) {
  HullStats stats;
  if (mesh.triangles.empty()) {
    stats.degenerate = true;
    return stats;
  }
  stats.facets = static_cast<int>(mesh.triangles.size());
  stats.vertices = static_cast<int>(mesh.vertices.size());
  // Signed tetrahedra from a reference point to each facet. A hull vertex as reference rather
  // than the origin keeps the terms small for clouds far from the origin (less cancellation).
  const Eigen::Vector3d& o = mesh.vertices.front();
  const double eps = toleranceFor(mesh.vertices);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[static_cast<size_t>(t[0])] - o;
    const Eigen::Vector3d b = mesh.vertices[static_cast<size_t>(t[1])] - o;
    const Eigen::Vector3d c = mesh.vertices[static_cast<size_t>(t[2])] - o;
    stats.volume_mm3 += a.dot(b.cross(c)) / 6.0;
    const Eigen::Vector3d n = (b - a).cross(c - a);
    stats.surface_area_mm2 += 0.5 * n.norm();
  }
  // Merge triangles sharing an edge that lie in one plane, to tolerance (union-find).
  std::vector<int> parent(mesh.triangles.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&parent](int i) {
    while (parent[static_cast<size_t>(i)] != i) {
      parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
      i = parent[static_cast<size_t>(i)];
    }
    return i;
  };
  std::unordered_map<long long, int> edge_owner;
  const long long nv = static_cast<long long>(mesh.vertices.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (int e = 0; e < 3; ++e) {
      const long long a = mesh.triangles[f][static_cast<size_t>(e)];
      const long long b = mesh.triangles[f][static_cast<size_t>((e + 1) % 3)];
      const auto other = edge_owner.find(b * nv + a);
      if (other != edge_owner.end()) {
        const auto& g = mesh.triangles[static_cast<size_t>(other->second)];
        if (inPlane(mesh, planeOf(mesh, mesh.triangles[f]), g, eps) &&
            inPlane(mesh, planeOf(mesh, g), mesh.triangles[f], eps)) {
          parent[static_cast<size_t>(root(static_cast<int>(f)))] = root(other->second);
        }
      } else {
        edge_owner[a * nv + b] = static_cast<int>(f);
      }
    }
  }
  for (size_t f = 0; f < parent.size(); ++f) {
    if (root(static_cast<int>(f)) == static_cast<int>(f)) ++stats.planar_faces;
  }
  return stats;
}

HullStats convexHull(const std::vector<Eigen::Vector3d>& points_mm) {
  return hullStats(convexHullMesh(points_mm));
}

}  // namespace endo::host
