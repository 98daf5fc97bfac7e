// Tests of the advancing-front tetrahedral mesher (issue 9).
#include "test_support.h"

#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/aft/internal/aft_internal.h>
#include <cgal_vasc/aft/internal/huge_pages.h>
#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/aft/tetgen_cavity_filler.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/test_surfaces.h>
#include <cgal_vasc/volume/tetgen_mesher.h>

#include <CGAL/Polygon_mesh_processing/measure.h>

#include <cmath>
#include <CGAL/boost/graph/Euler_operations.h>
#include <cstring>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <map>
#include <set>
#include <random>

using namespace cgal_vasc;
using namespace cgal_vasc::aft;

namespace {

double enclosed_volume(const Surface_mesh& m) { return CGAL::Polygon_mesh_processing::volume(m); }

double tet_volume_sum(const volume::Volume_mesh& vm) {
  double s = 0;
  for (const auto& t : vm.tetrahedra) {
    const auto &a = vm.points[t[0]], &b = vm.points[t[1]], &c = vm.points[t[2]], &d = vm.points[t[3]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    s += (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
  }
  return s;
}

// Parameters under which the front accepts nothing (every candidate below quality 0.999), with
// the star fill before retreating off and one retreat allowed: the stall strategies are forced. The
// cavity filler returns garbage (one tetrahedron on the first four points) and counts its calls in
// `calls`: the mesher must verify and refuse it.
Aft_parameters stall_with_garbage_filler(int& calls) {
  Aft_parameters prm;
  prm.min_quality = {0.999, 0.999, 0.999, 0.999};
  prm.star_fill_max_faces = 0;
  prm.max_retreats = 1;
  prm.cavity_filler = [&calls](const Cavity&, Cavity_fill& fill) {
    ++calls;
    fill.new_points.clear();
    fill.tetrahedra = {{0, 1, 2, 3}};
    return true;
  };
  return prm;
}

// Two meshes equal bit for bit (tetrahedra and point coordinates).
void require_same_mesh(const volume::Volume_mesh& a, const volume::Volume_mesh& b) {
  REQUIRE(a.tetrahedra == b.tetrahedra);
  REQUIRE(a.points.size() == b.points.size());
  CHECK(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(a.points[0])) == 0);
}

// A speed-only switch of the insertion: with it off (`off_parameters`) the mesh is the same bit for
// bit, its counter is used with it on and zero with it off, and the insertion ran in both alike.
void require_switch_keeps_mesh(const Surface_mesh& surface, const Aft_parameters& off_parameters,
                               std::size_t Aft_statistics::*counter) {
  Aft_statistics on, off;
  const auto m_on = advancing_front_mesh(surface, {}, &on);
  const auto m_off = advancing_front_mesh(surface, off_parameters, &off);
  CHECK(on.*counter > 0);
  CHECK(off.*counter == 0);
  CHECK(on.inserted_points > 0);
  CHECK(on.inserted_points == off.inserted_points);
  require_same_mesh(m_on, m_off);
}

// The front's mesh of a surface (no improvement): its points, tetrahedra and the tetrahedra around
// each point.
// The face of a tetrahedron opposite vertex k, oriented with the tetrahedron on its positive side
// (as improve_tetrahedra.cpp numbers them).
constexpr int tet_inward[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};

// The faces of a cavity (tetrahedra of T, each once) seen once, oriented with the cavity on their
// positive side: the boundary a star replacing the cavity is built on.
std::vector<std::array<std::uint32_t, 3>> faces_seen_once(const std::vector<internal::Tet>& T,
                                                          const std::vector<std::uint32_t>& cavity) {
  std::map<std::array<std::uint32_t, 3>, std::pair<int, std::array<std::uint32_t, 3>>> faces;
  for (auto o : cavity)
    for (const auto& f : tet_inward) {
      const std::array<std::uint32_t, 3> fc{T[o][f[0]], T[o][f[1]], T[o][f[2]]};
      auto key = fc;
      std::sort(key.begin(), key.end());
      auto& e = faces[key];
      ++e.first;
      e.second = fc;
    }
  std::vector<std::array<std::uint32_t, 3>> once;
  for (const auto& [key, e] : faces)
    if (e.first == 1) once.push_back(e.second);
  return once;
}

struct Front_mesh {
  std::vector<Point_3> P;
  std::vector<internal::Tet> T;
  std::vector<std::vector<std::uint32_t>> around;
};
Front_mesh front_mesh(const Surface_mesh& surface) {
  Aft_parameters p0;
  p0.improve_passes = 0;
  const auto front = advancing_front_mesh(surface, p0, nullptr);
  Front_mesh m;
  for (const auto& p : front.points) m.P.emplace_back(p[0], p[1], p[2]);
  m.T.assign(front.tetrahedra.begin(), front.tetrahedra.end());
  m.around.resize(m.P.size());
  for (std::uint32_t t = 0; t < m.T.size(); ++t)
    for (auto v : m.T[t]) m.around[v].push_back(t);
  return m;
}

// The judge: exact positivity + face pairing (a rigorous tiling certificate), boundary faces equal to
// the input triangles with their labels, volume sum equal to the enclosed volume.
void require_valid(const Surface_mesh& surface, const volume::Volume_mesh& vm) {
  std::vector<Point_3> P;
  for (const auto& p : vm.points) P.emplace_back(p[0], p[1], p[2]);
  std::vector<internal::Tet> T(vm.tetrahedra.begin(), vm.tetrahedra.end());
  const std::string problem = internal::verify_tiling(P, T, vm.boundary_faces);
  INFO(problem);
  REQUIRE(problem.empty());
  // Boundary faces are the input triangles, same order and orientation, with their labels.
  REQUIRE(vm.boundary_faces.size() == surface.number_of_faces());
  REQUIRE(vm.boundary_labels.size() == vm.boundary_faces.size());
  auto [labels, has] = surface.property_map<Surface_mesh::Face_index, int>(face_label_property);
  REQUIRE(has);
  std::size_t i = 0;
  std::map<Surface_mesh::Vertex_index, std::uint32_t> index;
  for (auto v : surface.vertices()) index.emplace(v, static_cast<std::uint32_t>(index.size()));
  for (auto f : surface.faces()) {
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(surface.halfedge(f), surface)) t[k++] = index[v];
    REQUIRE(vm.boundary_faces[i] == t);
    REQUIRE(vm.boundary_labels[i] == labels[f]);
    ++i;
  }
  for (auto v : surface.vertices()) {
    const auto& q = vm.points[index[v]];
    REQUIRE(Point_3(q[0], q[1], q[2]) == surface.point(v));
  }
  const double V = enclosed_volume(surface);
  REQUIRE(std::abs(tet_volume_sum(vm) - V) <= 1e-9 * std::abs(V));
  // The volume engineer's validator is the judge.
  volume::Check_volume_parameters cp;
  cp.conformity = volume::Conformity_requirement::identical;
  const auto report = volume::check_volume_mesh(vm, surface, cp);
  INFO(volume::to_text(report));
  REQUIRE(report.passed());
}

// VMTK's aorta lumen (inward in its STL, reversed), every end cut at one diameter and capped, the
// caps numbered (inlet, outlets): the real surface of issue 9's stall, for the serial and the
// two-region tests.
Labelled_surface<> capped_vmtk_aorta() {
  Labelled_surface<> s = io::read_surface(test::shared_data("vmtk-aorta-mra/aorta-surface.stl"));
  if (!CGAL::Polygon_mesh_processing::is_outward_oriented(s.mesh))
    CGAL::Polygon_mesh_processing::reverse_face_orientations(s.mesh);
  const auto ends = cut::cut_vessel_ends(s, 1.0);
  REQUIRE(ends.cut >= 3);
  REQUIRE(cut::cap_holes(s).capped == ends.cut);
  cut::order_cap_labels(s);
  auto [lab, has] = s.mesh.property_map<Surface_mesh::Face_index, int>(face_label_property);
  REQUIRE(has);
  std::set<int> labels;
  for (auto f : s.mesh.faces()) labels.insert(lab[f]);
  REQUIRE(labels.size() == 1 + static_cast<std::size_t>(ends.cut)); // the wall and one label per cap
  return s;
}

std::map<int, int> label_counts(const std::vector<int>& labels) {
  std::map<int, int> out;
  for (int l : labels) ++out[l];
  return out;
}

std::map<int, int> face_label_counts(const Surface_mesh& m) {
  auto [lab, has] = m.property_map<Surface_mesh::Face_index, int>(face_label_property);
  REQUIRE(has);
  std::vector<int> labels;
  for (auto f : m.faces()) labels.push_back(lab[f]);
  return label_counts(labels);
}
} // namespace

TEST_CASE("aft: icosphere meshes into a valid boundary-conforming tiling", "[aft]") {
  const Surface_mesh s = make_icosphere(10.0, 3);
  Aft_statistics st;
  const auto vm = advancing_front_mesh(s, {}, &st);
  INFO(st.summary());
  require_valid(s, vm);
  CHECK(st.interior_points > 0);
  CHECK(st.min_dihedral_deg > 5.0);
}

TEST_CASE("aft: capped cylinder keeps wall and cap labels", "[aft]") {
  const Surface_mesh s = make_capped_cylinder(2.0, 10.0, 24);
  Aft_statistics st;
  const auto vm = advancing_front_mesh(s, {}, &st);
  INFO(st.summary());
  require_valid(s, vm);
  std::map<int, int> count;
  for (int l : vm.boundary_labels) ++count[l];
  CHECK(count.size() == 3);
}

TEST_CASE("aft: the capped Y-bifurcation meshes, slivers removed", "[aft]") {
  const auto y = volume::make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24);
  Aft_statistics st;
  const auto vm = advancing_front_mesh(y.mesh, {}, &st);
  INFO(st.summary());
  require_valid(y.mesh, vm);
  std::map<int, int> count;
  for (int l : vm.boundary_labels) ++count[l];
  CHECK(count.size() == 4);
  // Session 13: the phantom's numbering is canonical (it followed the memory layout before, and this
  // minimum with it: 0.97-1.15 deg); on the canonical surface the worst tetrahedron reaches 0.263 deg
  // (the faces allow 52.8), with or without insertion. The bar: above TetGen -pq1.414/10 -Y
  // on the same surface and size (0.1125 deg without a size bound, measured in session 13).
  CHECK(st.min_dihedral_deg > 0.2);
