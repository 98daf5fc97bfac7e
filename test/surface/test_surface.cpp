// Tests of the surface stage: direct tessellation, marching tetrahedra, topology, checks, tools.
#include "test_support.h"

#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/internal/lattice_tables.h>
#include <cgal_vasc/surface/tessellate_direct.h>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>

using namespace cgal_vasc;
using namespace cgal_vasc::surface;
using image::Image_geometry;
using image::Label_image;

namespace {

Label_image make_image(std::size_t nx, std::size_t ny, std::size_t nz,
                       const std::function<bool(double, double, double)>& inside, Image_geometry g = {}) {
  g.dims = {nx, ny, nz};
  Label_image im(g, 0);
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i)
        im(i, j, k) = inside(double(i), double(j), double(k)) ? 1 : 0;
  return im;
}

std::size_t count_inside(const Label_image& im, int label = 0) {
  std::size_t n = 0;
  for (auto v : im.values())
    n += (label == 0 ? v != 0 : v == label) ? 1 : 0;
  return n;
}

Surface_report check(const Indexed_triangles& soup, bool self_intersections = true) {
  Check_parameters p;
  p.self_intersections = self_intersections;
  return check_soup(soup, p);
}

void require_valid(const Surface_report& r, const std::string& what) {
  INFO(what << "\n" << to_text(r));
  REQUIRE(r.valid());
  REQUIRE(r.closed());
  REQUIRE(r.manifold());
  REQUIRE(r.oriented());
  REQUIRE(r.self_intersecting_pairs == 0);
  REQUIRE(r.volume > 0);
}

/// Upper bound of the volume change (in voxels) caused by moved vertex copies and edge midpoints:
/// moving a point by d changes the volume by at most d times a third of the area of its triangles
/// (at most 3 voxel faces' worth, halved by the fan, for a vertex copy; 1 for a midpoint).
double volume_change_bound(const Direct_tessellation_statistics& s, const Direct_tessellation_parameters& p) {
  return double(s.split_vertices + s.vertex_copies) * p.vertex_shift_voxels * 1.0 +
         double(2 * s.split_edges) * p.edge_shift_voxels * (1.0 / 3.0) + 1e-9;
}

long total_genus(const Surface_report& r) {
  long g = 0;
  for (const auto& c : r.component_reports)
    g += c.genus;
  return g;
}

} // namespace

TEST_CASE("lattice vertex tables: circuits and directions", "[surface]") {
  const auto& t = internal::lattice_vertex_tables();
  CHECK(t.circuits[0] == 0);
  CHECK(t.circuits[255] == 0);
  CHECK(t.circuits[1] == 1);                 // one voxel: one circuit
  CHECK(t.circuits[1 | 128] == 2);           // two voxels touching at the vertex only
  CHECK(t.circuits[1 | 6 << 0 | 0] >= 1);
  CHECK(t.circuits[1 | 2 * 0 | 8] == 2);     // voxels 0 and 3 (diagonal along z): two circuits
  CHECK(t.diagonal[1 | 8][2 * 2 + 0] == 1);  // ... and the -z half-axis is a diagonal edge
  CHECK(t.circuits[1 | 6 | 24 | 96] >= 1);
  CHECK(t.circuits[255 - 1 - 128] == 2);     // background voxels touching at the vertex only
  CHECK(t.circuits[1 | 6 * 0 | 2 * 0 | 0x69 * 0 | 0x69] == 4); // 0x69 = voxels 0, 3, 5, 6: a 2x2x2 checkerboard
  for (int c = 0; c < 256; ++c) {
    INFO("configuration " << c);
    CHECK(t.circuits[c] <= 4);
    // A circuit whose face centres average to the vertex itself (a saddle) keeps the lattice
    // position; at most one circuit per configuration may do so, so the copies stay apart.
    int unmoved = 0;
    if (t.circuits[c] > 1)
      for (int q = 0; q < t.circuits[c]; ++q) {
        const double* d = t.direction[c][q];
        const double n2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        CHECK((std::abs(n2 - 1.0) < 1e-12 || n2 == 0.0));
        unmoved += n2 == 0.0 ? 1 : 0;
      }
    CHECK(unmoved <= 1);
  }
}

