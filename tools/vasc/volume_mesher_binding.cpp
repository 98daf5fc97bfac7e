#include "volume_mesher_binding.h"

#include <cgal_vasc/core/exceptions.h>
#ifdef CGAL_VASC_HAVE_TETGEN
#include <cgal_vasc/volume/tetgen_mesher.h>
#endif

#include <cmath>

namespace vasc {

using namespace cgal_vasc;

pipeline::Volume_mesher make_volume_mesher() {
  return [](const Labelled_surface<Surface_mesh>& surface, const pipeline::Pipeline_config::Volume& p, double size_mm,
            std::string& summary, Logger& logger) -> volume::Volume_mesh {
#ifdef CGAL_VASC_HAVE_TETGEN
    if (p.mesher == "tetgen") {
      volume::Tetgen_parameters tp;
      tp.keep_surface = p.keep_surface;
      tp.max_radius_edge_ratio = p.max_radius_edge_ratio;
      tp.min_dihedral_angle = p.min_dihedral_angle;
      tp.target_edge_length = size_mm;
      tp.time_limit = p.time_limit;
      volume::Tetgen_statistics st;
      auto mesh = volume::tetgen_mesh(surface, tp, &st, logger);
      summary = "TetGen" + std::string(st.surface_kept ? " -Y (surface kept)" : " (surface may be split)") + ", " +
                std::to_string(st.steiner_points) + " Steiner points, target edge " + std::to_string(size_mm) + " mm";
      return mesh;
    }
#endif
    (void)surface, (void)size_mm, (void)summary, (void)logger;
    throw Invalid_input("volume.mesher '" + p.mesher + "' is not available in this build (available: tetgen)");
  };
}

} // namespace vasc
