// The CGAL Mesh_3 backends as templates over the concurrency tag. Included ONLY by
// src/volume/mesh3_{surface,image}_{serial,parallel}.cpp: each instantiation compiles once.
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/mesh3_mesher.h>

#include <CGAL/ImageIO.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Polyhedral_mesh_domain_with_features_3.h>
#include <CGAL/Random.h>
#include <CGAL/make_mesh_3.h>
#include <CGAL/refine_mesh_3.h>

#include <cgal_vasc/core/logger.h>

#include <cmath>
#include <sstream>
#include <cstring>
#include <map>
#include <unordered_map>

namespace cgal_vasc::volume::internal {

/// Label boundaries (and, with feature_angle > 0, sharp edges) of `m` as polylines, split at
/// vertices where other than two feature edges meet; closed loops repeat their first point.
inline std::vector<std::vector<Point_3>> feature_polylines(const Surface_mesh& m, bool label_boundaries,
                                                           double feature_angle_degrees) {
  using H = Surface_mesh::Halfedge_index;
  using V = Surface_mesh::Vertex_index;
  const auto labels = m.property_map<Surface_mesh::Face_index, int>(face_label_property);
  const double cos_limit = std::cos(feature_angle_degrees * 3.14159265358979323846 / 180.0);
  auto normal = [&](Surface_mesh::Face_index f) {
    const H h = m.halfedge(f);
    const Vector_3 n = CGAL::cross_product(m.point(m.target(h)) - m.point(m.source(h)),
                                           m.point(m.target(m.next(h))) - m.point(m.source(h)));
    const double l = std::sqrt(n.squared_length());
    return l > 0 ? n / l : n;
  };
  std::vector<char> is_feature(m.number_of_edges() + m.number_of_removed_edges(), 0);
  std::vector<int> degree(m.number_of_vertices() + m.number_of_removed_vertices(), 0);
  for (auto e : m.edges()) {
    const H h = m.halfedge(e);
    if (m.is_border(e))
      continue;
    const auto f = m.face(h), g = m.face(m.opposite(h));
    bool feature = label_boundaries && labels.second && labels.first[f] != labels.first[g];
    if (!feature && feature_angle_degrees > 0.0)
      feature = normal(f) * normal(g) < cos_limit;
    if (feature) {
      is_feature[std::size_t(e)] = 1;
      ++degree[std::size_t(m.source(h))];
      ++degree[std::size_t(m.target(h))];
    }
  }
  std::vector<char> used(is_feature.size(), 0);
  std::vector<std::vector<Point_3>> out;
  auto walk = [&](H h) {
    // Follows feature edges from source(h) until a vertex of degree != 2 or the start.
    std::vector<Point_3> line{m.point(m.source(h))};
    const V start = m.source(h);
    for (;;) {
      used[std::size_t(m.edge(h))] = 1;
      const V v = m.target(h);
      line.push_back(m.point(v));
      if (v == start || degree[std::size_t(v)] != 2)
        break;
      H next;
      bool found = false;
      for (H k : CGAL::halfedges_around_source(v, m))
        if (is_feature[std::size_t(m.edge(k))] && !used[std::size_t(m.edge(k))]) {
          next = k;
          found = true;
          break;
        }
      if (!found)
        break;
      h = next;
    }
    out.push_back(std::move(line));
  };
  // Open polylines first (from endpoints), then the remaining closed loops.
  for (auto v : m.vertices())
    if (degree[std::size_t(v)] != 2 && degree[std::size_t(v)] > 0)
      for (H k : CGAL::halfedges_around_source(v, m))
        if (is_feature[std::size_t(m.edge(k))] && !used[std::size_t(m.edge(k))])
          walk(k);
  for (auto e : m.edges())
    if (is_feature[std::size_t(e)] && !used[std::size_t(e)])
      walk(m.halfedge(e));
  return out;
}

inline std::string mesh3_number(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

/// Runs the optimisers chosen in `p` on `c3t3`.
template <class C3t3, class Domain>
void optimise(C3t3& c3t3, const Domain& domain, const Mesh3_parameters& p) {
  namespace params = CGAL::parameters;
  const double t = p.optimiser_time_limit;
  if (p.lloyd)
    CGAL::lloyd_optimize_mesh_3(c3t3, domain, params::time_limit = t);
  if (p.odt)
    CGAL::odt_optimize_mesh_3(c3t3, domain, params::time_limit = t);
  if (p.perturb)
    CGAL::perturb_mesh_3(c3t3, domain, params::time_limit = t);
  if (p.exude)
    CGAL::exude_mesh_3(c3t3, params::time_limit = t);
}

/// Cells of the complex -> Volume_mesh (points mapped by `to_world`; orientation re-checked with
/// exact predicates and fixed; regions = subdomain indices).
template <class C3t3, class To_world>
Volume_mesh to_volume_mesh(const C3t3& c3t3, const To_world& to_world, Mesh3_statistics& s) {
  using Vertex_handle = typename C3t3::Triangulation::Vertex_handle;
  const auto& tr = c3t3.triangulation();
  auto cp = tr.geom_traits().construct_point_3_object();
  Volume_mesh mesh;
  std::map<Vertex_handle, std::uint32_t> index;
  auto id = [&](Vertex_handle v) {
    auto it = index.find(v);
    if (it != index.end())
      return it->second;
    const auto p = to_world(cp(tr.point(v)));
    const std::uint32_t i = std::uint32_t(mesh.points.size());
    mesh.points.push_back({p.x(), p.y(), p.z()});
    index.emplace(v, i);
    return i;
  };
  mesh.tetrahedra.reserve(c3t3.number_of_cells_in_complex());
  mesh.regions.reserve(c3t3.number_of_cells_in_complex());
  auto P = [&](std::uint32_t i) { return Point_3(mesh.points[i][0], mesh.points[i][1], mesh.points[i][2]); };
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    std::array<std::uint32_t, 4> t{id(c->vertex(0)), id(c->vertex(1)), id(c->vertex(2)), id(c->vertex(3))};
    const auto o = CGAL::orientation(P(t[0]), P(t[1]), P(t[2]), P(t[3]));
    if (o == CGAL::NEGATIVE)
      std::swap(t[0], t[1]);
    else if (o == CGAL::COPLANAR)
      ++s.removed_cells; // kept: the validator reports it (never silently dropped)
    mesh.tetrahedra.push_back(t);
    mesh.regions.push_back(int(c3t3.subdomain_index(c)));
  }
  if (mesh.tetrahedra.empty())
    throw Algorithm_failure("CGAL Mesh_3 produced no tetrahedra (criteria too coarse for the domain?)");
  mesh.boundary_faces = extract_boundary_faces(mesh.tetrahedra);
  mesh.boundary_labels.assign(mesh.boundary_faces.size(), wall_label);
  return mesh;
}

template <class Tr>
CGAL::Mesh_criteria_3<Tr> make_criteria(const Mesh3_parameters& p, bool with_edges) {
  namespace params = CGAL::parameters;
  const double facet_size = p.facet_size > 0 ? p.facet_size : p.size / std::sqrt(3.0);
  const double facet_distance = p.facet_distance > 0 ? p.facet_distance : p.size / 10.0;
  const double cell_size = p.cell_size > 0 ? p.cell_size : p.size * std::sqrt(6.0) / 4.0;
  const double edge_size = p.edge_size > 0 ? p.edge_size : p.size;
  if (with_edges)
    return CGAL::Mesh_criteria_3<Tr>(params::edge_size = edge_size, params::facet_angle = p.facet_angle,
                                     params::facet_size = facet_size, params::facet_distance = facet_distance,
                                     params::cell_radius_edge_ratio = p.cell_radius_edge_ratio,
                                     params::cell_size = cell_size);
  return CGAL::Mesh_criteria_3<Tr>(params::facet_angle = p.facet_angle, params::facet_size = facet_size,
                                   params::facet_distance = facet_distance,
                                   params::cell_radius_edge_ratio = p.cell_radius_edge_ratio,
                                   params::cell_size = cell_size);
}

template <class Concurrency_tag>
Volume_mesh mesh3_surface_impl(const Labelled_surface<>& surface, const Mesh3_parameters& p, Mesh3_statistics& s,
                               Logger& logger) {
  using Domain = CGAL::Polyhedral_mesh_domain_with_features_3<Kernel, Surface_mesh>;
  using Tr = typename CGAL::Mesh_triangulation_3<Domain, CGAL::Default, Concurrency_tag>::type;
  using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr, typename Domain::Corner_index, typename Domain::Curve_index>;
  namespace params = CGAL::parameters;
  const Stopwatch clock;
  CGAL::Random rng(p.seed);
  CGAL::get_default_random() = CGAL::Random(p.seed);
  Domain domain(surface.mesh, &rng);
  const auto polylines = feature_polylines(surface.mesh, p.protect_label_boundaries, p.feature_angle);
  s.protected_polylines = polylines.size();
  if (!polylines.empty())
    domain.add_features(polylines.begin(), polylines.end());
  const auto criteria = make_criteria<Tr>(p, true);
  logger.info("mesh3 (surface, " + std::string(std::is_same<Concurrency_tag, CGAL::Parallel_tag>::value ? "parallel" : "serial") +
              "): " + std::to_string(polylines.size()) + " protected polylines, size " + mesh3_number(p.size) + " mm");
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_perturb(), params::no_exude(), params::manifold());
  s.refine_seconds = clock.seconds();
  optimise(c3t3, domain, p);
  s.optimise_seconds = clock.seconds() - s.refine_seconds;
  Volume_mesh mesh = to_volume_mesh(c3t3, [](const Point_3& x) { return x; }, s);
  mesh.regions.clear(); // one subdomain
  mesh.label_names = surface.names;
  label_from_nearest_face(mesh, surface);
  return mesh;
}

