// Tests of the test surfaces and of the volume meshers (TetGen, CGAL Mesh_3): every mesh they
// produce on the phantoms must pass check_volume_mesh.
#include "test_support.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/isolated_run.h>
#include <cgal_vasc/volume/mesh3_mesher.h>
#include <cgal_vasc/volume/test_surfaces.h>
#include <cgal_vasc/volume/volume_quality.h>
#ifdef CGAL_VASC_HAVE_TETGEN
#include <cgal_vasc/volume/tetgen_mesher.h>
#endif

#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/Euler_operations.h>
#include <CGAL/boost/graph/helpers.h>

#include <set>

using namespace cgal_vasc;
using namespace cgal_vasc::volume;
namespace PMP = CGAL::Polygon_mesh_processing;

namespace {
constexpr double pi = 3.14159265358979323846;

std::set<int> labels_of(const Surface_mesh& m) {
  std::set<int> out;
  const auto l = m.property_map<Surface_mesh::Face_index, int>(face_label_property);
  REQUIRE(l.second);
  for (auto f : m.faces())
    out.insert(l.first[f]);
  return out;
}

void require_valid_surface(const Surface_mesh& m) {
  REQUIRE(CGAL::is_triangle_mesh(m));
  REQUIRE(CGAL::is_closed(m));
  REQUIRE(PMP::is_outward_oriented(m));
  REQUIRE_FALSE(PMP::does_self_intersect(m));
}
/// The check of a mesher that approximates the input surface (Mesh_3): boundary within `tolerance`
/// mm of it, everything else as for a conforming mesh.
Volume_check_report check_approximating(const Volume_mesh& mesh, const Surface_mesh& input, double tolerance) {
  Check_volume_parameters c;
  c.conformity = Conformity_requirement::approximate;
  c.approximation_tolerance = tolerance;
  return check_volume_mesh(mesh, input, c);
}

} // namespace

TEST_CASE("test surfaces: closed, outward, labelled, volumes near the analytic ones", "[volume]") {
  const auto sphere = make_sphere_surface(2.0, 3);
  require_valid_surface(sphere.mesh);
  CHECK(sphere.mesh.number_of_faces() == 20 * 64);
  CHECK(enclosed_volume(sphere.mesh) == Approx(4.0 / 3.0 * pi * 8.0).epsilon(0.01));
  CHECK(labels_of(sphere.mesh) == std::set<int>{1});

  const auto cylinder = make_capped_cylinder(1.5, 6.0, 32);
  require_valid_surface(cylinder.mesh);
  CHECK(labels_of(cylinder.mesh) == std::set<int>{1, 2, 3});
  CHECK(enclosed_volume(cylinder.mesh) == Approx(pi * 1.5 * 1.5 * 6.0).epsilon(0.01));
  const auto l = cylinder.mesh.property_map<Surface_mesh::Face_index, int>(face_label_property).first;
  for (auto f : cylinder.mesh.faces())
    if (l[f] != 1)
      for (auto v : CGAL::vertices_around_face(cylinder.mesh.halfedge(f), cylinder.mesh))
        CHECK(cylinder.mesh.point(v).z() == (l[f] == 2 ? 0.0 : 6.0)); // caps exactly planar

  const auto y = make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 32);
  require_valid_surface(y.mesh);
  CHECK(labels_of(y.mesh) == std::set<int>{1, 2, 3, 4});
  const double cylinders = pi * (5.0 + 2 * 0.64 * 5.0);
  CHECK(enclosed_volume(y.mesh) > 0.8 * cylinders);
  CHECK(enclosed_volume(y.mesh) < 1.3 * cylinders);

  CHECK_THROWS_AS(make_sphere_surface(-1.0, 2), Invalid_input);
  CHECK_THROWS_AS(make_capped_cylinder(1.0, 0.0, 16), Invalid_input);
  CHECK_THROWS_AS(make_capped_cylinder(1.0, 1.0, 3), Invalid_input);

  // Voxelisation: the voxel count times the voxel volume approaches the enclosed volume.
  const auto image = voxelize_surface(cylinder.mesh, 0.1);
  std::size_t inside = 0;
  for (auto v : image.values())
    inside += v != 0;
  CHECK(double(inside) * 1e-3 == Approx(enclosed_volume(cylinder.mesh)).epsilon(0.03));
}

