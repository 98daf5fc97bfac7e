// Tests of the smoothing (section 3.2) and the quality measures, on voxelised phantoms with known
// answers (sphere r = 10 voxels, tilted capped cylinder r = 4 voxels, parallel tubes r = 2 voxels
// one voxel apart) and on CGAL-built meshes.
#include "test_support.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/phantom/phantom.h>
#include <cgal_vasc/phantom/rasterize.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/smooth/internal/icosphere.h>
#include <cgal_vasc/smooth/smooth_surface.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/marching_tetrahedra.h>
#include "fixtures/real_data.h"

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/boost/graph/generators.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <iostream>

using namespace cgal_vasc;

namespace {

constexpr double pi = 3.14159265358979323846;

Surface_mesh tessellate(const image::Label_image& labels) {
  Surface_mesh mesh;
  surface::tessellate_direct_mesh(labels, mesh);
  REQUIRE(num_faces(mesh) > 0);
  return mesh;
}

Surface_mesh voxel_mesh(const phantom::Phantom& p) {
  const auto g = phantom::grid_around(p, {1.0, 1.0, 1.0}, 2.0);
  return tessellate(phantom::rasterize_labels(p, g));
}

double sphere_error(const Surface_mesh& m, const Point_3& c, double r) {
  double e = 0;
  for (auto v : m.vertices())
    e = std::max(e, std::abs(std::sqrt(CGAL::squared_distance(m.point(v), c)) - r));
  return e;
}

quality::Surface_quality measure(const Surface_mesh& m) { return quality::measure_quality(m); }

// The tilted cylinder of radius 4 voxels through a 26 x 26 x 30 grid: the grid's bottom and top
// planes cut it into a capped tube; cap faces get labels 2 and 3.
struct Capped_cylinder {
  Point_3 a{0, 0, 0};
  Vector_3 axis{0, 0, 1};
  double r = 4.0;
  double z_low = -0.5, z_high = 0;
  Surface_mesh mesh;
  double analytic_volume() const { return pi * r * r * (z_high - z_low) / axis.z(); }
  double cap_area() const { return pi * r * r / axis.z(); }
  double radial(const Point_3& p) const {
    const Vector_3 d = p - a;
    const double t = d * axis;
    return std::sqrt(std::max(0.0, d.squared_length() - t * t));
  }
};

Capped_cylinder capped_cylinder() {
  Capped_cylinder c;
  image::Image_geometry g;
  g.dims = {26, 26, 30};
  g.spacing = {1, 1, 1};
  g.origin = {0, 0, 0};
  const Vector_3 axis(0.22, 0.13, 1.0);
  c.axis = axis / std::sqrt(axis.squared_length());
  c.a = Point_3(10.37, 11.71, 0);
  c.z_high = double(g.dims[2]) - 0.5;
  const phantom::Straight_tube tube({c.a.x() - 30 * c.axis.x(), c.a.y() - 30 * c.axis.y(), -30 * c.axis.z()},
                                    {c.a.x() + 60 * c.axis.x(), c.a.y() + 60 * c.axis.y(), 60 * c.axis.z()}, c.r);
  c.mesh = tessellate(phantom::rasterize_labels(tube, g));
  auto labels = face_labels(c.mesh);
  for (auto f : c.mesh.faces()) {
    bool low = true, high = true;
    for (auto v : CGAL::vertices_around_face(c.mesh.halfedge(f), c.mesh)) {
      low &= c.mesh.point(v).z() == c.z_low;
      high &= c.mesh.point(v).z() == c.z_high;
    }
    if (low)
      labels[f] = 2;
    else if (high)
      labels[f] = 3;
  }
  return c;
}

} // namespace

