// TetGen 1.5 backend (AGPL: this file is the only one that includes tetgen.h; target cgal_vasc_tetgen).
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/internal/volume_utils.h>
#include <cgal_vasc/volume/isolated_run.h>
#include <cgal_vasc/volume/tetgen_mesher.h>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/boost/graph/helpers.h>

#include <tetgen.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>

namespace cgal_vasc::volume {

namespace {

std::string tetgen_error_text(int code) {
  switch (code) {
  case 1: return "TetGen ran out of memory (code 1)";
  case 2: return "TetGen hit an internal error (code 2)";
  case 3: return "the input surface self-intersects (TetGen code 3)";
  case 4: return "the input has a very small feature (TetGen code 4: points or edges closer than its tolerance)";
  case 5: return "the input has two very close facets (TetGen code 5)";
  case 10: return "TetGen found an input error (code 10)";
  default: return "TetGen failed with code " + std::to_string(code);
  }
}

// The size function of the call in progress, for TetGen's plain-function-pointer callback.
// In-process calls are serialised by `in_process_mutex`; isolated calls run in their own process.
const std::function<double(const Point_3&)>* current_size_function = nullptr;
std::mutex in_process_mutex;

bool tet_too_big(REAL* pa, REAL* pb, REAL* pc, REAL* pd, REAL* /*elen*/, REAL /*area*/) {
  const std::array<double, 3> a{pa[0], pa[1], pa[2]}, b{pb[0], pb[1], pb[2]}, c{pc[0], pc[1], pc[2]},
      d{pd[0], pd[1], pd[2]};
  const Point_3 centroid((a[0] + b[0] + c[0] + d[0]) / 4, (a[1] + b[1] + c[1] + d[1]) / 4,
                         (a[2] + b[2] + c[2] + d[2]) / 4);
  const double size = (*current_size_function)(centroid);
  if (!(size > 0.0))
    return false;
  const double volume = std::abs(double(internal::signed_volume(a, b, c, d)));
  return volume > regular_tetrahedron_volume(size);
}

struct Prepared_input {
  std::vector<double> points;
  std::vector<std::array<int, 3>> faces;
  std::vector<int> labels;
};

Prepared_input prepare(const Labelled_surface<>& surface) {
  const Surface_mesh& m = surface.mesh;
  if (m.number_of_faces() == 0)
    throw Invalid_input("tetgen_mesh: the surface has no faces");
  if (!CGAL::is_triangle_mesh(m))
    throw Invalid_input("tetgen_mesh: the surface is not a triangle mesh");
  if (!CGAL::is_closed(m))
    throw Invalid_input("tetgen_mesh: the surface is not closed (it has border edges): cap it first");
  const auto labels = m.property_map<Surface_mesh::Face_index, int>(face_label_property);
  Prepared_input in;
  std::vector<int> index(m.number_of_vertices() + m.number_of_removed_vertices(), -1);
  for (auto v : m.vertices()) {
    const auto& p = m.point(v);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
      throw Invalid_input("tetgen_mesh: vertex " + std::to_string(std::size_t(v)) + " has non-finite coordinates");
    index[std::size_t(v)] = int(in.points.size() / 3);
    in.points.insert(in.points.end(), {p.x(), p.y(), p.z()});
  }
  for (auto f : m.faces()) {
    std::array<int, 3> t{};
    int i = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m))
      t[i++] = index[std::size_t(v)];
    const int label = labels.second ? labels.first[f] : wall_label;
    if (label <= 0)
      throw Invalid_input("tetgen_mesh: face " + std::to_string(std::size_t(f)) + " has label " +
                          std::to_string(label) + " (labels must be > 0: wall 1, caps 2, 3, ...)");
    in.faces.push_back(t);
    in.labels.push_back(label);
  }
  return in;
}

std::string number(double x) {
  std::ostringstream s;
  s.precision(12);
  s << x;
  return s.str();
}

std::string make_switches(const Tetgen_parameters& p) {
  std::string s = "pzQ";
  if (p.keep_surface)
    s += "Y";
  if (p.max_radius_edge_ratio > 0.0) {
    s += "q" + number(p.max_radius_edge_ratio);
    if (p.min_dihedral_angle > 0.0)
      s += "/" + number(p.min_dihedral_angle);
  }
  const double volume = p.max_volume > 0.0 ? p.max_volume
                                           : (p.target_edge_length > 0.0 ? regular_tetrahedron_volume(p.target_edge_length)
                                                                         : 0.0);
  if (volume > 0.0)
    s += "a" + number(volume);
  if (!p.region_seeds.empty())
    s += "A";
  s += p.extra_switches;
  return s;
}

