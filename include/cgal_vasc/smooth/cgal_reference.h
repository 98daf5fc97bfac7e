/// \file cgal_reference.h
/// \brief CGAL's own smoothing and remeshing (Polygon_mesh_processing, CGAL 5.5), wrapped once in
/// src/smooth/cgal_reference.cpp, for the side-by-side comparison of issue 4 (`vasc bench chain`):
/// the same input, the same metrics as our lambda|mu smoothing + improvement.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <string>

namespace cgal_vasc::smooth {

/// \brief The CGAL methods compared.
enum class Cgal_method {
  smooth_shape,              ///< PMP::smooth_shape: implicit mean curvature flow (Desbrun et al. 1999)
  angle_smoothing_relaxation, ///< PMP::angle_and_area_smoothing (angle part; area needs Ceres) + PMP::tangential_relaxation
  isotropic_remeshing        ///< PMP::isotropic_remeshing to the input's mean edge length (split, collapse, flip, relax, project)
};

const char* to_string(Cgal_method method);

struct Cgal_reference_parameters {
  int iterations = 30;           ///< smooth_shape / angle smoothing / relaxation iterations (as ours: 30)
  /// smooth_shape time step per iteration, in units of the squared mean edge length of the input
  /// (CGAL's `time` is in mm^2 for mm coordinates). Project choice: 0.05.
  double shape_time_rel = 0.05;
  int remeshing_iterations = 5;  ///< isotropic_remeshing iterations (CGAL default 1)
  double target_edge_rel = 1.0;  ///< isotropic_remeshing target edge length / input mean edge length
  bool project = true;           ///< angle smoothing / relaxation / remeshing project onto the input (CGAL default)
};

/// \brief Runs `method` on `mesh` in place (a closed triangle mesh without degenerate faces).
/// \throw Invalid_input if the mesh is empty or not a triangle mesh.
void run_cgal_reference(Surface_mesh& mesh, Cgal_method method, const Cgal_reference_parameters& parameters = {});

} // namespace cgal_vasc::smooth