TEST_CASE("smooth: voxelised sphere r = 10 voxels, Taubin defaults vs plain Laplacian", "[smooth]") {
  const Point_3 c(0.3, 0.6, 0.1);
  const double r = 10.0;
  const phantom::Sphere sphere({c.x(), c.y(), c.z()}, r);
  const Surface_mesh voxels = voxel_mesh(sphere);
  const double v_true = 4.0 / 3.0 * pi * r * r * r;
  const auto q0 = measure(voxels);
  REQUIRE(q0.closed);
  REQUIRE_FALSE(q0.self_intersecting);

  Surface_mesh taubin = voxels;
  const auto st = smooth::smooth_surface(taubin, smooth::Smoothing_parameters{});
  const auto qt = measure(taubin);
  Surface_mesh laplace = voxels;
  smooth::Smoothing_parameters lp;
  lp.scheme = smooth::Smoothing_scheme::laplacian;
  (void)smooth::smooth_surface(laplace, lp);
  const auto ql = measure(laplace);
  const double et = sphere_error(taubin, c, r), el = sphere_error(laplace, c, r), e0 = sphere_error(voxels, c, r);
  const double dvt = 100 * (qt.volume - v_true) / v_true, dvl = 100 * (ql.volume - v_true) / v_true;
  WARN("sphere r=10: voxels: max |dist - r| " << e0 << ", volume " << 100 * (q0.volume - v_true) / v_true
                                             << " %; Taubin (" << st.iterations << " it): " << et << " voxel, "
                                             << dvt << " %; Laplacian: " << el << " voxel, " << dvl << " %");
  CHECK(st.free == num_vertices(voxels));
  CHECK(et <= 0.5);
  CHECK(std::abs(dvt) <= 2.0);
  CHECK(qt.closed);
  CHECK_FALSE(qt.self_intersecting);
  // The plain Laplacian with the same iterations shrinks measurably more.
  CHECK(ql.volume < qt.volume);
  CHECK(dvl < -2.0);
  CHECK(std::abs(dvl) > 2 * std::abs(dvt));
  // The staircase is gone: the max angle improves on the voxel surface's right angles only if
  // vertices moved; the mean displacement is a fraction of a voxel.
  CHECK(st.mean_displacement > 0.05);
  CHECK(st.mean_displacement < 0.5);
}

TEST_CASE("smooth: capped tilted cylinder r = 4 voxels keeps its caps planar and its labels", "[smooth]") {
  auto cyl = capped_cylinder();
  const auto q0 = measure(cyl.mesh);
  REQUIRE(q0.closed);
  Surface_mesh m = cyl.mesh;
  const auto st = smooth::smooth_surface(m, smooth::Smoothing_parameters{});
  INFO(smooth::to_string(st));
  CHECK(st.cap_interior > 0);
  CHECK(st.rim_sliding > 0);
  const auto labels = smooth::face_label_vector(m);
  CHECK(labels == smooth::face_label_vector(cyl.mesh)); // smoothing never touches labels
  // Every vertex of a cap face stays exactly on its plane; wall vertices within 0.5 voxel of the
  // analytic cylinder.
  double wall_error = 0, cap_off_plane = 0, cap_radial = 0;
  auto lm = face_labels(m);
  std::vector<int> vertex_label(num_vertices(m), 1);
  for (auto f : m.faces())
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m))
      if (lm[f] != 1)
        vertex_label[v.idx()] = lm[f];
  for (auto v : m.vertices()) {
    const auto& p = m.point(v);
    if (vertex_label[v.idx()] == 1)
      wall_error = std::max(wall_error, std::abs(cyl.radial(p) - cyl.r));
    else {
      const double plane = vertex_label[v.idx()] == 2 ? cyl.z_low : cyl.z_high;
      cap_off_plane = std::max(cap_off_plane, std::abs(p.z() - plane));
      cap_radial = std::max(cap_radial, cyl.radial(p) - cyl.r);
    }
  }
  const auto q = measure(m);
  const double dv = 100 * (q.volume - cyl.analytic_volume()) / cyl.analytic_volume();
  Surface_mesh lap = cyl.mesh;
  smooth::Smoothing_parameters lp;
  lp.scheme = smooth::Smoothing_scheme::laplacian;
  (void)smooth::smooth_surface(lap, lp);
  const double dvl = 100 * (measure(lap).volume - cyl.analytic_volume()) / cyl.analytic_volume();
  WARN("cylinder r=4: voxels volume " << 100 * (q0.volume - cyl.analytic_volume()) / cyl.analytic_volume()
                                      << " %; Taubin: wall max |rho - r| " << wall_error << " voxel, volume " << dv
                                      << " %, cap vertices off plane " << cap_off_plane << "; Laplacian volume " << dvl
                                      << " %");
  CHECK(wall_error <= 0.5);
  CHECK(cap_off_plane < 1e-9);
  CHECK(cap_radial <= 0.5);
  CHECK(std::abs(dv) <= 2.0);
  CHECK(dvl < dv - 1.0);
  CHECK(q.closed);
  CHECK_FALSE(q.self_intersecting);
  // Each cap keeps (about) the analytic ellipse area.
  std::map<int, double> area;
  for (auto f : m.faces()) {
    auto h = m.halfedge(f);
    area[lm[f]] += std::sqrt(CGAL::squared_area(m.point(m.source(h)), m.point(m.target(h)),
                                                m.point(m.target(m.next(h)))));
  }
  CHECK(area[2] == Approx(cyl.cap_area()).epsilon(0.05));
  CHECK(area[3] == Approx(cyl.cap_area()).epsilon(0.05));
}