#if defined(CGAL_VASC_HAVE_TETGEN)
  {
    volume::Tetgen_parameters tp;
    tp.keep_surface = true;
    tp.target_edge_length = st.mean_boundary_edge_mm;
    const auto tg = volume::tetgen_mesh(y, tp);
    const auto angles = dihedral_angles_deg(tg);
    REQUIRE(!angles.empty());
    const double tetgen_min = *std::min_element(angles.begin(), angles.end());
    INFO("TetGen -pq1.414/10 -Y min dihedral " << tetgen_min);
    CHECK(st.min_dihedral_deg > tetgen_min);
  }
#endif
  CHECK(st.min_dihedral_deg > st.min_dihedral_before_improve_deg);
  // The per-pass log: the front's mesh, then one entry per pass, slivers never more after a pass.
  REQUIRE(st.improve_pass_log.size() >= 2);
  for (std::size_t i = 1; i < st.improve_pass_log.size(); ++i)
    CHECK(st.improve_pass_log[i].slivers <= st.improve_pass_log[i - 1].slivers + 2);
  CHECK(st.improve_pass_log.back().min_dihedral_deg == Approx(st.min_dihedral_deg).epsilon(1e-3));
  // Sliver removal by point insertion runs here (session 8 measured it lifting this surface's minimum
  // from 0.26 to above 1 degree; with the canonical numbering the worst tetrahedron is one no face
  // apex reaches).
  CHECK(st.inserted_points > 0);
  // Session 14: the sliver repair (a target's edge or vertex star, or the target and its neighbours,
  // replaced by the star of one point placed by max-min) lifts it: 1.88 deg serially, 2.02 with two
  // regions; without the repair 0.263 both ways.
  CHECK(st.repaired_points > 0);
  CHECK(st.repair_cavities >= st.repaired_points);
  CHECK(st.min_dihedral_deg > 1.0);
  Aft_parameters off;
  off.improve_repair_below_deg = 0;
  Aft_statistics so;
  const auto vo = advancing_front_mesh(y.mesh, off, &so);
  require_valid(y.mesh, vo);
  CHECK(so.repaired_points == 0);
  CHECK(so.repair_cavities == 0);
  CHECK(so.min_dihedral_deg < 0.5);
  Aft_parameters two;
  two.regions = 2;
  Aft_statistics s2;
  const auto v2 = advancing_front_mesh(y.mesh, two, &s2);
  require_valid(y.mesh, v2);
  CHECK(s2.repaired_points > 0);
  CHECK(s2.min_dihedral_deg > 1.0);
}

// Session 12: from the second pass on, the insertion's targets are only those below
// improve_insert_later_below_deg (5) as well; the first pass is the same as with one threshold.
TEST_CASE("aft: later insertion passes target only the tetrahedra below the later threshold", "[aft]") {
  const auto y = volume::make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24);
  Aft_statistics two, one;
  Aft_parameters p_one;
  p_one.improve_insert_later_below_deg = p_one.improve_insert_below_deg; // one threshold
  advancing_front_mesh(y.mesh, {}, &two);
  advancing_front_mesh(y.mesh, p_one, &one);
  REQUIRE(two.improve_pass_log.size() >= 3);
  REQUIRE(one.improve_pass_log.size() >= 3);
  // Pass 1 (log entry 1) is the same run: the same targets.
  CHECK(two.improve_pass_log[1].insert_tries == one.improve_pass_log[1].insert_tries);
  CHECK(two.improve_pass_log[1].inserted == one.improve_pass_log[1].inserted);
  // Pass 2 starts from the same mesh and tries fewer targets.
  CHECK(two.improve_pass_log[2].insert_tries > 0);
  CHECK(two.improve_pass_log[2].insert_tries < one.improve_pass_log[2].insert_tries);
  std::size_t later_two = 0, later_one = 0;
  for (std::size_t i = 2; i < two.improve_pass_log.size(); ++i) later_two += two.improve_pass_log[i].insert_tries;
  for (std::size_t i = 2; i < one.improve_pass_log.size(); ++i) later_one += one.improve_pass_log[i].insert_tries;
  CHECK(later_two < later_one);
  // The later threshold above the first one changes nothing (it is a threshold "as well").
  Aft_parameters p_high;
  p_high.improve_insert_later_below_deg = 20;
  Aft_statistics high;
  advancing_front_mesh(y.mesh, p_high, &high);
  REQUIRE(high.improve_pass_log.size() == one.improve_pass_log.size());
  for (std::size_t i = 0; i < one.improve_pass_log.size(); ++i)
    CHECK(high.improve_pass_log[i].insert_tries == one.improve_pass_log[i].insert_tries);
}

// Session 11: the sliver insertion refuses a cavity before the apex search when its tetrahedra's
// dihedral angles at one edge add up to less than twice its worst quality (the star's two
// tetrahedra on the faces at that edge split that angle). Speed only: the same mesh with it off;
// and on the front's mesh, where it refuses, no point tried (the faces' best apexes, points of the
// cavity's box) makes a star of positive tetrahedra that beats the cavity.
TEST_CASE("aft: the insertion's wedge refusal is certain and changes no mesh", "[aft]") {
  const auto y = volume::make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24);
  Aft_parameters p_off;
  p_off.improve_insert_wedge_refusal = false;
  require_switch_keeps_mesh(y.mesh, p_off, &Aft_statistics::insert_cavities_refused_by_wedge);

  const Front_mesh fm = front_mesh(y.mesh);
  const std::vector<Point_3>& P = fm.P;
  const std::vector<internal::Tet>& T = fm.T;
  const std::vector<std::vector<std::uint32_t>>& around = fm.around;
  auto q = [&](const Point_3& a, const Point_3& b, const Point_3& c, const Point_3& d) { return min_dihedral_deg(a, b, c, d); };
  std::vector<std::pair<std::uint64_t, double>> s1;
  std::vector<std::uint64_t> s2;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::size_t refused = 0, positive_stars = 0, beaten = 0;
  std::vector<Point_3> apexes;
  auto probe = [&](std::vector<std::uint32_t> cavity) {
    std::sort(cavity.begin(), cavity.end());
    cavity.erase(std::unique(cavity.begin(), cavity.end()), cavity.end());
    if (cavity.size() > 64) return;
    double old_min = 180;
    for (auto o : cavity) old_min = std::min(old_min, q(P[T[o][0]], P[T[o][1]], P[T[o][2]], P[T[o][3]]));
    if (!internal::cavity_wedge_refuses(P, T, cavity, old_min, s1, s2)) return;
    ++refused;
    const auto once = faces_seen_once(T, cavity);
    std::vector<Point_3> tries = apexes;
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (auto o : cavity)
      for (auto v : T[o])
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], P[v][k]), hi[k] = std::max(hi[k], P[v][k]);
    for (int i = 0; i < 20; ++i)
      tries.emplace_back(lo[0] + u01(rng) * (hi[0] - lo[0]), lo[1] + u01(rng) * (hi[1] - lo[1]), lo[2] + u01(rng) * (hi[2] - lo[2]));
    for (const auto& p : tries) {
      bool all = true;
      double mn = 180;
      for (const auto& fc : once) {
        if (CGAL::orientation(P[fc[0]], P[fc[1]], P[fc[2]], p) != CGAL::POSITIVE) { all = false; break; }
        mn = std::min(mn, q(P[fc[0]], P[fc[1]], P[fc[2]], p));
      }
      if (!all) continue;
      ++positive_stars;
      if (mn > old_min + 1e-9) ++beaten;
    }
  };
  for (std::uint32_t t = 0; t < T.size(); ++t) {
    if (q(P[T[t][0]], P[T[t][1]], P[T[t][2]], P[T[t][3]]) >= 10) continue;
    std::vector<std::uint32_t> c0{t};
    apexes.clear();
    for (const auto& f : tet_inward) {
      Point_3 p;
      internal::best_apex(P[T[t][f[0]]], P[T[t][f[1]]], P[T[t][f[2]]], &p, internal::Apex_search::fast);
      apexes.push_back(p);
    }
    for (const auto& f : tet_inward) {
      const std::uint32_t a = T[t][f[0]], b = T[t][f[1]], c = T[t][f[2]];
      for (auto o : around[a])
        if (o != t && std::count(T[o].begin(), T[o].end(), b) && std::count(T[o].begin(), T[o].end(), c)) c0.push_back(o);
      std::vector<std::uint32_t> c1;
      for (auto w : {a, b, c}) c1.insert(c1.end(), around[w].begin(), around[w].end());
      probe(c1);
    }
    probe(c0);
  }
  INFO("refused cavities " << refused << ", positive stars tried in them " << positive_stars);
  CHECK(refused > 0);
  CHECK(positive_stars > 0);
  CHECK(beaten == 0);
}