TEST_CASE("isolated run: payload, exceptions, crash and time limit", "[volume]") {
  auto ok = run_isolated([] { return std::string("hello"); }, 10.0);
  CHECK(ok.status == Isolated_result::Status::finished);
  CHECK(ok.exit_code == 0);
  CHECK(ok.payload == "hello");
  CHECK(ok.peak_rss_bytes > 0);
  auto thrown = run_isolated([]() -> std::string { throw Invalid_input("bad thing"); }, 10.0);
  CHECK(thrown.exit_code == 2);
  CHECK(thrown.message == "bad thing");
  auto crash = run_isolated([]() -> std::string { std::abort(); }, 10.0);
  CHECK(crash.status == Isolated_result::Status::crashed);
  auto hang = run_isolated([]() -> std::string { for (;;) ::pause(); }, 0.3);
  CHECK(hang.status == Isolated_result::Status::timed_out);
  CHECK(hang.seconds < 5.0);

  Volume_mesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.tetrahedra = {{0, 1, 2, 3}};
  m.boundary_faces = extract_boundary_faces(m.tetrahedra);
  m.boundary_labels = {1, 2, 3, 4};
  m.regions = {7};
  m.label_names = {{1, "wall"}, {2, "inlet"}};
  const auto back = deserialize_volume_mesh(serialize_volume_mesh(m));
  CHECK(back.points == m.points);
  CHECK(back.tetrahedra == m.tetrahedra);
  CHECK(back.boundary_faces == m.boundary_faces);
  CHECK(back.boundary_labels == m.boundary_labels);
  CHECK(back.regions == m.regions);
  CHECK(back.label_names == m.label_names);
  const std::string bytes = serialize_volume_mesh(m);
  CHECK_THROWS_AS(deserialize_volume_mesh(bytes.substr(0, bytes.size() - 3)), Format_error);
}

#ifdef CGAL_VASC_HAVE_TETGEN
TEST_CASE("tetgen: -Y keeps the surface; conforming, labelled, volume exact to 1e-9", "[volume]") {
  const std::vector<std::pair<std::string, Labelled_surface<>>> cases = {
      {"sphere", make_sphere_surface(2.0, 3)},
      {"cylinder", make_capped_cylinder(1.0, 5.0, 24)},
      {"y-bifurcation", make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24)}};
  for (const auto& [name, surface] : cases) {
    INFO(name);
    for (bool keep : {true, false}) {
      INFO("keep_surface " << keep);
      Tetgen_parameters p;
      p.keep_surface = keep;
      p.target_edge_length = 0.4;
      Tetgen_statistics s;
      const Volume_mesh mesh = tetgen_mesh(surface, p, &s);
      Check_volume_parameters c;
      c.conformity = keep ? Conformity_requirement::identical : Conformity_requirement::conforming;
      const auto r = check_volume_mesh(mesh, surface.mesh, c);
      INFO(to_text(r));
      CHECK(r.passed());
      CHECK(r.volume_difference_rel <= 1e-9);
      CHECK(r.cells_volume == Approx(enclosed_volume(surface.mesh)).epsilon(1e-9));
      CHECK(r.unlabelled_faces == 0);
      CHECK(s.unlabelled_faces == 0);
      CHECK(r.faces_per_label.size() == labels_of(surface.mesh).size());
      if (keep) {
        CHECK(r.conformity == Conformity::identical);
        CHECK(s.surface_kept);
        CHECK(s.switches.find('Y') != std::string::npos);
      }
      CHECK(mesh.tetrahedra.size() > 1000);
      CHECK(s.peak_memory_bytes > 0);
      const auto q = volume_quality(mesh);
      CHECK(q.degenerate_tetrahedra == 0);
      CHECK(q.min_dihedral > 0.0);
    }
  }
}

TEST_CASE("tetgen: size, size function, regions, in-process", "[volume]") {
  const auto surface = make_capped_cylinder(1.0, 4.0, 24);
  Tetgen_parameters p;
  p.target_edge_length = 0.5;
  const auto coarse = tetgen_mesh(surface, p);
  p.target_edge_length = 0.25;
  const auto fine = tetgen_mesh(surface, p);
  CHECK(fine.tetrahedra.size() > 4 * coarse.tetrahedra.size());

  // A size function: fine near z = 4, coarse near z = 0.
  Tetgen_parameters graded;
  graded.size_function = [](const Point_3& x) { return 0.15 + 0.15 * (4.0 - x.z()); };
  graded.region_seeds = {{Point_3(0, 0, 2), 5}};
  graded.isolate = false;
  const auto g = tetgen_mesh(surface, graded);
  const auto gr = check_volume_mesh(g, surface.mesh);
  INFO(to_text(gr));
  REQUIRE(gr.passed());
  std::size_t top = 0, bottom = 0;
  for (const auto& t : g.tetrahedra) {
    const double z = (g.points[t[0]][2] + g.points[t[1]][2] + g.points[t[2]][2] + g.points[t[3]][2]) / 4;
    if (z > 3.0)
      ++top;
    else if (z < 1.0)
      ++bottom;
  }
  CHECK(top > 3 * bottom);
  REQUIRE(g.regions.size() == g.tetrahedra.size());
  CHECK(std::all_of(g.regions.begin(), g.regions.end(), [](int r) { return r == 5; }));
}

