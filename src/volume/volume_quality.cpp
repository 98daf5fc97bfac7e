// Element quality of a tetrahedral mesh (see include/cgal_vasc/volume/volume_quality.h).
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/boundary.h>
#include <cgal_vasc/volume/internal/volume_utils.h>
#include <cgal_vasc/volume/volume_quality.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace cgal_vasc::volume {

namespace {
using V3 = std::array<double, 3>;
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const V3& a) { return std::sqrt(dot(a, a)); }
constexpr double pi = 3.14159265358979323846;
constexpr int edge_vertices[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
constexpr int edge_faces[6][2] = {{2, 3}, {1, 3}, {1, 2}, {0, 3}, {0, 2}, {0, 1}};
} // namespace

std::array<double, 6> dihedral_angles(const V3& a, const V3& b, const V3& c, const V3& d) {
  const V3 p[4] = {a, b, c, d};
  // Outward normals of the faces opposite each vertex (outward for a positive tet).
  const V3 n[4] = {cross(sub(p[2], p[1]), sub(p[3], p[1])), cross(sub(p[3], p[0]), sub(p[2], p[0])),
                   cross(sub(p[1], p[0]), sub(p[3], p[0])), cross(sub(p[2], p[0]), sub(p[1], p[0]))};
  std::array<double, 6> out{};
  for (int e = 0; e < 6; ++e) {
    const V3& u = n[edge_faces[e][0]];
    const V3& w = n[edge_faces[e][1]];
    const double lu = norm(u), lw = norm(w);
    if (!(lu > 0.0) || !(lw > 0.0)) {
      out[e] = 0.0;
      continue;
    }
    const double c = std::clamp(-dot(u, w) / (lu * lw), -1.0, 1.0);
    out[e] = std::acos(c) * 180.0 / pi;
  }
  return out;
}

