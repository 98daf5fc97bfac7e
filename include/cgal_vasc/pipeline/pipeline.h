/// \file pipeline.h
/// \brief `vasc run`: the whole pipeline from an image to a labelled tetrahedral mesh, with every
/// intermediate result kept under the output folder, a validity check and a report.
///
/// Stages, in order, and the file each one leaves in the output folder:
///   segment    -> labels.nii.gz          (section 2: image operators, region growing; or the input labels)
///   tessellate -> surface_raw.vtp        (3.1 direct tessellation, 3.3 largest component)
///   smooth     -> surface_smoothed.vtp   (3.2 Taubin lambda|mu with the sphere-neighbour term)
///   improve    -> surface_improved.vtp   (3.5 edge collapse, diagonal swap, centroid smoothing)
///   cap        -> surface_capped.vtp (+ .labels.json)  (3.4 cut every vessel end, planar caps, labels)
///   remesh     -> surface_remeshed.vtp (+ .labels.json) (4, advancing-front re-triangulation; off by default)
///   volume     -> mesh.vtu (+ mesh_boundary.vtp), mesh.msh   (volume mesher; written only if valid)
///   report     -> report.html, report.json
/// A failing stage stops the run with an error naming the stage; the files of the stages before
/// it are kept; no mesh file is written unless the volume check passes.
#pragma once