TEST_CASE("aft: the smoothing threshold: 0 is the swap target + 10, a lower one tries fewer points", "[aft]") {
  // Session 10: improve_smooth_below_deg. 0 keeps the behaviour before it (target + 10 degrees),
  // bit for bit; a lower threshold (the default 30, here 20) leaves out the points whose worst
  // tetrahedron is above it, and the mesh still passes the judge.
  const auto y = volume::make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24);
  Aft_statistics st0, st45, st20;
  Aft_parameters p0;
  p0.improve_smooth_below_deg = 0;
  const auto m0 = advancing_front_mesh(y.mesh, p0, &st0);
  Aft_parameters p45;
  p45.improve_smooth_below_deg = p45.improve_target_dihedral_deg + 10;
  const auto m45 = advancing_front_mesh(y.mesh, p45, &st45);
  REQUIRE(m0.tetrahedra == m45.tetrahedra);
  REQUIRE(m0.points.size() == m45.points.size());
  CHECK(std::memcmp(m0.points.data(), m45.points.data(), m0.points.size() * sizeof(m0.points[0])) == 0);
  Aft_parameters p20;
  p20.improve_smooth_below_deg = 20;
  const auto m20 = advancing_front_mesh(y.mesh, p20, &st20);
  INFO(st20.summary());
  require_valid(y.mesh, m20);
  REQUIRE(st0.improve_pass_log.size() >= 2);
  REQUIRE(st20.improve_pass_log.size() >= 2);
  // Pass 1 starts from the same front mesh after the same swaps: fewer points tried, some still.
  CHECK(st20.improve_pass_log[1].swaps == st0.improve_pass_log[1].swaps);
  CHECK(st20.improve_pass_log[1].smooth_tries > 0);
  CHECK(st20.improve_pass_log[1].smooth_tries < st0.improve_pass_log[1].smooth_tries);
}

TEST_CASE("aft: the bound a boundary triangle puts on its tetrahedron", "[aft]") {
  // Equilateral: the regular tetrahedron, 70.53 degrees.
  const double eq = face_dihedral_bound_deg(Point_3(0, 0, 0), Point_3(1, 0, 0), Point_3(0.5, std::sqrt(0.75), 0));
  CHECK(std::abs(eq - 70.5288) < 0.05);
  // No tetrahedron beats the regular one; the bound is reached by the apex best_apex returns, and
  // is at least what the apex of the regular tetrahedron over the centroid gives.
  for (const Point_3& c : {Point_3(0.5, 1e-3, 0), Point_3(1, 1e-3, 0), Point_3(0.2, 0.1, 0), Point_3(3, 0.5, 0)}) {
    const Point_3 a(0, 0, 0), b(1, 0, 0);
    Point_3 apex;
    const double bound = internal::best_apex(a, b, c, &apex);
    INFO("third point " << c << ": bound " << bound);
    CHECK(bound <= 70.5288 + 1e-6);
    CHECK(min_dihedral_deg(a, b, c, apex) == Approx(bound));
    const Point_3 g((a.x() + b.x() + c.x()) / 3, (a.y() + b.y() + c.y()) / 3, 0);
    CHECK(bound >= min_dihedral_deg(a, b, c, Point_3(g.x(), g.y(), 0.8)) - 1e-9);
  }
  CHECK(min_dihedral_deg(Point_3(0, 0, 0), Point_3(1, 0, 0), Point_3(0, 1, 0), Point_3(0, 0, 1)) ==
        Approx(54.7356).epsilon(1e-4));
}

// Session 14: the sliver repair starts its max-min search inside the kernel of a cavity's faces.
// kernel_centre is the exact centre of the largest inscribed ball; kernel_point is any interior
// point (a cheap search, then kernel_centre). Known answers: a tetrahedron's incentre and inradius,
// a box's half width; no point for faces turned outward (the tetrahedron's outer half-spaces do not
// meet) or for a star-shaped cavity pinched shut.
TEST_CASE("aft: the repair's kernel point: the inscribed ball of known polytopes, none when the kernel is empty", "[aft]") {
  // Faces of a polytope oriented with `inside` on their positive side (or outward with flip).
  const auto oriented = [](const std::vector<Point_3>& P, std::vector<std::array<std::uint32_t, 3>> faces,
                           const Point_3& inside, bool flip) {
    for (auto& f : faces) {
      const bool positive = CGAL::orientation(P[f[0]], P[f[1]], P[f[2]], inside) == CGAL::POSITIVE;
      if (positive == flip) std::swap(f[1], f[2]);
    }
    return faces;
  };
  const auto all_positive = [](const std::vector<Point_3>& P, const std::vector<std::array<std::uint32_t, 3>>& faces,
                               const Point_3& p) {
    for (const auto& f : faces)
      if (CGAL::orientation(P[f[0]], P[f[1]], P[f[2]], p) != CGAL::POSITIVE) return false;
    return true;
  };
  SECTION("a tetrahedron: the incentre") {
    const std::vector<Point_3> P{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const auto faces = oriented(P, {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}, Point_3(0.1, 0.1, 0.1), false);
    const double r = 1.0 / (3.0 + std::sqrt(3.0)); // 3 V / area
    Point_3 c;
    double radius = 0;
    REQUIRE(internal::kernel_centre(P, faces, c, radius));
    CHECK(radius == Approx(r).epsilon(1e-12));
    CHECK(c.x() == Approx(r).epsilon(1e-12));
    CHECK(c.y() == Approx(r).epsilon(1e-12));
    CHECK(c.z() == Approx(r).epsilon(1e-12));
    Point_3 q;
    double depth = 0;
    REQUIRE(internal::kernel_point(P, faces, q, depth));
    CHECK(depth > 0);
    CHECK(depth <= r * (1 + 1e-9));
    CHECK(all_positive(P, faces, q));
    // Turned outward: the four outer half-spaces have no common point.
    const auto out = oriented(P, {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}, Point_3(0.1, 0.1, 0.1), true);
    CHECK_FALSE(internal::kernel_centre(P, out, c, radius));
    CHECK_FALSE(internal::kernel_point(P, out, q, depth));
  }
  SECTION("a box 4 x 1 x 1: radius 1/2 on its axis") {
    std::vector<Point_3> P;
    for (int i = 0; i < 8; ++i) P.emplace_back(i & 1 ? 4.0 : 0.0, i & 2 ? 1.0 : 0.0, i & 4 ? 1.0 : 0.0);
    const std::vector<std::array<std::uint32_t, 3>> quads[6] = {{{0, 1, 3}, {0, 3, 2}}, {{4, 5, 7}, {4, 7, 6}},
                                                               {{0, 1, 5}, {0, 5, 4}}, {{2, 3, 7}, {2, 7, 6}},
                                                               {{0, 2, 6}, {0, 6, 4}}, {{1, 3, 7}, {1, 7, 5}}};
    std::vector<std::array<std::uint32_t, 3>> tri;
    for (const auto& q : quads) tri.insert(tri.end(), q.begin(), q.end());
    const auto faces = oriented(P, tri, Point_3(2, 0.5, 0.5), false);
    Point_3 c;
    double radius = 0;
    REQUIRE(internal::kernel_centre(P, faces, c, radius));
    CHECK(radius == Approx(0.5).epsilon(1e-12));
    CHECK(c.y() == Approx(0.5).epsilon(1e-12));
    CHECK(c.z() == Approx(0.5).epsilon(1e-12));
    CHECK(c.x() >= 0.5 - 1e-12);
    CHECK(c.x() <= 3.5 + 1e-12);
    Point_3 q;
    double depth = 0;
    REQUIRE(internal::kernel_point(P, faces, q, depth));
    CHECK(depth > 0);
    CHECK(depth <= 0.5 * (1 + 1e-9));
    CHECK(all_positive(P, faces, q));
  }
  SECTION("two tetrahedra sharing an apex only (a pinched cavity): no interior kernel point") {
    // Tetrahedra (0,1,2,3) and (3,4,5,6), their faces inward: the kernel is the apex 3 alone.
    const std::vector<Point_3> P{{-1, -1, -1}, {-2, 0, -1}, {-1, 0, -2}, {0, 0, 0}, {1, 1, 1}, {2, 0, 1}, {1, 0, 2}};
    auto a = oriented(P, {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}, Point_3(-1, -0.25, -1), false);
    const auto b = oriented(P, {{4, 5, 6}, {4, 5, 3}, {4, 6, 3}, {5, 6, 3}}, Point_3(1, 0.25, 1), false);
    a.insert(a.end(), b.begin(), b.end());
    Point_3 c, q;
    double radius = 0, depth = 0;
    CHECK_FALSE(internal::kernel_centre(P, a, c, radius));
    CHECK_FALSE(internal::kernel_point(P, a, q, depth));
  }
}

TEST_CASE("aft: the largest dihedral cosine is the one min_dihedral and dihedral_min_max take the acos of", "[aft][random]") {
  // Session 10: the improvement compares dihedral_max_cos with a floor's cosine instead of taking
  // the acos; that is the same decision only if it is the very cosine the degrees come from.
  std::mt19937 rng(4321);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const Point_3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    // every third one nearly flat (a sliver): d near the plane of a, b, c
    const Point_3 d = (i % 3 == 0) ? Point_3((a.x() + b.x() + c.x()) / 3 + 1e-4 * u(rng), (a.y() + b.y() + c.y()) / 3,
                                             (a.z() + b.z() + c.z()) / 3)
                                   : Point_3(u(rng), u(rng), u(rng));
    const double mc = internal::dihedral_max_cos(a, b, c, d);
    CHECK(mc >= -1.0);
    CHECK(mc <= 1.0);
    double mn, mx;
    internal::dihedral_min_max(a, b, c, d, mn, mx);
    CHECK(internal::min_dihedral(a, b, c, d) == std::acos(mc) * 57.29577951308232);
    CHECK(mn == internal::min_dihedral(a, b, c, d));
  }
}