Volume_quality_report volume_quality(const Volume_mesh& mesh, const Volume_quality_parameters& prm) {
  if (prm.histogram_bins < 1 || prm.histogram_bins > 3600)
    throw Invalid_input("volume_quality: histogram_bins must be in [1, 3600], got " + std::to_string(prm.histogram_bins));
  Volume_quality_report r;
  const std::size_t np = mesh.points.size();
  r.tetrahedra = mesh.tetrahedra.size();
  r.points = np;
  r.boundary_faces = mesh.boundary_faces.size();
  r.requested_size = prm.requested_size;
  r.sliver_angle = prm.sliver_angle;
  r.dihedral_histogram.assign(std::size_t(prm.histogram_bins), 0);
  for (std::size_t t = 0; t < mesh.tetrahedra.size(); ++t)
    for (auto v : mesh.tetrahedra[t])
      if (v >= np)
        throw Invalid_input("volume_quality: tetrahedron " + std::to_string(t) + " has vertex " + std::to_string(v) +
                            " out of range (" + std::to_string(np) + " points)");
  const bool labelled = mesh.boundary_labels.size() == mesh.boundary_faces.size();
  std::vector<std::array<std::uint32_t, 3>> wall_faces;
  std::vector<char> wall_vertex(np, 0);
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
    for (auto v : mesh.boundary_faces[f])
      if (v >= np)
        throw Invalid_input("volume_quality: boundary face " + std::to_string(f) + " has vertex " +
                            std::to_string(v) + " out of range");
    const int label = labelled ? mesh.boundary_labels[f] : 0;
    ++r.faces_per_label[label];
    if (label == prm.wall_label) {
      auto k = mesh.boundary_faces[f];
      internal::sort3(k);
      wall_faces.push_back(k);
      for (auto v : k)
        wall_vertex[v] = 1;
    }
  }
  std::sort(wall_faces.begin(), wall_faces.end());
  if (!mesh.regions.empty())
    for (int region : mesh.regions)
      ++r.tetrahedra_per_region[region];

  double min_dihedral = HUGE_VAL, max_dihedral = -HUGE_VAL, min_rr = HUGE_VAL, max_rer = 0.0;
  internal::Neumaier_sum sum_min_dihedral, sum_rr, sum_rer, volume;
  std::size_t counted = 0;
  const double bin_width = 180.0 / prm.histogram_bins;
  for (const auto& t : mesh.tetrahedra) {
    const V3& a = mesh.points[t[0]];
    const V3& b = mesh.points[t[1]];
    const V3& c = mesh.points[t[2]];
    const V3& d = mesh.points[t[3]];
    const double vol = double(internal::signed_volume(a, b, c, d));
    if (!(vol > 0.0)) {
      ++r.degenerate_tetrahedra;
      continue;
    }
    ++counted;
    volume.add(vol);
    const auto angles = dihedral_angles(a, b, c, d);
    double tmin = HUGE_VAL;
    for (double x : angles) {
      tmin = std::min(tmin, x);
      max_dihedral = std::max(max_dihedral, x);
      const int bin = std::min(prm.histogram_bins - 1, std::max(0, int(x / bin_width)));
      ++r.dihedral_histogram[std::size_t(bin)];
    }
    min_dihedral = std::min(min_dihedral, tmin);
    sum_min_dihedral.add(tmin);
    // Circumradius: centre relative to a = (|u|^2 (v x w) + |v|^2 (w x u) + |w|^2 (u x v)) / (2 u.(v x w)).
    const V3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
    const V3 vw = cross(v, w), wu = cross(w, u), uv = cross(u, v);
    const double den = 2.0 * dot(u, vw);
    const double uu = dot(u, u), vv = dot(v, v), ww = dot(w, w);
    const V3 centre{(uu * vw[0] + vv * wu[0] + ww * uv[0]) / den, (uu * vw[1] + vv * wu[1] + ww * uv[1]) / den,
                    (uu * vw[2] + vv * wu[2] + ww * uv[2]) / den};
    const double R = norm(centre);
    const double area = 0.5 * (norm(cross(sub(c, b), sub(d, b))) + norm(vw) + norm(wu) + norm(uv));
    const double r_in = 3.0 * vol / area;
    const double rr = 3.0 * r_in / R;
    double lmin = HUGE_VAL;
    for (const auto& e : edge_vertices)
      lmin = std::min(lmin, norm(sub(mesh.points[t[e[0]]], mesh.points[t[e[1]]])));
    const double rer = R / lmin;
    min_rr = std::min(min_rr, rr);
    max_rer = std::max(max_rer, rer);
    sum_rr.add(rr);
    sum_rer.add(rer);
    if (tmin < prm.sliver_angle) {
      ++r.slivers;
      bool wall_face = false;
      if (!wall_faces.empty())
        for (auto f : outward_faces(t)) {
          internal::sort3(f);
          if (std::binary_search(wall_faces.begin(), wall_faces.end(), f))
            wall_face = true;
        }
      if (wall_face)
        ++r.slivers_with_wall_face;
      if (wall_vertex[t[0]] || wall_vertex[t[1]] || wall_vertex[t[2]] || wall_vertex[t[3]])
        ++r.slivers_with_wall_vertex;
    }
  }
  if (counted > 0) {
    r.min_dihedral = min_dihedral;
    r.max_dihedral = max_dihedral;
    r.mean_min_dihedral = double(sum_min_dihedral.value() / counted);
    r.min_radius_ratio = min_rr;
    r.mean_radius_ratio = double(sum_rr.value() / counted);
    r.max_radius_edge_ratio = max_rer;
    r.mean_radius_edge_ratio = double(sum_rer.value() / counted);
  }
  r.total_volume = double(volume.value());

  // Unique edges.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  edges.reserve(6 * mesh.tetrahedra.size());
  for (const auto& t : mesh.tetrahedra)
    for (const auto& e : edge_vertices)
      edges.emplace_back(std::min(t[e[0]], t[e[1]]), std::max(t[e[0]], t[e[1]]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  if (!edges.empty()) {
    double lmin = HUGE_VAL, lmax = 0.0;
    internal::Neumaier_sum sum;
    std::size_t within = 0;
    const double lo = prm.requested_size / std::sqrt(2.0), hi = prm.requested_size * std::sqrt(2.0);
    for (const auto& [i, j] : edges) {
      const double l = norm(sub(mesh.points[i], mesh.points[j]));
      lmin = std::min(lmin, l);
      lmax = std::max(lmax, l);
      sum.add(l);
      if (l >= lo && l <= hi)
        ++within;
    }
    r.min_edge = lmin;
    r.max_edge = lmax;
    r.mean_edge = double(sum.value() / edges.size());
    if (prm.requested_size > 0.0) {
      r.min_size_ratio = lmin / prm.requested_size;
      r.max_size_ratio = lmax / prm.requested_size;
      r.mean_size_ratio = r.mean_edge / prm.requested_size;
      r.fraction_within_sqrt2 = double(within) / double(edges.size());
    }
  }
  return r;
}

std::string to_text(const Volume_quality_report& r) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "quality: " << r.tetrahedra << " tetrahedra, " << r.points << " points, " << r.boundary_faces
      << " boundary faces, volume " << r.total_volume << " mm^3";
  if (r.degenerate_tetrahedra)
    out << ", " << r.degenerate_tetrahedra << " degenerate (left out)";
  out << "\n  dihedral angle: min " << r.min_dihedral << ", max " << r.max_dihedral << ", mean of per-tet min "
      << r.mean_min_dihedral << " degrees\n";
  out << "  radius ratio (3 r_in / R, 1 = regular): min " << r.min_radius_ratio << ", mean " << r.mean_radius_ratio
      << "\n  radius-edge ratio (R / shortest edge, regular 0.612): max " << r.max_radius_edge_ratio << ", mean "
      << r.mean_radius_edge_ratio << "\n  edge length: min " << r.min_edge << ", max " << r.max_edge << ", mean "
      << r.mean_edge << " mm";
  if (r.requested_size > 0.0)
    out << "; / requested " << r.requested_size << " mm: min " << r.min_size_ratio << ", max " << r.max_size_ratio
        << ", mean " << r.mean_size_ratio << ", " << 100.0 * r.fraction_within_sqrt2 << "% within [1/sqrt2, sqrt2]";
  out << "\n  slivers (min dihedral < " << r.sliver_angle << " degrees): " << r.slivers << ", "
      << r.slivers_with_wall_face << " with a wall face, " << r.slivers_with_wall_vertex << " with a wall vertex\n";
  out << "  dihedral histogram (" << 180.0 / std::max<std::size_t>(1, r.dihedral_histogram.size()) << " degree bins):";
  for (auto n : r.dihedral_histogram)
    out << " " << n;
  out << "\n  boundary faces per label:";
  for (const auto& [label, n] : r.faces_per_label)
    out << " " << label << ":" << n;
  if (!r.tetrahedra_per_region.empty()) {
    out << "\n  tetrahedra per region:";
    for (const auto& [region, n] : r.tetrahedra_per_region)
      out << " " << region << ":" << n;
  }
  out << "\n";
  return out.str();
}