TEST_CASE("smooth: two tubes r = 2 voxels one voxel apart do not cross with the sphere term", "[smooth]") {
  // Axes half a voxel off the lattice: the voxel walls facing each other are exactly one voxel apart.
  const double r = 2.0, gap = 1.0;
  const phantom::Straight_tube t1({0.5, 0.5, -12}, {0.5, 0.5, 12}, r);
  const phantom::Straight_tube t2({0.5 + 2 * r + gap, 0.5, -12}, {0.5 + 2 * r + gap, 0.5, 12}, r);
  image::Image_geometry g;
  g.dims = {16, 12, 30};
  g.origin = {-4, -5, -14.5};
  const Surface_mesh m1 = tessellate(phantom::rasterize_labels(t1, g));
  const Surface_mesh m2 = tessellate(phantom::rasterize_labels(t2, g));
  Surface_mesh both = m1;
  both += m2;
  REQUIRE_FALSE(measure(both).self_intersecting);
  const std::size_t n1 = num_vertices(m1);
  auto gap_of = [&](const Surface_mesh& joint) {
    // Copy the smoothed positions back to the two tubes and measure the distance between them.
    Surface_mesh a = m1, b = m2;
    for (auto v : a.vertices())
      a.point(v) = joint.point(Surface_mesh::Vertex_index(v.idx()));
    std::vector<Point_3> pa;
    for (auto v : b.vertices())
      b.point(v) = joint.point(Surface_mesh::Vertex_index(std::uint32_t(v.idx() + n1)));
    for (auto v : a.vertices())
      pa.push_back(a.point(v));
    const auto d = quality::distances_to_mesh(pa, b);
    return *std::min_element(d.begin(), d.end());
  };
  CHECK(gap_of(both) == Approx(gap));
  struct Run {
    const char* name;
    smooth::Sphere_term sphere;
    int rings;
    bool intersects = false;
    double gap = 0;
    std::size_t interactions = 0;
  };
  std::vector<Run> runs = {{"repulsion (default)", smooth::Sphere_term::repulsion, 2},
                           {"off", smooth::Sphere_term::off, 2},
                           {"attraction, 1 ring (literal reading)", smooth::Sphere_term::attraction, 1}};
  for (auto& run : runs) {
    Surface_mesh m = both;
    smooth::Smoothing_parameters p;
    p.sphere = run.sphere;
    p.sphere_exclude_rings = run.rings;
    p.keep_valid = false; // the raw scheme: the validity guard would hide a crossing
    run.interactions = smooth::smooth_surface(m, p).sphere_interactions;
    run.intersects = measure(m).self_intersecting;
    run.gap = gap_of(m);
    WARN("parallel tubes r=2 gap 1 voxel, sphere term " << run.name << ": "
                                                        << (run.intersects ? "SELF-INTERSECTING" : "no self-intersections")
                                                        << ", smallest wall distance " << run.gap << " voxel, "
                                                        << run.interactions << " active pair-steps");
  }
  CHECK_FALSE(runs[0].intersects);
  CHECK(runs[0].interactions > 0);
  CHECK(runs[0].gap > 0.5);
  // The repulsion keeps the walls further apart than smoothing without it.
  CHECK(runs[0].gap > runs[1].gap);
  // Whatever the sphere term, the validity guard (on by default) never lets the walls cross.
  for (const auto sphere : {smooth::Sphere_term::off, smooth::Sphere_term::attraction}) {
    Surface_mesh m = both;
    smooth::Smoothing_parameters p;
    p.sphere = sphere;
    p.sphere_exclude_rings = 1;
    const auto st = smooth::smooth_surface(m, p);
    CHECK(st.guarded);
    CHECK_FALSE(measure(m).self_intersecting);
  }
}

