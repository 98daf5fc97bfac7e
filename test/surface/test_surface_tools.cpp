// Tests of the surface stage, part 2: marching tetrahedra, topology, phantoms, real data, the tools.
#include "test_support.h"
#include "fixtures/real_data.h"

#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/vmtk_convention.h>
#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>
#include <cgal_vasc/segment/segment.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/marching_tetrahedra.h>
#include <cgal_vasc/surface/surface_distance.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/topology.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>

using namespace cgal_vasc;
using namespace cgal_vasc::surface;
using image::Image_geometry;
using image::Label_image;

namespace {

constexpr double pi = 3.14159265358979323846;

template <class T>
image::Image<T> sample(std::size_t nx, std::size_t ny, std::size_t nz, const std::function<T(double, double, double)>& f,
                       Image_geometry g = {}) {
  g.dims = {nx, ny, nz};
  image::Image<T> im(g, T{});
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        const auto w = im.geometry().index_to_world(image::Index3{std::int64_t(i), std::int64_t(j), std::int64_t(k)});
        im(i, j, k) = f(w[0], w[1], w[2]);
      }
  return im;
}

Surface_report check(const Indexed_triangles& soup) { return check_soup(soup); }

void require_valid(const Surface_report& r, const std::string& what, bool allow_open = false) {
  INFO(what << "\n" << to_text(r, allow_open));
  REQUIRE(r.valid(allow_open));
}

long total_genus(const Surface_report& r) {
  long g = 0;
  for (const auto& c : r.component_reports)
    g += c.genus;
  return g;
}

std::size_t count_nonzero(const Label_image& im) {
  std::size_t n = 0;
  for (auto v : im.values())
    n += v != 0;
  return n;
}

} // namespace

// ---------------------------------------------------------------------------------------------------------
TEST_CASE("marching tetrahedra: sampled sphere converges in volume and area at three resolutions", "[surface]") {
  const double R = 5.0;
  double prev_v = 1e9, prev_a = 1e9;
  for (double h : {R / 3, R / 6, R / 12}) {
    Image_geometry g;
    const std::size_t n = std::size_t(std::ceil(3 * R / h)) + 1;
    g.spacing = {h, h, h};
    g.origin = {-0.5 * h * (n - 1) + 0.013, -0.5 * h * (n - 1) - 0.021, -0.5 * h * (n - 1) + 0.007};
    const auto f = sample<float>(n, n, n, [R](double x, double y, double z) { return float(R - std::sqrt(x * x + y * y + z * z)); }, g);
    Marching_tetrahedra_parameters p;
    p.iso_value = 0.0;
    const auto soup = marching_tetrahedra(f, p);
    const auto r = check(soup);
    require_valid(r, "sphere h=" + std::to_string(h));
    CHECK(r.components == 1);
    CHECK(total_genus(r) == 0);
    const double ev = std::abs(r.volume - 4.0 / 3.0 * pi * R * R * R) / (4.0 / 3.0 * pi * R * R * R);
    const double ea = std::abs(r.area - 4 * pi * R * R) / (4 * pi * R * R);
    std::cout << "marching tetrahedra, sphere R = " << R << " mm, h = " << h << " mm: " << soup.triangles.size()
              << " triangles, volume error " << ev << ", area error " << ea << "\n";
    CHECK(ev < prev_v);
    CHECK(ea < prev_a);
    prev_v = ev;
    prev_a = ea;
  }
  CHECK(prev_v < 0.01);
  CHECK(prev_a < 0.02);
}