std::string to_json(const Volume_quality_report& r, int indent) {
  nlohmann::json j;
  j["tetrahedra"] = r.tetrahedra;
  j["points"] = r.points;
  j["boundary_faces"] = r.boundary_faces;
  j["degenerate_tetrahedra"] = r.degenerate_tetrahedra;
  j["volume_mm3"] = r.total_volume;
  j["dihedral_deg"] = {{"min", r.min_dihedral}, {"max", r.max_dihedral}, {"mean_of_min", r.mean_min_dihedral},
                       {"histogram", r.dihedral_histogram},
                       {"bin_width", 180.0 / std::max<std::size_t>(1, r.dihedral_histogram.size())}};
  j["radius_ratio"] = {{"min", r.min_radius_ratio}, {"mean", r.mean_radius_ratio}};
  j["radius_edge_ratio"] = {{"max", r.max_radius_edge_ratio}, {"mean", r.mean_radius_edge_ratio}};
  j["edge_length_mm"] = {{"min", r.min_edge}, {"max", r.max_edge}, {"mean", r.mean_edge}};
  if (r.requested_size > 0.0)
    j["size_ratio"] = {{"requested_mm", r.requested_size}, {"min", r.min_size_ratio}, {"max", r.max_size_ratio},
                       {"mean", r.mean_size_ratio}, {"fraction_within_sqrt2", r.fraction_within_sqrt2}};
  j["slivers"] = {{"angle_deg", r.sliver_angle}, {"count", r.slivers}, {"with_wall_face", r.slivers_with_wall_face},
                  {"with_wall_vertex", r.slivers_with_wall_vertex}};
  nlohmann::json labels = nlohmann::json::object();
  for (const auto& [label, n] : r.faces_per_label)
    labels[std::to_string(label)] = n;
  j["faces_per_label"] = labels;
  nlohmann::json regions = nlohmann::json::object();
  for (const auto& [region, n] : r.tetrahedra_per_region)
    regions[std::to_string(region)] = n;
  j["tetrahedra_per_region"] = regions;
  return j.dump(indent);
}

} // namespace cgal_vasc::volume
