#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <map>
#include <random>
#include <stdexcept>

#include "endo/host/hull.hpp"

namespace endo::host {
namespace {

using Eigen::Vector3d;

std::vector<Vector3d> cubeCorners(double side, const Vector3d& origin = Vector3d::Zero()) {
  std::vector<Vector3d> pts;
  for (int i = 0; i < 8; ++i) {
    pts.push_back(origin + side * Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  }
  return pts;
}

std::vector<Vector3d> randomInBall(int n, double radius, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vector3d> pts;
  while (static_cast<int>(pts.size()) < n) {
    const Vector3d q(u(rng), u(rng), u(rng));
    if (q.squaredNorm() <= 1.0) pts.push_back(radius * q);
  }
  return pts;
}

std::vector<Vector3d> randomOnSphere(int n, double radius, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.push_back(radius * Vector3d(g(rng), g(rng), g(rng)).normalized());
  return pts;
}

/// Checks the mesh is a closed, consistently oriented surface that contains every input point:
/// each directed edge appears once and its reverse once, and no input point is above any facet.
void expectValidHull(const HullMesh& mesh, const std::vector<Vector3d>& input, double tol) {
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : mesh.triangles) {
    for (int e = 0; e < 3; ++e) ++edges[{t[e], t[(e + 1) % 3]}];
  }
  for (const auto& [edge, count] : edges) {
    ASSERT_EQ(count, 1) << "edge " << edge.first << "-" << edge.second << " repeated";
    ASSERT_EQ(edges.count({edge.second, edge.first}), 1u) << "open edge";
  }
  // Points x facets is tens of millions of tests: plain doubles in the inner loop, because the
  // sanitizer pass builds with -O0, where Eigen expressions are two orders slower.
  std::vector<double> xyz;
  xyz.reserve(3 * input.size());
  for (const Vector3d& q : input) xyz.insert(xyz.end(), {q.x(), q.y(), q.z()});
  for (const auto& t : mesh.triangles) {
    const Vector3d& a = mesh.vertices[t[0]];
    const Vector3d n = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a);
    ASSERT_GT(n.norm(), 0.0) << "zero-area facet";
    const Vector3d unit = n.normalized();
    const double nx = unit.x(), ny = unit.y(), nz = unit.z(), limit = unit.dot(a) + tol;
    double worst = -HUGE_VAL;
    for (size_t i = 0; i < xyz.size(); i += 3) {
      worst = std::max(worst, nx * xyz[i] + ny * xyz[i + 1] + nz * xyz[i + 2]);
    }
    ASSERT_LE(worst, limit) << "a point is outside a facet";
  }
  ASSERT_EQ(mesh.vertices.size(), mesh.input_index.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    ASSERT_EQ(mesh.vertices[i], input[mesh.input_index[i]]);
  }
}

TEST(Hull, UnitCubeTwelveTrianglesSixPlanarFaces) {
  const auto pts = cubeCorners(1.0);
  const HullStats s = convexHull(pts);
  EXPECT_NEAR(s.volume_mm3, 1.0, 1e-12);
  EXPECT_NEAR(s.surface_area_mm2, 6.0, 1e-12);
  EXPECT_EQ(s.vertices, 8);
  EXPECT_EQ(s.facets, 12);
  EXPECT_EQ(s.planar_faces, 6);
  EXPECT_FALSE(s.degenerate);
  expectValidHull(convexHullMesh(pts), pts, 1e-12);
}

TEST(Hull, CubeFarFromOriginKeepsItsVolume) {
  // Coordinates of 1e4 mm with a 1 mm cube: the tolerance must follow the coordinates.
  const auto pts = cubeCorners(1.0, Vector3d(1e4, -2e4, 3e4));
  const HullStats s = convexHull(pts);
  EXPECT_NEAR(s.volume_mm3, 1.0, 1e-9);
  EXPECT_EQ(s.vertices, 8);
  EXPECT_EQ(s.facets, 12);
}

TEST(Hull, DenseCubeGridOnlyCornersAreVertices) {
  // 11^3 lattice points: most lie on faces, edges or inside, exactly coplanar with facets.
  std::vector<Vector3d> pts;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (int k = 0; k <= 10; ++k) pts.emplace_back(2.0 * i, 2.0 * j, 2.0 * k);
  std::shuffle(pts.begin(), pts.end(), std::mt19937(7));
  const HullStats s = convexHull(pts);
  EXPECT_NEAR(s.volume_mm3, 8000.0, 1e-8);
  EXPECT_EQ(s.vertices, 8);
  EXPECT_EQ(s.facets, 12);
  EXPECT_EQ(s.planar_faces, 6);
  expectValidHull(convexHullMesh(pts), pts, 1e-9);
}

TEST(Hull, TetrahedronIsExact) {
  std::vector<Vector3d> pts{{0, 0, 0}, {3, 0, 0}, {0, 4, 0}, {0, 0, 5}};
  // Interior points and points on an edge must not change anything.
  pts.emplace_back(0.5, 0.5, 0.5);
  pts.emplace_back(1.5, 0, 0);
  pts.emplace_back(0.2, 0.3, 0.1);
  const HullStats s = convexHull(pts);
  EXPECT_NEAR(s.volume_mm3, 3.0 * 4.0 * 5.0 / 6.0, 1e-12);
  EXPECT_EQ(s.vertices, 4);
  EXPECT_EQ(s.facets, 4);
  EXPECT_EQ(s.planar_faces, 4);
}

TEST(Hull, DuplicatesChangeNothing) {
  std::vector<Vector3d> pts;
  for (int copy = 0; copy < 5; ++copy) {
    for (const Vector3d& q : cubeCorners(3.0)) pts.push_back(q);
  }
  std::shuffle(pts.begin(), pts.end(), std::mt19937(3));
  const HullStats s = convexHull(pts);
  EXPECT_NEAR(s.volume_mm3, 27.0, 1e-12);
  EXPECT_EQ(s.vertices, 8);
  EXPECT_EQ(s.facets, 12);
  expectValidHull(convexHullMesh(pts), pts, 1e-12);
}

TEST(Hull, DegenerateInputGivesZeroVolume) {
  EXPECT_TRUE(convexHull({}).degenerate);
  EXPECT_TRUE(convexHull({{1, 2, 3}}).degenerate);
  EXPECT_TRUE(convexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}).degenerate);
  // Many points, but all on one tilted plane, or all on one line, or all the same point.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-50, 50);
  std::vector<Vector3d> plane, line, same;
  const Vector3d e1 = Vector3d(1, 2, 3).normalized(), e2 = Vector3d(3, 0, -1).normalized();
  for (int i = 0; i < 500; ++i) {
    plane.push_back(Vector3d(5, 6, 7) + u(rng) * e1 + u(rng) * e2);
    line.push_back(Vector3d(1, 1, 1) + u(rng) * e1);
    same.emplace_back(4, 4, 4);
  }
  for (const auto* pts : {&plane, &line, &same}) {
    const HullStats s = convexHull(*pts);
    EXPECT_TRUE(s.degenerate);
    EXPECT_EQ(s.volume_mm3, 0.0);
    EXPECT_EQ(s.facets, 0);
    EXPECT_EQ(s.vertices, 0);
  }
  // One point off the plane makes it a proper (thin) solid again.
  plane.push_back(Vector3d(5, 6, 7) + 2.0 * e1.cross(e2));
  const HullStats s = convexHull(plane);
  EXPECT_FALSE(s.degenerate);
  EXPECT_GT(s.volume_mm3, 0.0);
  expectValidHull(convexHullMesh(plane), plane, 1e-8);
}