/// Runs TetGen on `input` and converts its output. Throws Invalid_input / Algorithm_failure.
Volume_mesh run_tetgen(const Prepared_input& input, const Tetgen_parameters& p, const std::string& switches,
                       const Label_table& names) {
  tetgenio in, out;
  in.firstnumber = 0;
  in.numberofpoints = int(input.points.size() / 3);
  in.pointlist = new REAL[input.points.size()];
  std::copy(input.points.begin(), input.points.end(), in.pointlist);
  in.numberoffacets = int(input.faces.size());
  in.facetlist = new tetgenio::facet[input.faces.size()];
  in.facetmarkerlist = new int[input.faces.size()];
  for (std::size_t f = 0; f < input.faces.size(); ++f) {
    tetgenio::facet& facet = in.facetlist[f];
    facet.numberofpolygons = 1;
    facet.polygonlist = new tetgenio::polygon[1];
    facet.numberofholes = 0;
    facet.holelist = nullptr;
    facet.polygonlist[0].numberofvertices = 3;
    facet.polygonlist[0].vertexlist = new int[3];
    for (int i = 0; i < 3; ++i)
      facet.polygonlist[0].vertexlist[i] = input.faces[f][i];
    in.facetmarkerlist[f] = input.labels[f];
  }
  if (!p.region_seeds.empty()) {
    in.numberofregions = int(p.region_seeds.size());
    in.regionlist = new REAL[5 * p.region_seeds.size()];
    for (std::size_t r = 0; r < p.region_seeds.size(); ++r) {
      const auto& [seed, id] = p.region_seeds[r];
      in.regionlist[5 * r + 0] = seed.x();
      in.regionlist[5 * r + 1] = seed.y();
      in.regionlist[5 * r + 2] = seed.z();
      in.regionlist[5 * r + 3] = id;
      in.regionlist[5 * r + 4] = -1.0;
    }
  }
  if (p.size_function) {
    current_size_function = &p.size_function;
    in.tetunsuitable = &tet_too_big;
  }
  std::vector<char> sw(switches.begin(), switches.end());
  sw.push_back('\0');
  try {
    tetrahedralize(sw.data(), &in, &out);
  } catch (int code) {
    current_size_function = nullptr;
    if (code == 1)
      throw Resource_error(tetgen_error_text(code));
    if (code == 2)
      throw Algorithm_failure(tetgen_error_text(code));
    throw Invalid_input(tetgen_error_text(code));
  }
  current_size_function = nullptr;
  if (out.numberoftetrahedra <= 0)
    throw Algorithm_failure("TetGen produced no tetrahedra (is the surface closed and non-degenerate?)");
  if (out.numberofcorners != 4)
    throw Algorithm_failure("TetGen produced elements with " + std::to_string(out.numberofcorners) + " corners");

  Volume_mesh mesh;
  mesh.label_names = names;
  mesh.points.resize(std::size_t(out.numberofpoints));
  for (int i = 0; i < out.numberofpoints; ++i)
    mesh.points[std::size_t(i)] = {out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]};
  mesh.tetrahedra.resize(std::size_t(out.numberoftetrahedra));
  auto P = [&](std::uint32_t i) { return Point_3(mesh.points[i][0], mesh.points[i][1], mesh.points[i][2]); };
  for (int t = 0; t < out.numberoftetrahedra; ++t) {
    std::array<std::uint32_t, 4> v{};
    for (int i = 0; i < 4; ++i) {
      const int id = out.tetrahedronlist[4 * t + i];
      if (id < 0 || id >= out.numberofpoints)
        throw Algorithm_failure("TetGen output tetrahedron " + std::to_string(t) + " has vertex " +
                                std::to_string(id) + " out of range");
      v[std::size_t(i)] = std::uint32_t(id);
    }
    if (CGAL::orientation(P(v[0]), P(v[1]), P(v[2]), P(v[3])) == CGAL::NEGATIVE)
      std::swap(v[0], v[1]);
    mesh.tetrahedra[std::size_t(t)] = v;
  }
  if (!p.region_seeds.empty() && out.numberoftetrahedronattributes > 0) {
    mesh.regions.resize(mesh.tetrahedra.size());
    for (int t = 0; t < out.numberoftetrahedra; ++t)
      mesh.regions[std::size_t(t)] = int(std::lround(out.tetrahedronattributelist[t * out.numberoftetrahedronattributes]));
  }
  // Boundary faces: from the tetrahedra (outward by construction), labels from TetGen's markers.
  std::vector<std::pair<std::array<std::uint32_t, 3>, int>> markers;
  markers.reserve(std::size_t(out.numberoftrifaces));
  for (int f = 0; f < out.numberoftrifaces; ++f) {
    std::array<std::uint32_t, 3> k{std::uint32_t(out.trifacelist[3 * f]), std::uint32_t(out.trifacelist[3 * f + 1]),
                                   std::uint32_t(out.trifacelist[3 * f + 2])};
    internal::sort3(k);
    markers.emplace_back(k, out.trifacemarkerlist ? out.trifacemarkerlist[f] : 0);
  }
  std::sort(markers.begin(), markers.end());
  mesh.boundary_faces = extract_boundary_faces(mesh.tetrahedra);
  mesh.boundary_labels.resize(mesh.boundary_faces.size(), 0);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    auto k = mesh.boundary_faces[f];
    internal::sort3(k);
    auto it = std::lower_bound(markers.begin(), markers.end(), std::make_pair(k, std::numeric_limits<int>::min()));
    if (it != markers.end() && it->first == k)
      mesh.boundary_labels[f] = it->second;
  }
  remove_unused_points(mesh);
  return mesh;
}

} // namespace