TEST_CASE("smooth: icosphere is a fixed point up to shrinkage; Taubin shrinks far less", "[smooth]") {
  const Surface_mesh ico = smooth::internal::make_icosphere(4, 10.0);
  const double v0 = measure(ico).volume;
  Surface_mesh a = ico, b = ico;
  smooth::Smoothing_parameters p;
  (void)smooth::smooth_surface(a, p);
  p.scheme = smooth::Smoothing_scheme::laplacian;
  (void)smooth::smooth_surface(b, p);
  const double va = measure(a).volume, vb = measure(b).volume;
  // Taubin's pass band amplifies the lowest frequencies slightly (f(k) = (1 - lambda k)(1 - mu k)
  // peaks at 1.001 for k = k_PB / 2): the sphere grows a little, the Laplacian shrinks it much more.
  WARN("icosphere r=10, 30 iterations: Taubin volume " << 100 * (va - v0) / v0 << " %, Laplacian "
                                                      << 100 * (vb - v0) / v0 << " %");
  CHECK(std::abs(va - v0) / v0 < 0.02);
  CHECK(vb < va);
  CHECK((v0 - vb) / v0 > 5 * std::abs(va - v0) / v0);
  // Uniform weights on a near-uniform mesh: the same within round-off of the 1/d weights' effect.
  Surface_mesh c = ico;
  smooth::Smoothing_parameters u;
  u.weights = smooth::Edge_weights::uniform;
  (void)smooth::smooth_surface(c, u);
  CHECK(std::abs(measure(c).volume - v0) / v0 < 0.02);
}

TEST_CASE("smooth: same result at scale 1e-3 and 1e3", "[smooth]") {
  const phantom::Sphere sphere({0.3, 0.6, 0.1}, 6.0);
  const Surface_mesh base = voxel_mesh(sphere);
  Surface_mesh ref = base;
  (void)smooth::smooth_surface(ref);
  for (double s : {1e-3, 1e3}) {
    Surface_mesh m = base;
    for (auto v : m.vertices())
      m.point(v) = Point_3(m.point(v).x() * s, m.point(v).y() * s, m.point(v).z() * s);
    (void)smooth::smooth_surface(m);
    double e = 0;
    for (auto v : m.vertices())
      e = std::max(e, std::sqrt(CGAL::squared_distance(
                          Point_3(m.point(v).x() / s, m.point(v).y() / s, m.point(v).z() / s), ref.point(v))));
    CHECK(e < 1e-9);
  }
}

TEST_CASE("smooth: open boundary vertices stay fixed", "[smooth]") {
  Surface_mesh m = smooth::internal::make_icosphere(3, 5.0);
  std::vector<Surface_mesh::Face_index> upper;
  for (auto f : m.faces()) {
    auto h = m.halfedge(f);
    if (m.point(m.source(h)).z() > 2.0 && m.point(m.target(h)).z() > 2.0 && m.point(m.target(m.next(h))).z() > 2.0)
      upper.push_back(f);
  }
  for (auto f : upper)
    CGAL::Euler::remove_face(m.halfedge(f), m);
  m.collect_garbage();
  REQUIRE_FALSE(CGAL::is_closed(m));
  const Surface_mesh before = m;
  const auto st = smooth::smooth_surface(m);
  CHECK(st.border > 0);
  std::size_t border_checked = 0;
  for (auto v : m.vertices())
    if (m.is_border(v)) {
      CHECK(m.point(v) == before.point(v));
      ++border_checked;
    }
  CHECK(border_checked == st.border);
}

TEST_CASE("smooth: bad parameters and meshes are refused", "[smooth][bad-input]") {
  Surface_mesh m = smooth::internal::make_icosphere(1, 1.0);
  smooth::Smoothing_parameters p;
  p.mu = -0.5; // |mu| < lambda: eq. 8 needs mu < -lambda
  CHECK_THROWS_AS(smooth::smooth_surface(m, p), Invalid_input);
  p = {};
  p.lambda = std::nan("");
  CHECK_THROWS_AS(smooth::smooth_surface(m, p), Invalid_input);
  p = {};
  p.iterations = -1;
  CHECK_THROWS_AS(smooth::smooth_surface(m, p), Invalid_input);
  p = {};
  p.sphere_scale_mu = -0.3;
  CHECK_THROWS_AS(smooth::smooth_surface(m, p), Invalid_input);
  Surface_mesh quad;
  auto a = quad.add_vertex(Point_3(0, 0, 0)), b = quad.add_vertex(Point_3(1, 0, 0)),
       c = quad.add_vertex(Point_3(1, 1, 0)), d = quad.add_vertex(Point_3(0, 1, 0));
  quad.add_face(a, b, c, d);
  CHECK_THROWS_AS(smooth::smooth_surface(quad), Invalid_input);
}