TEST_CASE("marching tetrahedra: binary shapes, values on the iso-value, orientation, bad input", "[surface][bad-input]") {
  SECTION("torus (binary, iso 0.5), mirrored direction") {
    Image_geometry g;
    g.direction = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
    g.spacing = {0.8, 0.8, 1.2};
    const auto im = sample<std::uint8_t>(24, 24, 14, [](double x, double y, double z) -> std::uint8_t {
      const double cx = -0.8 * 11.5, cy = -0.8 * 11.5, cz = 1.2 * 6.5;
      const double r = std::sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy)) - 6;
      return r * r + (z - cz) * (z - cz) < 7 ? 1 : 0;
    }, g);
    const auto r = check(marching_tetrahedra(im));
    require_valid(r, "torus");
    CHECK(r.components == 1);
    CHECK(total_genus(r) == 1);
  }
  SECTION("integer image with many values equal to the iso-value") {
    std::mt19937 rng(7);
    auto im = sample<float>(10, 9, 8, [&](double, double, double) { return float(rng() % 3); });
    Marching_tetrahedra_parameters p;
    p.iso_value = 1.0;
    Marching_tetrahedra_statistics s;
    const auto r = check(marching_tetrahedra(im, p, &s));
    CHECK(s.values_on_iso > 0);
    require_valid(r, "values on the iso-value");
  }
  SECTION("dark inside, paper orientation") {
    const auto f = sample<float>(12, 12, 12, [](double x, double y, double z) {
      return float(std::sqrt((x - 5.5) * (x - 5.5) + (y - 5.5) * (y - 5.5) + (z - 5.5) * (z - 5.5)));
    });
    Marching_tetrahedra_parameters p;
    p.iso_value = 4.0;
    p.inside_above = false;
    const auto r = check(marching_tetrahedra(f, p));
    require_valid(r, "dark sphere");
    CHECK(r.volume == Approx(4.0 / 3.0 * pi * 64).epsilon(0.05));
    p.orientation = Orientation::toward_increasing_label; // increasing values point outward here
    CHECK(check(marching_tetrahedra(f, p)).volume > 0);
    p.inside_above = true; // inside = far from the centre: the surface bounds a cavity
    p.orientation = Orientation::outward;
    const auto rc = check(marching_tetrahedra(f, p));
    CHECK(rc.valid());
  }
  SECTION("bad input") {
    auto f = sample<float>(4, 4, 4, [](double, double, double) { return 0.0f; });
    f(1, 2, 3) = std::nanf("");
    CHECK_THROWS_AS(marching_tetrahedra(f), Invalid_input);
    image::Image_f empty;
    CHECK_THROWS_AS(marching_tetrahedra(empty), Invalid_input);
    Marching_tetrahedra_parameters p;
    p.iso_value = std::numeric_limits<double>::infinity();
    f(1, 2, 3) = 0;
    CHECK_THROWS_AS(marching_tetrahedra(f, p), Invalid_input);
    CHECK(marching_tetrahedra(f).triangles.empty()); // nothing above 0.5
  }
}

TEST_CASE("marching tetrahedra: 300 random binary images give valid closed manifolds", "[surface][random]") {
  std::size_t failures = 0;
  for (unsigned seed = 1; seed <= 300; ++seed) {
    std::mt19937 rng(seed + 5000);
    const std::size_t n = 6 + rng() % 6;
    std::bernoulli_distribution b(0.2 + 0.6 * double(rng() % 100) / 100.0);
    const auto im = sample<std::uint8_t>(n, n, n, [&](double, double, double) -> std::uint8_t { return b(rng) ? 1 : 0; });
    const auto soup = marching_tetrahedra(im);
    if (soup.triangles.empty())
      continue;
    const auto r = check(soup);
    if (!r.valid()) {
      ++failures;
      UNSCOPED_INFO("seed " << seed << "\n" << to_text(r));
    }
  }
  CHECK(failures == 0);
}

