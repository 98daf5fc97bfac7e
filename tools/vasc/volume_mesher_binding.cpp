#include "volume_mesher_binding.h"

#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/mesh3_mesher.h>
#ifdef CGAL_VASC_HAVE_TETGEN
#include <cgal_vasc/volume/tetgen_mesher.h>
#endif

#include <cmath>
#include <sstream>

namespace vasc {

using namespace cgal_vasc;

namespace {
std::string mm(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x << " mm";
  return s.str();
}
} // namespace

pipeline::Volume_mesher make_volume_mesher() {
  return [](const Labelled_surface<Surface_mesh>& surface, const pipeline::Pipeline_config::Volume& p, double size_mm,
            const pipeline::Size_field_function& size_field, std::string& summary, Logger& logger) -> volume::Volume_mesh {
    const std::string field_text = size_field ? " (graded: the remesh stage's size field)" : "";
#ifdef CGAL_VASC_HAVE_TETGEN
    if (p.mesher == "tetgen") {
      volume::Tetgen_parameters tp;
      tp.keep_surface = p.keep_surface;
      tp.max_radius_edge_ratio = p.max_radius_edge_ratio;
      tp.min_dihedral_angle = p.min_dihedral_angle;
      tp.target_edge_length = size_mm;
      tp.size_function = size_field;
      tp.time_limit = p.time_limit;
      volume::Tetgen_statistics st;
      auto mesh = volume::tetgen_mesh(surface, tp, &st, logger);
      summary = "TetGen" + std::string(st.surface_kept ? " -Y (surface kept)" : " (surface may be split)") + ", " +
                std::to_string(st.steiner_points) + " Steiner points, target edge " + mm(size_mm) + field_text;
      return mesh;
    }
#endif
    if (p.mesher == "mesh3") {
      // CGAL Mesh_3, surface form: the boundary approximates the capped surface (cap rims
      // protected, caps planar); the pipeline checks it as "approximate" within size_mm.
      volume::Mesh3_parameters mp;
      mp.size = size_mm;
      // No overall time limit in Mesh_3: bound each optimiser by a share of the stage's limit.
      mp.optimiser_time_limit = p.time_limit > 0 ? p.time_limit / 4 : 0.0;
      volume::Mesh3_statistics st;
      auto mesh = volume::mesh3_from_surface(surface, mp, &st, logger);
      summary = std::string("CGAL Mesh_3 surface form (") + (st.parallel ? "parallel" : "serial") + ", " +
                std::to_string(st.protected_polylines) + " protected rims, perturb+exude), target edge " +
                mm(size_mm) + " (uniform: Mesh_3 is given no size field here)" + ", boundary approximates the surface";
      return mesh;
    }
    if (p.mesher == "aft") {
      // Our advancing front: the boundary is the capped surface triangle for triangle.
      aft::Aft_parameters ap;
      ap.size_mm = size_mm;
      ap.size_field = size_field;
      aft::Aft_statistics st;
      auto mesh = aft::advancing_front_mesh(surface.mesh, ap, &st, logger);
      if (mesh.label_names.empty())
        mesh.label_names = surface.names;
      summary = "advancing front (surface kept), " + std::to_string(st.interior_points) + " interior points, " +
                std::to_string(st.retreats) + " retreats, target edge " + mm(size_mm) + field_text;
      return mesh;
    }
    (void)surface, (void)size_mm, (void)size_field, (void)summary, (void)logger;
    throw Invalid_input("volume.mesher '" + p.mesher + "' is not available in this build (available: " +
#ifdef CGAL_VASC_HAVE_TETGEN
                        "tetgen, "
#endif
                        "mesh3, aft)");
  };
}

} // namespace vasc
