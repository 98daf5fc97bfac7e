// Validation of a tetrahedral Volume_mesh (see include/cgal_vasc/volume/check_volume_mesh.h).
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/internal/volume_utils.h>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace cgal_vasc::volume {

const char* to_string(Conformity c) {
  switch (c) {
  case Conformity::not_checked: return "not_checked";
  case Conformity::identical: return "identical";
  case Conformity::split: return "split";
  case Conformity::approximating: return "approximating";
  }
  return "?";
}

const char* to_string(Conformity_requirement c) {
  switch (c) {
  case Conformity_requirement::conforming: return "conforming";
  case Conformity_requirement::identical: return "identical";
  case Conformity_requirement::approximate: return "approximate";
  case Conformity_requirement::report_only: return "report_only";
  }
  return "?";
}

bool Volume_check_report::passed() const {
  return std::all_of(checks.begin(), checks.end(), [](const Check_item& c) { return c.passed; });
}

const Check_item* Volume_check_report::find(const std::string& name) const {
  for (const auto& c : checks)
    if (c.name == name)
      return &c;
  return nullptr;
}

bool Volume_check_report::passed(const std::string& name) const {
  const auto* c = find(name);
  return c && c->passed;
}

namespace {

using internal::Neumaier_sum;
using internal::sort3;
using internal::Union_find;
using Face_key = std::array<std::uint32_t, 3>;

struct Face_record {
  Face_key key;
  std::uint32_t owner;
  std::uint8_t parity;
  std::uint8_t listed; // 0: face of a tetrahedron, 1: entry of boundary_faces
};

struct Edge_record {
  std::uint32_t a, b;
  std::uint8_t forward;
};

std::string fmt(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

void add_check(Volume_check_report& r, const std::string& name, std::size_t failures, std::string detail) {
  r.checks.push_back(Check_item{name, failures == 0, failures, std::move(detail)});
}

struct Point_hash {
  std::size_t operator()(const std::array<double, 3>& p) const {
    std::size_t h = 0;
    for (double x : p) {
      if (x == 0.0)
        x = 0.0; // -0 and +0 hash alike
      std::uint64_t bits;
      std::memcpy(&bits, &x, sizeof bits);
      h ^= std::hash<std::uint64_t>()(bits) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    }
    return h;
  }
};

using AABB_input_primitive = CGAL::AABB_face_graph_triangle_primitive<Surface_mesh>;
using AABB_input_tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, AABB_input_primitive>>;
using Triangle_3 = Kernel::Triangle_3;
using AABB_soup_primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle_3>::const_iterator>;
using AABB_soup_tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, AABB_soup_primitive>>;

void check_conformity(const Volume_mesh& mesh, const std::vector<char>& valid_face, const Surface_mesh& input,
                      const Check_volume_parameters& prm, Volume_check_report& r) {
  using Vec = std::array<double, 3>;
  r.conformity_required = prm.conformity;
  r.input_faces = input.number_of_faces();
  for (auto f : input.faces())
    if (input.degree(f) != 3)
      throw Invalid_input("check_volume_mesh: the input surface is not a triangle mesh (face " +
                          std::to_string(std::size_t(f)) + " has " + std::to_string(input.degree(f)) +
                          " sides)");
  if (input.number_of_faces() == 0)
    throw Invalid_input("check_volume_mesh: the input surface has no faces");
  const auto input_labels = input.property_map<Surface_mesh::Face_index, int>(face_label_property);
  const bool has_input_labels = input_labels.second;

  // Input bounding-box diagonal: the length scale of the tolerances.
  CGAL::Bbox_3 box;
  for (auto v : input.vertices())
    box += input.point(v).bbox();
  const double diagonal = std::sqrt(CGAL::square(box.xmax() - box.xmin()) + CGAL::square(box.ymax() - box.ymin()) +
                                    CGAL::square(box.zmax() - box.zmin()));
  const double tol = prm.conformity_tolerance_rel * diagonal;

  // 1. Identical triangles: points equal bit for bit, same vertex triple, same orientation.
  std::unordered_map<Vec, std::uint32_t, Point_hash> input_index;
  input_index.reserve(input.number_of_vertices() * 2);
  for (auto v : input.vertices()) {
    const auto& p = input.point(v);
    input_index.emplace(Vec{p.x(), p.y(), p.z()}, std::uint32_t(v));
  }
  std::map<Face_key, std::pair<int, std::size_t>> input_faces;
  for (auto f : input.faces()) {
    Face_key k{};
    int i = 0;
    for (auto v : CGAL::vertices_around_face(input.halfedge(f), input))
      k[i++] = std::uint32_t(v);
    const int parity = sort3(k);
    input_faces.emplace(k, std::make_pair(parity, std::size_t(f)));
  }
  std::size_t valid_faces = 0;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (!valid_face[f])
      continue;
    ++valid_faces;
    Face_key k{};
    bool all = true;
    for (int i = 0; i < 3 && all; ++i) {
      auto it = input_index.find(mesh.points[mesh.boundary_faces[f][i]]);
      if (it == input_index.end())
        all = false;
      else
        k[i] = it->second;
    }
    if (!all)
      continue;
    const int parity = sort3(k);
    auto it = input_faces.find(k);
    if (it != input_faces.end() && it->second.first == parity)
      ++r.identical_faces;
  }

  // 2. Split: every boundary face inside the input triangle nearest to its centroid, or (when the
  // mesher merged coplanar input triangles into one facet, as TetGen does without -M) inside the
  // union of coplanar input triangles: points just inside each corner lie on input triangles in
  // whose planes the whole face lies. Coverage: the areas agree.
  AABB_input_tree tree(faces(input).first, faces(input).second, input);
  tree.accelerate_distance_queries();
  std::vector<long double> covered(input.number_of_faces(), 0.0L);
  auto to_point = [&](std::uint32_t i) { return Point_3(mesh.points[i][0], mesh.points[i][1], mesh.points[i][2]); };
  auto unit_normal = [&](Surface_mesh::Face_index face, Point_3& a, Point_3& b, Point_3& c) {
    const auto h = input.halfedge(face);
    a = input.point(input.source(h));
    b = input.point(input.target(h));
    c = input.point(input.target(input.next(h)));
    Vector_3 n = CGAL::cross_product(b - a, c - a);
    const double len = std::sqrt(n.squared_length());
    return len > 0.0 ? n / len : Vector_3(0, 0, 0);
  };
  Neumaier_sum boundary_area, input_area;
  bool per_triangle = true;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (!valid_face[f])
      continue;
    const auto& bf = mesh.boundary_faces[f];
    const Point_3 p[3] = {to_point(bf[0]), to_point(bf[1]), to_point(bf[2])};
    const Point_3 centroid = CGAL::centroid(p[0], p[1], p[2]);
    const Vector_3 face_normal = CGAL::cross_product(p[1] - p[0], p[2] - p[0]);
    const long double area = 0.5L * std::sqrt((long double)face_normal.squared_length());
    const auto face = tree.closest_point_and_primitive(centroid).second;
    if (has_input_labels && !mesh.boundary_labels.empty() && r.label_array_size_ok &&
        input_labels.first[face] != mesh.boundary_labels[f])
      ++r.label_mismatches;
    Point_3 a, b, c;
    const Vector_3 n = unit_normal(face, a, b, c);
    auto in_plane = [&](const Vector_3& normal, const Point_3& origin) {
      bool ok = normal != CGAL::NULL_VECTOR;
      for (const auto& q : p) {
        const double off = std::abs((q - origin) * normal);
        r.max_plane_distance_rel = std::max(r.max_plane_distance_rel, diagonal > 0 ? off / diagonal : off);
        ok = ok && off <= tol;
      }
      return ok;
    };
    bool inside_one = in_plane(n, a);
    const Point_3* corners[3] = {&a, &b, &c};
    for (const auto& q : p)
      for (int e = 0; e < 3 && inside_one; ++e) {
        const Point_3& u = *corners[e];
        const Point_3& w = *corners[(e + 1) % 3];
        const double side = CGAL::cross_product(w - u, q - u) * n / std::sqrt((w - u).squared_length());
        if (side < -tol) // > 0 inside
          inside_one = false;
      }
    bool on_surface = inside_one;
    if (!inside_one && n != CGAL::NULL_VECTOR) {
      on_surface = true;
      for (const auto& q : p) {
        const Point_3 sample = q + 1e-3 * (centroid - q);
        const auto hit = tree.closest_point_and_primitive(sample);
        Point_3 a2, b2, c2;
        const Vector_3 n2 = unit_normal(hit.second, a2, b2, c2);
        if (std::sqrt(CGAL::squared_distance(sample, hit.first)) > tol || !in_plane(n2, a2))
          on_surface = false;
      }
      if (on_surface)
        ++r.faces_across_input_edges;
    }
    if (!on_surface) {
      ++r.faces_outside_input;
      continue;
    }
    if (face_normal * n < 0.0) {
      ++r.reversed_faces;
      continue;
    }
    boundary_area.add(area);
    if (inside_one)
      covered[std::size_t(face)] += area;
    else
      per_triangle = false;
  }
  for (auto f : input.faces()) {
    const auto h = input.halfedge(f);
    const double area = std::sqrt(CGAL::squared_area(input.point(input.source(h)), input.point(input.target(h)),
                                                     input.point(input.target(input.next(h)))));
    input_area.add(area);
    if (per_triangle && std::abs(double(covered[std::size_t(f)]) - area) > prm.coverage_tolerance_rel * area)
      ++r.uncovered_input_faces;
  }
  r.coverage_difference_rel = input_area.value() > 0
                                  ? double(std::abs(boundary_area.value() - input_area.value()) / input_area.value())
                                  : 1.0;
  if (!(r.coverage_difference_rel <= prm.coverage_tolerance_rel) && r.uncovered_input_faces == 0)
    r.uncovered_input_faces = 1;

  // 3. Vertex-sampled two-sided distance (always measured).
  double d2 = 0.0;
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f)
    if (valid_face[f])
      for (auto i : mesh.boundary_faces[f])
        d2 = std::max(d2, tree.squared_distance(to_point(i)));
  r.max_distance_to_input = std::sqrt(d2);
  std::vector<Triangle_3> soup;
  soup.reserve(valid_faces);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f)
    if (valid_face[f])
      soup.emplace_back(to_point(mesh.boundary_faces[f][0]), to_point(mesh.boundary_faces[f][1]),
                        to_point(mesh.boundary_faces[f][2]));
  if (!soup.empty()) {
    AABB_soup_tree soup_tree(soup.cbegin(), soup.cend());
    soup_tree.accelerate_distance_queries();
    d2 = 0.0;
    for (auto v : input.vertices())
      d2 = std::max(d2, soup_tree.squared_distance(input.point(v)));
    r.max_distance_to_boundary = std::sqrt(d2);
  } else {
    r.max_distance_to_boundary = std::numeric_limits<double>::infinity();
  }

  if (r.identical_faces == valid_faces && valid_faces == input.number_of_faces())
    r.conformity = Conformity::identical;
  else if (valid_faces > 0 && r.faces_outside_input == 0 && r.reversed_faces == 0 && r.uncovered_input_faces == 0)
    r.conformity = Conformity::split;
  else
    r.conformity = Conformity::approximating;

  std::size_t failures = 0;
  const double distance = std::max(r.max_distance_to_input, r.max_distance_to_boundary);
  switch (prm.conformity) {
  case Conformity_requirement::conforming:
    if (r.conformity == Conformity::approximating)
      failures = std::max<std::size_t>(1, r.faces_outside_input + r.reversed_faces + r.uncovered_input_faces);
    break;
  case Conformity_requirement::identical:
    if (r.conformity != Conformity::identical)
      failures = std::max<std::size_t>(1, valid_faces - std::min(valid_faces, r.identical_faces));
    break;
  case Conformity_requirement::approximate:
    if (!(distance <= prm.approximation_tolerance))
      failures = 1;
    break;
  case Conformity_requirement::report_only:
    break;
  }
  if (prm.require_input_labels && prm.conformity != Conformity_requirement::report_only)
    failures += r.label_mismatches;
  std::ostringstream d;
  d << to_string(r.conformity) << " (required: " << to_string(prm.conformity) << "): " << r.identical_faces
    << " of " << valid_faces << " boundary faces are input triangles (" << r.input_faces << " input triangles), "
    << r.faces_outside_input << " off the input surface, " << r.faces_across_input_edges
    << " across edges of coplanar input triangles, " << r.reversed_faces << " reversed, "
    << r.uncovered_input_faces << " input triangles not covered (area difference "
    << fmt(r.coverage_difference_rel) << "), max off-plane " << fmt(r.max_plane_distance_rel)
    << " of the diagonal, distance boundary->input " << fmt(r.max_distance_to_input) << " mm, input->boundary "
    << fmt(r.max_distance_to_boundary) << " mm";
  if (prm.conformity == Conformity_requirement::approximate)
    d << " (tolerance " << fmt(prm.approximation_tolerance) << " mm)";
  d << ", " << r.label_mismatches << " label mismatches" << (has_input_labels ? "" : " (input unlabelled)");
  add_check(r, "conformity", failures, d.str());
}

