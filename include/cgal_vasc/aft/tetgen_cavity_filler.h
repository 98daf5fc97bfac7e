/// \file tetgen_cavity_filler.h
/// \brief The advancing front's last-resort cavity filler (issue 9: "a small constrained Delaunay
/// cavity fill for the remaining region") by TetGen -pY on the cavity: the cavity's faces are kept
/// exactly (-Y), TetGen may add interior points. advancing_front_mesh verifies every fill exactly
/// (positive tetrahedra tiling the cavity, no front point inside) and refuses a wrong one.
/// Header only, because TetGen is the separate AGPL target `cgal_vasc_tetgen`: include it only
/// where CGAL_VASC_HAVE_TETGEN is defined and that target is linked (the tools, the tests).
/// `tool_cavity_filler` (available in every build) is the one place where the tools (`vasc volume
/// --mesher aft`, `vasc bench aft`) decide their default filler.
#pragma once

#include <cgal_vasc/aft/advancing_front_mesh.h>

#include <string>

#if defined(CGAL_VASC_HAVE_TETGEN)
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/tetgen_mesher.h>

#include <CGAL/boost/graph/helpers.h>

#include <array>
#include <map>
#include <vector>

namespace cgal_vasc::aft {

/// \brief A Cavity_filler running TetGen -pY (no quality switches, no volume bound: the fewest
/// tetrahedra; in a forked child, 60 s limit: a TetGen crash is a refused fill) on the cavity. Returns false when the cavity is not
/// a closed 2-manifold surface (a pinched front component) or TetGen refuses it.
inline Cavity_filler tetgen_cavity_filler() {
  return [](const Cavity& cavity, Cavity_fill& fill) -> bool {
    Labelled_surface<> s;
    std::vector<Surface_mesh::Vertex_index> vs;
    for (const auto& p : cavity.points) vs.push_back(s.mesh.add_vertex(Point_3(p[0], p[1], p[2])));
    for (const auto& f : cavity.faces) // the cavity's faces point into it: reversed, outward
      if (s.mesh.add_face(vs[f[0]], vs[f[2]], vs[f[1]]) == Surface_mesh::null_face()) return false;
    if (!CGAL::is_closed(s.mesh)) return false;
    face_labels(s.mesh);
    volume::Tetgen_parameters tp;
    tp.keep_surface = true;
    tp.max_radius_edge_ratio = 0;
    tp.min_dihedral_angle = 0;
    // In a forked child: TetGen 1.5 can abort (assertion in addsteiner4recoversegment) or crash on
    // a cavity; in this process that killed the caller (the capped cylinder and Y of vasc bench
    // aft, level 4, session 8). A crash or a timeout is now a refused fill (the mesher goes on with
    // its other strategies). The child's CPU time is not in the caller's thread CPU time (vasc bench aft adds it).
    tp.isolate = true;
    tp.time_limit = 60.0;
    volume::Volume_mesh vm;
    try {
      vm = volume::tetgen_mesh(s, tp);
    } catch (const std::exception&) {
      return false;
    }
    // Output points: the cavity's (found by their exact coordinates) and new interior ones.
    std::map<std::array<double, 3>, std::uint32_t> index;
    for (std::size_t i = 0; i < cavity.points.size(); ++i) index.emplace(cavity.points[i], static_cast<std::uint32_t>(i));
    std::vector<std::uint32_t> map(vm.points.size());
    fill.new_points.clear();
    fill.tetrahedra.clear();
    for (std::size_t i = 0; i < vm.points.size(); ++i) {
      const auto it = index.find(vm.points[i]);
      if (it != index.end()) {
        map[i] = it->second;
      } else {
        map[i] = static_cast<std::uint32_t>(cavity.points.size() + fill.new_points.size());
        fill.new_points.push_back(vm.points[i]);
      }
    }
    for (const auto& t : vm.tetrahedra) fill.tetrahedra.push_back({map[t[0]], map[t[1]], map[t[2]], map[t[3]]});
    return !fill.tetrahedra.empty();
  };
}

} // namespace cgal_vasc::aft
#endif

namespace cgal_vasc::aft {

/// \brief The tools' last-resort cavity filler and how they name it in their reports.
struct Tool_cavity_filler {
  Cavity_filler filler; ///< empty: no last resort (the mesher fails where the star fill cannot fill)
  std::string name;     ///< e.g. "TetGen -pY", "none (--no-tetgen-cavity-fill)"
};

/// \brief The default of `vasc volume --mesher aft` and `vasc bench aft` (one decision for both):
/// TetGen -pY on a cavity the star fill and the retreats could not fill, when vasc is built with
/// TetGen and the user did not refuse it (`--no-tetgen-cavity-fill`, `refused`).
inline Tool_cavity_filler tool_cavity_filler(bool refused) {
#if defined(CGAL_VASC_HAVE_TETGEN)
  if (!refused) return {tetgen_cavity_filler(), "TetGen -pY"};
  return {Cavity_filler(), "none (--no-tetgen-cavity-fill)"};
#else
  (void)refused;
  return {Cavity_filler(), "none (built without TetGen)"};
#endif
}

/// \brief The help text of the tools' `--no-tetgen-cavity-fill` flag.
inline const char* tool_cavity_filler_flag_help() {
  return "aft: no TetGen -pY on a cavity our star fill and retreats could not fill (the last resort, on by "
         "default when vasc is built with TetGen; without it such a stall fails the run)";
}

} // namespace cgal_vasc::aft
