// The size field (paper 4): known answers for uniform fields, sources, curvature and local radius.
#include "test_support.h"

#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/sizing/size_field.h>
#include <cgal_vasc/volume/tetgen_mesher.h>
#include <cgal_vasc/volume/test_surfaces.h>

#include <CGAL/Polygon_mesh_processing/orientation.h>

#include <cmath>
#include <random>

using namespace cgal_vasc;
using namespace cgal_vasc::sizing;

namespace {
using V = Surface_mesh::Vertex_index;

void scale(Surface_mesh& m, double s) {
  for (V v : m.vertices())
    m.point(v) = Point_3(m.point(v).x() * s, m.point(v).y() * s, m.point(v).z() * s);
}

/// Adjacent grid nodes never differ by more than gradation * distance (the gradation limit).
void check_gradation(const Size_field& f, double g) {
  REQUIRE(f.has_grid());
  const auto& geo = f.grid_geometry();
  const auto& v = f.grid_values();
  const double s = geo.spacing[0];
  double worst = 0.0;
  for (std::size_t k = 0; k + 1 < geo.dims[2]; ++k)
    for (std::size_t j = 0; j + 1 < geo.dims[1]; ++j)
      for (std::size_t i = 0; i + 1 < geo.dims[0]; ++i) {
        const double h = v[geo.linear(i, j, k)];
        for (auto [di, dj, dk] : {std::array<int, 3>{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, 1, 1}}) {
          const double d = s * std::sqrt(double(di * di + dj * dj + dk * dk));
          worst = std::max(worst, std::abs(h - double(v[geo.linear(i + di, j + dj, k + dk)])) / d);
        }
      }
  CHECK(worst <= g * (1.0 + 1e-4));
}
} // namespace

TEST_CASE("sizing: a uniform field is uniform", "[sizing]") {
  const Size_field f(2.5);
  for (const Point_3& p : {Point_3(0, 0, 0), Point_3(1e6, -3, 2), Point_3(-1e-9, 0, 7)})
    CHECK(f(p) == 2.5);
  CHECK(!f.has_grid());
  SECTION("build_size_field without adaptation makes no grid") {
    auto s = volume::make_sphere_surface(5.0, 3);
    Size_field_parameters p;
    p.background_size_mm = 1.25;
    p.curvature_fraction = 0.0;
    const auto g = build_size_field(s, p);
    CHECK(!g.has_grid());
    CHECK(g(Point_3(0, 0, 0)) == 1.25);
    CHECK(g.statistics.min_vertex_size == 1.25);
    CHECK(g.statistics.max_vertex_size == 1.25);
  }
  SECTION("the default background is the mean edge length") {
    auto s = volume::make_capped_cylinder(3.0, 20.0, 40);
    Size_field_parameters p;
    p.curvature_fraction = 0.0;
    const auto g = build_size_field(s, p);
    double sum = 0;
    for (auto e : s.mesh.edges())
      sum += std::sqrt(CGAL::squared_distance(s.mesh.point(s.mesh.source(s.mesh.halfedge(e))),
                                              s.mesh.point(s.mesh.target(s.mesh.halfedge(e)))));
    CHECK(g.background_size() == Approx(sum / double(s.mesh.number_of_edges())));
  }
}