#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/volume/volume_mesh.h>

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cgal_vasc::pipeline {

enum class Stage { segment = 0, tessellate, smooth, improve, cap, remesh, volume, report };
inline constexpr int stage_count = 8;
const char* stage_name(Stage s);
/// \throw Invalid_input naming the unknown stage and listing the valid ones.
Stage parse_stage(const std::string& name);

/// \brief Every parameter of the pipeline. Defaults are the paper's (see doc/pipeline.md for
/// the source of each) or this project's documented choices.
struct Pipeline_config {
  std::string input = "data/phantom_carotid.nii.gz"; ///< image; relative paths from the config file's folder
  std::string output = "out";                        ///< output folder (relative: from the current folder)

  struct Segment {
    bool input_is_labels = false;   ///< the input is already a segmentation: skip the image operators
    int label = 0;                  ///< input_is_labels: the label to mesh (0: every nonzero voxel)
    std::string operations = "normalise,contrast,grow,binarize,filter"; ///< section 2, in order
    std::string normalise = "data_range"; ///< data_range | window | percentiles | type_range (doc/image.md)
    std::array<double, 2> window{0.0, 1.0}; ///< normalise = window: image values (rescale applied) mapped to 0 and 1
    double low_percentile = 0.5, high_percentile = 99.5; ///< percent, for normalise = percentiles
    int contrast_iterations = 1;    ///< eq. 2 applications
    bool automatic = true;          ///< automatic seed and range (beyond the paper; doc/image.md)
    /// A seed of the region growing (section 2: "selected interactively").
    struct Seed_point {
      std::array<double, 3> position{0, 0, 0}; ///< world mm (LPS, as read), or a voxel of the input file
      bool voxel = false;                      ///< position is a voxel index (i, j, k) of the input file
      std::optional<double> i_min;             ///< this seed's own I_min (normalised units)
      std::optional<int> opening;              ///< this seed's own opening (voxels)
    };
    std::vector<Seed_point> seeds;  ///< when not automatic: [x, y, z] (mm) or {"mm"|"voxel": [..], "i_min", "opening"}
    double alpha = 0.9;             ///< I_min = alpha I(seed), section 2
    std::optional<double> i_min;    ///< overrides alpha I(seed) for every seed (normalised units)
    double i_max = 1.0;             ///< upper end of the growing range R_I, section 2
    int opening = 0;                ///< leak stopping: opening by reconstruction, voxels (0: the paper's plain growing; doc/image.md)
    std::optional<std::array<double, 2>> binarize; ///< eq. 3 interval; null: the grow's range, or [0.5, 1] without a grow
    std::string paint_file;         ///< voxel painting script (doc/image.md), relative to the config
    std::optional<std::array<double, 3>> crop_low, crop_high; ///< crop box, voxel indices of the input file, inclusive
    int filter_iterations = 1;      ///< statistical filter repetitions
  } segment;

  struct Tessellate {
    bool four_triangles = false;    ///< 4 triangles per voxel face (face-centre point), 3.1
  } tessellate;

  struct Smooth {
    bool enabled = true;
    int iterations = 30;            ///< lambda|mu iterations (doc/smooth.md)
    double lambda = 0.6307;         ///< eq. 5, Taubin 1995
    double mu = -0.6732;            ///< eq. 8, Taubin 1995
    double sphere_scale = 0.3;      ///< sphere-neighbour term scale, 3.2
    bool untangle = true;           ///< move vertices near self-intersections back toward the raw surface (smooth/untangle.h: Smoothing_parameters::keep_valid)
  } smooth;

  struct Improve {
    bool enabled = true;
    double edge_ratio_tolerance = 10.0;   ///< eq. 9
    double max_normal_turn_degrees = 10.0; ///< 3.5
    int centroid_passes = 1;              ///< element smoothing sweeps, 3.5
  } improve;

  struct Cap {
    double end_diameters = 1.0;     ///< cut every vessel end this many diameters from its tip (0: no automatic cut)
    double min_end_diameter_edges = 2.0; ///< ends narrower than this many mean edge lengths stay closed (project choice)
    std::vector<std::array<double, 3>> cuts; ///< geodesic cuts at these world points (3.4), before the automatic ones
    int inlet = 0;                  ///< label id (after ordering) of the inlet; 0: the largest cap
  } cap;

  struct Remesh {
    /// section 4 re-triangulation of the capped surface (remesh/remesh_surface.h); on by default
    /// since Dec 15: every example config runs end to end with it and passes `vasc check` (doc/pipeline.md)
    bool enabled = true;
    /// target edge length, mm; 0: the mean edge length of the capped surface (the cap stage keeps
    /// only ends at least cap.min_end_diameter_edges = 2 mean edges across, so every cap rim gets at
    /// least about 2 pi = 6 sides at this size; doc/remesh.md "The pipeline's default size")
    double size = 0.0;
    std::string placement = "quadratic"; ///< quadratic (the paper's local parabolic element) | linear
    /// degrees: features::detect_features' ridge angle (an edge is a ridge line when its face normals
    /// differ by more; label boundaries are always lines), 0..180. Default 180 = label boundaries
    /// only (remesh::label_features: one patch per label, the cap rims as lines), the path tested
    /// on every real example; below 180 the angle criterion adds ridge lines (doc/features.md: 30
    /// for image-based vessels; the paper's 10 gives hundreds of patches on marching-cubes surfaces).
    double ridge_angle = 180.0;
    /// Size field (sizing/size_field.h, doc/sizing.md) with `size` as the background, used when
    /// curvature > 0 or across_diameter > 0 (else the size is uniform). The same field is passed
    /// to the volume mesher (TetGen and aft take a size field; mesh3 stays uniform at volume.size).
    /// size = curvature x radius of curvature where smaller (dimensionless, radians per element;
    /// 0 = off, 0..10; paper 4 curvature adaptation) ...
    double curvature = 0.0;
    /// ... and local diameter / across_diameter (elements across the vessel, 0 = off, 0..1000;
    /// issue 8: CFD sizes by elements across the diameter) ...
    double across_diameter = 0.0;
    double gradation = 0.3;        ///< ... growing by at most this many mm per mm (0.01..10; MMG's hgrad 1.3) ...
    double min_size_rel = 0.25;    ///< ... and never below this fraction of `size` (0.001..1; noisy curvature)
  } remesh;

  struct Volume {
    std::string mesher = "tetgen";  ///< tetgen | mesh3 | aft (whichever this build has)
    double size = 0.0;              ///< target edge length, mm; 0: the mean edge length of the capped surface
    bool keep_surface = true;       ///< boundary = the capped surface, triangle for triangle (TetGen -Y)
    /// What the volume check requires of the boundary against the capped surface: auto (identical
    /// with keep_surface, else conforming; approximate for mesh3), identical, conforming (input
    /// triangles kept or split exactly within their planes), approximate (within the size).
    std::string conformity = "auto";
    double approximation_tolerance = 0.0; ///< mm, for conformity approximate; 0: the size
    double max_radius_edge_ratio = 1.414; ///< TetGen -q
    double min_dihedral_angle = 10.0;     ///< TetGen -q/, degrees
    double time_limit = 900.0;      ///< seconds
  } volume;

  struct Report {
    int picture_px = 320;           ///< size of each rendered view
  } report;
};

/// \brief Reads a config (strict: unknown keys, wrong types and out-of-range values are
/// Invalid_input naming the key). Relative input/paint paths are taken from the config's folder.
Pipeline_config read_pipeline_config(const std::filesystem::path& path);
/// \brief The config as JSON (every key, defaults included): `vasc run --print-config`.
nlohmann::json config_to_json(const Pipeline_config& config);
/// \brief Parses JSON text into a config (same rules as read_pipeline_config; `base` resolves paths).
Pipeline_config config_from_json(const nlohmann::json& j, const std::filesystem::path& base);

/// \brief A volume mesher bound by the caller: the library never links the AGPL TetGen adapter
/// itself; `vasc run` (and the tests) pass make_volume_mesher() from
/// tools/vasc/volume_mesher_binding.cpp. Returns the mesh and sets `summary` to one line.
/// `size_field` (mm at a point) is empty unless the remesh stage built a graded size field; a
/// mesher that takes a size field uses it instead of the uniform `size_mm`.
using Size_field_function = std::function<double(const Point_3&)>;
using Volume_mesher = std::function<volume::Volume_mesh(const Labelled_surface<Surface_mesh>& surface,
                                                        const Pipeline_config::Volume& parameters, double size_mm,
                                                        const Size_field_function& size_field,
                                                        std::string& summary, Logger& logger)>;

struct Run_options {
  Stage from = Stage::segment; ///< restart from this stage, reading the previous stage's file
  Stage to = Stage::report;    ///< stop after this stage
  Volume_mesher mesher;        ///< required when the volume stage runs
};

struct Stage_record {
  std::string name;
  bool ran = false;
  bool ok = false;
  double seconds = 0.0;
  double peak_memory_mb = 0.0; ///< process peak RSS after the stage
  std::string output;          ///< file written
  std::string summary;         ///< one line: what it did
};

struct Run_result {
  bool ok = false;
  std::vector<Stage_record> stages;
  std::filesystem::path report_html, report_json, mesh;
};

/// \brief Runs the pipeline. Progress goes to `logger`.
/// \throw Error (the message starts with "stage 'NAME': ") when a stage fails; the report is
/// still written with the failure when the failing stage is after segmentation.
Run_result run_pipeline(const Pipeline_config& config, const Run_options& options, Logger& logger);

} // namespace cgal_vasc::pipeline