Volume_check_report check_impl(const Volume_mesh& mesh, const Surface_mesh* input, const Check_volume_parameters& prm) {
  Volume_check_report r;
  const std::size_t np = mesh.points.size();
  r.points = np;
  r.tetrahedra = mesh.tetrahedra.size();
  r.boundary_faces = mesh.boundary_faces.size();

  // --- indices -------------------------------------------------------------------------------
  std::vector<char> finite(np, 1);
  for (std::size_t i = 0; i < np; ++i)
    for (double x : mesh.points[i])
      if (!std::isfinite(x))
        finite[i] = 0;
  r.non_finite_points = std::size_t(std::count(finite.begin(), finite.end(), 0));
  std::vector<char> valid_tet(mesh.tetrahedra.size(), 1);
  for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t) {
    const auto& v = mesh.tetrahedra[t];
    bool ok = true;
    for (int i = 0; i < 4; ++i) {
      if (v[i] >= np || !finite[v[i]])
        ok = false;
      for (int j = 0; j < i; ++j)
        if (v[i] == v[j])
          ok = false;
    }
    if (!ok) {
      valid_tet[t] = 0;
      ++r.bad_tetrahedra;
    }
  }
  std::vector<char> valid_face(mesh.boundary_faces.size(), 1);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    const auto& v = mesh.boundary_faces[f];
    if (v[0] >= np || v[1] >= np || v[2] >= np || v[0] == v[1] || v[1] == v[2] || v[0] == v[2] ||
        !finite[v[0]] || !finite[v[1]] || !finite[v[2]]) {
      valid_face[f] = 0;
      ++r.bad_boundary_faces;
    }
  }
  r.label_array_size_ok = mesh.boundary_labels.size() == mesh.boundary_faces.size();
  r.region_array_size_ok = mesh.regions.empty() || mesh.regions.size() == mesh.tetrahedra.size();
  {
    std::ostringstream d;
    d << r.bad_tetrahedra << " tetrahedra and " << r.bad_boundary_faces
      << " boundary faces with out-of-range, repeated or non-finite vertices; " << r.non_finite_points
      << " non-finite points; " << mesh.boundary_labels.size() << " labels for " << mesh.boundary_faces.size()
      << " boundary faces; " << mesh.regions.size() << " regions for " << mesh.tetrahedra.size() << " tetrahedra";
    if (mesh.tetrahedra.empty())
      d << "; no tetrahedra";
    add_check(r, "indices",
              r.bad_tetrahedra + r.bad_boundary_faces + r.non_finite_points + (r.label_array_size_ok ? 0 : 1) +
                  (r.region_array_size_ok ? 0 : 1) + (mesh.tetrahedra.empty() ? 1 : 0),
              d.str());
  }

  auto P = [&](std::uint32_t i) { return Point_3(mesh.points[i][0], mesh.points[i][1], mesh.points[i][2]); };

  // --- orientation (exact) -----------------------------------------------------------------------
  for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t) {
    if (!valid_tet[t])
      continue;
    const auto& v = mesh.tetrahedra[t];
    const auto o = CGAL::orientation(P(v[0]), P(v[1]), P(v[2]), P(v[3]));
    if (o == CGAL::NEGATIVE)
      ++r.inverted_tetrahedra;
    else if (o == CGAL::COPLANAR)
      ++r.zero_volume_tetrahedra;
  }
  add_check(r, "orientation", r.inverted_tetrahedra + r.zero_volume_tetrahedra,
            std::to_string(r.inverted_tetrahedra) + " inverted and " + std::to_string(r.zero_volume_tetrahedra) +
                " zero-volume tetrahedra (CGAL::orientation, exact predicates)");

  // --- faces: one sorted array of tetrahedron faces and listed boundary faces --------------------
  std::vector<Face_record> records;
  records.reserve(4 * mesh.tetrahedra.size() + mesh.boundary_faces.size());
  for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t) {
    if (!valid_tet[t])
      continue;
    for (auto f : outward_faces(mesh.tetrahedra[t])) {
      const int parity = sort3(f);
      records.push_back(Face_record{f, std::uint32_t(t), std::uint8_t(parity), 0});
    }
  }
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    if (!valid_face[f])
      continue;
    auto k = mesh.boundary_faces[f];
    const int parity = sort3(k);
    records.push_back(Face_record{k, std::uint32_t(f), std::uint8_t(parity), 1});
  }
  std::sort(records.begin(), records.end(), [](const Face_record& a, const Face_record& b) {
    return a.key != b.key ? a.key < b.key : a.listed < b.listed;
  });
  Union_find tet_components(mesh.tetrahedra.size());
  for (std::size_t i = 0; i < records.size();) {
    std::size_t j = i;
    while (j < records.size() && records[j].key == records[i].key)
      ++j;
    std::size_t nt = 0, nl = 0;
    for (std::size_t k = i; k < j; ++k)
      (records[k].listed ? nl : nt)++;
    if (nt > 2) {
      ++r.faces_on_more_than_two_tetrahedra;
      r.listed_faces_not_on_boundary += nl;
    } else if (nt == 2) {
      ++r.interior_faces;
      if (records[i].parity == records[i + 1].parity)
        ++r.interior_faces_same_orientation;
      tet_components.unite(records[i].owner, records[i + 1].owner);
      r.listed_faces_not_on_boundary += nl;
    } else if (nt == 1) {
      if (nl == 0)
        ++r.unlisted_boundary_faces;
      else {
        r.duplicate_listed_faces += nl - 1;
        for (std::size_t k = i + 1; k < j; ++k)
          if (records[k].parity != records[i].parity)
            ++r.inward_listed_faces;
      }
    } else {
      ++r.listed_faces_not_on_boundary;
      r.duplicate_listed_faces += nl - 1;
    }
    i = j;
  }
  records.clear();
  records.shrink_to_fit();
  add_check(r, "interior_faces", r.faces_on_more_than_two_tetrahedra + r.interior_faces_same_orientation,
            std::to_string(r.interior_faces) + " interior faces; " +
                std::to_string(r.faces_on_more_than_two_tetrahedra) + " faces of more than two tetrahedra; " +
                std::to_string(r.interior_faces_same_orientation) +
                " shared by two tetrahedra with the same orientation (overlapping or inverted)");
  add_check(r, "boundary_faces", r.unlisted_boundary_faces + r.listed_faces_not_on_boundary + r.duplicate_listed_faces,
            std::to_string(r.unlisted_boundary_faces) + " faces of one tetrahedron missing from boundary_faces; " +
                std::to_string(r.listed_faces_not_on_boundary) +
                " listed boundary faces not on exactly one tetrahedron; " + std::to_string(r.duplicate_listed_faces) +
                " listed twice or more");

  // --- labels -------------------------------------------------------------------------------------
  if (r.label_array_size_ok) {
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      const int label = mesh.boundary_labels[f];
      ++r.faces_per_label[label];
      if (label == 0)
        ++r.unlabelled_faces;
      else if (!mesh.label_names.empty() && !mesh.label_names.count(label))
        ++r.unnamed_label_faces;
    }
  }
  {
    std::size_t failures = r.label_array_size_ok ? 0 : std::max<std::size_t>(1, mesh.boundary_faces.size());
    if (prm.require_nonzero_labels)
      failures += r.unlabelled_faces;
    if (prm.require_named_labels)
      failures += r.unnamed_label_faces;
    std::ostringstream d;
    if (!r.label_array_size_ok)
      d << "labels array has " << mesh.boundary_labels.size() << " entries for " << mesh.boundary_faces.size()
        << " faces; ";
    d << r.unlabelled_faces << " faces labelled 0, " << r.unnamed_label_faces << " with a label missing from "
      << "label_names; faces per label:";
    for (const auto& [label, n] : r.faces_per_label)
      d << " " << label << ":" << n;
    add_check(r, "labels", failures, d.str());
  }

  // --- boundary surface: closed, manifold, consistently oriented ----------------------------------
  {
    std::vector<Edge_record> edges;
    edges.reserve(3 * mesh.boundary_faces.size());
    std::vector<std::uint32_t> vertex_face_count(np + 1, 0);
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      if (!valid_face[f])
        continue;
      const auto& v = mesh.boundary_faces[f];
      for (int i = 0; i < 3; ++i) {
        const std::uint32_t a = v[i], b = v[(i + 1) % 3];
        edges.push_back(a < b ? Edge_record{a, b, 1} : Edge_record{b, a, 0});
        ++vertex_face_count[a + 1];
      }
    }
    std::sort(edges.begin(), edges.end(), [](const Edge_record& x, const Edge_record& y) {
      return x.a != y.a ? x.a < y.a : x.b < y.b;
    });
    std::size_t unique_edges = 0;
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i;
      while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b)
        ++j;
      ++unique_edges;
      const std::size_t n = j - i;
      if (n == 1)
        ++r.open_boundary_edges;
      else if (n > 2)
        ++r.non_manifold_boundary_edges;
      else if (edges[i].forward == edges[i + 1].forward)
        ++r.inconsistent_boundary_edges;
      i = j;
    }
    // Vertex fans: the link of a boundary vertex (the opposite edges of its faces) must be connected.
    std::partial_sum(vertex_face_count.begin(), vertex_face_count.end(), vertex_face_count.begin());
    std::vector<std::uint32_t> incident(vertex_face_count.back());
    std::vector<std::uint32_t> fill(vertex_face_count.begin(), vertex_face_count.end() - 1);
    Union_find vertex_components(np);
    std::size_t boundary_vertices = 0, valid_faces = 0;
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      if (!valid_face[f])
        continue;
      ++valid_faces;
      const auto& v = mesh.boundary_faces[f];
      for (int i = 0; i < 3; ++i)
        incident[fill[v[i]]++] = std::uint32_t(f);
      vertex_components.unite(v[0], v[1]);
      vertex_components.unite(v[0], v[2]);
    }
    std::vector<std::uint32_t> link_vertices;
    std::vector<std::uint32_t> link_parent;
    for (std::size_t v = 0; v < np; ++v) {
      const std::uint32_t begin = vertex_face_count[v], end = vertex_face_count[v + 1];
      if (begin == end)
        continue;
      ++boundary_vertices;
      if (vertex_components.find(v) == v)
        ++r.boundary_components;
      link_vertices.clear();
      for (std::uint32_t k = begin; k < end; ++k)
        for (auto w : mesh.boundary_faces[incident[k]])
          if (w != v)
            link_vertices.push_back(w);
      std::sort(link_vertices.begin(), link_vertices.end());
      link_vertices.erase(std::unique(link_vertices.begin(), link_vertices.end()), link_vertices.end());
      Union_find link(link_vertices.size());
      auto local = [&](std::uint32_t w) {
        return std::size_t(std::lower_bound(link_vertices.begin(), link_vertices.end(), w) - link_vertices.begin());
      };
      for (std::uint32_t k = begin; k < end; ++k) {
        const auto& fv = mesh.boundary_faces[incident[k]];
        std::uint32_t others[2];
        int n = 0;
        for (auto w : fv)
          if (w != v)
            others[n++] = w;
        link.unite(local(others[0]), local(others[1]));
      }
      std::size_t components = 0;
      for (std::size_t k = 0; k < link_vertices.size(); ++k)
        if (link.find(k) == k)
          ++components;
      if (components > 1)
        ++r.non_manifold_boundary_vertices;
    }
    r.boundary_euler_characteristic =
        (long long)boundary_vertices - (long long)unique_edges + (long long)valid_faces;
    add_check(r, "boundary_closed_manifold",
              r.open_boundary_edges + r.non_manifold_boundary_edges + r.inconsistent_boundary_edges +
                  r.non_manifold_boundary_vertices,
              std::to_string(r.open_boundary_edges) + " open edges (holes), " +
                  std::to_string(r.non_manifold_boundary_edges) + " non-manifold edges, " +
                  std::to_string(r.inconsistent_boundary_edges) + " edges with inconsistent orientation, " +
                  std::to_string(r.non_manifold_boundary_vertices) + " non-manifold vertices; " +
                  std::to_string(r.boundary_components) + " components, Euler characteristic " +
                  std::to_string(r.boundary_euler_characteristic));
  }

  // --- points -------------------------------------------------------------------------------------
  {
    std::vector<char> used(np, 0);
    for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t)
      if (valid_tet[t])
        for (auto i : mesh.tetrahedra[t])
          used[i] = 1;
    r.unused_points = std::size_t(std::count(used.begin(), used.end(), 0));
    std::vector<std::uint32_t> order(np);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(),
              [&](std::uint32_t a, std::uint32_t b) { return mesh.points[a] < mesh.points[b]; });
    for (std::size_t i = 1; i < np; ++i)
      if (mesh.points[order[i]] == mesh.points[order[i - 1]])
        ++r.duplicate_points;
    add_check(r, "points", r.unused_points + r.duplicate_points,
              std::to_string(r.unused_points) + " points used by no tetrahedron, " +
                  std::to_string(r.duplicate_points) + " duplicates (equal coordinates)");
  }

  // --- volume ---------------------------------------------------------------------------------------
  {
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (std::size_t i = 0; i < np; ++i)
      if (finite[i])
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], mesh.points[i][a]);
          hi[a] = std::max(hi[a], mesh.points[i][a]);
        }
    std::array<double, 3> o{0, 0, 0};
    if (lo[0] <= hi[0])
      for (int a = 0; a < 3; ++a)
        o[a] = 0.5 * (lo[a] + hi[a]);
    auto rel = [&](std::uint32_t i) {
      return std::array<double, 3>{mesh.points[i][0] - o[0], mesh.points[i][1] - o[1], mesh.points[i][2] - o[2]};
    };
    Neumaier_sum cells, enclosed;
    for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t) {
      if (!valid_tet[t])
        continue;
      const auto& v = mesh.tetrahedra[t];
      cells.add(internal::signed_volume(rel(v[0]), rel(v[1]), rel(v[2]), rel(v[3])));
    }
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      if (!valid_face[f])
        continue;
      const auto& v = mesh.boundary_faces[f];
      enclosed.add(internal::signed_volume({0.0, 0.0, 0.0}, rel(v[0]), rel(v[1]), rel(v[2])));
    }
    r.cells_volume = double(cells.value());
    r.enclosed_volume = double(enclosed.value());
    const long double diff = cells.value() - enclosed.value();
    r.volume_difference_rel = r.enclosed_volume != 0.0 ? double(std::abs(diff) / std::abs(enclosed.value()))
                                                       : (diff == 0 ? 0.0 : HUGE_VAL);
    const bool ok = r.volume_difference_rel <= prm.volume_tolerance_rel && r.cells_volume > 0.0;
    add_check(r, "volume", ok ? 0 : 1,
              "cells " + fmt(r.cells_volume) + " mm^3, enclosed by the boundary " + fmt(r.enclosed_volume) +
                  " mm^3, relative difference " + fmt(r.volume_difference_rel) + " (tolerance " +
                  fmt(prm.volume_tolerance_rel) + ")");
    add_check(r, "boundary_outward", r.inward_listed_faces + (r.enclosed_volume > 0.0 ? 0 : 1),
              std::to_string(r.inward_listed_faces) +
                  " listed boundary faces facing into their tetrahedron; enclosed volume " + fmt(r.enclosed_volume) +
                  " mm^3 (must be > 0)");
  }
  for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t)
    if (valid_tet[t] && tet_components.find(t) == t)
      ++r.tetrahedra_components;

  if (input)
    check_conformity(mesh, valid_face, *input, prm, r);
  return r;
}

} // namespace