TEST_CASE("direct tessellation: every 2x2x2 configuration gives a valid surface", "[surface]") {
  for (int c = 1; c < 256; ++c) {
    Label_image im = make_image(4, 4, 4, [c](double x, double y, double z) {
      if (x < 1 || y < 1 || z < 1 || x > 2 || y > 2 || z > 2)
        return false;
      const int b = int(x - 1) + 2 * int(y - 1) + 4 * int(z - 1);
      return ((c >> b) & 1) != 0;
    });
    for (bool four : {false, true}) {
      Direct_tessellation_parameters p;
      p.four_triangles = four;
      Direct_tessellation_statistics s;
      const auto soup = tessellate_direct(im, p, &s);
      const auto r = check(soup);
      require_valid(r, "configuration " + std::to_string(c) + (four ? " (4 triangles)" : ""));
      CHECK(s.inside_voxels == count_inside(im));
      if (s.split_vertices == 0 && s.split_edges == 0)
        CHECK(r.volume == Approx(double(count_inside(im))).epsilon(1e-12));
      else
        CHECK(std::abs(r.volume - double(count_inside(im))) <= volume_change_bound(s, p));
    }
  }
}

TEST_CASE("direct tessellation: sphere, torus, cylinder with exact volume, anisotropic and rotated", "[surface]") {
  Image_geometry g;
  g.spacing = {0.7, 0.9, 1.3};
  g.origin = {-12.5, 40.0, 3.25};
  SECTION("identity direction") {}
  SECTION("rotation") { g.direction = {0, -1, 0, 1, 0, 0, 0, 0, 1}; }
  SECTION("mirror (determinant -1), as in NIfTI RAS -> LPS") { g.direction = {-1, 0, 0, 0, 1, 0, 0, 0, 1}; }
  const double voxel = g.spacing[0] * g.spacing[1] * g.spacing[2];
  struct Shape {
    std::string name;
    std::function<bool(double, double, double)> f;
    long genus;
  };
  const std::vector<Shape> shapes = {
      {"sphere", [](double x, double y, double z) { return (x - 10) * (x - 10) + (y - 10) * (y - 10) + (z - 10) * (z - 10) < 49; }, 0},
      {"torus", [](double x, double y, double z) {
         const double r = std::sqrt((x - 10) * (x - 10) + (y - 10) * (y - 10)) - 6;
         return r * r + (z - 10) * (z - 10) < 6.5; }, 1},
      {"cylinder", [](double x, double y, double z) { return (x - 10) * (x - 10) + (y - 10) * (y - 10) < 20 && z > 2 && z < 17; }, 0},
      {"Y-bifurcation", [](double x, double y, double z) {
         auto seg = [&](double ax, double ay, double az, double bx, double by, double bz, double r) {
           const double vx = bx - ax, vy = by - ay, vz = bz - az;
           double t = ((x - ax) * vx + (y - ay) * vy + (z - az) * vz) / (vx * vx + vy * vy + vz * vz);
           t = std::clamp(t, 0.0, 1.0);
           const double dx = x - ax - t * vx, dy = y - ay - t * vy, dz = z - az - t * vz;
           return dx * dx + dy * dy + dz * dz < r * r;
         };
         return seg(10, 10, 1, 10, 10, 10, 3) || seg(10, 10, 10, 4, 10, 18, 2.2) || seg(10, 10, 10, 16, 10, 18, 2.2); }, 0},
  };
  for (const auto& shape : shapes) {
    Label_image im = make_image(21, 21, 21, shape.f, g);
    for (bool four : {false, true}) {
      Direct_tessellation_parameters p;
      p.four_triangles = four;
      Direct_tessellation_statistics s;
      const auto soup = tessellate_direct(im, p, &s);
      const auto r = check(soup);
      require_valid(r, shape.name);
      CHECK(r.components == 1);
      CHECK(total_genus(r) == shape.genus);
      if (s.split_vertices == 0 && s.split_edges == 0)
        CHECK(r.volume == Approx(double(count_inside(im)) * voxel).epsilon(1e-12));
      else
        CHECK(std::abs(r.volume - double(count_inside(im)) * voxel) <= volume_change_bound(s, p) * voxel);
    }
  }
}