TEST_CASE("tetgen: bad input and hangs give clear errors", "[volume][bad-input]") {
  // Two overlapping spheres in one surface: self-intersecting.
  Labelled_surface<> two = make_sphere_surface(1.0, 2);
  const auto other = make_sphere_surface(1.0, 2, Point_3(0.5, 0.2, 0.1));
  {
    std::vector<Surface_mesh::Vertex_index> map;
    for (auto v : other.mesh.vertices())
      map.push_back(two.mesh.add_vertex(other.mesh.point(v)));
    auto l = face_labels(two.mesh);
    for (auto f : other.mesh.faces()) {
      std::vector<Surface_mesh::Vertex_index> vs;
      for (auto v : CGAL::vertices_around_face(other.mesh.halfedge(f), other.mesh))
        vs.push_back(map[std::size_t(v)]);
      l[two.mesh.add_face(vs)] = 1;
    }
  }
  try {
    tetgen_mesh(two);
    FAIL("no exception");
  } catch (const Invalid_input& e) {
    CHECK(std::string(e.what()).find("self-intersect") != std::string::npos);
  }
  // Open surface.
  Labelled_surface<> open = make_sphere_surface(1.0, 1);
  CGAL::Euler::remove_face(open.mesh.halfedge(*open.mesh.faces().begin()), open.mesh);
  CHECK_THROWS_AS(tetgen_mesh(open), Invalid_input);
  // Label 0.
  Labelled_surface<> unlabelled = make_sphere_surface(1.0, 1);
  face_labels(unlabelled.mesh)[*unlabelled.mesh.faces().begin()] = 0;
  CHECK_THROWS_AS(tetgen_mesh(unlabelled), Invalid_input);
  // Bad parameters.
  Tetgen_parameters bad;
  bad.max_radius_edge_ratio = 0.5;
  CHECK_THROWS_AS(tetgen_mesh(make_sphere_surface(1.0, 1), bad), Invalid_input);
  // A time limit far too short for the work: killed, with a message saying so.
  Tetgen_parameters slow;
  slow.target_edge_length = 0.02;
  slow.time_limit = 0.2;
  try {
    tetgen_mesh(make_sphere_surface(1.0, 3), slow);
    FAIL("no exception");
  } catch (const Algorithm_failure& e) {
    CHECK(std::string(e.what()).find("did not finish within") != std::string::npos);
  }
}
#endif

TEST_CASE("mesh3 surface form: valid, labelled, planar caps, serial and parallel", "[volume]") {
  const auto cylinder = make_capped_cylinder(1.0, 4.0, 32);
  for (bool parallel : {false, true}) {
    if (parallel && !mesh3_parallel_available())
      continue;
    INFO("parallel " << parallel);
    Mesh3_parameters p;
    p.size = 0.3;
    p.parallel = parallel;
    Mesh3_statistics s;
    const Volume_mesh mesh = mesh3_from_surface(cylinder, p, &s);
    CHECK(s.parallel == parallel);
    CHECK(s.protected_polylines == 2); // the two cap rims
    const auto r = check_approximating(mesh, cylinder.mesh, 0.1);
    INFO(to_text(r));
    CHECK(r.passed());
    CHECK(r.faces_per_label.size() == 3);
    CHECK(r.cells_volume == Approx(enclosed_volume(cylinder.mesh)).epsilon(0.02));
    // Caps stay planar: every vertex of a cap face is on its cap plane.
    double worst = 0.0;
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f)
      if (mesh.boundary_labels[f] != wall_label)
        for (auto v : mesh.boundary_faces[f])
          worst = std::max(worst, std::abs(mesh.points[v][2] - (mesh.boundary_labels[f] == 2 ? 0.0 : 4.0)));
    CHECK(worst < 1e-9);
  }
  const auto sphere = make_sphere_surface(1.5, 3);
  Mesh3_parameters p;
  p.size = 0.3;
  p.lloyd = true;
  p.optimiser_time_limit = 5.0;
  const auto mesh = mesh3_from_surface(sphere, p);
  const auto r = check_approximating(mesh, sphere.mesh, 0.1);
  INFO(to_text(r));
  CHECK(r.passed());
  CHECK(volume_quality(mesh).min_dihedral > 1.0);

  Mesh3_parameters bad;
  bad.size = -1.0;
  CHECK_THROWS_AS(mesh3_from_surface(cylinder, bad), Invalid_input);
  bad.size = 1.0;
  bad.facet_angle = 60.0;
  CHECK_THROWS_AS(mesh3_from_surface(cylinder, bad), Invalid_input);
}