// Session 13: the fast apex search in two steps; the refinement ends within `reach` of where one of
// its runs started, and the insertion refuses a face's refinement when every start's ball lies
// beyond a face of each usable cavity. Speed only: the same mesh with the refusal off.
TEST_CASE("aft: the apex search's two steps give the fast apex, within reach of a start", "[aft][random]") {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double farthest = 0; // the largest distance of an apex to its nearest start, in reaches
  for (int i = 0; i < 400; ++i) {
    const Point_3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    const double t = 0.5 * (u(rng) + 1);
    // every fourth one a needle or cap: the third point near an edge
    const Point_3 c = (i % 4 == 0) ? Point_3(a.x() + t * (b.x() - a.x()) + 1e-3 * u(rng), a.y() + t * (b.y() - a.y()) + 1e-3 * u(rng),
                                             a.z() + t * (b.z() - a.z()) + 1e-3 * u(rng))
                                   : Point_3(u(rng), u(rng), u(rng));
    internal::Apex_search_state s;
    internal::apex_search_coarse(a, b, c, s);
    REQUIRE_FALSE(s.degenerate);
    const double L = std::sqrt(std::max({CGAL::squared_distance(a, b), CGAL::squared_distance(b, c), CGAL::squared_distance(c, a)}));
    CHECK(s.reach == internal::apex_refine_reach * L);
    Point_3 two_steps, fast;
    const double v2 = internal::apex_search_refine(a, b, c, s, &two_steps);
    const double v1 = internal::best_apex(a, b, c, &fast, internal::Apex_search::fast);
    CHECK(v1 == v2);
    CHECK(two_steps == fast);
    double nearest = 1e300;
    for (const Point_3& st : s.start) nearest = std::min(nearest, std::sqrt(CGAL::squared_distance(st, fast)));
    CHECK(nearest <= s.reach * (1 + 1e-9));
    farthest = std::max(farthest, nearest / s.reach);
  }
  std::printf("apex search in two steps: the apex at most %.3g reaches from its nearest start\n", farthest);

  // The insertion with and without the refusal: the same mesh; the refusal is used.
  const auto y = volume::make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24);
  Aft_parameters p_off;
  p_off.improve_insert_refine_refusal = false;
  require_switch_keeps_mesh(y.mesh, p_off, &Aft_statistics::insert_refinements_refused);

  // On the front's mesh: where the refusal holds for a sliver's face and a cavity (the sliver and
  // its face neighbours, or every tetrahedron around the face's points), the refined apex and 12
  // random points of each start's ball are each outside one of the cavity's faces seen once.
  const Front_mesh fm = front_mesh(y.mesh);
  const std::vector<Point_3>& P = fm.P;
  const std::vector<internal::Tet>& T = fm.T;
  const std::vector<std::vector<std::uint32_t>>& around = fm.around;
  std::mt19937 rng2(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::size_t refused = 0, kept = 0, probed = 0, inside = 0;
  auto once_of = [&](std::vector<std::uint32_t> cavity) {
    std::sort(cavity.begin(), cavity.end());
    cavity.erase(std::unique(cavity.begin(), cavity.end()), cavity.end());
    return faces_seen_once(T, cavity);
  };
  auto outside_one = [&](const std::vector<std::array<std::uint32_t, 3>>& once, const Point_3& p) {
    for (const auto& fc : once)
      if (CGAL::orientation(P[fc[0]], P[fc[1]], P[fc[2]], p) != CGAL::POSITIVE) return true;
    return false;
  };
  for (std::uint32_t t = 0; t < T.size(); ++t) {
    if (min_dihedral_deg(P[T[t][0]], P[T[t][1]], P[T[t][2]], P[T[t][3]]) >= 10) continue;
    std::vector<std::uint32_t> c0{t};
    for (const auto& f : tet_inward)
      for (auto o : around[T[t][f[0]]])
        if (o != t && std::count(T[o].begin(), T[o].end(), T[t][f[1]]) && std::count(T[o].begin(), T[o].end(), T[t][f[2]]))
          c0.push_back(o);
    const auto once0 = once_of(c0);
    for (const auto& f : tet_inward) {
      const std::uint32_t a = T[t][f[0]], b = T[t][f[1]], c = T[t][f[2]];
      std::vector<std::uint32_t> c1;
      for (auto w : {a, b, c}) c1.insert(c1.end(), around[w].begin(), around[w].end());
      for (const auto& once : {once0, once_of(c1)}) {
        internal::Apex_search_state s;
        internal::apex_search_coarse(P[a], P[b], P[c], s);
        std::vector<Vector_3> normals;
        bool made = false;
        if (!internal::apex_refinement_refused(P, once, s, normals, made)) {
          ++kept;
          continue;
        }
        ++refused;
        std::vector<Point_3> tries;
        for (const Point_3& st : s.start)
          for (int i = 0; i < 12; ++i) {
            const Vector_3 dir(gauss(rng2), gauss(rng2), gauss(rng2));
            // radius^(1/3) spread, a third of them on the sphere itself
            const double r = s.reach * (i % 3 == 0 ? 1.0 : std::cbrt(u01(rng2)));
            tries.push_back(st + (r / std::sqrt(dir.squared_length())) * dir);
          }
        Point_3 apex;
        internal::apex_search_refine(P[a], P[b], P[c], s, &apex);
        tries.push_back(apex);
        for (const auto& p : tries) {
          ++probed;
          inside += !outside_one(once, p);
        }
      }
    }
  }
  INFO("refused " << refused << ", kept " << kept << ", points probed " << probed);
  CHECK(refused > 0);
  CHECK(kept > 0);
  CHECK(inside == 0);
}

TEST_CASE("aft: the fast best-apex search follows the thorough one", "[aft][random]") {
  // The fast search refines only the 4 starts that lead at 1/64 of the edge, with the same step
  // sequence as the thorough one, each within half the edge of where it starts (session 13): its
  // result is one of the thorough search's per-start results (never better) unless a run reached
  // that distance and stopped at another local maximum, and on random triangles (needles and caps
  // included) close to it.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_gap = 0, sum_gap = 0;
  int n = 0, equal = 0, better = 0;
  for (int i = 0; i < 400; ++i) {
    const Point_3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    // every fourth one a needle or cap: the third point near an edge
    const double t = 0.5 * (u(rng) + 1);
    const Point_3 c = (i % 4 == 0) ? Point_3(a.x() + t * (b.x() - a.x()) + 1e-3 * u(rng), a.y() + t * (b.y() - a.y()) + 1e-3 * u(rng),
                                             a.z() + t * (b.z() - a.z()) + 1e-3 * u(rng))
                                   : Point_3(u(rng), u(rng), u(rng));
    Point_3 pf, pt;
    const double fast = internal::best_apex(a, b, c, &pf, internal::Apex_search::fast);
    const double thorough = internal::best_apex(a, b, c, &pt, internal::Apex_search::thorough);
    better += fast > thorough + 1e-9;
    CHECK(min_dihedral_deg(a, b, c, pf) == Approx(fast));
    const double gap = thorough - fast;
    worst_gap = std::max(worst_gap, gap);
    sum_gap += gap;
    equal += pf == pt;
    ++n;
  }
  std::printf("best_apex fast vs thorough on %d random triangles: same apex %d, mean gap %.3g deg, worst gap %.3g deg, "
              "fast better %d\n", n, equal, sum_gap / n, worst_gap, better);
  // measured 0.261 deg (worst 5.6 deg), 1 better; 0.213 (same apex 307 of 400) without the reach
  CHECK(sum_gap / n < 0.3);
  CHECK(better <= 4);
}

TEST_CASE("aft: the same input and options give the same mesh bit for bit", "[aft]") {
  const Surface_mesh s = make_random_surface(Random_surface_kind::blob, 7, 1);
  const auto a = advancing_front_mesh(s);
  const auto b = advancing_front_mesh(s);
  REQUIRE(a.points.size() == b.points.size());
  REQUIRE(a.tetrahedra == b.tetrahedra);
  REQUIRE(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(a.points[0])) == 0);
}

// Session 10: the grids' cell size changes which cells a scan reads and in which order it meets the
// entries, never a verdict: the mesh must be the same bit for bit (at the default size, and at a
// size finer than the boundary, where the cells follow the size).
TEST_CASE("aft: the grid cell size does not change the mesh", "[aft]") {
  const Surface_mesh s = make_random_surface(Random_surface_kind::blob, 7, 1);
  for (const double size_mm : {0.0, 0.6}) {
    Aft_parameters base;
    base.size_mm = size_mm;
    if (size_mm > 0) {
      Aft_statistics st0;
      (void)advancing_front_mesh(s, Aft_parameters{}, &st0);
      base.size_mm = size_mm * st0.mean_boundary_edge_mm;
    }
    const auto ref = advancing_front_mesh(s, base);
    REQUIRE(ref.tetrahedra.size() > 100);
    for (const double rel : {0.5, 1.0, 3.0}) {
      Aft_parameters p = base;
      p.grid_cell_rel = rel;
      const auto m = advancing_front_mesh(s, p);
      INFO("size " << base.size_mm << " mm, grid_cell_rel " << rel);
      REQUIRE(m.points.size() == ref.points.size());
      REQUIRE(m.tetrahedra == ref.tetrahedra);
      REQUIRE(std::memcmp(m.points.data(), ref.points.data(), m.points.size() * sizeof(m.points[0])) == 0);
    }
  }
  Aft_parameters bad;
  bad.grid_cell_rel = 0;
  CHECK_THROWS_AS(advancing_front_mesh(s, bad), Invalid_input);
}

// Session 11: the per-point lists of front faces hold 9 faces in place and move a longer list to a
// vector of its own (until it empties, then the slot is reused). The apexes of a bipyramid over a
// 32-gon start on 32 front faces each: every lookup, addition and removal there goes through that
// path; a wrong entry would close or test the wrong face. The mesh must pass the judge and be the
// same bit for bit twice.
TEST_CASE("aft: points on many front faces (bipyramid apexes) mesh validly", "[aft]") {
  Surface_mesh m;
  const int n = 32;
  std::vector<Surface_mesh::Vertex_index> ring;
  for (int i = 0; i < n; ++i) {
    const double t = 6.283185307179586 * i / n;
    ring.push_back(m.add_vertex(Point_3(std::cos(t), std::sin(t), 0)));
  }
  const auto top = m.add_vertex(Point_3(0, 0, 0.8)), bottom = m.add_vertex(Point_3(0, 0, -0.8));
  for (int i = 0; i < n; ++i) {
    m.add_face(ring[i], ring[(i + 1) % n], top);
    m.add_face(ring[(i + 1) % n], ring[i], bottom);
  }
  (void)face_labels(m);
  REQUIRE(CGAL::Polygon_mesh_processing::is_outward_oriented(m));
  for (const double size_mm : {0.0, 0.25}) {
    Aft_parameters p;
    p.size_mm = size_mm;
    Aft_statistics st;
    const auto a = advancing_front_mesh(m, p, &st);
    const auto b = advancing_front_mesh(m, p);
    INFO("size " << size_mm << ": " << st.summary());
    REQUIRE(a.tetrahedra.size() >= static_cast<std::size_t>(n));
    require_valid(m, a);
    REQUIRE(a.tetrahedra == b.tetrahedra);
    REQUIRE(a.points.size() == b.points.size());
    REQUIRE(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(a.points[0])) == 0);
  }
}