// ---------------------------------------------------------------------------------------------------------
TEST_CASE("analytic phantoms: sphere, Y-bifurcation, curved tube tessellate into valid surfaces", "[surface]") {
  for (const std::string kind : {"sphere", "y_bifurcation", "curved_tube", "parallel_tubes"}) {
    phantom::Phantom_parameters pp;
    pp.gap = 2.0; // parallel tubes 2 mm apart: 4 voxels, separate components
    const auto ph = phantom::make_phantom(kind, pp);
    const auto g = phantom::grid_around(*ph, {0.5, 0.45, 0.6}, 1.5);
    const auto labels = phantom::rasterize_labels(*ph, g);
    Direct_tessellation_statistics s;
    const auto direct = tessellate_direct(labels, {}, &s);
    const auto r = check(direct);
    require_valid(r, kind + " (direct)");
    const std::size_t expected_components = kind == "parallel_tubes" ? 2 : 1;
    CHECK(r.components == expected_components);
    CHECK(total_genus(r) == 0);
    const double voxel = g.voxel_volume();
    if (s.split_vertices == 0 && s.split_edges == 0)
      CHECK(r.volume == Approx(double(count_nonzero(labels)) * voxel).epsilon(1e-12));
    CHECK(r.volume == Approx(ph->volume()).epsilon(0.06));
    const auto mt = check(marching_tetrahedra(phantom::rasterize_fraction(*ph, g, 2)));
    require_valid(mt, kind + " (marching tetrahedra on the partial-volume image)");
    CHECK(mt.components == expected_components);
    CHECK(mt.volume == Approx(ph->volume()).epsilon(0.06));
  }
}

// ---------------------------------------------------------------------------------------------------------
TEST_CASE("topology: components, selection, degenerate elements", "[surface]") {
  // three blobs: big, medium, small; one hollow (a cavity)
  const auto im = sample<std::uint8_t>(30, 12, 12, [](double x, double y, double z) -> std::uint8_t {
    auto ball = [&](double cx, double r) { return (x - cx) * (x - cx) + (y - 5.5) * (y - 5.5) + (z - 5.5) * (z - 5.5) < r * r; };
    const bool big = ball(6, 5) && !ball(6, 2);
    return (big || ball(17, 3.5) || ball(25, 2)) ? 1 : 0;
  });
  const auto soup = tessellate_direct(im);
  const auto comps = connected_components(soup);
  REQUIRE(comps.size() == 4); // big outer, its cavity, medium, small
  CHECK(comps[0].triangles.size() >= comps[1].triangles.size());
  {
    auto s = soup;
    Component_selection sel;
    sel.keep_largest = 1;
    const auto st = select_components(s, sel);
    CHECK(st.components_after == 1);
    CHECK(check(s).valid());
  }
  {
    auto s = soup;
    Component_selection sel;
    sel.keep_point = std::array<double, 3>{17, 5.5, 5.5}; // inside the medium ball
    const auto st = select_components(s, sel);
    CHECK(st.point_enclosed);
    CHECK(st.components_after == 1);
    const auto r = check(s);
    REQUIRE(r.components == 1);
    CHECK(r.volume > 0);
    const auto c = connected_components(s);
    CHECK(c[0].bbox[0] < 17);
    CHECK(c[0].bbox[3] > 17);
    CHECK(c[0].bbox[3] < 22);
  }
  {
    auto s = soup;
    Component_selection sel;
    // in the cavity of the big ball: the innermost enclosing surface is the cavity's own (volume < 0)
    sel.keep_point = std::array<double, 3>{6, 5.5, 5.5};
    const auto st = select_components(s, sel);
    CHECK(st.point_enclosed);
    CHECK(check(s).volume < 0);
  }
  {
    auto s = soup;
    Component_selection sel;
    sel.keep_point = std::array<double, 3>{29.5, 11, 11}; // outside everything: the closest (small ball)
    const auto st = select_components(s, sel);
    CHECK(!st.point_enclosed);
    CHECK(connected_components(s)[0].bbox[0] > 21);
  }
  {
    auto s = soup;
    Component_selection sel;
    sel.min_triangles = comps[1].triangles.size();
    std::size_t expected = 0;
    for (const auto& c : comps)
      expected += c.triangles.size() >= sel.min_triangles ? 1 : 0;
    const auto st = select_components(s, sel);
    CHECK(st.components_after == expected);
    CHECK(expected < comps.size());
  }
  {
    auto s = soup;
    s.triangles.push_back({0, 0, 1});
    s.labels.push_back(1);
    CHECK(!check(s).valid());
    CHECK(remove_repeated_vertex_triangles(s) == 1);
    CHECK(check(s).valid());
  }
  {
    Component_selection sel;
    sel.keep_point = std::array<double, 3>{std::nan(""), 0, 0};
    auto s = soup;
    CHECK_THROWS_AS(select_components(s, sel), Invalid_input);
  }
}