template <class Concurrency_tag>
Volume_mesh mesh3_image_impl(const image::Label_image& labels, const Mesh3_parameters& p,
                             const Labelled_surface<>* label_source, Mesh3_statistics& s, Logger& logger) {
  using Domain = CGAL::Labeled_mesh_domain_3<Kernel>;
  using Tr = typename CGAL::Mesh_triangulation_3<Domain, CGAL::Default, Concurrency_tag>::type;
  using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
  namespace params = CGAL::parameters;
  const Stopwatch clock;
  const auto& g = labels.geometry();
  // The image is meshed in its index frame scaled by the spacing (origin 0: Image_3 keeps its
  // translation in floats), then mapped to the world in double: x = origin + D x_local.
  _image* raw = ::_createImage(g.nx(), g.ny(), g.nz(), 1, g.spacing[0], g.spacing[1], g.spacing[2], 1, WK_FIXED,
                               SGN_UNSIGNED);
  if (!raw)
    throw Resource_error("mesh3_from_image: could not allocate the CGAL image");
  std::memcpy(raw->data, labels.data(), labels.size());
  CGAL::Image_3 image(raw);
  CGAL::Random rng(p.seed);
  CGAL::get_default_random() = CGAL::Random(p.seed);
  Domain domain = Domain::create_labeled_image_mesh_domain(image, params::relative_error_bound = p.relative_error_bound,
                                                           params::p_rng = &rng);
  const auto criteria = make_criteria<Tr>(p, false);
  logger.info("mesh3 (image, " + std::string(std::is_same<Concurrency_tag, CGAL::Parallel_tag>::value ? "parallel" : "serial") +
              "): " + std::to_string(g.nx()) + "x" + std::to_string(g.ny()) + "x" + std::to_string(g.nz()) +
              " voxels, size " + mesh3_number(p.size) + " mm");
  C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_perturb(), params::no_exude(), params::manifold());
  s.refine_seconds = clock.seconds();
  optimise(c3t3, domain, p);
  s.optimise_seconds = clock.seconds() - s.refine_seconds;
  const auto& d = g.direction;
  auto to_world = [&](const Point_3& x) {
    return Point_3(g.origin[0] + d[0] * x.x() + d[1] * x.y() + d[2] * x.z(),
                   g.origin[1] + d[3] * x.x() + d[4] * x.y() + d[5] * x.z(),
                   g.origin[2] + d[6] * x.x() + d[7] * x.y() + d[8] * x.z());
  };
  // A reflecting direction matrix flips every tetrahedron: to_volume_mesh re-orients each one.
  Volume_mesh mesh = to_volume_mesh(c3t3, to_world, s);
  if (label_source) {
    mesh.label_names = label_source->names;
    label_from_nearest_face(mesh, *label_source);
  } else {
    mesh.label_names = {{wall_label, "wall"}};
  }
  return mesh;
}

} // namespace cgal_vasc::volume::internal