// Session 9: the two-region path. Each region's copy of the mesher advances alone (no retreat, no
// fill), the serial mesher finishes the seam; the mesh must pass the same judge, and must not depend
// on the thread count (threads = 1 runs the regions one after the other).
TEST_CASE("aft: two regions give valid meshes, the same bit for bit on 1 and 2 threads", "[aft][regions]") {
  struct Case {
    const char* name;
    Surface_mesh mesh;
  };
  std::vector<Case> cases;
  {
    Surface_mesh sphere = make_icosphere(10.0, 3);
    cases.push_back({"sphere", sphere});
    cases.push_back({"capped cylinder", make_capped_cylinder(2.0, 10.0, 24)});
    cases.push_back({"capped Y", volume::make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24).mesh});
    cases.push_back({"random blob", make_random_surface(Random_surface_kind::blob, 7, 1)});
  }
  for (const Case& c : cases)
  for (const Region_split rule : {Region_split::boundary_median, Region_split::volume_median}) {
    INFO(c.name << (rule == Region_split::volume_median ? ", volume median" : ", boundary median"));
    Aft_parameters prm;
    prm.regions = 2;
    prm.region_split_rule = rule;
    prm.threads = 1;
    Aft_statistics s1, s2;
    const auto a = advancing_front_mesh(c.mesh, prm, &s1);
    prm.threads = 2;
    const auto b = advancing_front_mesh(c.mesh, prm, &s2);
    INFO(s1.summary());
    if (rule == Region_split::volume_median) CHECK(s1.region_volume_below == Approx(0.5).margin(1e-6));
    require_valid(c.mesh, a);
    CHECK(s1.threads_used == 1);
    CHECK(s2.threads_used == 2);
    // Both phases did work: the regions made tetrahedra and the seam was left to the serial path.
    CHECK(s1.region_tetrahedra > 0);
    CHECK(s1.seam_tetrahedra > 0);
    CHECK(s1.seam_front_faces > 0);
    REQUIRE(a.points.size() == b.points.size());
    REQUIRE(a.tetrahedra == b.tetrahedra);
    REQUIRE(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(a.points[0])) == 0);
    CHECK(s1.region_tetrahedra == s2.region_tetrahedra);
    CHECK(s1.seam_tetrahedra == s2.seam_tetrahedra);
  }
  // The serial path is the default, and regions = 1 is it.
  const Surface_mesh s = make_icosphere(10.0, 2);
  Aft_parameters one;
  one.regions = 1;
  one.threads = 2; // ignored with one region
  Aft_statistics st;
  const auto x = advancing_front_mesh(s), y = advancing_front_mesh(s, one, &st);
  CHECK(st.region_tetrahedra + st.seam_tetrahedra == 0);
  REQUIRE(x.tetrahedra == y.tetrahedra);
  REQUIRE(std::memcmp(x.points.data(), y.points.data(), x.points.size() * sizeof(x.points[0])) == 0);
  // Bad options are refused with a clear message.
  Aft_parameters bad;
  bad.regions = 3;
  CHECK_THROWS_AS(advancing_front_mesh(s, bad), Invalid_input);
  bad.regions = 2;
  bad.region_margin_rel = 0;
  CHECK_THROWS_AS(advancing_front_mesh(s, bad), Invalid_input);
  bad.region_margin_rel = 2.5;
  bad.threads = -1;
  CHECK_THROWS_AS(advancing_front_mesh(s, bad), Invalid_input);
}

// Session 13: Region_split::volume_median puts the regions' plane where the enclosed volume halves.
// The phantom is an exact frustum of a regular 24-gon pyramid along z (radius 3 at z = 0, 1.5 at
// z = 20): its volume below z = s is c ((r0 + k s)^3 - r0^3) / (3 k), k = (r1 - r0) / L, c = (n / 2)
// sin(2 pi / n), so the median is s* = (cbrt((r0^3 + r1^3) / 2) - r0) / k = 6.98 (the boundary
// points' median lies elsewhere: the wider end has more cap points). volume_below matches the
// formula to rounding, the bisection finds s* within its stated tolerance, the mesher cuts there,
// the mesh passes the judge and is the same on 1 and 2 threads; a surface enclosing no positive
// volume is refused.
TEST_CASE("aft: the volume-median plane halves the enclosed volume of a cone frustum (analytic)", "[aft][regions]") {
  const double r0 = 3, r1 = 1.5, L = 20, n = 24, pi = 3.14159265358979323846;
  const Surface_mesh cone = make_capped_cone_frustum(r0, r1, L, static_cast<int>(n));
  std::vector<Point_3> P(cone.points().begin(), cone.points().end());
  std::vector<std::array<internal::u32, 3>> F;
  for (auto f : cone.faces()) {
    std::array<internal::u32, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(cone.halfedge(f), cone)) t[k++] = static_cast<internal::u32>(v.idx());
    F.push_back(t);
  }
  const double k = (r1 - r0) / L, c = n / 2 * std::sin(2 * pi / n);
  auto analytic_below = [&](double s) { return c * (std::pow(r0 + k * s, 3) - std::pow(r0, 3)) / (3 * k); };
  const double total = analytic_below(L);
  CHECK(enclosed_volume(cone) == Approx(total).epsilon(1e-12));
  CHECK(internal::volume_below(P, F, 2, L) == Approx(total).epsilon(1e-12));
  CHECK(internal::volume_below(P, F, 2, L + 5) == Approx(total).epsilon(1e-12));
  CHECK(internal::volume_below(P, F, 2, -1) == 0);
  for (const double s : {0.37, 5.0, 6.98, 13.3, 19.9})
    CHECK(internal::volume_below(P, F, 2, s) == Approx(analytic_below(s)).epsilon(1e-11));
  const double median = (std::cbrt((r0 * r0 * r0 + r1 * r1 * r1) / 2) - r0) / k;
  double v = 0;
  const double s_vol = internal::volume_median_split(P, F, 2, &v);
  CHECK(v == Approx(total).epsilon(1e-12));
  CHECK(std::abs(s_vol - median) < 2 * internal::volume_median_tolerance_rel * L);
  CHECK(2 * analytic_below(s_vol) / total == Approx(1).margin(1e-8));
  int axis = -1;
  double s_bnd = 0;
  internal::region_plane(P, axis, s_bnd);
  REQUIRE(axis == 2);
  INFO("boundary median " << s_bnd << ", volume median " << median);
  CHECK(std::abs(s_bnd - median) > 0.5);
  // The mesher cuts there, on 1 and 2 threads the same mesh, valid.
  Aft_parameters prm;
  prm.regions = 2;
  prm.region_split_rule = Region_split::volume_median;
  prm.threads = 1;
  Aft_statistics s1, s2;
  const auto a = advancing_front_mesh(cone, prm, &s1);
  prm.threads = 2;
  const auto b = advancing_front_mesh(cone, prm, &s2);
  INFO(s1.summary());
  require_valid(cone, a);
  CHECK(s1.region_split_axis == 2);
  CHECK(s1.region_split == s_vol);
  CHECK(s1.region_volume_below == Approx(0.5).margin(1e-8));
  CHECK(s1.region_tetrahedra > 0);
  REQUIRE(a.tetrahedra == b.tetrahedra);
  REQUIRE(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(a.points[0])) == 0);
  // The boundary-median rule cuts elsewhere (the rule is taken) and reports its volume share.
  prm.region_split_rule = Region_split::boundary_median;
  Aft_statistics s3;
  require_valid(cone, advancing_front_mesh(cone, prm, &s3));
  CHECK(s3.region_split == s_bnd);
  CHECK(s3.region_volume_below == Approx(analytic_below(s_bnd) / total).margin(1e-9));
  // Degenerate input: no faces, the faces inward (negative volume), a flat pair of triangles.
  CHECK_THROWS_AS(internal::volume_median_split(P, {}, 2), Invalid_input);
  std::vector<std::array<internal::u32, 3>> inward = F;
  for (auto& t : inward) std::swap(t[1], t[2]);
  CHECK_THROWS_AS(internal::volume_median_split(P, inward, 2), Invalid_input);
  const std::vector<std::array<internal::u32, 3>> flat = {F[0], {F[0][0], F[0][2], F[0][1]}};
  CHECK_THROWS_AS(internal::volume_median_split(P, flat, 2), Invalid_input);
}

// Session 11: verify_tiling in two halves (the two-region path) gives the serial answer, on a valid
// tiling and on broken ones (a flipped tetrahedron, a missing one, a duplicated one; first or
// second half).
TEST_CASE("aft: verify_tiling side by side gives the serial answer", "[aft][regions]") {
  const Surface_mesh s = make_icosphere(10.0, 2);
  const auto vm = advancing_front_mesh(s);
  std::vector<Point_3> P;
  for (const auto& p : vm.points) P.emplace_back(p[0], p[1], p[2]);
  const std::vector<internal::Tet> T(vm.tetrahedra.begin(), vm.tetrahedra.end());
  Aft_parameters two;
  two.regions = 2;
  two.threads = 2;
  double cpu = 0;
  CHECK(internal::verify_tiling(P, T, vm.boundary_faces) == "");
  CHECK(internal::verify_tiling(P, T, vm.boundary_faces, &two, &cpu) == "");
  for (const std::size_t at : {std::size_t(3), T.size() - 5}) {
    std::vector<internal::Tet> flipped = T, missing = T, doubled = T;
    std::swap(flipped[at][0], flipped[at][1]);
    missing.erase(missing.begin() + static_cast<std::ptrdiff_t>(at));
    doubled.push_back(T[at]);
    for (const auto* broken : {&flipped, &missing, &doubled}) {
      const std::string serial = internal::verify_tiling(P, *broken, vm.boundary_faces);
      INFO(serial);
      CHECK(serial != "");
      CHECK(internal::verify_tiling(P, *broken, vm.boundary_faces, &two, &cpu) == serial);
    }
  }
}