TEST_CASE("topology: the paper's naive tessellation (all faces, 1e-8 weld) repaired with CGAL", "[surface]") {
  // Every voxel face as its own 4 points, welded with the paper's tolerance: two cubes touching
  // along an edge and a third touching at a corner give non-manifold edges and vertices.
  const auto im = sample<std::uint8_t>(8, 8, 8, [](double x, double y, double z) -> std::uint8_t {
    const bool a = x >= 1 && x <= 2 && y >= 1 && y <= 2 && z >= 1 && z <= 3;
    const bool b = x >= 3 && x <= 4 && y >= 3 && y <= 4 && z >= 1 && z <= 3;
    const bool c = x == 5 && y == 5 && z == 4;
    return a || b || c ? 1 : 0;
  });
  Indexed_triangles soup;
  const auto& g = im.geometry();
  for (std::int64_t k = -1; k < 8; ++k)
    for (std::int64_t j = -1; j < 8; ++j)
      for (std::int64_t i = -1; i < 8; ++i)
        for (int a = 0; a < 3; ++a) {
          image::Index3 p{i, j, k}, q = p;
          (a == 0 ? q.i : a == 1 ? q.j : q.k) += 1;
          const bool ip = im.value_or(p, 0) != 0, iq = im.value_or(q, 0) != 0;
          if (ip == iq)
            continue;
          const int u = (a + 1) % 3, w = (a + 2) % 3;
          std::array<double, 3> c0{double(p.i) - 0.5, double(p.j) - 0.5, double(p.k) - 0.5};
          c0[a] += 1;
          std::array<std::array<double, 3>, 4> c{c0, c0, c0, c0};
          c[1][u] += 1;
          c[2][u] += 1;
          c[2][w] += 1;
          c[3][w] += 1;
          const std::uint32_t base = std::uint32_t(soup.points.size());
          for (auto& x : c)
            soup.points.push_back(g.index_to_world(image::Vec3{x[0], x[1], x[2]}));
          if (ip) {
            soup.triangles.push_back({base, base + 1, base + 2});
            soup.triangles.push_back({base, base + 2, base + 3});
          } else {
            soup.triangles.push_back({base, base + 2, base + 1});
            soup.triangles.push_back({base, base + 3, base + 2});
          }
        }
  auto welded = soup;
  const auto ws = weld_points(welded);
  CHECK(ws.points_merged > 0);
  const auto before = check(welded);
  CHECK(before.non_manifold_edges == 3); // the cubes share a lattice edge 3 voxels long
  CHECK(before.non_manifold_vertices > 0);
  CHECK(!before.valid());
  Surface_mesh mesh;
  const auto rs = repair_soup_to_mesh(soup, mesh);
  CHECK(rs.points_duplicated_by_orientation > 0);
  const auto after = check_surface(mesh);
  INFO(to_text(after));
  CHECK(after.manifold());
  CHECK(after.oriented());
  // CGAL's orient_polygon_soup opens the non-manifold edges (border edges), and the copies it
  // makes touch: the generic repair is not enough for voxel surfaces, the direct tessellator is.
  CHECK(!after.valid());
  std::cout << "naive tessellation repaired with CGAL: " << rs.points_duplicated_by_orientation
            << " points duplicated by orient_polygon_soup, " << rs.non_manifold_vertex_copies
            << " vertex copies, " << after.border_edges << " border edges, self-intersecting pairs "
            << after.self_intersecting_pairs << "\n";
  // the direct tessellator handles the same image by construction
  CHECK(check(tessellate_direct(im)).valid());
}