TEST_CASE("sizing: point and line sources grow linearly from h0 beyond r0", "[sizing]") {
  Point_source ps{Point_3(1, 2, 3), 0.5, 1.0, 0.2};
  Line_source ls{Point_3(20, 0, 0), Point_3(30, 0, 0), 0.25, 0.5, 0.1};
  const Size_field f(5.0, {ps}, {ls});
  CHECK(f(Point_3(1, 2, 3)) == Approx(0.5));
  CHECK(f(Point_3(1.6, 2, 3)) == Approx(0.5));                       // inside r0
  CHECK(f(Point_3(1, 2, 9)) == Approx(0.5 + 0.2 * (6.0 - 1.0)));     // d = 6
  CHECK(f(Point_3(1, 2 + 3.0, 3 + 4.0)) == Approx(0.5 + 0.2 * 4.0)); // d = 5
  CHECK(f(Point_3(1, 2, 100)) == 5.0);                               // the background caps it
  CHECK(f(Point_3(25, 0, 0.3)) == Approx(0.25));
  CHECK(f(Point_3(25, 4.5, 0)) == Approx(0.25 + 0.1 * 4.0));         // 4.5 from the segment's middle
  CHECK(f(Point_3(33, 0, 4)) == Approx(0.25 + 0.1 * 4.5));           // 5 from the end point b
  CHECK(f.source_size(Point_3(1, 2, 100)) ==
        Approx(std::min(0.5 + 0.2 * 96, 0.25 + 0.1 * (std::sqrt(19.0 * 19 + 4 + 10000) - 0.5))));
  SECTION("sources in build_size_field are evaluated exactly, over the grid") {
    auto s = volume::make_sphere_surface(10.0, 3);
    Size_field_parameters p;
    p.background_size_mm = 3.0;
    p.point_sources = {Point_source{Point_3(0, 0, 10), 0.3, 0.0, 0.25}};
    const auto g = build_size_field(s, p);
    CHECK(g(Point_3(0, 0, 10)) == Approx(0.3));
    CHECK(g(Point_3(0, 0, 6)) == Approx(0.3 + 0.25 * 4));
    CHECK(g(Point_3(0, 0, -10)) == Approx(3.0)); // curvature 0.5 * 10 > 3: no effect
  }
}

TEST_CASE("sizing: curvature adaptation on spheres of known radius", "[sizing]") {
  for (double radius : {2.0, 5.0, 20.0}) {
    INFO("radius " << radius);
    auto s = volume::make_sphere_surface(radius, 4);
    const auto R = vertex_radius_of_curvature(s);
    for (double r : R)
      REQUIRE(r == Approx(radius).epsilon(0.05));
    Size_field_parameters p;
    p.background_size_mm = 4.0 * radius; // larger than the radius: the paper's refinement applies
    p.curvature_fraction = 0.5;
    const auto f = build_size_field(s, p);
    REQUIRE(f.has_grid());
    CHECK(f.statistics.curvature_vertices == s.mesh.number_of_vertices());
    // At the surface, the field is the fraction of the radius (the splat is conservative: never above).
    for (V v : s.mesh.vertices()) {
      const double h = f(s.mesh.point(v));
      CHECK(h <= 0.5 * radius * 1.001);
      CHECK(h >= 0.5 * radius * 0.93);
    }
    // At the centre, the gradation limit: at most 0.5 R + 0.3 R (+ the 8 % of the chamfer metric).
    const double centre = f(Point_3(0, 0, 0));
    CHECK(centre > 0.5 * radius);
    CHECK(centre <= (0.5 + 0.3 * 1.09) * radius);
    check_gradation(f, p.gradation);
  }
  SECTION("a sphere bigger than the size asks for nothing") {
    auto s = volume::make_sphere_surface(10.0, 3);
    Size_field_parameters p;
    p.background_size_mm = 1.0;
    const auto f = build_size_field(s, p);
    CHECK(!f.has_grid());
    CHECK(f.statistics.curvature_vertices == 0);
  }
  SECTION("cap rims are creases, not curvature") {
    auto s = volume::make_capped_cylinder(3.0, 30.0, 48);
    const auto R = vertex_radius_of_curvature(s);
    double mn = 1e300;
    for (double r : R)
      mn = std::min(mn, r);
    CHECK(mn == Approx(3.0).epsilon(0.06)); // the wall's radius, not the rim's
  }
}