TEST_CASE("quality: angles, aspect ratio and fidelity on known shapes", "[quality]") {
  Surface_mesh t;
  auto a = t.add_vertex(Point_3(0, 0, 0)), b = t.add_vertex(Point_3(1, 0, 0)), c = t.add_vertex(Point_3(0, 1, 0));
  t.add_face(a, b, c);
  auto q = quality::measure_quality(t);
  CHECK(q.max_angle.max == Approx(90));
  CHECK(q.min_angle.min == Approx(45));
  CHECK(q.max_angle_deviation.max == Approx(30));
  CHECK(q.aspect_ratio.max == Approx(std::sqrt(2.0) / (2 * std::sqrt(3.0) * (0.5 / (1 + std::sqrt(2.0) / 2)))));
  CHECK_FALSE(q.closed);
  CHECK(q.border_edges == 3);
  CHECK(q.max_angle_histogram.counts[3] == 1); // [90, 100)
  const Surface_mesh s10 = smooth::internal::make_icosphere(5, 10.0), s105 = smooth::internal::make_icosphere(5, 10.5);
  const auto qs = quality::measure_quality(s10);
  CHECK(qs.closed);
  CHECK(qs.non_manifold_vertices == 0);
  CHECK(qs.connected_components == 1);
  CHECK(qs.volume == Approx(4.0 / 3.0 * pi * 1000).epsilon(0.01));
  CHECK(qs.max_angle.max < 80);
  quality::Fidelity_parameters fp;
  fp.voxel_size = 0.5;
  const auto f = quality::measure_fidelity(s10, s105, fp);
  CHECK(f.a_to_b.max == Approx(0.5).margin(0.02));
  CHECK(f.b_to_a.max == Approx(0.5).margin(0.02));
  CHECK(f.hausdorff / fp.voxel_size == Approx(1.0).margin(0.04));
  CHECK(f.volume_change_percent == Approx(100 * (1000.0 / 1157.625 - 1)).epsilon(0.01));
  CHECK(quality::to_json(f).find("hausdorff_voxels") != std::string::npos);
  CHECK(quality::to_json(qs).find("max_angle_histogram") != std::string::npos);
  Surface_mesh empty;
  CHECK_THROWS_AS(quality::measure_fidelity(empty, s10), Invalid_input);
}

TEST_CASE("smooth/quality tools: vasc smooth, vasc quality --json, bad input", "[smooth][tool]") {
  test::Temp_dir dir("smooth_tool");
  const auto in = dir / "ico.ply";
  cut::write_labelled_surface(in, {smooth::internal::make_icosphere(3, 5.0), {}});
  auto r = test::run_vasc("smooth \"" + in.string() + "\" \"" + (dir / "out.off").string() + "\" --report");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("smoothing:") != std::string::npos);
  CHECK(r.output.find("symmetric Hausdorff") != std::string::npos);
  CHECK(std::filesystem::exists(dir / "out.off"));
  r = test::run_vasc("quality \"" + (dir / "out.off").string() + "\" --json");
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("\"closed\": true") != std::string::npos);
  r = test::run_vasc("smooth \"" + (dir / "missing.off").string() + "\" \"" + (dir / "x.off").string() + "\"");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("missing.off") != std::string::npos);
  r = test::run_vasc("smooth \"" + in.string() + "\" \"" + (dir / "x.off").string() + "\" --mu -0.1");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("mu") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "x.off"));
  r = test::run_vasc("smooth \"" + in.string() + "\" \"" + (dir / "x.xyz").string() + "\"");
  CHECK(r.exit_code == 1);
}

// ---- validity guard (untangle.h) -------------------------------------------------------------------

TEST_CASE("untangle: vertices pushed through another wall go back until no face intersects", "[smooth][untangle]") {
  // Two disjoint icosahedra (the valid reference); the moved copy pushes the second into the first.
  Surface_mesh mesh;
  CGAL::make_icosahedron(mesh, Point_3(0, 0, 0), 1.0);
  CGAL::make_icosahedron(mesh, Point_3(3, 0, 0), 1.0);
  REQUIRE(surface::check_surface(mesh, {}).valid());
  const auto reference = smooth::vertex_positions(mesh);
  for (auto v : mesh.vertices())
    if (mesh.point(v).x() > 1.5)
      mesh.point(v) = mesh.point(v) + Vector_3(-1.6, 0, 0);
  REQUIRE(surface::check_surface(mesh, {}).self_intersecting_pairs > 0);
  const auto st = smooth::untangle_toward(mesh, reference);
  CHECK(st.new_pairs > 0);
  CHECK(st.input_pairs == 0);
  CHECK(st.moved_vertices > 0);
  CHECK(surface::check_surface(mesh, {}).valid());
  // Vertices far from the contact keep the moved positions (only the offending region went back).
  std::size_t kept = 0;
  for (auto v : mesh.vertices())
    kept += mesh.point(v) != reference[v.idx()];
  CHECK(kept > 0);
  // A reference of another size is refused.
  CHECK_THROWS_AS(smooth::untangle_toward(mesh, std::vector<Point_3>(3)), Invalid_input);
}

