// Feature sets made meshable at a size: small patches of detect_features() merged, lines rebuilt
// as the boundaries between the merged patches (paper 4; doc/remesh.md "Ridge angles below 180").
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/remesh/remesh_surface.h>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/centroid.h>

#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>
#include <vector>

namespace cgal_vasc::remesh {

namespace {
using Mesh = Surface_mesh;
using FI = Mesh::Face_index;
using HI = Mesh::Halfedge_index;
using EI = Mesh::Edge_index;
} // namespace

std::string to_string(const Simplify_statistics& s) {
  std::ostringstream o;
  o << "features: " << s.patches_before << " patches, " << s.lines_before << " lines (" << s.embedded_lines_before
    << " inside one patch) -> " << s.patches_after << " patches, " << s.lines_after << " lines; " << s.merged_patches
    << " small patches merged, " << s.unmergeable_patches << " small patches without a neighbour of their label\n";
  return o.str();
}

namespace {

// force < 0: merge the small patches; force >= 0: merge only that patch (into its neighbour of the
// same label sharing the longest boundary), Invalid_input if it has none.
Simplified_features simplify_impl(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& fs,
                                  const Size_function& size, const Simplify_parameters& params, int force) {
  const Mesh& m = input.mesh;
  if (m.has_garbage()) throw Invalid_input("simplify_features: the mesh has removed elements (call collect_garbage first)");
  if (!size) throw Invalid_input("simplify_features: no size function");
  if (fs.face_patch.size() != m.number_of_faces() || fs.patch_label.size() != fs.patch_count)
    throw Invalid_input("simplify_features: the feature set does not describe this mesh (sizes differ)");
  if (!(params.min_patch_area_rel >= 0) || !(params.min_patch_width_rel >= 0) ||
      !std::isfinite(params.min_patch_area_rel) || !std::isfinite(params.min_patch_width_rel))
    throw Invalid_input("simplify_features: min_patch_area_rel and min_patch_width_rel must be finite and >= 0");
  for (FI f : m.faces())
    if (m.degree(f) != 3) throw Invalid_input("simplify_features: the input has a non-triangle face");
  for (FI f : m.faces()) {
    const int p = fs.face_patch[std::size_t(f)];
    if (p < 0 || std::size_t(p) >= fs.patch_count)
      throw Invalid_input("simplify_features: face " + std::to_string(std::size_t(f)) + " has no valid patch id");
  }

  Simplified_features out;
  Simplify_statistics& st = out.statistics;
  st.patches_before = fs.patch_count;
  st.lines_before = fs.lines.size();
  for (const auto& l : fs.lines)
    if (l.left_patch == l.right_patch) ++st.embedded_lines_before;

  // per patch: area, area-weighted size, perimeter; per pair of patches: shared boundary length
  const std::size_t n = fs.patch_count;
  std::vector<double> area(n, 0.0), area_size(n, 0.0), perimeter(n, 0.0);
  std::vector<std::map<int, double>> shared(n);
  for (FI f : m.faces()) {
    const HI h = m.halfedge(f);
    const Point_3 &a = m.point(m.source(h)), &b = m.point(m.target(h)), &c = m.point(m.target(m.next(h)));
    const double A = 0.5 * std::sqrt(CGAL::cross_product(b - a, c - a).squared_length());
    const double hs = size(CGAL::centroid(a, b, c));
    if (!(hs > 0) || !std::isfinite(hs)) {
      std::ostringstream msg;
      msg << "simplify_features: the size must be positive and finite; it is " << hs << " at " << CGAL::centroid(a, b, c);
      throw Invalid_input(msg.str());
    }
    const std::size_t p = std::size_t(fs.face_patch[std::size_t(f)]);
    area[p] += A;
    area_size[p] += A * hs;
  }
  for (EI e : m.edges()) {
    const HI h = m.halfedge(e);
    const FI f = m.face(h), g = m.face(m.opposite(h));
    const int pf = f == Mesh::null_face() ? -1 : fs.face_patch[std::size_t(f)];
    const int pg = g == Mesh::null_face() ? -1 : fs.face_patch[std::size_t(g)];
    if (pf == pg) continue;
    const double L = std::sqrt(CGAL::squared_distance(m.point(m.source(h)), m.point(m.target(h))));
    if (pf >= 0) perimeter[std::size_t(pf)] += L;
    if (pg >= 0) perimeter[std::size_t(pg)] += L;
    if (pf >= 0 && pg >= 0 && fs.patch_label[std::size_t(pf)] == fs.patch_label[std::size_t(pg)]) {
      shared[std::size_t(pf)][pg] += L;
      shared[std::size_t(pg)][pf] += L;
    }
  }

  // merge, smallest small patch first (a patch is its own representative until merged)
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<char> alive(n, 1), stuck(n, 0);
  auto small = [&](std::size_t p) {
    const double h = area[p] > 0 ? area_size[p] / area[p] : 0.0;
    if (!(h > 0)) return true; // zero-area patch
    return area[p] < params.min_patch_area_rel * h * h ||
           (perimeter[p] > 0 && 2.0 * area[p] / perimeter[p] < params.min_patch_width_rel * h);
  };
  bool forced_done = false;
  while (true) {
    int best = -1;
    if (force >= 0) {
      if (forced_done) break;
      best = force;
      forced_done = true;
    } else {
      for (std::size_t p = 0; p < n; ++p)
        if (alive[p] && !stuck[p] && small(p) && (best < 0 || area[p] < area[std::size_t(best)])) best = int(p);
    }
    if (best < 0) break;
    const std::size_t a = std::size_t(best);
    int into = -1;
    double longest = -1;
    for (const auto& [q, L] : shared[a])
      if (L > longest) {
        longest = L;
        into = q;
      }
    if (into < 0) {
      if (force >= 0)
        throw Invalid_input("merge_patch: patch " + std::to_string(force) + " has no neighbour of its label (" +
                            std::to_string(fs.patch_label[std::size_t(force)]) + ")");
      stuck[a] = 1;
      ++st.unmergeable_patches;
      continue;
    }
    const std::size_t b = std::size_t(into);
    parent[a] = int(b);
    alive[a] = 0;
    ++st.merged_patches;
    area[b] += area[a];
    area_size[b] += area_size[a];
    perimeter[b] = perimeter[a] + perimeter[b] - 2.0 * longest;
    shared[b].erase(int(a));
    for (const auto& [q, L] : shared[a]) {
      if (q == int(b)) continue;
      shared[b][q] += L;
      auto& sq = shared[std::size_t(q)];
      sq.erase(int(a));
      sq[int(b)] += L;
    }
    shared[a].clear();
    stuck[b] = 0; // bigger now: may have a neighbour to join or be large enough
  }
  auto root = [&](int p) {
    while (parent[std::size_t(p)] != p) p = parent[std::size_t(p)];
    return p;
  };

  if (st.merged_patches == 0 && st.embedded_lines_before == 0) {
    out.features = fs;
    st.patches_after = fs.patch_count;
    st.lines_after = fs.lines.size();
    return out;
  }

  // rebuild: the merged patch ids as face labels of a copy, label_features() on it (patch
  // boundaries become the lines, corners where three or more meet), then the real labels back
  Labelled_surface<Surface_mesh> groups;
  groups.mesh = m;
  auto lab = face_labels(groups.mesh);
  for (FI f : groups.mesh.faces()) lab[f] = root(fs.face_patch[std::size_t(f)]);
  out.features = label_features(groups);
  auto& nf = out.features;
  for (FI f : m.faces())
    nf.patch_label[std::size_t(nf.face_patch[std::size_t(f)])] = fs.patch_label[std::size_t(fs.face_patch[std::size_t(f)])];
  nf.edge_line.assign(m.number_of_edges(), -1);
  for (std::size_t li = 0; li < nf.lines.size(); ++li) {
    const auto& l = nf.lines[li];
    const std::size_t k = l.vertices.size();
    for (std::size_t i = 0; i + 1 < k + (l.closed ? 1 : 0); ++i) {
      const auto hh = CGAL::halfedge(l.vertices[i], l.vertices[(i + 1) % k], m);
      nf.edge_line[std::size_t(m.edge(hh.first))] = int(li);
    }
  }
  for (const auto& l : nf.lines)
    if (l.closed) ++nf.statistics.closed_lines;
  st.patches_after = nf.patch_count;
  st.lines_after = nf.lines.size();
  return out;
}

} // namespace

namespace detail {
// The self-intersecting face pairs of `mesh` (exact predicates), for remesh_surface's recovery.
// Degenerate faces are left out (PMP::self_intersections requires non-degenerate faces).
std::vector<std::pair<std::size_t, std::size_t>> intersecting_face_pairs(const Surface_mesh& mesh) {
  std::vector<FI> regular;
  for (FI f : mesh.faces()) {
    const HI h = mesh.halfedge(f);
    if (!CGAL::collinear(mesh.point(mesh.source(h)), mesh.point(mesh.target(h)), mesh.point(mesh.target(mesh.next(h)))))
      regular.push_back(f);
  }
  std::vector<std::pair<FI, FI>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(regular, mesh, std::back_inserter(pairs));
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& [f, g] : pairs) out.emplace_back(std::size_t(f), std::size_t(g));
  return out;
}
} // namespace detail

Simplified_features simplify_features(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& fs,
                                      const Size_function& size, const Simplify_parameters& params) {
  return simplify_impl(input, fs, size, params, -1);
}

features::Feature_set merge_patch(const Labelled_surface<Surface_mesh>& input, const features::Feature_set& fs,
                                  std::size_t patch) {
  if (patch >= fs.patch_count)
    throw Invalid_input("merge_patch: patch " + std::to_string(patch) + " out of range (" +
                        std::to_string(fs.patch_count) + " patches)");
  return simplify_impl(input, fs, uniform_size(1.0), {}, int(patch)).features;
}

} // namespace cgal_vasc::remesh