TEST(Hull, RejectsNonFiniteCoordinates) {
  EXPECT_THROW(convexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, std::nan("")}}),
               std::invalid_argument);
  EXPECT_THROW(convexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, HUGE_VAL}}),
               std::invalid_argument);
}

TEST(Hull, RandomBallVolumeApproachesSphere) {
  const double r = 50.0;
  const double sphere = 4.0 / 3.0 * M_PI * r * r * r;
  const auto pts = randomInBall(20000, r, 42);
  double previous = 0;
  // Nested prefixes: the hull of a superset contains the hull of the subset, so volumes grow;
  // all stay below the ball. Lower bounds leave room above the expected n^(-2/3) deficit.
  const std::vector<std::pair<int, double>> steps{{100, 0.55}, {1000, 0.82}, {20000, 0.96}};
  for (const auto& [n, min_fraction] : steps) {
    const std::vector<Vector3d> sub(pts.begin(), pts.begin() + n);
    const HullStats s = convexHull(sub);
    EXPECT_LT(s.volume_mm3, sphere) << n;
    EXPECT_GT(s.volume_mm3, min_fraction * sphere) << n;
    EXPECT_GT(s.volume_mm3, previous) << n;
    previous = s.volume_mm3;
    // Euler: a triangulated sphere-like surface has F = 2V - 4 facets.
    EXPECT_EQ(s.facets, 2 * s.vertices - 4) << n;
    if (n <= 1000) expectValidHull(convexHullMesh(sub), sub, 1e-9);
  }
}