TEST_CASE("sizing: local radius of a tube, elements across the diameter", "[sizing]") {
  for (double factor : {1.0, 1e-3, 1e3}) {
    INFO("scale " << factor);
    auto s = volume::make_capped_cylinder(3.0, 60.0, 96);
    scale(s.mesh, factor);
    const auto D = vertex_local_diameter(s.mesh);
    std::size_t checked = 0;
    for (V v : s.mesh.vertices()) {
      const Point_3& p = s.mesh.point(v);
      if (std::abs(p.z() / factor - 30.0) < 20.0 && std::hypot(p.x(), p.y()) > 2.9 * factor) {
        CHECK(D[std::size_t(v)] == Approx(6.0 * factor).epsilon(0.01));
        ++checked;
      }
    }
    CHECK(checked > 500);
    Size_field_parameters p;
    p.background_size_mm = 5.0 * factor;
    p.curvature_fraction = 0.0;
    p.elements_across_diameter = 10.0;
    const auto f = build_size_field(s, p);
    CHECK(f.statistics.radius_rays_missed == 0);
    for (V v : s.mesh.vertices()) {
      const Point_3& q = s.mesh.point(v);
      if (std::abs(q.z() / factor - 30.0) < 20.0 && std::hypot(q.x(), q.y()) > 2.9 * factor) {
        CHECK(f(q) <= 0.6 * factor * 1.01);
        CHECK(f(q) >= 0.6 * factor * 0.97);
      }
    }
    // On the axis, 3 mm from the wall: 0.6 + 0.3 * 3 at most.
    CHECK(f(Point_3(0, 0, 30 * factor)) <= (0.6 + 0.3 * 3 * 1.09) * factor);
    check_gradation(f, p.gradation);
  }
  SECTION("an inside-out tube gives the same diameters") {
    auto s = volume::make_capped_cylinder(3.0, 60.0, 64);
    auto a = vertex_local_diameter(s.mesh);
    CGAL::Polygon_mesh_processing::reverse_face_orientations(s.mesh);
    auto b = vertex_local_diameter(s.mesh);
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i)
      CHECK(a[i] == Approx(b[i]));
  }
}

TEST_CASE("sizing: the field plugs into the meshers and is written for viewing", "[sizing]") {
  auto s = volume::make_capped_cylinder(2.0, 20.0, 48);
  Size_field_parameters p;
  p.background_size_mm = 3.0;
  p.elements_across_diameter = 8.0;
  const auto f = build_size_field(s, p);
  aft::Size_function a = f.function();
  volume::Tetgen_parameters t;
  t.size_function = f.function();
  CHECK(a(Point_3(2, 0, 10)) == Approx(f(Point_3(2, 0, 10))));
  CHECK(t.size_function(Point_3(0, 0, 10)) == Approx(f(Point_3(0, 0, 10))));
  test::Temp_dir dir("sizing");
  const auto img = f.sample_grid();
  CHECK(img.dims() == f.grid_geometry().dims);
  io::write_image(dir / "size.vti", img);
  const auto back = image::to_float(io::read_image(dir / "size.vti"));
  REQUIRE(back.size() == img.size());
  for (std::size_t n = 0; n < img.size(); n += 97)
    CHECK(back[n] == img[n]);
}

TEST_CASE("sizing: bad input throws typed exceptions", "[sizing][bad-input]") {
  const double nan = std::nan("");
  for (double h : {0.0, -1.0, nan, double(INFINITY)})
    CHECK_THROWS_AS(Size_field(h), Invalid_input);
  for (double h : {0.0, -1.0, nan}) {
    CHECK_THROWS_AS(Size_field(1.0, {Point_source{Point_3(0, 0, 0), h, 1.0, 0.1}}), Invalid_input);
    CHECK_THROWS_AS(Size_field(1.0, {}, {Line_source{Point_3(0, 0, 0), Point_3(1, 0, 0), h, 1.0, 0.1}}), Invalid_input);
  }
  CHECK_THROWS_AS(Size_field(1.0, {Point_source{Point_3(0, 0, 0), 1.0, -1.0, 0.1}}), Invalid_input);
  CHECK_THROWS_AS(Size_field(1.0, {Point_source{Point_3(0, 0, 0), 1.0, 1.0, nan}}), Invalid_input);
  CHECK_THROWS_AS(Size_field(1.0, {Point_source{Point_3(nan, 0, 0), 1.0, 1.0, 0.1}}), Invalid_input);
  auto s = volume::make_sphere_surface(5.0, 2);
  auto bad = [&](auto change) {
    Size_field_parameters p;
    change(p);
    CHECK_THROWS_AS(build_size_field(s, p), Invalid_input);
  };
  bad([](Size_field_parameters& p) { p.background_size_mm = -1; });
  bad([&](Size_field_parameters& p) { p.background_size_mm = nan; });
  bad([](Size_field_parameters& p) { p.gradation = 0; });
  bad([](Size_field_parameters& p) { p.curvature_fraction = -0.5; });
  bad([&](Size_field_parameters& p) { p.elements_across_diameter = nan; });
  bad([](Size_field_parameters& p) { p.grid_spacing_mm = -2; });
  bad([](Size_field_parameters& p) { p.point_sources.push_back(Point_source{Point_3(0, 0, 0), 0.0, 1.0, 0.1}); });
  CHECK_THROWS_AS(build_size_field(Labelled_surface<>{}), Invalid_input);
  {
    auto g = s;
    g.mesh.remove_face(*g.mesh.faces().begin());
    CHECK_THROWS_AS(build_size_field(g), Invalid_input);
    CHECK_THROWS_AS(vertex_local_diameter(g.mesh), Invalid_input);
  }
  {
    auto g = s;
    g.mesh.point(*g.mesh.vertices().begin()) = Point_3(nan, 0, 0);
    CHECK_THROWS_AS(build_size_field(g), Invalid_input);
  }
  Size_field_parameters p;
  p.background_size_mm = 10.0;
  p.grid_spacing_mm = 1e-3; // 10^4 per axis
  CHECK_THROWS_AS(build_size_field(s, p), Resource_error);
  CHECK_THROWS_AS(Size_field(1.0).sample({0, 0, 0}, {1, 1, 1}, 1e-4, 1000), Resource_error);
  CHECK_THROWS_AS(Size_field(1.0).sample_grid(), Invalid_input);
}