TEST_CASE("direct tessellation: blobs touching along an edge and at a corner, checkerboard", "[surface]") {
  SECTION("two cubes touching along one voxel edge") {
    Label_image im = make_image(10, 10, 6, [](double x, double y, double z) {
      return (x >= 1 && x <= 3 && y >= 1 && y <= 3 && z >= 1 && z <= 4) || (x >= 4 && x <= 6 && y >= 4 && y <= 6 && z >= 1 && z <= 4);
    });
    Direct_tessellation_statistics s;
    const auto r = check(tessellate_direct(im, {}, &s));
    require_valid(r, "edge-touching cubes");
    CHECK(r.components == 2); // the label is 6-connected: touching along an edge is not a connection
    CHECK(total_genus(r) == 0);
    CHECK(s.split_edges == 4);
  }
  SECTION("two cubes touching at one voxel corner") {
    Label_image im = make_image(10, 10, 10, [](double x, double y, double z) {
      return (x >= 1 && x <= 3 && y >= 1 && y <= 3 && z >= 1 && z <= 3) || (x >= 4 && x <= 6 && y >= 4 && y <= 6 && z >= 4 && z <= 6);
    });
    Direct_tessellation_statistics s;
    const auto r = check(tessellate_direct(im, {}, &s));
    require_valid(r, "corner-touching cubes");
    CHECK(r.components == 2);
    CHECK(s.split_vertices == 1);
    CHECK(r.volume == Approx(54.0).margin(volume_change_bound(s, {})));
  }
  SECTION("a 3D checkerboard of voxels") {
    Label_image im = make_image(8, 8, 8, [](double x, double y, double z) { return (int(x + y + z) % 2) == 0; });
    const auto r = check(tessellate_direct(im));
    require_valid(r, "checkerboard");
    CHECK(r.components == count_inside(im)); // every voxel is its own 6-connected component
  }
  SECTION("background touching along an edge: a cavity pair stays two cavities") {
    Label_image im = make_image(8, 8, 8, [](double x, double y, double z) {
      const bool hole = (x == 3 && y == 3 && z == 3) || (x == 4 && y == 4 && z == 3);
      return x >= 1 && x <= 6 && y >= 1 && y <= 6 && z >= 1 && z <= 6 && !hole;
    });
    const auto r = check(tessellate_direct(im));
    require_valid(r, "edge-touching cavities");
    // the background is 18-connected: the two cavities are one cavity, joined along their edge
    CHECK(r.components == 2);
    CHECK(r.volume == Approx(216.0 - 2.0).margin(0.5));
  }
}

TEST_CASE("direct tessellation: orientation, labels, pairs, bad input", "[surface][bad-input]") {
  Label_image im = make_image(8, 8, 8, [](double x, double y, double z) { return x > 1 && x < 6 && y > 1 && y < 5 && z > 2 && z < 6; });
  for (auto& v : im.values())
    if (v)
      v = 3;
  im(4, 3, 4) = 5; // another label inside
  Direct_tessellation_parameters p;
  p.label = 3;
  auto r = check(tessellate_direct(im, p));
  CHECK(r.closed());
  CHECK(r.volume == Approx(count_inside(im, 3)));
  CHECK(r.components == 2); // the outer boundary and the cavity of label 5
  p.orientation = Orientation::toward_increasing_label;
  r = check(tessellate_direct(im, p));
  CHECK(r.volume == Approx(-double(count_inside(im, 3))));
  CHECK(r.inward_components == 2); // the paper's convention is reported as not outward
  CHECK(!r.oriented());
  // label pairs: (0,3) and (3,5); their areas add up to the closed surface of 3
  const auto pairs = tessellate_label_pairs(im);
  REQUIRE(pairs.size() == 2);
  const auto r03 = check(pairs.at({0, 3}));
  const auto r35 = check(pairs.at({3, 5}));
  CHECK(r03.closed());
  CHECK(r35.closed());
  CHECK(r35.area == Approx(6.0));
  CHECK(r03.volume == Approx(-double(count_inside(im) )));
  Label_image empty;
  CHECK_THROWS_AS(tessellate_direct(empty), Invalid_input);
  p = {};
  p.label = 300;
  CHECK_THROWS_AS(tessellate_direct(im, p), Invalid_input);
  p = {};
  p.vertex_shift_voxels = 0.6;
  CHECK_THROWS_AS(tessellate_direct(im, p), Invalid_input);
  Indexed_triangles reused = tessellate_direct(im); // the output-reusing form leaves no stale result
  REQUIRE(!reused.triangles.empty());
  CHECK_THROWS_AS(tessellate_direct(im, reused, p), Invalid_input);
  CHECK(reused.triangles.empty());
  CHECK(reused.points.empty());
  // nothing inside: an empty surface, not an error
  p = {};
  p.label = 9;
  CHECK(tessellate_direct(im, p).triangles.empty());
}