TEST(Hull, PointsOnSphereAreAllVertices) {
  const auto pts = randomOnSphere(3000, 80.0, 5);
  const HullMesh mesh = convexHullMesh(pts);
  const HullStats s = hullStats(mesh);
  EXPECT_EQ(s.vertices, 3000);
  EXPECT_EQ(s.facets, 2 * 3000 - 4);
  const double sphere = 4.0 / 3.0 * M_PI * 80.0 * 80.0 * 80.0;
  EXPECT_LT(s.volume_mm3, sphere);
  EXPECT_GT(s.volume_mm3, 0.99 * sphere);
  expectValidHull(mesh, pts, 1e-9);
}

TEST(Hull, HemisphereWithFlatBase) {
  // Shaped like the robot's workspace: a dome plus many points exactly on the base plane.
  auto pts = randomOnSphere(4000, 100.0, 9);
  for (Vector3d& q : pts) q.z() = std::abs(q.z());
  for (int i = 0; i < 1000; ++i) {
    const double a = 2 * M_PI * i / 1000.0;
    pts.emplace_back(100 * std::cos(a) * 0.999, 100 * std::sin(a) * 0.999, 0.0);
  }
  const HullStats s = convexHull(pts);
  const double half = 2.0 / 3.0 * M_PI * 1e6;
  EXPECT_LT(s.volume_mm3, half);
  EXPECT_GT(s.volume_mm3, 0.98 * half);
  expectValidHull(convexHullMesh(pts), pts, 1e-8);
}

#if defined(__SANITIZE_ADDRESS__) || !defined(__OPTIMIZE__)
// Sanitizer and -O0 builds (scripts/test.sh's Debug ASan pass) measure the instrumentation, not
// the algorithm: there the test checks the results only.
constexpr bool kTimingMeaningful = false;
#else
constexpr bool kTimingMeaningful = true;
#endif

TEST(Hull, TwentyThousandPointsWellUnderASecond) {
  // Processor time, not wall time: the build machines are shared and wall time would flake.
  for (const auto& pts : {randomInBall(20000, 60.0, 1), randomOnSphere(20000, 60.0, 2)}) {
    const std::clock_t start = std::clock();
    const HullStats s = convexHull(pts);
    const double seconds = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
    EXPECT_GT(s.volume_mm3, 0.0);
    if (kTimingMeaningful) {
      EXPECT_LT(seconds, 0.5);
    }
  }
}