TEST_CASE("sizing: vasc sizing writes the field as an image", "[sizing][tool]") {
  test::Temp_dir dir("sizing");
  io::write_surface(dir / "cyl.vtp", volume::make_capped_cylinder(3.0, 30.0, 64));
  const auto r = test::run_vasc("sizing \"" + (dir / "cyl.vtp").string() + "\" \"" + (dir / "h.vti").string() +
                                "\" --size 2 --across-diameter 10 --point-source 0,0,0,0.2,0,0.3");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto img = image::to_float(io::read_image(dir / "h.vti"));
  float lo = 1e30f, hi = 0.0f;
  for (float v : img.values()) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  CHECK(lo >= 0.2f * 0.999f);
  CHECK(lo <= 0.35f); // a node near the point source
  CHECK(hi <= 2.0f);
  const auto vtk = test::run_vasc("sizing \"" + (dir / "cyl.vtp").string() + "\" \"" + (dir / "h.vtk").string() +
                                  "\" --size 1.5 --curvature 0 --sample-spacing 1");
  REQUIRE(vtk.exit_code == 0);
  CHECK(image::to_float(io::read_image(dir / "h.vtk")).geometry().spacing[0] == 1.0);
  SECTION("bad input") {
    CHECK(test::run_vasc("sizing \"" + (dir / "cyl.vtp").string() + "\" \"" + (dir / "x.vti").string() + "\" --size -1")
              .exit_code != 0);
    CHECK(test::run_vasc("sizing \"" + (dir / "cyl.vtp").string() + "\" \"" + (dir / "x.vti").string() +
                         "\" --point-source 1,2,3")
              .exit_code != 0);
    CHECK(!std::filesystem::exists(dir / "x.vti"));
  }
}

TEST_CASE("sizing: the VMTK aorta surface", "[sizing][real-data]") {
  const auto s = io::read_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.vtp"));
  Size_field_parameters p;
  p.background_size_mm = 2.0;
  p.curvature_fraction = 0.0;
  p.elements_across_diameter = 10.0;
  const auto f = build_size_field(s, p);
  const auto& st = f.statistics;
  CHECK(st.radius_rays_missed == 0);
  CHECK(st.min_local_diameter > 3.0);  // the renal arteries are the thinnest vessels, several mm wide
  CHECK(st.max_local_diameter < 100.0);
  CHECK(st.min_vertex_size >= st.min_local_diameter / 10.0 * 0.999);
  CHECK(st.max_vertex_size <= 2.0);
  check_gradation(f, p.gradation);
  p.curvature_fraction = 0.5;
  const auto g = build_size_field(s, p);
  CHECK(g.statistics.min_vertex_size >= g.min_size() * 0.999);
  CHECK(g.statistics.mean_vertex_size <= st.mean_vertex_size);
  WARN("aorta: local diameters " << st.min_local_diameter << ".." << st.max_local_diameter << " mm, sizes "
                                 << st.min_vertex_size << ".." << st.max_vertex_size << " (mean " << st.mean_vertex_size
                                 << ") mm; with curvature " << g.statistics.min_vertex_size << ".."
                                 << g.statistics.max_vertex_size << " (mean " << g.statistics.mean_vertex_size << ")");
}