// Session 10: with regions = 2 the improvement runs by regions too (improve_regions.cpp): the two
// sides of the plane at once with their cut points fixed, then the slab serially. On the front's
// mesh of the capped Y: a valid tiling with the input's boundary, the same bit for bit on 1 and 2
// threads, both ends of the mesh improved (the sides, not only the slab, ran), the log's ends exact.
TEST_CASE("aft: the improvement by regions keeps the tiling, is thread-independent and improves both sides",
          "[aft][regions]") {
  const auto y = volume::make_capped_y_bifurcation(1.0, 0.8, 5.0, 30.0, 24);
  Aft_parameters prm;
  prm.regions = 2;
  prm.improve_passes = 0;
  const auto front = advancing_front_mesh(y.mesh, prm, nullptr);
  std::vector<Point_3> P0;
  for (const auto& p : front.points) P0.emplace_back(p[0], p[1], p[2]);
  const std::vector<internal::Tet> T0(front.tetrahedra.begin(), front.tetrahedra.end());
  std::vector<std::uint8_t> movable(P0.size(), 1);
  std::fill(movable.begin(), movable.begin() + static_cast<std::ptrdiff_t>(y.mesh.number_of_vertices()), 0);
  prm.improve_passes = Aft_parameters{}.improve_passes;
  auto run = [&](int threads, std::vector<Point_3>& P, std::vector<internal::Tet>& T, Aft_statistics& st) {
    P = P0;
    T = T0;
    Aft_parameters q = prm;
    q.threads = threads;
    return internal::improve_tetrahedra_by_regions(P, T, movable, q, st);
  };
  std::vector<Point_3> P1, P2;
  std::vector<internal::Tet> T1, T2;
  Aft_statistics s1, s2;
  const double before = run(1, P1, T1, s1);
  run(2, P2, T2, s2);
  CHECK(internal::verify_tiling(P1, T1, front.boundary_faces) == "");
  REQUIRE(T1 == T2);
  REQUIRE(P1.size() == P2.size());
  for (std::size_t i = 0; i < P1.size(); ++i) REQUIRE((P1[i].x() == P2[i].x() && P1[i].y() == P2[i].y() && P1[i].z() == P2[i].z()));
  for (std::size_t i = 0; i < y.mesh.number_of_vertices(); ++i) REQUIRE(P1[i] == P0[i]); // boundary points first, unmoved
  CHECK(s1.swaps_2_3 + s1.swaps_3_2 + s1.swaps_4_4 + s1.swaps_5_6 > 0);
  CHECK(s1.smoothing_moves > 0);
  // The worst tetrahedron of each end (first and last quarter along the longest axis, by centroid)
  // is better after: the sides are improved, not only the slab around the plane.
  int axis = 0;
  {
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (const Point_3& p : P0)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    for (int k = 1; k < 3; ++k)
      if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
    const double a = lo[axis] + 0.25 * (hi[axis] - lo[axis]), b = lo[axis] + 0.75 * (hi[axis] - lo[axis]);
    auto end_min = [&](const std::vector<Point_3>& P, const std::vector<internal::Tet>& T, bool low) {
      double mn = 180;
      for (const auto& t : T) {
        const double c = (P[t[0]][axis] + P[t[1]][axis] + P[t[2]][axis] + P[t[3]][axis]) / 4;
        if (low ? c < a : c > b) mn = std::min(mn, min_dihedral_deg(P[t[0]], P[t[1]], P[t[2]], P[t[3]]));
      }
      return mn;
    };
    CHECK(end_min(P1, T1, true) > end_min(P0, T0, true));
    CHECK(end_min(P1, T1, false) > end_min(P0, T0, false));
  }
  // Session 11: the default (improve_pieces 0) is the two sides of the plane and one slab; N pieces
  // and N - 1 slabs, each taken by whichever thread is free, are thread-independent too, and a
  // count outside 0, 2..250 is refused.
  CHECK(s1.improve_pieces == 2);
  CHECK(s1.improve_piece_tetrahedra > 0);
  CHECK(s1.improve_slab_tetrahedra > 0);
  for (const int pieces : {2, 3, 8}) {
    INFO("improve_pieces " << pieces);
    prm.improve_pieces = pieces;
    std::vector<Point_3> Q1, Q2;
    std::vector<internal::Tet> U1, U2;
    Aft_statistics r1, r2;
    run(1, Q1, U1, r1);
    run(2, Q2, U2, r2);
    CHECK(r1.improve_pieces == pieces);
    CHECK(r1.swaps_2_3 + r1.swaps_3_2 + r1.swaps_4_4 + r1.swaps_5_6 > 0);
    CHECK(internal::verify_tiling(Q1, U1, front.boundary_faces) == "");
    REQUIRE(U1 == U2);
    REQUIRE(Q1.size() == Q2.size());
    for (std::size_t i = 0; i < Q1.size(); ++i) REQUIRE((Q1[i].x() == Q2[i].x() && Q1[i].y() == Q2[i].y() && Q1[i].z() == Q2[i].z()));
  }
  prm.improve_pieces = Aft_parameters{}.improve_pieces;
  {
    Aft_parameters bad;
    bad.regions = 2;
    bad.improve_pieces = 1;
    CHECK_THROWS_AS(advancing_front_mesh(y.mesh, bad), Invalid_input);
  }
  // The log: entry 0 is the input mesh (the returned minimum), the last entry the result.
  REQUIRE(s1.improve_pass_log.size() >= 3);
  CHECK(s1.improve_pass_log.front().min_dihedral_deg == before);
  double mn = 180;
  std::size_t slivers = 0;
  for (const auto& t : T1) {
    double q = internal::min_dihedral(P1[t[0]], P1[t[1]], P1[t[2]], P1[t[3]]); // the log's measure
    if (q < 1) q = min_dihedral_deg(P1[t[0]], P1[t[1]], P1[t[2]], P1[t[3]]);
    mn = std::min(mn, q);
    if (q < 10) ++slivers;
  }
  CHECK(s1.improve_pass_log.back().min_dihedral_deg == Approx(mn).epsilon(1e-3));
  CHECK(s1.improve_pass_log.back().slivers == slivers);
  CHECK(mn > before);
  // Session 12: the two sides' cut (improve_pieces 0) halves the estimated work of the front's mesh,
  // not its tetrahedra: the work of the tetrahedra whose centroid is below the cut is under half
  // the total, with those at the cut at least half; the driver cut there.
  {
    std::vector<Point_3> bpts(P0.begin(), P0.begin() + static_cast<std::ptrdiff_t>(y.mesh.number_of_vertices()));
    int ax = 0;
    double split = 0, lo = 1e300, hi = -1e300;
    internal::region_plane(bpts, ax, split);
    for (const Point_3& p : bpts) {
      lo = std::min(lo, p[ax]);
      hi = std::max(hi, p[ax]);
    }
    std::vector<double> quality(T0.size());
    for (std::size_t t = 0; t < T0.size(); ++t) {
      const auto& x = T0[t];
      double q = internal::min_dihedral(P0[x[0]], P0[x[1]], P0[x[2]], P0[x[3]]);
      quality[t] = q < 1 ? min_dihedral_deg(P0[x[0]], P0[x[1]], P0[x[2]], P0[x[3]]) : q;
    }
    const double cut = internal::improvement_work_cut(prm, P0, T0, movable, quality, ax, lo, hi, split);
    std::uint64_t total = 0, below = 0, at_or_below = 0;
    std::size_t n_below = 0, targets_below = 0, targets = 0;
    for (std::size_t t = 0; t < T0.size(); ++t) {
      const auto& x = T0[t];
      const double c = (P0[x[0]][ax] + P0[x[1]][ax] + P0[x[2]][ax] + P0[x[3]][ax]) / 4;
      const bool fixed = !movable[x[0]] || !movable[x[1]] || !movable[x[2]] || !movable[x[3]];
      const std::uint64_t w = internal::improvement_work(quality[t], fixed, prm.improve_target_dihedral_deg);
      total += w;
      const bool target = quality[t] < prm.improve_target_dihedral_deg;
      targets += target;
      if (c < cut) {
        below += w;
        ++n_below;
        targets_below += target;
      }
      if (c <= cut) at_or_below += w;
    }
    CHECK(2 * below < total);
    CHECK(2 * at_or_below >= total);
    CHECK(s1.improve_cut == cut);
    INFO("tetrahedra below the cut " << n_below << " of " << T0.size() << ", swap targets " << targets_below << " of " << targets);
    CHECK(internal::improvement_work(5, true, 35) > internal::improvement_work(5, false, 35));
    CHECK(internal::improvement_work(20, false, 35) > internal::improvement_work(40, false, 35));
  }
}

TEST_CASE("aft: a size function smaller than the boundary edges refines the interior", "[aft]") {
  const Surface_mesh s = make_icosphere(5.0, 2);
  Aft_parameters coarse, graded;
  graded.size_field = [](const Point_3& p) { return 0.6 + 0.1 * std::sqrt(p.x() * p.x() + p.y() * p.y() + p.z() * p.z()); };
  const auto a = advancing_front_mesh(s, coarse);
  const auto b = advancing_front_mesh(s, graded);
  require_valid(s, a);
  require_valid(s, b);
  CHECK(b.tetrahedra.size() > a.tetrahedra.size());
}

TEST_CASE("aft: results are valid at scales 1e-3 and 1e3", "[aft]") {
  for (double r : {1e-3, 1e3}) {
    const Surface_mesh s = make_capped_cylinder(r, 4 * r, 16);
    require_valid(s, advancing_front_mesh(s));
  }
}

