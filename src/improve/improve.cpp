// Surface improvement (section 3.5): reason names, parameter checks, the Surface_mesh instantiation.
#include <cgal_vasc/improve/improve_surface.h>

#include <cgal_vasc/core/mesh_types.h>

#include <cgal_vasc/surface/exact_triangles.h>

#include <sstream>

namespace cgal_vasc::improve {

const char* to_string(Collapse_result r) {
  static const char* names[] = {"collapsed",      "vanished",    "not_needed",     "border_edge",
                                "label_boundary", "constrained", "link_condition", "degenerate",
                                "would_invert",   "normal_turn", "self_intersection"};
  return names[std::size_t(r)];
}
const char* to_string(Swap_result r) {
  static const char* names[] = {"swapped",     "not_better", "border_edge",  "label_boundary",
                                "edge_exists", "degenerate", "would_invert", "normal_turn",
                                "self_intersection"};
  return names[std::size_t(r)];
}
const char* to_string(Move_result r) {
  static const char* names[] = {"moved", "constrained", "degenerate", "would_invert", "normal_turn", "self_intersection"};
  return names[std::size_t(r)];
}

bool triangles_meet(const std::array<Vec3d, 3>& a, const std::array<std::size_t, 3>& ia, const std::array<Vec3d, 3>& b,
                    const std::array<std::size_t, 3>& ib) {
  auto P = [](const Vec3d& v) { return Point_3(v[0], v[1], v[2]); };
  return surface::triangles_conflict({P(a[0]), P(a[1]), P(a[2])}, {ia[0], ia[1], ia[2]}, {P(b[0]), P(b[1]), P(b[2])},
                                     {ib[0], ib[1], ib[2]});
}

void check_parameters(const Improve_parameters& p) {
  auto bad = [](const std::string& what) { throw Invalid_input("improvement parameters: " + what); };
  if (!std::isfinite(p.edge_ratio_tolerance) || p.edge_ratio_tolerance <= 1)
    bad("edge_ratio_tolerance must be > 1, got " + std::to_string(p.edge_ratio_tolerance));
  if (!std::isfinite(p.small_element_ratio) || p.small_element_ratio < 0 || p.small_element_ratio >= 1)
    bad("small_element_ratio must be in [0, 1), got " + std::to_string(p.small_element_ratio));
  if (!std::isfinite(p.max_normal_turn_degrees) || p.max_normal_turn_degrees <= 0 || p.max_normal_turn_degrees >= 90)
    bad("max_normal_turn_degrees must be in (0, 90), got " + std::to_string(p.max_normal_turn_degrees));
  if (!std::isfinite(p.swap_min_gain_degrees) || p.swap_min_gain_degrees < 0)
    bad("swap_min_gain_degrees must be >= 0, got " + std::to_string(p.swap_min_gain_degrees));
  if (p.collapse_passes < 0 || p.swap_passes < 0 || p.centroid_passes < 0)
    bad("pass counts must be >= 0");
}

std::string to_string(const Improve_statistics& s) {
  std::ostringstream o;
  o << "improvement: " << s.faces_before << " -> " << s.faces_after << " faces; " << s.marked_edges
    << " short edges marked, " << s.small_elements << " small elements\n  collapse (" << s.collapse_seconds << " s):";
  for (int i = 0; i < collapse_result_count; ++i)
    o << " " << to_string(Collapse_result(i)) << " " << s.collapse[i];
  o << "\n  swap (" << s.swap_seconds << " s):";
  for (int i = 0; i < swap_result_count; ++i)
    o << " " << to_string(Swap_result(i)) << " " << s.swap[i];
  o << "\n  centroid (" << s.move_seconds << " s):";
  for (int i = 0; i < move_result_count; ++i)
    o << " " << to_string(Move_result(i)) << " " << s.move[i];
  o << "\n";
  return o.str();
}

template Improve_statistics improve_surface<Surface_mesh>(Surface_mesh&, const Improve_parameters&, Logger&);

} // namespace cgal_vasc::improve