Volume_mesh tetgen_mesh(const Labelled_surface<>& surface, const Tetgen_parameters& p, Tetgen_statistics* statistics,
                        Logger& logger) {
  if (p.max_radius_edge_ratio != 0.0 && !(p.max_radius_edge_ratio >= 1.0))
    throw Invalid_input("tetgen_mesh: max_radius_edge_ratio must be 0 (off) or >= 1, got " +
                        std::to_string(p.max_radius_edge_ratio));
  if (!(p.min_dihedral_angle >= 0.0 && p.min_dihedral_angle < 70.0))
    throw Invalid_input("tetgen_mesh: min_dihedral_angle must be in [0, 70) degrees, got " +
                        std::to_string(p.min_dihedral_angle));
  if (!(p.target_edge_length >= 0.0) || !(p.max_volume >= 0.0) || !std::isfinite(p.target_edge_length) ||
      !std::isfinite(p.max_volume))
    throw Invalid_input("tetgen_mesh: target_edge_length and max_volume must be finite and >= 0");
  if (p.extra_switches.find_first_of(" \t\n") != std::string::npos)
    throw Invalid_input("tetgen_mesh: extra_switches must not contain spaces: '" + p.extra_switches + "'");
  if (p.size_function && p.max_radius_edge_ratio == 0.0)
    throw Invalid_input("tetgen_mesh: a size function needs TetGen's refinement: set max_radius_edge_ratio (-q)");

  const Prepared_input input = prepare(surface);
  if (p.check_self_intersections) {
    std::vector<std::pair<Surface_mesh::Face_index, Surface_mesh::Face_index>> pairs;
    CGAL::Polygon_mesh_processing::self_intersections(surface.mesh, std::back_inserter(pairs));
    if (!pairs.empty())
      throw Invalid_input("tetgen_mesh: the input surface self-intersects (" + std::to_string(pairs.size()) +
                          " pairs of intersecting triangles, e.g. faces " + std::to_string(std::size_t(pairs[0].first)) +
                          " and " + std::to_string(std::size_t(pairs[0].second)) + "; exact predicates)");
  }
  const std::string switches = make_switches(p);
  logger.info("tetgen: " + std::to_string(input.points.size() / 3) + " points, " + std::to_string(input.faces.size()) +
              " triangles, switches -" + switches);
  Tetgen_statistics s;
  s.switches = switches;
  s.input_points = input.points.size() / 3;
  s.input_faces = input.faces.size();
  Volume_mesh mesh;
  const Stopwatch clock;
  if (p.isolate) {
    const auto result = run_isolated(
        [&]() { return serialize_volume_mesh(run_tetgen(input, p, switches, surface.names)); }, p.time_limit);
    s.peak_memory_bytes = result.peak_rss_bytes;
    if (result.status == Isolated_result::Status::timed_out)
      throw Algorithm_failure("tetgen_mesh: TetGen (-" + switches + ") " + result.message);
    if (result.status != Isolated_result::Status::finished)
      throw Algorithm_failure("tetgen_mesh: TetGen (-" + switches + ") " + result.message +
                              (p.check_self_intersections ? std::string()
                                                          : std::string(" (the input may self-intersect: enable "
                                                                        "check_self_intersections to find out)")));
    if (result.exit_code != 0) {
      // The child's exception text: say it was the input when TetGen said so.
      const std::string& text = result.message;
      if (text.find("self-intersects") != std::string::npos || text.find("small feature") != std::string::npos ||
          text.find("close facets") != std::string::npos || text.find("input error") != std::string::npos)
        throw Invalid_input("tetgen_mesh: " + text);
      throw Algorithm_failure("tetgen_mesh: " + text);
    }
    mesh = deserialize_volume_mesh(result.payload);
  } else {
    std::lock_guard<std::mutex> lock(in_process_mutex);
    try {
      mesh = run_tetgen(input, p, switches, surface.names);
    } catch (const Invalid_input& e) {
      throw Invalid_input(std::string("tetgen_mesh: ") + e.what());
    }
  }
  s.seconds = clock.seconds();
  s.boundary_faces = mesh.boundary_faces.size();
  s.steiner_points = mesh.points.size() > s.input_points ? mesh.points.size() - s.input_points : 0;
  s.unlabelled_faces = std::size_t(std::count(mesh.boundary_labels.begin(), mesh.boundary_labels.end(), 0));
  s.surface_kept = p.keep_surface && s.boundary_faces == s.input_faces;
  logger.info("tetgen: " + std::to_string(mesh.tetrahedra.size()) + " tetrahedra, " +
              std::to_string(mesh.points.size()) + " points (" + std::to_string(s.steiner_points) + " Steiner), " +
              std::to_string(s.boundary_faces) + " boundary faces (" +
              (s.surface_kept ? std::string("the input triangles, kept with -Y")
                              : (s.boundary_faces == s.input_faces ? std::string("as many as the input's")
                                                                   : std::string("input triangles split"))) +
              ") in " + number(s.seconds) + " s");
  if (statistics)
    *statistics = s;
  return mesh;
}

} // namespace cgal_vasc::volume