TEST_CASE("weld: tolerance merges close points only", "[surface][bad-input]") {
  Indexed_triangles s;
  s.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1e-9, 0, 0}, {1, 1e-9, 0}, {0.5, 0.5, 1e-6}};
  s.triangles = {{0, 1, 2}, {3, 4, 5}};
  auto w = s;
  const auto st = weld_points(w);
  CHECK(st.points_merged == 2);
  CHECK(w.points.size() == 4);
  Weld_parameters p;
  p.tolerance = -1;
  CHECK_THROWS_AS(weld_points(w, p), Invalid_input);
  s.points[5][0] = std::nan("");
  CHECK_THROWS_AS(weld_points(s), Invalid_input);
}

// ---------------------------------------------------------------------------------------------------------
namespace {
image::Image_f box_masked(const image::Image_f& f, std::int64_t i0, std::int64_t i1, std::int64_t j0, std::int64_t j1,
                          std::int64_t k0, std::int64_t k1, float outside) {
  image::Image_f out = f;
  const auto& g = f.geometry();
  for (std::size_t k = 0; k < g.nz(); ++k)
    for (std::size_t j = 0; j < g.ny(); ++j)
      for (std::size_t i = 0; i < g.nx(); ++i)
        if (std::int64_t(i) < i0 || std::int64_t(i) > i1 || std::int64_t(j) < j0 || std::int64_t(j) > j1 ||
            std::int64_t(k) < k0 || std::int64_t(k) > k1)
          out(i, j, k) = outside;
  return out;
}

Label_image threshold(const image::Image_f& f, float t) {
  Label_image l(f.geometry(), 0);
  for (std::size_t n = 0; n < f.size(); ++n)
    l[n] = f[n] >= t ? 1 : 0;
  return l;
}

Indexed_triangles largest(Indexed_triangles s) {
  Component_selection sel;
  sel.keep_largest = 1;
  select_components(s, sel);
  return s;
}
} // namespace