TEST_CASE("mesh3 image form: placement kept, regions, labels from the surface", "[volume]") {
  const Point_3 centre(100.0, -50.0, 20.0);
  const auto sphere = make_sphere_surface(2.0, 4, centre);
  const auto image = voxelize_surface(sphere.mesh, 0.2);
  CHECK(image.geometry().origin[0] > 90.0);
  Mesh3_parameters p;
  p.size = 0.5;
  const auto mesh = mesh3_from_image(image, p, &sphere);
  const auto r = check_approximating(mesh, sphere.mesh, 0.3); // voxel-scale approximation of the surface
  INFO(to_text(r));
  CHECK(r.passed());
  CHECK(r.cells_volume == Approx(4.0 / 3.0 * pi * 8.0).epsilon(0.05));
  REQUIRE(mesh.regions.size() == mesh.tetrahedra.size());
  CHECK(std::all_of(mesh.regions.begin(), mesh.regions.end(), [](int x) { return x == 1; }));
  double cx = 0.0;
  for (const auto& q : mesh.points)
    cx += q[0];
  CHECK(cx / double(mesh.points.size()) == Approx(100.0).margin(0.2));

  // A reflecting direction (x flipped): still positively oriented, placed in the world.
  image::Label_image flipped = image;
  auto g = flipped.geometry();
  flipped.set_placement(g.spacing, {-g.origin[0], g.origin[1], g.origin[2]}, {-1, 0, 0, 0, 1, 0, 0, 0, 1});
  const auto mf = mesh3_from_image(flipped, p);
  const auto rf = check_volume_mesh(mf);
  INFO(to_text(rf));
  CHECK(rf.passed());
  double fx = 0.0;
  for (const auto& q : mf.points)
    fx += q[0];
  CHECK(fx / double(mf.points.size()) == Approx(-100.0).margin(0.2));

  CHECK_THROWS_AS(mesh3_from_image(image::Label_image(image.geometry(), 0), p), Invalid_input);
}

TEST_CASE("mesh3 both forms on every phantom (sphere, capped cylinder, capped Y) pass the check", "[volume]") {
  // The "Done means" of issue 6 for Mesh_3: both forms, every phantom; boundary within size/2 of
  // the surface (as vasc bench volume requires), no inverted or zero-volume tetrahedron, every
  // boundary face labelled with a label of the surface, the cells' volume near the enclosed one.
  const std::vector<std::pair<std::string, Labelled_surface<>>> cases = {
      {"sphere", make_sphere_surface(2.0, 3)},
      {"cylinder", make_capped_cylinder(1.0, 5.0, 24)},
      {"y-bifurcation", make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24)}};
  for (const auto& [name, surface] : cases) {
    const double size = 0.4; // mm
    const auto image = voxelize_surface(surface.mesh, 0.1);
    for (bool from_image : {false, true}) {
      INFO(name << (from_image ? ": image form" : ": surface form"));
      Mesh3_parameters p;
      p.size = size;
      p.perturb = false;
      p.exude = false;
      // Serial: the parallel Mesh_3 is not deterministic, and its image-form cylinder came out 5.0 %
      // under the enclosed volume in 1 run of 5 (the bound below); the serial one gives one mesh.
      p.parallel = false;
      const Volume_mesh mesh = from_image ? mesh3_from_image(image, p, &surface) : mesh3_from_surface(surface, p);
      const auto r = check_approximating(mesh, surface.mesh, 0.5 * size);
      INFO(to_text(r));
      CHECK(r.passed());
      CHECK(r.inverted_tetrahedra == 0);
      CHECK(r.zero_volume_tetrahedra == 0);
      CHECK(r.unlabelled_faces == 0);
      CHECK(r.faces_per_label.size() == labels_of(surface.mesh).size());
      CHECK(r.volume_difference_rel <= 1e-9); // cells vs the mesh's own boundary
      // The image form meshes a 0.1 mm voxelisation of the surface with facets that are chords of it:
      // on the 1 mm cylinder it is 4.9 % under the enclosed volume (serial, measured), so 8 % there.
      CHECK(r.cells_volume == Approx(enclosed_volume(surface.mesh)).epsilon(from_image ? 0.08 : 0.05));
      CHECK(mesh.tetrahedra.size() > 500);
    }
  }
}