TEST_CASE("smooth: the validity guard keeps a 12-triangle cube valid",
          "[smooth][untangle]") {
  namespace PMP = CGAL::Polygon_mesh_processing;
  // CGAL's data/meshes/cube.off (2 x 2 x 2, 12 triangles), as that file lists it.
  Surface_mesh cube;
  {
    const double xyz[8][3] = {{-1, -1, -1}, {-1, 1, -1}, {1, 1, -1}, {1, -1, -1},
                              {-1, -1, 1},  {-1, 1, 1},  {1, 1, 1},  {1, -1, 1}};
    const int tri[12][3] = {{0, 1, 3}, {3, 1, 2}, {0, 4, 1}, {1, 4, 5}, {3, 2, 7}, {7, 2, 6},
                            {4, 0, 3}, {7, 4, 3}, {6, 4, 7}, {6, 5, 4}, {1, 5, 6}, {2, 1, 6}};
    std::vector<Surface_mesh::Vertex_index> v;
    for (const auto& p : xyz)
      v.push_back(cube.add_vertex(Point_3(p[0], p[1], p[2])));
    for (const auto& t : tri)
      REQUIRE(cube.add_face(v[t[0]], v[t[1]], v[t[2]]) != Surface_mesh::null_face());
  }
  REQUIRE(surface::check_surface(cube, {}).valid());
  const double v0 = surface::check_surface(cube, {}).volume;
  { // the raw scheme folds it (3 self-intersecting pairs: what `vasc smooth` wrote before the guard)
    Surface_mesh raw = cube;
    smooth::Smoothing_parameters p;
    p.keep_valid = false;
    (void)smooth::smooth_surface(raw, p);
    CHECK(surface::check_surface(raw, {}).self_intersecting_pairs > 0);
  }
  // Taubin's filter attenuates every non-zero frequency of so coarse a mesh: the cube shrinks toward
  // a point (`vasc smooth` refuses that result); whatever it does, the result must stay valid.
  Surface_mesh m = cube;
  const auto st = smooth::smooth_surface(m);
  const auto r = surface::check_surface(m, {});
  INFO(surface::to_text(r) << "\n" << smooth::to_string(st));
  CHECK(st.guarded);
  CHECK(st.guard.new_pairs > 0);
  CHECK(r.valid());
  CHECK(r.volume > 0);
  CHECK(r.volume <= v0 * (1 + 1e-9));

}

TEST_CASE("smooth: the guard leaves the input's own defects alone and adds none", "[smooth][untangle]") {
  namespace PMP = CGAL::Polygon_mesh_processing;
  // Two overlapping icospheres: self-intersecting as given.
  Surface_mesh m = smooth::internal::make_icosphere(2, 1.0);
  Surface_mesh b = smooth::internal::make_icosphere(2, 1.0);
  for (auto v : b.vertices())
    b.point(v) = b.point(v) + Vector_3(1.2, 0.1, 0.05);
  m += b;
  using F = Surface_mesh::Face_index;
  std::vector<std::pair<F, F>> before, after;
  PMP::self_intersections(m, std::back_inserter(before));
  REQUIRE_FALSE(before.empty());
  const auto st = smooth::smooth_surface(m);
  CHECK(st.guard.input_pairs == before.size());
  PMP::self_intersections(m, std::back_inserter(after));
  std::set<std::pair<std::size_t, std::size_t>> known;
  for (const auto& [a, c] : before)
    known.insert(std::minmax(std::size_t(a), std::size_t(c)));
  for (const auto& [a, c] : after)
    CHECK(known.count(std::minmax(std::size_t(a), std::size_t(c))) == 1);
  // vasc smooth refuses such an input with the file named, and writes nothing.
  test::Temp_dir dir("smooth_defects");
  const auto in = dir / "two.off";
  cut::write_labelled_surface(in, {m, {}});
  const auto r = test::run_vasc("smooth \"" + in.string() + "\" \"" + (dir / "out.off").string() + "\"");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("two.off") != std::string::npos);
  CHECK(r.output.find("self-intersecting") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "out.off"));
}