TEST_CASE("real data: VMTK's aorta segmentation tessellates into a valid surface close to VMTK's own", "[surface][real-data]") {
  const auto phi_any = io::read_image(test::shared_data("vmtk-aorta-mra/aorta-final-levelset.mha"));
  const auto phi = image::to_float(phi_any);
  const auto& g = phi.geometry();
  // VMTK's surface, in VMTK's coordinates (index * spacing - Offset), mapped to LPS
  Indexed_triangles vmtk;
  {
    const auto path = test::shared_data("vmtk-aorta-mra/aorta-surface.stl");
    const auto tmp = test::run_vasc("check --no-self-intersections \"" + path.string() + "\"");
    INFO(tmp.output);
    // VMTK's STL is a closed genus-0 2-manifold, but its triangles face inward (negative volume,
    // also in VMTK's own coordinates, whose map from LPS has determinant +1): vasc check says so.
    CHECK(tmp.exit_code != 0);
    CHECK(tmp.output.find("oriented inward") != std::string::npos);
    CHECK(tmp.output.find("2-manifold:            yes") != std::string::npos);
  }
  vmtk = read_triangle_soup(test::shared_data("vmtk-aorta-mra/aorta-surface.stl"));
  for (auto& p : vmtk.points)
    p = io::vmtk_to_lps(g, p);
  // the segmented box of issue 2 (VMTK's level set covers only i 56-94, j 84-178, k 9-23)
  const auto phi_box = box_masked(phi, 56, 94, 84, 178, 9, 23, 1e3f);
  Label_image seg(g, 0);
  for (std::size_t n = 0; n < phi.size(); ++n)
    seg[n] = phi_box[n] < 0 ? 1 : 0;
  const double vox = g.min_spacing();
  {
    const auto direct = largest(tessellate_direct(seg));
    const auto r = check(direct);
    require_valid(r, "aorta, direct");
    const auto d = vertex_to_surface_distance(direct, vmtk);
    std::cout << "aorta (VMTK level set < 0 in the box), direct tessellation: " << direct.triangles.size()
              << " triangles; distance to VMTK's aorta-surface: mean " << d.mean << " mm (" << d.mean / vox
              << " voxels), 95th percentile " << d.p95 << " mm (" << d.p95 / vox << " voxels), max " << d.max << " mm\n";
    CHECK(d.mean < 0.6 * vox);
    CHECK(d.p95 < 1.0 * vox);
  }
  {
    Marching_tetrahedra_parameters p;
    p.iso_value = 0.0;
    p.inside_above = false;
    const auto mt = largest(marching_tetrahedra(phi_box, p));
    const auto r = check(mt);
    require_valid(r, "aorta, marching tetrahedra on the level set");
    const auto d = vertex_to_surface_distance(mt, vmtk);
    std::cout << "aorta, marching tetrahedra on the level set (iso 0): " << mt.triangles.size()
              << " triangles; distance to VMTK's aorta-surface: mean " << d.mean << " mm (" << d.mean / vox
              << " voxels), 95th percentile " << d.p95 << " mm (" << d.p95 / vox << " voxels), max " << d.max << " mm\n";
    CHECK(d.mean < 0.25 * vox);
  }
  {
    // the image stage's segmentation of aorta.mha (doc/image.md: crop to the box, normalise, region
    // growing from the recorded seed, file voxel (76, 119, 15), binarize)
    const auto sr = test::segment_vmtk_aorta();
    const auto direct = largest(tessellate_direct(sr.labels));
    require_valid(check(direct), "aorta.mha, segment stage, direct");
    const auto d = vertex_to_surface_distance(direct, vmtk);
    std::cout << "aorta.mha (segment stage: crop, normalise, region growing, binarize), direct tessellation: "
              << direct.triangles.size() << " triangles; distance to VMTK's aorta-surface: mean " << d.mean << " mm ("
              << d.mean / vox << " voxels), 95th percentile " << d.p95 << " mm (" << d.p95 / vox << " voxels), max "
              << d.max << " mm\n";
    CHECK(d.mean < 1.0 * vox);
    CHECK(d.p95 < 2.0 * vox);
  }
  {
    // a plain threshold of the MRA itself in the box: midway between the mean intensity inside and
    // outside VMTK's segmentation, largest component
    const auto mra = image::to_float(io::read_image(test::shared_data("vmtk-aorta-mra/aorta.mha")));
    double si = 0, so = 0;
    std::size_t ni = 0, no = 0;
    for (std::size_t n = 0; n < mra.size(); ++n) {
      if (phi_box[n] >= 1e3f)
        continue;
      if (phi_box[n] < 0) {
        si += mra[n];
        ++ni;
      } else {
        so += mra[n];
        ++no;
      }
    }
    const float t = float(0.5 * (si / ni + so / no));
    const auto masked = box_masked(mra, 56, 94, 84, 178, 9, 23, 0.0f);
    const auto soup = largest(tessellate_direct(threshold(masked, t)));
    require_valid(check(soup), "aorta.mha thresholded at " + std::to_string(t));
  }
}