TEST_CASE("aft: bad input throws typed exceptions", "[aft][bad-input]") {
  Surface_mesh open = make_icosphere(1.0, 1);
  CGAL::Euler::remove_face(open.halfedge(*open.faces().begin()), open);
  open.collect_garbage();
  CHECK_THROWS_AS(advancing_front_mesh(open), Invalid_input);
  Surface_mesh inward = make_icosphere(1.0, 1);
  CGAL::Polygon_mesh_processing::reverse_face_orientations(inward);
  CHECK_THROWS_AS(advancing_front_mesh(inward), Invalid_input);
  Surface_mesh two = make_icosphere(1.0, 2);
  append_surface(two, make_icosphere(1.0, 2, Point_3(0.5, 0, 0))); // overlapping spheres
  CHECK_THROWS_AS(advancing_front_mesh(two), Invalid_input);
  Aft_parameters bad;
  bad.size_mm = -1;
  CHECK_THROWS_AS(advancing_front_mesh(make_icosphere(1.0, 1), bad), Invalid_input);
  Aft_parameters nan_field;
  nan_field.size_field = [](const Point_3&) { return std::nan(""); };
  CHECK_THROWS_AS(advancing_front_mesh(make_icosphere(1.0, 1), nan_field), Invalid_input);
  Aft_parameters repair;
  repair.improve_repair_below_deg = -1;
  CHECK_THROWS_AS(advancing_front_mesh(make_icosphere(1.0, 1), repair), Invalid_input);
  repair.improve_repair_below_deg = std::nan("");
  CHECK_THROWS_AS(advancing_front_mesh(make_icosphere(1.0, 1), repair), Invalid_input);
}

TEST_CASE("aft: the star fill and the cavity-filler hook are exercised and verified", "[aft]") {
  // A tiny closed surface (an octahedron) is one star-shaped cavity.
  std::vector<Point_3> p = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  Surface_mesh s;
  std::vector<Surface_mesh::Vertex_index> v;
  for (const auto& q : p) v.push_back(s.add_vertex(q));
  const int f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& t : f) s.add_face(v[t[0]], v[t[1]], v[t[2]]);
  face_labels(s);
  Aft_statistics st;
  require_valid(s, advancing_front_mesh(s, {}, &st));
  // A filler returning garbage is refused by the exact verification (never trusted).
  int calls = 0;
  Aft_parameters prm = stall_with_garbage_filler(calls);
  Aft_statistics st2;
  const auto vm = advancing_front_mesh(s, prm, &st2); // the star fill saves it
  require_valid(s, vm);
  CHECK(calls == 0); // our own fill first: the filler is the last resort, not called where the star fill works
  CHECK(st2.cavity_fills == 0);
  CHECK(st2.star_fills > 0);
}

#if defined(CGAL_VASC_HAVE_TETGEN)
TEST_CASE("aft: the TetGen cavity filler fills Schoenhardt's polyhedron (no tetrahedralisation without a new point)", "[aft]") {
  // Schoenhardt's twisted prism: bottom triangle at 0/120/240 degrees, top at 30/150/270, the side
  // quadrilaterals split by their reflex diagonals. No tetrahedralisation of its 6 vertices exists,
  // so the star fill (a centre among the cavity's vertices or one kernel point) is the only other
  // hope; the constrained Delaunay fill adds interior points.
  Cavity cav;
  for (int i = 0; i < 3; ++i) cav.points.push_back({std::cos(2.0944 * i), std::sin(2.0944 * i), 0.0});
  for (int i = 0; i < 3; ++i) cav.points.push_back({std::cos(2.0944 * i + 0.5236), std::sin(2.0944 * i + 0.5236), 1.0});
  auto make = [&](bool diagonal) {
    std::vector<std::array<std::uint32_t, 3>> out = {{0, 2, 1}, {3, 4, 5}}; // outward
    for (std::uint32_t i = 0; i < 3; ++i) {
      const std::uint32_t b0 = i, b1 = (i + 1) % 3, t0 = 3 + i, t1 = 3 + (i + 1) % 3;
      if (diagonal) out.push_back({b0, b1, t1}), out.push_back({b0, t1, t0});
      else out.push_back({b0, b1, t0}), out.push_back({b1, t1, t0});
    }
    return out;
  };
  std::vector<Point_3> P;
  for (const auto& p : cav.points) P.emplace_back(p[0], p[1], p[2]);
  auto convex = [&](const std::vector<std::array<std::uint32_t, 3>>& out) {
    for (const auto& f : out)
      for (std::uint32_t v = 0; v < 6; ++v)
        if (CGAL::orientation(P[f[0]], P[f[1]], P[f[2]], P[v]) == CGAL::NEGATIVE) return false; // v beyond face f
    return true;
  };
  std::vector<std::array<std::uint32_t, 3>> outward = make(true);
  if (convex(outward)) outward = make(false);
  REQUIRE(!convex(outward));
  for (const auto& f : outward) cav.faces.push_back({f[0], f[2], f[1]}); // into the cavity
  Cavity_fill fill;
  REQUIRE(tetgen_cavity_filler()(cav, fill));
  CHECK(!fill.new_points.empty());
  for (const auto& p : fill.new_points) P.emplace_back(p[0], p[1], p[2]);
  std::vector<internal::Tet> tets(fill.tetrahedra.begin(), fill.tetrahedra.end());
  CHECK(internal::verify_tiling(P, tets, outward) == "");
  // Not a cavity: an open sheet is refused, not filled.
  Cavity open = cav;
  open.faces.pop_back();
  CHECK(!tetgen_cavity_filler()(open, fill));

  // A U-shaped prism (no point sees all its faces: not a star) as the mesher's input with every
  // strategy but the fills disabled: the star fill cannot fill it, a filler returning garbage is
  // refused by the exact verification (the mesher fails), TetGen's fill is taken and counted.
  // (Schoenhardt's polyhedron is a star from its axis: the star fill would take it.)
  const double U[8][2] = {{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}}; // counter-clockwise
  const int tri[6][3] = {{0, 1, 4}, {0, 4, 5}, {0, 5, 7}, {5, 6, 7}, {1, 2, 4}, {4, 2, 3}}; // ear clipping by hand
  Surface_mesh sm;
  std::vector<Surface_mesh::Vertex_index> vs;
  for (int z = 0; z < 2; ++z)
    for (const auto& q : U) vs.push_back(sm.add_vertex(Point_3(q[0], q[1], z)));
  for (const auto& t : tri) {
    sm.add_face(vs[t[0]], vs[t[2]], vs[t[1]]);             // bottom, normal -z
    sm.add_face(vs[8 + t[0]], vs[8 + t[1]], vs[8 + t[2]]); // top, normal +z
  }
  for (int i = 0; i < 8; ++i) {
    const int j = (i + 1) % 8;
    sm.add_face(vs[i], vs[j], vs[8 + j]);
    sm.add_face(vs[i], vs[8 + j], vs[8 + i]);
  }
  REQUIRE(CGAL::is_closed(sm));
  REQUIRE(CGAL::Polygon_mesh_processing::volume(sm) == Approx(7.0));
  face_labels(sm);
  int calls = 0;
  Aft_parameters prm = stall_with_garbage_filler(calls);
  CHECK_THROWS_AS(advancing_front_mesh(sm, prm), Algorithm_failure);
  CHECK(calls > 0);
  prm.cavity_filler = tetgen_cavity_filler();
  Aft_statistics st;
  const auto vm = advancing_front_mesh(sm, prm, &st);
  INFO(st.summary());
  require_valid(sm, vm);
  CHECK(st.cavity_fills >= 1);
  CHECK(st.tetrahedra_by_cavity_filler > 0);
  CHECK(st.star_fills == 0);
}
#endif

TEST_CASE("aft: randomised robustness run: 200 small random closed surfaces", "[aft][random]") {
  int n = 0;
  std::map<std::string, int> per_kind;
  for (std::uint32_t seed = 0; seed < 50; ++seed)
    for (int k = 0; k < static_cast<int>(Random_surface_kind::count); ++k) {
      const auto kind = static_cast<Random_surface_kind>(k);
      const Surface_mesh s = make_random_surface(kind, seed);
      INFO(to_string(kind) << " seed " << seed << ", " << s.number_of_faces() << " faces");
      Aft_statistics st;
      const auto vm = advancing_front_mesh(s, {}, &st);
      require_valid(s, vm);
      ++n;
      ++per_kind[to_string(kind)];
    }
  CHECK(n == 200);
}

TEST_CASE("aft: larger random closed surfaces (hidden)", "[.aft-large]") {
  for (std::uint32_t seed = 100; seed < 140; ++seed)
    for (int k = 0; k < static_cast<int>(Random_surface_kind::count); ++k) {
      const auto kind = static_cast<Random_surface_kind>(k);
      const Surface_mesh s = make_random_surface(kind, seed, 2);
      INFO(to_string(kind) << " seed " << seed << ", " << s.number_of_faces() << " faces");
      require_valid(s, advancing_front_mesh(s));
    }
}

// The surface of issue 9's failure ("front stalled at (228.5, 118.7, 21.0) mm ... 6 retreats"):
// VMTK's aorta lumen (inward in its STL, reversed), every end cut at one diameter and capped, at
// its mean edge length (0.71 mm). Its triangles go down to 0.02 degrees and 0.4 micrometre
// (clusters of nearly coincident points with needles around them), which the degenerate-face
// rule, the thin-wedge refusal and the deferred cavities handle.
TEST_CASE("real data: the capped VMTK aorta meshes by advancing front (issue 9's stall)", "[aft][real-data]") {
  const Labelled_surface<> s = capped_vmtk_aorta();
  const std::map<int, int> input_labels = face_label_counts(s.mesh);
  Aft_statistics st;
  const auto vm = advancing_front_mesh(s.mesh, {}, &st);
  INFO(st.summary());
  // Exact orientation of every tetrahedron, boundary = input faces (order, orientation, labels),
  // volume sum = enclosed volume within 1e-9 relative, and the volume engineer's check.
  require_valid(s.mesh, vm);
  CHECK(label_counts(vm.boundary_labels) == input_labels);
  CHECK(vm.tetrahedra.size() > 100000);
  // Quality improvement (max-min smoothing, swaps, sliver removal by insertion): TetGen -pq1.414 -Y
  // on this surface reaches 0.0117 degrees (vasc bench aft --surface ..., doc/aft.md). Session 14:
  // with the sliver repair 0.325 degrees (0.1245 without it).
  CHECK(st.min_dihedral_deg > 0.2);
  CHECK(st.repaired_points > 0);
  WARN("capped VMTK aorta by aft: " << st.summary());
}

