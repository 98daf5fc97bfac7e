// Planar caps of boundary loops: best-fit plane, 2D constrained Delaunay with interior refinement
// (never splitting the rim), lifted back onto the plane.
#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/internal/border_cycles.h>

#include <cgal_vasc/core/exceptions.h>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_no_edge_refinement_2.h>
#include <CGAL/Polygon_mesh_processing/bbox.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <cmath>
#include <sstream>

namespace cgal_vasc::cut {

using V = Surface_mesh::Vertex_index;
using F = Surface_mesh::Face_index;
using H = Surface_mesh::Halfedge_index;

namespace {

struct Rim_index {
  int i = -1; // index in the rim, -1 for a Steiner point
};
using Vb0 = CGAL::Delaunay_mesh_vertex_base_2<Kernel>;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<Rim_index, Kernel, Vb0>;
using Fb = CGAL::Delaunay_mesh_face_base_2<Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::No_constraint_intersection_tag>;
using Criteria = CGAL::Delaunay_mesh_size_criteria_2<CDT>;
using Mesher = CGAL::Delaunay_mesher_no_edge_refinement_2<CDT, Criteria>;
using Point_2 = Kernel::Point_2;

double min_angle_deg(const Point_3& a, const Point_3& b, const Point_3& c) {
  auto ang = [](const Point_3& p, const Point_3& q, const Point_3& r) {
    const Vector_3 u = q - p, v = r - p;
    const double d = std::sqrt(u.squared_length() * v.squared_length());
    if (d == 0)
      return 0.0;
    return std::acos(std::clamp(u * v / d, -1.0, 1.0)) * 180.0 / M_PI;
  };
  return std::min({ang(a, b, c), ang(b, c, a), ang(c, a, b)});
}

} // namespace

Cap_statistics cap_holes(Labelled_surface<Surface_mesh>& surface, const Cap_params& params, bool allow_refusals,
                         Logger& logger) {
  Surface_mesh& m = surface.mesh;
  if (!(params.shape_bound > 0) || !(params.size_factor > 0) || !(params.planarity_tolerance_rel >= 0))
    throw Invalid_input("cap: shape_bound and size_factor must be positive, planarity_tolerance_rel non-negative");
  for (F f : m.faces())
    if (m.degree(f) != 3)
      throw Invalid_input("cap: face " + std::to_string(std::size_t(f)) + " is not a triangle");
  auto labels = face_labels(m);
  int next_label = wall_label + 1;
  for (F f : m.faces())
    next_label = std::max(next_label, labels[f] + 1);
  const auto bb = CGAL::Polygon_mesh_processing::bbox(m);
  const double diag = std::sqrt(CGAL::square(bb.xmax() - bb.xmin()) + CGAL::square(bb.ymax() - bb.ymin()) +
                                CGAL::square(bb.zmax() - bb.zmin()));

  // Collect every boundary cycle first (capping changes the border halfedges).
  const std::vector<std::vector<V>> cycles = internal::border_cycles(m);

  Cap_statistics stats;
  for (const auto& rim : cycles) {
    Cap_result r;
    r.rim_vertices = rim.size();
    const std::size_t n = rim.size();
    // Best-fit plane: centroid of the rim vertices, Newell normal (the vector area of the loop,
    // oriented like the border cycle, hence like the faces that will fill it).
    double cx = 0, cy = 0, cz = 0;
    for (V v : rim) {
      cx += m.point(v).x();
      cy += m.point(v).y();
      cz += m.point(v).z();
    }
    const Point_3 c(cx / n, cy / n, cz / n);
    Vector_3 N(0, 0, 0);
    for (std::size_t i = 0; i < n; ++i)
      N = N + CGAL::cross_product(m.point(rim[i]) - c, m.point(rim[(i + 1) % n]) - c);
    const double area2 = std::sqrt(N.squared_length());
    if (n < 3 || !(area2 > 0)) {
      r.outcome = Cap_outcome::degenerate;
      ++stats.refused_degenerate;
      stats.loops.push_back(r);
      continue;
    }
    const Vector_3 nrm = N / area2;
    r.centroid = c;
    r.normal = nrm;
    const double eq_diameter = 2.0 * std::sqrt(0.5 * area2 / M_PI);
    for (V v : rim)
      r.rim_distance_max = std::max(r.rim_distance_max, std::abs((m.point(v) - c) * nrm));
    if (r.rim_distance_max > params.max_nonplanarity_rel * eq_diameter) {
      r.outcome = Cap_outcome::not_planar;
      ++stats.refused_not_planar;
      stats.loops.push_back(r);
      continue;
    }
    if (r.rim_distance_max <= params.planarity_tolerance_rel * diag) {
      for (V v : rim)
        m.point(v) = m.point(v) - ((m.point(v) - c) * nrm) * nrm;
      r.rim_snapped = true;
    }
    // Frame (e1, e2, n) right-handed: the rim is counter-clockwise in (e1, e2).
    Vector_3 e1 = std::abs(nrm.x()) < 0.9 ? CGAL::cross_product(nrm, Vector_3(1, 0, 0))
                                          : CGAL::cross_product(nrm, Vector_3(0, 1, 0));
    e1 = e1 / std::sqrt(e1.squared_length());
    const Vector_3 e2 = CGAL::cross_product(nrm, e1);
    CDT cdt;
    std::vector<CDT::Vertex_handle> handles(n);
    double rim_length = 0;
    bool folds = false;
    try {
      for (std::size_t i = 0; i < n; ++i) {
        const Vector_3 d = m.point(rim[i]) - c;
        handles[i] = cdt.insert(Point_2(d * e1, d * e2));
        if (handles[i]->info().i >= 0 && handles[i]->info().i != int(i))
          folds = true; // two rim vertices project onto the same point
        handles[i]->info().i = int(i);
        rim_length += std::sqrt(CGAL::squared_distance(m.point(rim[i]), m.point(rim[(i + 1) % n])));
      }
      if (!folds && cdt.number_of_vertices() == n)
        for (std::size_t i = 0; i < n; ++i)
          cdt.insert_constraint(handles[i], handles[(i + 1) % n]);
      else
        folds = true;
    } catch (const std::exception&) { // CGAL: intersecting constraints
      folds = true;
    }
    if (!folds && cdt.number_of_vertices() != n)
      folds = true;
    Mesher mesher(cdt, Criteria(params.shape_bound, params.size_factor * rim_length / double(n)));
    if (!folds) {
      // CGAL 5.5's mesher leaves its seeds_mark member uninitialised until seeds are set, and init()
      // reads it (undefined behaviour, UBSan: invalid bool load): clear_seeds() sets it.
      mesher.clear_seeds();
      mesher.init(); // marks the faces inside the rim as in domain
      // A simple polygon: every rim edge has exactly one in-domain face and the in-domain area is
      // the polygon's (a projection that folds over itself fails one of these).
      double dom_area = 0;
      for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
        if (f->is_in_domain())
          dom_area += cdt.triangle(f).area();
      double poly_area = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const Point_2& p = handles[i]->point();
        const Point_2& q = handles[(i + 1) % n]->point();
        poly_area += 0.5 * (p.x() * q.y() - q.x() * p.y());
      }
      if (!(poly_area > 0) || std::abs(dom_area - poly_area) > 1e-9 * poly_area)
        folds = true;
    }
    if (folds) {
      r.outcome = Cap_outcome::projection_folds;
      ++stats.refused_projection_folds;
      stats.loops.push_back(r);
      continue;
    }
    mesher.refine_mesh();

    const int label = next_label++;
    std::map<CDT::Vertex_handle, V> to_mesh;
    for (std::size_t i = 0; i < n; ++i)
      to_mesh[handles[i]] = rim[i];
    auto mesh_vertex = [&](CDT::Vertex_handle vh) {
      auto it = to_mesh.find(vh);
      if (it != to_mesh.end())
        return it->second;
      const Point_2& p = vh->point();
      const V v = m.add_vertex(c + p.x() * e1 + p.y() * e2);
      ++r.interior_vertices;
      to_mesh[vh] = v;
      return v;
    };
    r.min_angle_deg = 180;
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
      if (!f->is_in_domain())
        continue;
      const V a = mesh_vertex(f->vertex(0)), b = mesh_vertex(f->vertex(1)), d = mesh_vertex(f->vertex(2));
      const F nf = m.add_face(a, b, d);
      if (nf == Surface_mesh::null_face())
        throw Algorithm_failure("cap: could not add a cap face to loop of " + std::to_string(n) +
                                " vertices (the rim touches another boundary or itself)");
      labels[nf] = label;
      ++r.faces;
      r.area += std::sqrt(CGAL::cross_product(m.point(b) - m.point(a), m.point(d) - m.point(a)).squared_length()) / 2;
      r.min_angle_deg = std::min(r.min_angle_deg, min_angle_deg(m.point(a), m.point(b), m.point(d)));
    }
    r.label = label;
    ++stats.capped;
    stats.loops.push_back(r);
    std::ostringstream msg;
    msg << "cap: label " << label << ", " << n << " rim vertices, " << r.faces << " faces, area " << r.area
        << " mm^2, rim off-plane " << r.rim_distance_max << " mm" << (r.rim_snapped ? " (snapped)" : "");
    logger.verbose(msg.str());
  }
  const std::size_t refused = stats.refused_degenerate + stats.refused_not_planar + stats.refused_projection_folds;
  if (refused > 0 && !allow_refusals)
    throw Algorithm_failure("cap: " + std::to_string(refused) + " of " + std::to_string(cycles.size()) +
                            " boundary loops not capped (" + std::to_string(stats.refused_not_planar) +
                            " not planar, " + std::to_string(stats.refused_projection_folds) +
                            " fold when projected, " + std::to_string(stats.refused_degenerate) + " degenerate)");
  return stats;
}

} // namespace cgal_vasc::cut