TEST_CASE("smooth: the grid sphere search gives the brute-force result bit for bit on random meshes",
          "[smooth][random]") {
  // Two tubes 1 voxel apart (many sphere interactions) and the capped cylinder (plane and rim
  // vertices), jittered at random; 3 % of the vertices get a large kick, so that the fast set, the
  // single-vertex searches and the rebuilds all run. The grid's lists, whatever the skin, must find
  // exactly the pairs that all-pairs finds: the active neighbours are summed in index order, so the
  // positions must agree to the last bit.
  const phantom::Straight_tube t1({0.5, 0.5, -8}, {0.5, 0.5, 8}, 2.0);
  const phantom::Straight_tube t2({5.5, 0.5, -8}, {5.5, 0.5, 8}, 2.0);
  image::Image_geometry g;
  g.dims = {16, 12, 20};
  g.origin = {-4, -5, -9.5};
  Surface_mesh tubes = tessellate(phantom::rasterize_labels(t1, g));
  tubes += tessellate(phantom::rasterize_labels(t2, g));
  const Surface_mesh capped = capped_cylinder().mesh;
  std::size_t total_requeries = 0, total_rebuilds = 0, total_fast = 0;
  for (int seed = 1; seed <= 4; ++seed) {
    const Surface_mesh& base = seed % 2 ? tubes : capped;
    CGAL::Random rng(static_cast<unsigned>(seed));
    smooth::Smoothing_parameters p;
    p.iterations = 12;
    p.weights = seed <= 2 ? smooth::Edge_weights::inverse_distance : smooth::Edge_weights::uniform;
    p.sphere = seed == 4 ? smooth::Sphere_term::attraction : smooth::Sphere_term::repulsion;
    p.sphere_exclude_rings = seed == 4 ? 1 : 2;
    const auto classification = smooth::classify_vertices(base);
    auto arrays = smooth::make_smoothing_arrays(base, classification, p);
    for (std::size_t i = 0; i < arrays.size(); ++i) {
      const double a = rng.get_double() < 0.03 ? 1.5 : 0.2;
      for (int d = 0; d < 3; ++d)
        arrays.xyz[3 * i + d] += rng.get_double(-a, a);
    }
    auto brute = arrays;
    smooth::Smoothing_statistics sb;
    p.sphere_search = smooth::Sphere_search::brute_force;
    smooth::smooth_arrays(brute, p, sb);
    REQUIRE(sb.sphere_interactions > 0);
    p.sphere_search = smooth::Sphere_search::grid;
    for (const double skin : {0.02, 0.5, 3.0}) {
      auto grid = arrays;
      smooth::Smoothing_statistics sg;
      p.sphere_skin_rel = skin;
      smooth::smooth_arrays(grid, p, sg);
      INFO("seed " << seed << " skin " << skin << ": " << sg.sphere_rebuilds << " builds, " << sg.sphere_requeries
                   << " single-vertex searches, fast set up to " << sg.sphere_fast_max);
      CHECK(sg.sphere_interactions == sb.sphere_interactions);
      std::size_t differ = 0;
      for (std::size_t k = 0; k < grid.xyz.size(); ++k)
        differ += grid.xyz[k] != brute.xyz[k];
      CHECK(differ == 0);
      total_requeries += sg.sphere_requeries;
      total_rebuilds += sg.sphere_rebuilds;
      total_fast += sg.sphere_fast_max;
      // The parallel path (TBB; chunks of vertices, outputs merged in order): the same bits and the
      // same search statistics with 2 and 3 threads as with 1.
      for (const int threads : {2, 3}) {
        auto par = arrays;
        smooth::Smoothing_statistics sp;
        p.threads = threads;
        smooth::smooth_arrays(par, p, sp);
        p.threads = 1;
#ifdef CGAL_VASC_HAVE_TBB
        CHECK(sp.threads == threads);
#endif
        std::size_t differ_threads = 0;
        for (std::size_t k = 0; k < par.xyz.size(); ++k)
          differ_threads += par.xyz[k] != grid.xyz[k];
        CHECK(differ_threads == 0);
        CHECK(sp.sphere_interactions == sg.sphere_interactions);
        CHECK(sp.sphere_rebuilds == sg.sphere_rebuilds);
        CHECK(sp.sphere_requeries == sg.sphere_requeries);
        CHECK(sp.sphere_fast_max == sg.sphere_fast_max);
        CHECK(sp.sphere_candidates == sg.sphere_candidates);
        CHECK(sp.sphere_vertices_last == sg.sphere_vertices_last);
      }
    }
    // All pairs with 2 threads too.
    auto brute2 = arrays;
    smooth::Smoothing_statistics sb2;
    p.sphere_search = smooth::Sphere_search::brute_force;
    p.threads = 2;
    smooth::smooth_arrays(brute2, p, sb2);
    p.threads = 1;
    CHECK(brute2.xyz == brute.xyz);
  }
  // The paths beyond the plain lists ran.
  CHECK(total_requeries > 0);
  CHECK(total_fast > 0);
  CHECK(total_rebuilds > 12);
}