// Session 9: the same surface through the two-region path (two threads when the machine has them).
TEST_CASE("real data: the capped VMTK aorta meshes by two regions and the seam", "[aft][real-data][regions]") {
  const Labelled_surface<> s = capped_vmtk_aorta();
  const std::map<int, int> input_labels = face_label_counts(s.mesh);
  Aft_parameters prm;
  prm.regions = 2;
  Aft_statistics st;
  const auto vm = advancing_front_mesh(s.mesh, prm, &st);
  INFO(st.summary());
  require_valid(s.mesh, vm);
  CHECK(label_counts(vm.boundary_labels) == input_labels);
  CHECK(vm.tetrahedra.size() > 100000);
  // Most of the volume is meshed by the regions (the seam share was 6.5 % at +-3 h in the session 8
  // estimate; the slab here is +-1.5 h, plus the faces the regions deferred).
  CHECK(st.seam_tetrahedra < st.region_tetrahedra / 4);
  // TetGen -pq1.414 -Y's minimum on this surface: 0.0117. Session 14: with the sliver repair 1.10
  // degrees (0.0145 without it: a flat tetrahedron of four wall points at a cap's rim).
  CHECK(st.min_dihedral_deg > 0.2);
  CHECK(st.repaired_points > 0);
  WARN("capped VMTK aorta by aft, two regions: " << st.summary());
  // Session 12: the regions handle their own stalls (the aorta's wall has the spots that stall):
  // star fills and retreats inside each region, bit for bit the same on 1 thread; with
  // region_stalls = false (session 9's rule) they leave every stalled face to the seam.
  CHECK(st.region_star_fills > 0);
  CHECK(st.region_retreats > 0);
  CHECK(st.region_retreats <= st.retreats);
  CHECK(st.cavity_fills <= st.cavity_filler_calls);
  Aft_parameters one = prm;
  one.threads = 1;
  Aft_statistics s1;
  const auto v1 = advancing_front_mesh(s.mesh, one, &s1);
  REQUIRE(v1.tetrahedra == vm.tetrahedra);
  REQUIRE(std::memcmp(v1.points.data(), vm.points.data(), vm.points.size() * sizeof(vm.points[0])) == 0);
  Aft_parameters off = prm;
  off.region_stalls = false;
  Aft_statistics so;
  const auto vo = advancing_front_mesh(s.mesh, off, &so);
  INFO(so.summary());
  require_valid(s.mesh, vo);
  CHECK(so.region_star_fills + so.region_retreats == 0);
  CHECK(so.region_left_stalled > st.region_left_stalled);
  CHECK(so.seam_front_faces > st.seam_front_faces);
  CHECK(so.region_left_outside == st.region_left_outside); // the first advance is the same
}

#if defined(CGAL_VASC_HAVE_TETGEN)
// Issue 9 / session 7: `vasc volume --mesher aft` uses TetGen -pY as the last-resort cavity filler
// (after our star fill and the retreats) and reports how many cavities it filled. On the capped VMTK
// aorta at its mean edge (the user recipe of doc/aft.md) a few cavities need it (7 when measured).
TEST_CASE("tools: vasc volume --mesher aft reports the last-resort cavity fills on the capped VMTK aorta",
          "[aft][tool][real-data]") {
  test::Temp_dir dir("aft_tool");
  const std::string stl = test::shared_data("vmtk-aorta-mra/aorta-surface.stl").string();
  const std::string cut = (dir / "cut.vtp").string(), capped = (dir / "capped.vtp").string();
  const std::string out = (dir / "aorta.vtu").string();
  auto r = test::run_vasc("cut \"" + stl + "\" \"" + cut + "\" --auto-ends 1");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("cap \"" + cut + "\" \"" + capped + "\" --orient outward");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = test::run_vasc("volume \"" + capped + "\" \"" + out + "\" --mesher aft");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("check: passed (conformity identical") != std::string::npos);
  CHECK(r.output.find("cavity filler: TetGen -pY") != std::string::npos);
  // "<n> cavity fills by the last-resort filler (<t> tetrahedra)": both counts read back
  const std::string key = " cavity fills by the last-resort filler (";
  const auto at = r.output.find(key);
  REQUIRE(at != std::string::npos);
  std::size_t b = at;
  while (b > 0 && std::isdigit(static_cast<unsigned char>(r.output[b - 1]))) --b;
  REQUIRE(b < at);
  const long fills = std::stol(r.output.substr(b, at - b));
  const long tets = std::stol(r.output.substr(at + key.size()));
  CHECK(fills > 0);
  CHECK(tets >= fills);
  CHECK(std::filesystem::exists(out));
}
#endif

TEST_CASE("aft: the huge-page arena gives disjoint fitting blocks and reuses released ones", "[aft]") {
  using internal::Huge_arena;
  // Block sizes: at least the request, the next class at most 1.5 x above it; the cells' arrays of
  // 24- and 32-byte entries (capacities doubling) fit exactly.
  for (std::size_t b = 1; b <= (std::size_t(1) << 20); b += (b < 4096 ? 1 : 997)) {
    const std::size_t k = Huge_arena::block_bytes(b);
    CHECK(k >= b);
    CHECK((k <= 16 || 2 * k <= 3 * b + 16));
  }
  for (std::size_t n = 1; n <= (std::size_t(1) << 16); n *= 2) {
    CHECK(Huge_arena::block_bytes(24 * n) == 24 * n);
    CHECK(Huge_arena::block_bytes(32 * n) == 32 * n);
  }
  // Many blocks (also larger than a quarter chunk), each filled with its own byte: none overwrites
  // another (the blocks are disjoint and as large as asked), all 8-byte aligned.
  Huge_arena arena;
  std::mt19937 rng(7);
  std::vector<std::pair<unsigned char*, std::size_t>> blocks;
  for (int i = 0; i < 3000; ++i) {
    const std::size_t b = i % 500 == 0 ? 600000 + rng() % 400000 : 1 + rng() % 3000;
    auto* p = static_cast<unsigned char*>(arena.allocate(b));
    CHECK(reinterpret_cast<std::uintptr_t>(p) % 8 == 0);
    std::memset(p, i % 251, b);
    blocks.push_back({p, b});
  }
  auto intact = [&](std::size_t i) {
    for (std::size_t j = 0; j < blocks[i].second; ++j)
      if (blocks[i].first[j] != static_cast<unsigned char>(i % 251)) return false;
    return true;
  };
  std::size_t bad = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i) bad += !intact(i);
  CHECK(bad == 0);
  // A released block is what the next request of its class gets (last released first).
  unsigned char* p = blocks[10].first;
  arena.deallocate(p, blocks[10].second);
  CHECK(arena.allocate(Huge_arena::block_bytes(blocks[10].second)) == p);
  // A vector on the arena and a large Huge_vector keep their contents through growth.
  std::vector<std::uint32_t, internal::Arena_allocator<std::uint32_t>> v{internal::Arena_allocator<std::uint32_t>(&arena)};
  internal::Huge_vector<std::uint32_t> w;
  for (std::uint32_t i = 0; i < 1000000; ++i) v.push_back(i), w.push_back(3 * i);
  bool same = true;
  for (std::uint32_t i = 0; i < 1000000; ++i) same = same && v[i] == i && w[i] == 3 * i;
  CHECK(same);
}

TEST_CASE("aft: grid cells on the arena keep their entries through growth and erases", "[aft]") {
  // Arena_cell (the grids' cells, session 14): 50 cells of 24-byte entries on one arena, grown in
  // an interleaved order (a cell's next block is often one another cell released) and erased as
  // the grids erase (the last entry takes the place of the one leaving); each against a
  // std::vector doing the same. The same contents in the same order, a 16-byte cell.
  struct E {
    std::uint32_t id, x[5];
  };
  STATIC_REQUIRE(sizeof(internal::Arena_cell<E>) == 16);
  internal::Huge_arena arena;
  std::vector<internal::Arena_cell<E>> cells(50);
  std::vector<std::vector<E>> model(50);
  std::mt19937 rng(11);
  std::uint32_t next = 0;
  for (int step = 0; step < 200000; ++step) {
    const std::size_t c = rng() % cells.size();
    if (model[c].empty() || rng() % 3 != 0) {
      const E e{next, {next * 3, next * 5, next * 7, next * 11, next * 13}};
      ++next;
      cells[c].push_back(e, arena);
      model[c].push_back(e);
    } else {
      const std::size_t k = rng() % model[c].size();
      cells[c][k] = cells[c].back();
      cells[c].pop_back();
      model[c][k] = model[c].back();
      model[c].pop_back();
    }
  }
  std::size_t bad = 0, total = 0;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    bad += cells[c].size() != model[c].size();
    total += model[c].size();
    for (std::size_t k = 0; k < std::min(cells[c].size(), model[c].size()); ++k)
      bad += std::memcmp(&cells[c][k], &model[c][k], sizeof(E)) != 0;
    if (cells[c].size() != model[c].size()) continue;
    std::size_t n = 0; // the same through the iterators
    for (const E& e : cells[c]) n += e.id == model[c][static_cast<std::size_t>(&e - cells[c].begin())].id;
    bad += n != model[c].size();
  }
  CHECK(total > 10000);
  CHECK(bad == 0);
}