TEST_CASE("real data: carotid.vtk and AVM.nii.gz tessellate into valid surfaces after a threshold", "[surface][real-data]") {
  {
    const auto f = image::to_float(io::read_image(test::shared_data("intracranial-pcmra/carotid.vtk")));
    const auto soup = largest(tessellate_direct(threshold(f, 200.0f)));
    require_valid(check(soup), "carotid.vtk, speed >= 200");
    Marching_tetrahedra_parameters p;
    p.iso_value = 200.0;
    require_valid(check(largest(marching_tetrahedra(f, p))), "carotid.vtk, iso 200");
  }
  {
    const auto f = image::to_float(io::read_image(test::shared_data("cta-brain-avm/AVM.nii.gz")));
    Direct_tessellation_statistics s;
    const auto all = tessellate_direct(threshold(f, 150.0f), {}, &s);
    const auto soup = largest(all);
    std::cout << "AVM.nii.gz, value >= 150: " << all.triangles.size() << " triangles in all, largest component "
              << soup.triangles.size() << "; " << s.split_vertices << " split vertices, " << s.split_edges
              << " split edges; tessellation " << s.seconds << " s\n";
    require_valid(check(soup), "AVM.nii.gz, value >= 150");
  }
}

// ---------------------------------------------------------------------------------------------------------
TEST_CASE("vasc tessellate and vasc check", "[surface][tool]") {
  test::Temp_dir dir("surface");
  Label_image im = sample<std::uint8_t>(20, 20, 20, [](double x, double y, double z) -> std::uint8_t {
    const bool a = (x - 6) * (x - 6) + (y - 6) * (y - 6) + (z - 6) * (z - 6) < 16;
    const bool b = (x - 14) * (x - 14) + (y - 14) * (y - 14) + (z - 14) * (z - 14) < 6;
    return a || b ? 1 : 0;
  });
  io::write_image(dir / "seg.nii.gz", im);
  const std::string seg = "\"" + (dir / "seg.nii.gz").string() + "\"";
  auto r = test::run_vasc("tessellate " + seg + " \"" + (dir / "out.off").string() + "\"");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("check --json \"" + (dir / "out.off").string() + "\"");
  REQUIRE(r.exit_code == 0);
  auto j = nlohmann::json::parse(r.output);
  CHECK(j["valid_closed_manifold"] == true);
  CHECK(j["components"] == 2);
  r = test::run_vasc("tessellate " + seg + " \"" + (dir / "out.vtp").string() + "\" --label 1");
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("check --json \"" + (dir / "out.vtp").string() + "\"");
  REQUIRE(r.exit_code == 0);
  CHECK(nlohmann::json::parse(r.output)["label_counts"].size() == 1);
  r = test::run_vasc("tessellate " + seg + " \"" + (dir / "one.ply").string() + "\" --keep largest --four-triangles");
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("check --json \"" + (dir / "one.ply").string() + "\"");
  REQUIRE(r.exit_code == 0);
  CHECK(nlohmann::json::parse(r.output)["components"] == 1);
  r = test::run_vasc("tessellate " + seg + " \"" + (dir / "iso.stl").string() + "\" --method iso --keep-point 14,14,14");
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("check \"" + (dir / "iso.stl").string() + "\"");
  CHECK(r.exit_code == 0);
  // bad input: missing file, unknown method, a gray image for direct, a non-manifold surface
  CHECK(test::run_vasc("tessellate \"" + (dir / "missing.nii").string() + "\" \"" + (dir / "x.off").string() + "\"").exit_code != 0);
  r = test::run_vasc("tessellate " + seg + " \"" + (dir / "x.off").string() + "\" --method marching");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("--method") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "x.off"));
  {
    std::ofstream off(dir / "bad.off");
    off << "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n";
  }
  r = test::run_vasc("check \"" + (dir / "bad.off").string() + "\"");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("non-manifold edge") != std::string::npos);
  r = test::run_vasc("check --allow-open \"" + (dir / "bad.off").string() + "\"");
  CHECK(r.exit_code != 0);
  {
    std::ofstream off(dir / "open.off");
    off << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  }
  CHECK(test::run_vasc("check \"" + (dir / "open.off").string() + "\"").exit_code != 0);
  CHECK(test::run_vasc("check --allow-open \"" + (dir / "open.off").string() + "\"").exit_code == 0);
}