namespace {
/// Random binary images 8^3 .. (8 + size_range - 1)^3 from reproducible seeds: random voxels,
/// random blobs, random thin structures; each must tessellate into a valid closed manifold.
void random_direct_tessellations(unsigned first_seed, unsigned count, std::size_t size_range) {
  std::size_t failures = 0, reuse_differs = 0;
  Indexed_triangles reused; // the output-reusing form, fed images of every size in turn
  for (unsigned seed = first_seed; seed < first_seed + count; ++seed) {
    std::mt19937 rng(seed);
    const std::size_t n = 8 + rng() % size_range;
    Label_image im = make_image(n, n - rng() % 3, n - rng() % 4, [](double, double, double) { return false; });
    const int kind = int(seed % 3);
    auto& v = im.values();
    if (kind == 0) { // random voxels
      const double density = 0.1 + 0.8 * double(rng() % 1000) / 1000.0;
      std::bernoulli_distribution b(density);
      for (auto& x : v)
        x = b(rng) ? 1 : 0;
    } else if (kind == 1) { // random blobs
      const int blobs = 1 + int(rng() % 6);
      std::uniform_real_distribution<double> U(0.0, double(n));
      for (int b = 0; b < blobs; ++b) {
        const double cx = U(rng), cy = U(rng), cz = U(rng), r = 1.0 + U(rng) / 3.0;
        for (std::size_t k = 0; k < im.dims()[2]; ++k)
          for (std::size_t j = 0; j < im.dims()[1]; ++j)
            for (std::size_t i = 0; i < im.dims()[0]; ++i)
              if ((i - cx) * (i - cx) + (j - cy) * (j - cy) + (k - cz) * (k - cz) < r * r)
                im(i, j, k) = 1;
      }
    } else { // random thin structures: random walks, 1 voxel wide, moving along 6, 18 or 26 neighbours
      const int walks = 1 + int(rng() % 4);
      for (int w = 0; w < walks; ++w) {
        std::int64_t p[3] = {std::int64_t(rng() % im.dims()[0]), std::int64_t(rng() % im.dims()[1]), std::int64_t(rng() % im.dims()[2])};
        const int steps = 10 + int(rng() % 60);
        for (int s = 0; s < steps; ++s) {
          im(p[0], p[1], p[2]) = 1;
          for (int a = 0; a < 3; ++a) {
            if (rng() % 2)
              continue;
            p[a] = std::clamp<std::int64_t>(p[a] + (rng() % 2 ? 1 : -1), 0, std::int64_t(im.dims()[a]) - 1);
          }
        }
      }
    }
    Direct_tessellation_parameters p;
    p.four_triangles = (seed % 5) == 0;
    const auto soup = tessellate_direct(im, p);
    tessellate_direct(im, reused, p);
    if (reused.points != soup.points || reused.triangles != soup.triangles || reused.labels != soup.labels) {
      ++reuse_differs;
      UNSCOPED_INFO("seed " << seed << ": the output-reusing form differs");
    }
    if (soup.triangles.empty())
      continue;
    const auto r = check(soup);
    if (!r.valid()) {
      ++failures;
      UNSCOPED_INFO("seed " << seed << " kind " << kind << "\n" << to_text(r));
    }
  }
  CHECK(failures == 0);
  CHECK(reuse_differs == 0);
}
} // namespace