TEST(Hull, NastyCloudsStayClosedAndOrderIndependent) {
  // Inputs full of ties and near-ties: integer lattice points in a ball (many exactly coplanar
  // facets), a cylinder of stacked rings (cocircular and coplanar), clusters of 1e-9 mm noise
  // around cube corners (before near-duplicate merging, such clusters gave facets 10 mm off),
  // and a plane with 1e-7 mm of noise. Every hull must be closed, contain all points to the
  // documented 1e-6 of the cloud's scale and not depend on the input order.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> tiny(-1e-9, 1e-9);
  std::vector<std::vector<Vector3d>> clouds(4);
  for (int x = -8; x <= 8; ++x)
    for (int y = -8; y <= 8; ++y)
      for (int z = -8; z <= 8; ++z)
        if (x * x + y * y + z * z <= 64) clouds[0].emplace_back(x, y, z);
  for (int ring = 0; ring <= 10; ++ring)
    for (int k = 0; k < 36; ++k)
      clouds[1].emplace_back(20 * std::cos(k * M_PI / 18), 20 * std::sin(k * M_PI / 18),
                             3.0 * ring);
  for (const Vector3d& c : cubeCorners(10.0))
    for (int k = 0; k < 30; ++k) clouds[2].push_back(c + Vector3d(tiny(rng), tiny(rng), tiny(rng)));
  std::uniform_real_distribution<double> u(-30, 30), noise(-1e-7, 1e-7);
  for (int k = 0; k < 400; ++k) clouds[3].emplace_back(u(rng), u(rng), noise(rng));
  for (size_t c = 0; c < clouds.size(); ++c) {
    SCOPED_TRACE("cloud " + std::to_string(c));
    auto pts = clouds[c];
    const HullMesh mesh = convexHullMesh(pts);
    const HullStats s = hullStats(mesh);
    ASSERT_FALSE(s.degenerate) << "cloud " << c;
    double scale = 0;
    for (const Vector3d& q : pts) scale = std::max(scale, q.cwiseAbs().maxCoeff());
    expectValidHull(mesh, pts, 3e-6 * scale);
    std::shuffle(pts.begin(), pts.end(), rng);
    const HullStats t = convexHull(pts);
    EXPECT_NEAR(t.volume_mm3, s.volume_mm3, 1e-9 * std::max(1.0, s.volume_mm3)) << "cloud " << c;
  }
  // Known answers where they exist: the cylinder is a 36-gon prism, the noisy cube a cube.
  const HullStats prism = convexHull(clouds[1]);
  EXPECT_EQ(prism.vertices, 72);
  EXPECT_EQ(prism.planar_faces, 38);
  EXPECT_NEAR(prism.volume_mm3, 36 * 0.5 * 400 * std::sin(M_PI / 18) * 30, 1e-8);
  // The noisy cube's clusters are 2e-9 mm wide, far above Qhull's roundoff (about 1e-14 of
  // the coordinates): several points of a cluster are true hull corners, all at a cube corner.
  const HullMesh noisy_cube = convexHullMesh(clouds[2]);
  EXPECT_NEAR(hullStats(noisy_cube).volume_mm3, 1000.0, 1e-6);
  EXPECT_GE(noisy_cube.vertices.size(), 8u);
  for (const Vector3d& v : noisy_cube.vertices) {
    const Vector3d corner = 10.0 * (v / 10.0).array().round().matrix();
    EXPECT_LT((v - corner).cwiseAbs().maxCoeff(), 2e-9) << "a vertex away from the corners";
  }
}

TEST(Hull, NearlyDegenerateCloudsGiveADefinedAnswer) {
  // Clouds at the edge of what doubles resolve: never a crash or an exception, a finite
  // non-negative volume, and degenerate exactly when there is no volume.
  const Vector3d far(1e6, -2e6, 3e6);
  std::vector<std::vector<Vector3d>> clouds = {
      {far, far + Vector3d(1e-9, 0, 0), far + Vector3d(0, 1e-9, 0), far + Vector3d(0, 0, 1e-9)},
      {far, far, far, far + Vector3d(1, 0, 0)},                     // duplicates on a line
      {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1e-300}},            // flat to 1e-300
      {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 1e-15}},  // collinear to 1e-15
  };
  for (size_t c = 0; c < clouds.size(); ++c) {
    SCOPED_TRACE("cloud " + std::to_string(c));
    HullStats s;
    ASSERT_NO_THROW(s = convexHull(clouds[c]));
    EXPECT_TRUE(std::isfinite(s.volume_mm3));
    EXPECT_GE(s.volume_mm3, 0.0);
    EXPECT_EQ(s.degenerate, s.facets == 0);
  }
}

}  // namespace
}  // namespace endo::host