Volume_check_report check_volume_mesh(const Volume_mesh& mesh, const Check_volume_parameters& parameters) {
  return check_impl(mesh, nullptr, parameters);
}

Volume_check_report check_volume_mesh(const Volume_mesh& mesh, const Surface_mesh& input,
                                      const Check_volume_parameters& parameters) {
  return check_impl(mesh, &input, parameters);
}

std::string to_text(const Volume_check_report& r) {
  std::ostringstream out;
  out << "volume mesh: " << r.points << " points, " << r.tetrahedra << " tetrahedra, " << r.boundary_faces
      << " boundary faces, " << r.tetrahedra_components << " connected component(s)\n";
  for (const auto& c : r.checks)
    out << "  " << (c.passed ? "pass" : "FAIL") << "  " << c.name << ": " << c.detail << "\n";
  out << (r.passed() ? "valid" : "INVALID") << "\n";
  return out.str();
}

std::string to_json(const Volume_check_report& r, int indent) {
  nlohmann::json j;
  j["passed"] = r.passed();
  nlohmann::json checks = nlohmann::json::object();
  for (const auto& c : r.checks)
    checks[c.name] = {{"passed", c.passed}, {"failures", c.failures}, {"detail", c.detail}};
  j["checks"] = checks;
  j["points"] = r.points;
  j["tetrahedra"] = r.tetrahedra;
  j["boundary_faces"] = r.boundary_faces;
  j["bad_tetrahedra"] = r.bad_tetrahedra;
  j["bad_boundary_faces"] = r.bad_boundary_faces;
  j["non_finite_points"] = r.non_finite_points;
  j["inverted_tetrahedra"] = r.inverted_tetrahedra;
  j["zero_volume_tetrahedra"] = r.zero_volume_tetrahedra;
  j["interior_faces"] = r.interior_faces;
  j["faces_on_more_than_two_tetrahedra"] = r.faces_on_more_than_two_tetrahedra;
  j["interior_faces_same_orientation"] = r.interior_faces_same_orientation;
  j["unlisted_boundary_faces"] = r.unlisted_boundary_faces;
  j["listed_faces_not_on_boundary"] = r.listed_faces_not_on_boundary;
  j["duplicate_listed_faces"] = r.duplicate_listed_faces;
  j["inward_listed_faces"] = r.inward_listed_faces;
  j["unlabelled_faces"] = r.unlabelled_faces;
  j["unnamed_label_faces"] = r.unnamed_label_faces;
  nlohmann::json per_label = nlohmann::json::object();
  for (const auto& [label, n] : r.faces_per_label)
    per_label[std::to_string(label)] = n;
  j["faces_per_label"] = per_label;
  j["open_boundary_edges"] = r.open_boundary_edges;
  j["non_manifold_boundary_edges"] = r.non_manifold_boundary_edges;
  j["inconsistent_boundary_edges"] = r.inconsistent_boundary_edges;
  j["non_manifold_boundary_vertices"] = r.non_manifold_boundary_vertices;
  j["boundary_components"] = r.boundary_components;
  j["boundary_euler_characteristic"] = r.boundary_euler_characteristic;
  j["unused_points"] = r.unused_points;
  j["duplicate_points"] = r.duplicate_points;
  j["cells_volume"] = r.cells_volume;
  j["enclosed_volume"] = r.enclosed_volume;
  j["volume_difference_rel"] = r.volume_difference_rel;
  j["tetrahedra_components"] = r.tetrahedra_components;
  j["conformity"] = to_string(r.conformity);
  if (r.conformity != Conformity::not_checked) {
    j["conformity_required"] = to_string(r.conformity_required);
    j["input_faces"] = r.input_faces;
    j["identical_faces"] = r.identical_faces;
    j["faces_outside_input"] = r.faces_outside_input;
    j["reversed_faces"] = r.reversed_faces;
    j["uncovered_input_faces"] = r.uncovered_input_faces;
    j["faces_across_input_edges"] = r.faces_across_input_edges;
    j["coverage_difference_rel"] = r.coverage_difference_rel;
    j["label_mismatches"] = r.label_mismatches;
    j["max_plane_distance_rel"] = r.max_plane_distance_rel;
    j["max_distance_to_input"] = r.max_distance_to_input;
    j["max_distance_to_boundary"] = r.max_distance_to_boundary;
  }
  return j.dump(indent);
}

} // namespace cgal_vasc::volume