TEST_CASE("label pairs: 300 random images of up to 5 labels, pairs found as by a face scan", "[surface][random]") {
  std::size_t differs = 0;
  for (unsigned seed = 1; seed <= 300; ++seed) {
    std::mt19937 rng(seed);
    const std::size_t n = 3 + rng() % 9;
    Label_image im = make_image(n, n + rng() % 3, std::max<std::size_t>(1, n - rng() % 3),
                                [](double, double, double) { return false; });
    const int labels = 1 + int(rng() % 5);
    const double density = double(rng() % 1000) / 1000.0;
    std::bernoulli_distribution filled(density);
    for (auto& x : im.values())
      x = filled(rng) ? std::uint8_t(1 + rng() % unsigned(labels)) : std::uint8_t(0);
    // Reference: every voxel face of the grid and of its one-voxel border, read with value_or.
    std::set<std::pair<int, int>> expected;
    std::map<std::pair<int, int>, std::size_t> face_count;
    const std::int64_t d[3] = {std::int64_t(im.dims()[0]), std::int64_t(im.dims()[1]), std::int64_t(im.dims()[2])};
    for (std::int64_t k = -1; k < d[2]; ++k)
      for (std::int64_t j = -1; j < d[1]; ++j)
        for (std::int64_t i = -1; i < d[0]; ++i) {
          const int a = im.value_or({i, j, k}, 0);
          for (int b : {int(im.value_or({i + 1, j, k}, 0)), int(im.value_or({i, j + 1, k}, 0)),
                        int(im.value_or({i, j, k + 1}, 0))})
            if (a != b) {
              expected.emplace(std::min(a, b), std::max(a, b));
              ++face_count[{std::min(a, b), std::max(a, b)}];
            }
        }
    const auto pairs = tessellate_label_pairs(im);
    std::set<std::pair<int, int>> got;
    // Every triangle of the surface of (a, b) lies on a voxel face with a on the side it points
    // away from and b on the side it points to; together they cover each such face.
    bool faces_agree = true;
    for (const auto& [ab, soup] : pairs) {
      got.insert(ab);
      std::set<std::array<std::int64_t, 4>> covered; // axis, lower voxel
      for (const auto& t : soup.triangles) {
        const auto &p0 = soup.points[t[0]], &p1 = soup.points[t[1]], &p2 = soup.points[t[2]];
        const double u[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        const double w[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        const double nrm[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
        int axis = 0;
        for (int c = 1; c < 3; ++c)
          if (std::abs(nrm[c]) > std::abs(nrm[axis]))
            axis = c;
        std::int64_t low[3];
        for (int c = 0; c < 3; ++c) {
          const double centroid = (p0[c] + p1[c] + p2[c]) / 3;
          low[c] = c == axis ? std::int64_t(std::floor(centroid)) : std::int64_t(std::lround(centroid));
        }
        std::int64_t high[3] = {low[0], low[1], low[2]};
        ++high[axis];
        const int from = im.value_or({low[0], low[1], low[2]}, 0), to = im.value_or({high[0], high[1], high[2]}, 0);
        const bool up = nrm[axis] > 0; // points from the lower voxel to the higher one
        if ((up ? std::make_pair(from, to) : std::make_pair(to, from)) != ab)
          faces_agree = false;
        covered.insert({axis, low[0], low[1], low[2]});
      }
      if (covered.size() != face_count[ab])
        faces_agree = false;
    }
    if (got != expected || !faces_agree) {
      ++differs;
      FAIL_CHECK("seed " << seed << ": " << got.size() << " pairs, expected " << expected.size()
                         << (faces_agree ? "" : "; the triangles do not cover exactly the faces of their pair"));
    }
  }
  CHECK(differs == 0);
}

TEST_CASE("direct tessellation: 1,200 random binary images give valid closed manifolds", "[surface][random]") {
  random_direct_tessellations(1, 1200, 5);
}

TEST_CASE("direct tessellation: 5,000 larger random binary images (slow)", "[.][surface-slow][random]") {
  random_direct_tessellations(100000, 5000, 17);
}
