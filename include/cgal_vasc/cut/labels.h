/// \file labels.h
/// \brief Boundary labels of a capped surface: per-label geometry (what a CFD boundary-condition
/// set-up needs), the stable numbering rule of caps, renaming, and the JSON sidecar
/// `<surface>.labels.json` (format in doc/cut.md).
///
/// Labelling rule (doc/cut.md): label 1 is the wall ("wall"); caps are numbered 2, 3, ...: the
/// inlet (the cap of largest area, or a cap chosen by the user) is 2 and named "inlet"; the other
/// caps follow by decreasing area, ties (relative difference below 1e-6) broken by the centroid's
/// x, then y, then z coordinate, and are named "outlet_1", "outlet_2", ... The same input surface
/// therefore always gets the same ids, whatever the order in which its caps were made.
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/io/surface_io.h>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace cgal_vasc::cut {

/// \brief Geometry of one label (one boundary of the CFD domain).
struct Label_info {
  int id = 0;
  std::string name;
  std::size_t faces = 0;
  double area = 0;                            ///< mm^2
  std::array<double, 3> centroid{};           ///< area-weighted, mm
  std::array<double, 3> normal{};             ///< unit sum of the face area vectors (outward for a cap of an outward surface); zero if it cancels (a closed wall)
  double equivalent_diameter = 0;             ///< 2 sqrt(area / pi), mm
};

/// \brief Geometry of every label present on the surface, sorted by id. Names come from
/// `surface.names` (empty when absent).
std::vector<Label_info> label_infos(const Labelled_surface<Surface_mesh>& surface);

/// \brief Parameters of the cap numbering.
struct Label_order_params {
  /// Current id of the cap to become the inlet; empty: the cap of largest area (doc/cut.md).
  std::optional<int> inlet;
  /// Relative area difference under which two caps count as equal and are ordered by centroid
  /// (coordinates closer than this fraction of the equivalent diameter count as equal too).
  double area_tie_rel = 1e-6;
};

/// \brief Renumbers every label other than the wall by the labelling rule and names them
/// ("wall", "inlet", "outlet_1", ...). Labels 0 (unlabelled) are treated as wall.
/// \throw Invalid_input if `params.inlet` is not a cap label of the surface.
void order_cap_labels(Labelled_surface<Surface_mesh>& surface, const Label_order_params& params = {});

/// \brief Gives label `id` the name `name`. \throw Invalid_input if no face carries `id` or the
/// name is empty or already used by another label.
void rename_label(Labelled_surface<Surface_mesh>& surface, int id, const std::string& name);

/// \brief The sidecar path of a surface file: `<surface>.labels.json`.
std::filesystem::path label_sidecar_path(const std::filesystem::path& surface_path);

/// \brief The sidecar as JSON text (format in doc/cut.md).
std::string label_sidecar_json(const std::vector<Label_info>& labels, const std::string& surface_file);

/// \brief Writes the sidecar of `surface` (atomically). \throw Io_error.
void write_label_sidecar(const std::filesystem::path& sidecar, const Labelled_surface<Surface_mesh>& surface,
                         const std::string& surface_file);

/// \brief Reads a sidecar back. \throw Io_error if unreadable, Format_error (naming the file and
/// the field) if malformed.
std::vector<Label_info> read_label_sidecar(const std::filesystem::path& sidecar);

/// \brief How read_labelled_surface() reads a surface file.
struct Surface_load_options {
  /// Reorient every component outward first (surface::orient_outward: closed components by their
  /// signed volume and nesting, open ones with their boundary loops fan-closed). VMTK's
  /// aorta-surface.stl, for one, faces inward. Off: the file's orientation is kept.
  bool orient_outward = false;
};

/// \brief What read_labelled_surface() found.
struct Surface_load_report {
  bool sidecar = false;            ///< a `<surface>.labels.json` was read
  std::size_t reversed_components = 0; ///< reoriented by `orient_outward`
};

/// \brief Reads a surface with io::read_triangle_soup (labels from the file: .vtp CellEntityIds or
/// ModelFaceID, STL solids, PLY/OFF face labels), optionally reorients it outward, builds the mesh
/// (io::surface_from_soup) and takes the label names of `<surface>.labels.json` when it exists
/// (they win over names stored in the file). The tools of the smooth, improve, quality and cut
/// stages read through it, so the labels of a capped surface survive them.
/// \throw Io_error, Format_error as io::read_surface and read_label_sidecar.
Labelled_surface<Surface_mesh> read_labelled_surface(const std::filesystem::path& path,
                                                     const Surface_load_options& options = {},
                                                     Surface_load_report* report = nullptr);

/// \brief Writes a surface with io::write_surface (labels as the format stores them; .vtp:
/// CellEntityIds) and, when the surface carries a label other than the wall or `sidecar` is true,
/// its sidecar `<surface>.labels.json` (recomputed areas, centroids, normals). A stale sidecar
/// of an earlier file of that name is removed when none is written.
void write_labelled_surface(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface,
                            bool sidecar = false, const io::Surface_write_options& options = {});

} // namespace cgal_vasc::cut