TEST_CASE("smooth: 1 and 2 threads give the same surface bit for bit (voxel ball, defaults and no sphere term)",
          "[smooth][random]") {
  // A larger mesh than the random test's (17 K vertices: the chunks are long), through
  // smooth_surface with the defaults (1/d weights, repulsion, guard) and without the sphere term.
  const phantom::Sphere ball({0.31, 0.17, 0.23}, 30.0);
  const Surface_mesh input = tessellate(phantom::rasterize_labels(ball, phantom::grid_around(ball, {1, 1, 1}, 2.0)));
  REQUIRE(num_vertices(input) > 10000);
  for (const auto sphere : {smooth::Sphere_term::repulsion, smooth::Sphere_term::off}) {
    smooth::Smoothing_parameters p;
    p.sphere = sphere;
    Surface_mesh serial = input, parallel = input;
    const auto s1 = smooth::smooth_surface(serial, p);
    p.threads = 2;
    const auto s2 = smooth::smooth_surface(parallel, p);
    std::size_t differ = 0;
    for (auto v : serial.vertices())
      differ += serial.point(v) != parallel.point(v);
    CHECK(differ == 0);
    CHECK(s1.sphere_interactions == s2.sphere_interactions);
    CHECK(s1.sphere_rebuilds == s2.sphere_rebuilds);
  }
}

TEST_CASE("smooth: aorta.mha segmented: p95 distance to the iso-surface within half a voxel; where the max is",
          "[smooth][real-data]") {
  // The paper's claim (every point within half a voxel of the iso-surface) measured on real data:
  // the segment stage's aorta (doc/image.md), direct tessellation, smoothed with the defaults,
  // distances from the vertices to the marching-tetrahedra iso-surface of the labels at 0.5 (as
  // vasc bench chain). The bound that holds is the 95th percentile within half the smallest
  // spacing (0.879 mm in plane, 1.5 mm between slices); the maximum is reported with its vertex.
  const auto seg = test::segment_vmtk_aorta();
  const auto& labels = seg.labels;
  image::Image_f f(labels.geometry(), 0.0f);
  for (std::size_t n = 0; n < f.size(); ++n)
    f[n] = labels[n] ? 1.0f : 0.0f;
  Surface_mesh iso;
  surface::to_mesh(surface::marching_tetrahedra(f), iso);
  auto input = test::segmented_vmtk_aorta();
  const Surface_mesh voxel_faces = input.mesh;
  Surface_mesh m = input.mesh;
  (void)smooth::smooth_surface(m, smooth::Smoothing_parameters{});
  const std::vector<Point_3> before(voxel_faces.points().begin(), voxel_faces.points().end());
  const std::vector<Point_3> after(m.points().begin(), m.points().end());
  REQUIRE(before.size() == after.size());
  const std::vector<double> d0 = quality::distances_to_mesh(before, iso), d1 = quality::distances_to_mesh(after, iso);
  const std::vector<double> to_voxels = quality::distances_to_mesh(after, voxel_faces);
  const std::size_t worst = std::size_t(std::max_element(d1.begin(), d1.end()) - d1.begin());
  std::vector<double> sorted = d1;
  const auto s1 = quality::summarize(sorted);
  const double h = labels.geometry().min_spacing();
  const auto& g = labels.geometry();
  const double half_max_spacing = 0.5 * std::max({g.spacing[0], g.spacing[1], g.spacing[2]});
  WARN("aorta.mha smoothed: to the iso-surface max " << s1.max << " mm, p95 " << s1.p95 << " mm, mean " << s1.mean
       << " mm; half voxel " << 0.5 * h << " mm (in plane), " << half_max_spacing << " mm (slices); worst vertex "
       << worst << " at " << after[worst] << " (voxel-face position " << before[worst] << ", moved "
       << std::sqrt(CGAL::squared_distance(before[worst], after[worst])) << " mm; its voxel-face distance to the iso "
       << d0[worst] << " mm; now " << to_voxels[worst] << " mm from the voxel faces)");
  CHECK(s1.p95 <= 0.5 * h);
  CHECK(s1.mean <= 0.25 * h);
}