TEST_CASE("orient_outward: closed, nested and open components; vasc check --fix", "[surface][tool][real-data]") {
  // a hollow ball (a solid shell: outer surface and a cavity) and a separate small ball
  Label_image im = sample<std::uint8_t>(30, 30, 30, [](double x, double y, double z) -> std::uint8_t {
    const double r2 = (x - 12) * (x - 12) + (y - 12) * (y - 12) + (z - 12) * (z - 12);
    const double s2 = (x - 25) * (x - 25) + (y - 25) * (y - 25) + (z - 25) * (z - 25);
    return (r2 < 81 && r2 > 16) || s2 < 6 ? 1 : 0;
  });
  const Indexed_triangles good = tessellate_direct(im);
  REQUIRE(check(good).valid());
  REQUIRE(check(good).components == 3);
  SECTION("closed: every component reversed, or one, comes back as the tessellator made it") {
    for (int which = -1; which < 3; ++which) {
      Indexed_triangles s = good;
      const auto comps = connected_components(s);
      for (std::size_t c = 0; c < comps.size(); ++c)
        if (which < 0 || int(c) == which)
          for (auto t : comps[c].triangles)
            std::swap(s.triangles[t][1], s.triangles[t][2]);
      CHECK(!check(s).oriented());
      const auto st = orient_outward(s);
      CHECK(st.components == 3);
      CHECK(st.reversed == (which < 0 ? 3u : 1u));
      CHECK(st.open_components == 0);
      CHECK(s.triangles == good.triangles);
      CHECK(orient_outward(s).reversed == 0); // idempotent
    }
  }
  SECTION("open: a ball with a hole, reversed, is turned back; check reports it") {
    Indexed_triangles s = tessellate_direct(sample<std::uint8_t>(24, 24, 24, [](double x, double y, double z) -> std::uint8_t {
      return (x - 12) * (x - 12) + (y - 12) * (y - 12) + (z - 12) * (z - 12) < 64 ? 1 : 0;
    }));
    std::vector<std::array<std::uint32_t, 3>> kept;
    for (const auto& t : s.triangles)
      if (s.points[t[0]][2] < 17.5 || s.points[t[1]][2] < 17.5 || s.points[t[2]][2] < 17.5)
        kept.push_back(t);
    REQUIRE(kept.size() < s.triangles.size());
    s.triangles = kept;
    s.labels.assign(kept.size(), wall_label);
    Component_selection sel;
    sel.keep_largest = 1;
    select_components(s, sel); // drops the unused points
    const auto open_good = s;
    CHECK(check(s).inward_open_components == 0);
    s.reverse_orientation();
    CHECK(check(s).inward_open_components == 1);
    const auto st = orient_outward(s);
    CHECK(st.open_components == 1);
    CHECK(st.reversed_open == 1);
    CHECK(s.triangles == open_good.triangles);
  }
  SECTION("vasc check --fix on VMTK's aorta-surface.stl (closed, inward)") {
    test::Temp_dir dir("orient");
    const auto stl = test::shared_data("vmtk-aorta-mra/aorta-surface.stl").string();
    const auto fixed = (dir / "aorta-outward.vtp").string();
    auto r = test::run_vasc("check --no-self-intersections --json \"" + stl + "\"");
    CHECK(r.exit_code != 0);
    const auto j0 = nlohmann::json::parse(r.output.substr(0, r.output.rfind('}') + 1));
    CHECK(j0["inward_components"] == 1);
    r = test::run_vasc("check --no-self-intersections \"" + stl + "\" --fix \"" + fixed + "\"");
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(r.output.find("1 of 1 component(s) reoriented outward") != std::string::npos);
    const auto back = read_triangle_soup(fixed);
    const auto rep = check_soup(back, [] {
      Check_parameters p;
      p.self_intersections = false;
      return p;
    }());
    CHECK(rep.oriented());
    CHECK(rep.volume > 13000); // 13,184 mm^3 with the sign turned
  }
}
