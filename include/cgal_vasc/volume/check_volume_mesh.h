/// \file check_volume_mesh.h
/// \brief Proves (or refutes) that a Volume_mesh is a valid, CFD-ready tetrahedral mesh: every
/// tetrahedron positively oriented (exact predicates), faces shared consistently, the labelled
/// boundary closed, manifold and outward, no stray points, the volume of the cells equal to the
/// volume enclosed by the boundary and, given the input surface, the boundary conforming to it.
///
/// Every check is evaluated even when an earlier one fails (bad indices excepted: tetrahedra and
/// faces with out-of-range or repeated vertices are counted and then left out of the other checks),
/// so the report says everything that is wrong at once. Never throws on a bad mesh: a bad mesh is a
/// failed report. See doc/volume.md for the definition of each check.
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace cgal_vasc::volume {

/// \brief What the boundary must be with respect to the input surface (when one is given).
enum class Conformity_requirement {
  conforming,  ///< the input triangles exactly (identical) or each split into boundary faces (TetGen -p)
  identical,   ///< the input triangles exactly, triangle for triangle (TetGen -p -Y)
  approximate, ///< boundary and input within `approximation_tolerance` mm of each other (CGAL Mesh_3)
  report_only  ///< measure, never fail
};

/// \brief How the boundary relates to the input surface (the measured outcome).
enum class Conformity {
  not_checked,   ///< no input surface given
  identical,     ///< same triangles (same points, same orientation)
  split,         ///< every boundary face lies in the plane of an input triangle and inside it (or
                 ///< inside a union of coplanar input triangles, when the mesher merged them), with
                 ///< the same orientation, and the boundary covers the input's area
  approximating, ///< neither: vertex-sampled distances are reported
};

const char* to_string(Conformity c);
const char* to_string(Conformity_requirement c);

struct Check_volume_parameters {
  /// Largest accepted |V_cells - V_enclosed| / V_enclosed. 1e-9: issue 6 ("within 1e-9 relative for
  /// the conforming TetGen mesh"); the measured value is always reported.
  double volume_tolerance_rel = 1e-9;
  /// Conformity ("split"): largest distance of a boundary vertex from its input triangle's plane,
  /// and largest barycentric excursion outside it, relative to the input's bounding-box diagonal
  /// (dimensionless). TetGen's Steiner points on facets are rounded doubles: 1e-9 leaves 6 orders
  /// of magnitude above double rounding.
  double conformity_tolerance_rel = 1e-9;
  /// Relative tolerance on the area covered by the boundary faces inside each input triangle.
  double coverage_tolerance_rel = 1e-6;
  /// What the boundary must be w.r.t. the input surface (used only when one is given).
  Conformity_requirement conformity = Conformity_requirement::conforming;
  /// mm; for Conformity_requirement::approximate, the largest accepted vertex-sampled two-sided
  /// distance between the boundary and the input surface.
  double approximation_tolerance = 0.0;
  /// Every boundary label must be non-zero (0 = unlabelled, core/mesh_types.h).
  bool require_nonzero_labels = true;
  /// Every boundary label must have a name in Volume_mesh::label_names (ignored when it is empty).
  bool require_named_labels = true;
  /// With an input surface carrying "f:label": boundary labels must equal the labels of the input
  /// triangles they lie in (or, when approximating, of the nearest input triangle).
  bool require_input_labels = true;
};

/// \brief One check: a name, pass/fail, how many elements failed it, a one-line detail.
struct Check_item {
  std::string name;
  bool passed = true;
  std::size_t failures = 0;
  std::string detail;
};

struct Volume_check_report {
  // sizes
  std::size_t points = 0, tetrahedra = 0, boundary_faces = 0;
  // indices: out-of-range or repeated vertex ids, wrong array sizes, non-finite coordinates
  std::size_t bad_tetrahedra = 0, bad_boundary_faces = 0, non_finite_points = 0;
  bool label_array_size_ok = true, region_array_size_ok = true;
  // orientation (CGAL::orientation, exact predicates)
  std::size_t inverted_tetrahedra = 0, zero_volume_tetrahedra = 0;
  // faces of the tetrahedra
  std::size_t interior_faces = 0;
  std::size_t faces_on_more_than_two_tetrahedra = 0;
  std::size_t interior_faces_same_orientation = 0; ///< shared by two tets that do not face each other
  std::size_t unlisted_boundary_faces = 0;          ///< on exactly one tet, missing from boundary_faces
  std::size_t listed_faces_not_on_boundary = 0;     ///< in boundary_faces, but on zero or two tets
  std::size_t duplicate_listed_faces = 0;           ///< listed more than once
  std::size_t inward_listed_faces = 0;              ///< listed with the orientation of the tet's inside
  // labels
  std::size_t unlabelled_faces = 0, unnamed_label_faces = 0;
  std::map<int, std::size_t> faces_per_label;
  // boundary surface
  std::size_t open_boundary_edges = 0;          ///< edges of one boundary face (holes)
  std::size_t non_manifold_boundary_edges = 0;  ///< edges of more than two boundary faces
  std::size_t inconsistent_boundary_edges = 0;  ///< two faces traversing an edge the same way
  std::size_t non_manifold_boundary_vertices = 0; ///< more than one fan of faces around a vertex
  std::size_t boundary_components = 0;
  long long boundary_euler_characteristic = 0;
  // points
  std::size_t unused_points = 0, duplicate_points = 0;
  // volume (mm^3), reference point = bounding-box centre, Neumaier-compensated sums in long double
  double cells_volume = 0.0, enclosed_volume = 0.0, volume_difference_rel = 0.0;
  std::size_t tetrahedra_components = 0;
  // conformity to the input surface
  Conformity conformity = Conformity::not_checked;
  Conformity_requirement conformity_required = Conformity_requirement::conforming;
  std::size_t input_faces = 0;
  std::size_t identical_faces = 0;          ///< boundary faces that are input faces
  std::size_t faces_outside_input = 0;      ///< boundary faces not inside any input triangle
  std::size_t reversed_faces = 0;           ///< inside an input triangle but facing the other way
  std::size_t faces_across_input_edges = 0; ///< on the surface, inside coplanar input triangles merged
  std::size_t uncovered_input_faces = 0;    ///< input triangles whose area is not covered
  double coverage_difference_rel = 0.0;     ///< |area(boundary on input) - area(input)| / area(input)
  std::size_t label_mismatches = 0;         ///< boundary label != input triangle's label
  double max_plane_distance_rel = 0.0;      ///< largest off-plane distance / input diagonal (split)
  double max_distance_to_input = 0.0;       ///< mm, boundary vertices -> input surface
  double max_distance_to_boundary = 0.0;    ///< mm, input vertices -> boundary surface

  std::vector<Check_item> checks;

  bool passed() const;
  /// \brief The check of that name, nullptr if absent.
  const Check_item* find(const std::string& name) const;
  /// \brief Whether the check of that name exists and passed.
  bool passed(const std::string& name) const;
};

/// \brief Checks `mesh` alone (no conformity check). Names of the checks: "indices",
/// "orientation", "interior_faces", "boundary_faces", "labels", "boundary_closed_manifold",
/// "boundary_outward", "points", "volume".
Volume_check_report check_volume_mesh(const Volume_mesh& mesh, const Check_volume_parameters& parameters = {});

/// \brief Also checks the boundary against `input` (check "conformity"; labels compared when
/// `input` has the "f:label" face property).
Volume_check_report check_volume_mesh(const Volume_mesh& mesh, const Surface_mesh& input,
                                      const Check_volume_parameters& parameters = {});

/// \brief Human-readable report, one line per check then the figures.
std::string to_text(const Volume_check_report& report);
/// \brief JSON object: {"passed": bool, "checks": {name: {"passed", "failures", "detail"}}, figures...}.
std::string to_json(const Volume_check_report& report, int indent = 2);

} // namespace cgal_vasc::volume