// ------------------------------------------------------------------------------------------ real data
namespace {
/// The VMTK aorta surface (closed, inward in its STL), reversed, every end cut at one diameter and
/// capped (cut stage), caps numbered by the labelling rule: the capped real aorta.
Labelled_surface<> capped_vmtk_aorta() {
  Labelled_surface<> s = io::read_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.stl"));
  if (!PMP::is_outward_oriented(s.mesh))
    PMP::reverse_face_orientations(s.mesh); // VMTK's aorta-surface.stl is inward
  const auto ends = cut::cut_vessel_ends(s, 1.0);
  REQUIRE(ends.cut >= 3);
  const auto caps = cut::cap_holes(s);
  REQUIRE(caps.capped == ends.cut);
  cut::order_cap_labels(s);
  require_valid_surface(s.mesh);
  return s;
}
} // namespace

// (The image form on aorta.mha segmented is run by `vasc volume --mesher mesh3-image`, doc/volume.md:
// about 45 s of CPU at 1.5 mm, too slow for the suite; the test below meshes the capped surface's
// voxelisation at 2.5 mm instead.)
TEST_CASE("real data: the capped VMTK aorta meshed by TetGen and Mesh_3 (surface form) passes the check",
          "[volume][real-data]") {
  const auto aorta = capped_vmtk_aorta();
  const std::size_t n_labels = labels_of(aorta.mesh).size();
  REQUIRE(n_labels >= 4);
  const double enclosed = enclosed_volume(aorta.mesh);
#ifdef CGAL_VASC_HAVE_TETGEN
  {
    Tetgen_parameters p;
    p.keep_surface = true;
    p.target_edge_length = 1.2; // mm
    Tetgen_statistics s;
    const auto mesh = tetgen_mesh(aorta, p, &s);
    Check_volume_parameters c;
    c.conformity = Conformity_requirement::identical;
    const auto r = check_volume_mesh(mesh, aorta.mesh, c);
    INFO(to_text(r));
    CHECK(r.passed());
    CHECK(r.conformity == Conformity::identical);
    CHECK(r.inverted_tetrahedra == 0);
    CHECK(r.zero_volume_tetrahedra == 0);
    CHECK(r.volume_difference_rel <= 1e-9);
    CHECK(r.cells_volume == Approx(enclosed).epsilon(1e-9));
    CHECK(r.faces_per_label.size() == n_labels);
    CHECK(mesh.tetrahedra.size() > 10000);
    WARN("VMTK aorta, TetGen " << s.switches << ": " << mesh.tetrahedra.size() << " tetrahedra, min dihedral "
                               << volume_quality(mesh).min_dihedral << " deg, " << s.seconds << " s");
  }
#endif
  {
    Mesh3_parameters p;
    p.size = 2.5; // mm (about 15 K tetrahedra: the test stays short)
    p.parallel = false; // deterministic: the parallel Mesh_3 is not (see the phantom test above)
    Mesh3_statistics s;
    const auto mesh = mesh3_from_surface(aorta, p, &s);
    const auto r = check_approximating(mesh, aorta.mesh, 1.25); // size / 2
    INFO(to_text(r));
    CHECK(r.passed());
    CHECK(r.inverted_tetrahedra == 0);
    CHECK(r.faces_per_label.size() == n_labels);
    CHECK(r.cells_volume == Approx(enclosed).epsilon(0.03));
    CHECK(s.protected_polylines == n_labels - 1); // one rim per cap
    WARN("VMTK aorta, Mesh_3 surface form: " << mesh.tetrahedra.size() << " tetrahedra, min dihedral "
                                             << volume_quality(mesh).min_dihedral << " deg, " << s.seconds << " s");
  }
  {
    // The image form on the capped surface voxelised at 0.5 mm (labels from the surface).
    const auto image = voxelize_surface(aorta.mesh, 0.5);
    Mesh3_parameters p;
    p.size = 2.5;
    p.perturb = false;
    p.exude = false;
    p.parallel = false; // deterministic
    const auto mesh = mesh3_from_image(image, p, &aorta);
    const auto r = check_approximating(mesh, aorta.mesh, 1.25); // size / 2
    INFO(to_text(r));
    CHECK(r.passed());
    CHECK(r.inverted_tetrahedra == 0);
    CHECK(r.unlabelled_faces == 0);
    CHECK(r.faces_per_label.size() == n_labels);
    CHECK(r.cells_volume == Approx(enclosed).epsilon(0.05));
    WARN("VMTK aorta, Mesh_3 image form (0.5 mm voxels): " << mesh.tetrahedra.size() << " tetrahedra");
  }
}
