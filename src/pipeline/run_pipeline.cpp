// vasc run: the stages in order, each leaving its file, then the check and the report.
#include <cgal_vasc/pipeline/pipeline.h>

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/improve/improve_surface.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/image_summary.h>
#include <cgal_vasc/io/mip.h>
#include <cgal_vasc/io/png.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/io/volume_io.h>
#include <cgal_vasc/pipeline/html_report.h>
#include <cgal_vasc/pipeline/render.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/features/features.h>
#include <cgal_vasc/remesh/remesh_surface.h>
#include <cgal_vasc/sizing/size_field.h>
#include <cgal_vasc/segment/segment.h>
#include <cgal_vasc/smooth/smooth_surface.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/volume_quality.h>

#include <CGAL/Polygon_mesh_processing/connected_components.h>

#include <cmath>
#include <iomanip>
#include <sstream>

namespace cgal_vasc::pipeline {

namespace fs = std::filesystem;
namespace PMP = CGAL::Polygon_mesh_processing;

namespace {

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

const char* stage_file(Stage s) {
  switch (s) {
  case Stage::segment: return "labels.nii.gz";
  case Stage::tessellate: return "surface_raw.vtp";
  case Stage::smooth: return "surface_smoothed.vtp";
  case Stage::improve: return "surface_improved.vtp";
  case Stage::cap: return "surface_capped.vtp";
  case Stage::remesh: return "surface_remeshed.vtp";
  case Stage::volume: return "mesh.vtu";
  case Stage::report: return "report.html";
  }
  return "";
}

Render_mesh to_render_mesh(const Labelled_surface<Surface_mesh>& s) {
  Render_mesh r;
  const auto& m = s.mesh;
  std::vector<std::uint32_t> index(m.number_of_vertices() + m.number_of_removed_vertices(), 0);
  for (auto v : m.vertices()) {
    index[v.idx()] = static_cast<std::uint32_t>(r.points.size());
    const auto& p = m.point(v);
    r.points.push_back({p.x(), p.y(), p.z()});
  }
  auto [labels, has_labels] = m.property_map<Surface_mesh::Face_index, int>(face_label_property);
  for (auto f : m.faces()) {
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m))
      if (k < 3)
        t[k++] = index[v.idx()];
    r.triangles.push_back(t);
    r.labels.push_back(has_labels ? labels[f] : wall_label);
  }
  return r;
}

Render_mesh to_render_mesh(const volume::Volume_mesh& v) {
  Render_mesh r;
  r.points = v.points;
  r.triangles = v.boundary_faces;
  r.labels = v.boundary_labels;
  return r;
}

std::string views_png(const Render_mesh& mesh, int px) {
  Render_parameters p;
  p.size_px = px;
  p.draw_edges = mesh.triangles.size() < 20000;
  const Rgb_picture pic = side_by_side(
      {render_surface(mesh, View::anterior, p), render_surface(mesh, View::lateral, p), render_surface(mesh, View::superior, p)});
  return io::encode_png(pic.rgb.data(), pic.width, pic.height, 3);
}

/// Keeps the component with the most faces (3.3); returns how many were dropped.
std::size_t keep_largest(Surface_mesh& mesh) {
  auto component = mesh.add_property_map<Surface_mesh::Face_index, std::size_t>("f:cc_tmp", 0).first;
  const std::size_t before = PMP::connected_components(mesh, component);
  mesh.remove_property_map(component);
  if (before <= 1)
    return 0;
  PMP::keep_largest_connected_components(mesh, 1);
  mesh.collect_garbage();
  return before - 1;
}

struct Stage_scope {
  Stage_record& record;
  Logger& logger;
  Stopwatch clock;
  Stage_scope(Stage_record& r, Logger& l, int index) : record(r), logger(l) {
    record.ran = true;
    logger.info("[" + std::to_string(index + 1) + "/" + std::to_string(stage_count) + "] " + record.name + " ...");
  }
  void done(const std::string& summary) {
    record.ok = true;
    record.seconds = clock.seconds();
    record.peak_memory_mb = static_cast<double>(peak_memory_bytes()) / (1024.0 * 1024.0);
    record.summary = summary;
    logger.progress_end();
    logger.info("      " + record.name + " done in " + fmt(record.seconds, 3) + " s: " + summary);
  }
};

void check_surface_or_throw(const Surface_mesh& mesh, const std::string& what, surface::Surface_report& report) {
  surface::Check_parameters cp;
  report = surface::check_surface(mesh, cp);
  if (!report.valid()) {
    std::string first = report.problems.empty() ? "" : ": " + report.problems.front();
    throw Algorithm_failure(what + " is not a valid closed 2-manifold surface" + first);
  }
}

} // namespace

Run_result run_pipeline(const Pipeline_config& config, const Run_options& options, Logger& logger) {
  Run_result result;
  const fs::path out(config.output);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec)
    throw Io_error("cannot create the output folder '" + out.string() + "': " + ec.message());
  for (int i = 0; i < stage_count; ++i) {
    Stage_record record;
    record.name = stage_name(Stage(i));
    result.stages.push_back(record);
  }
  auto path_of = [&](Stage s) { return out / stage_file(s); };
  auto runs = [&](Stage s) { return int(s) >= int(options.from) && int(s) <= int(options.to); };
  // --from STAGE reads the file of the stage that feeds it (required) and, for the report, the
  // files of the stages before that when they exist.
  const Stage feeder = options.from == Stage::volume  ? (config.remesh.enabled ? Stage::remesh : Stage::cap)
                       : options.from == Stage::report ? Stage::volume
                       : options.from == Stage::segment ? Stage::segment
                                                        : Stage(int(options.from) - 1);
  auto needs = [&](Stage s) {
    return int(s) < int(options.from) && (s == feeder || fs::exists(out / stage_file(s)));
  };

  // Everything the report shows, filled as stages run (or from the kept files on --from).
  image::Any_image input;
  image::Label_image labels;
  bool have_labels = false;
  Labelled_surface<Surface_mesh> raw, smoothed, improved, capped, remeshed;
  bool have_raw = false, have_smoothed = false, have_improved = false, have_capped = false, have_remeshed = false;
  // The surface the volume mesher fills: the capped one, or the remeshed one when remesh is on.
  auto volume_input = [&]() -> const Labelled_surface<Surface_mesh>& { return have_remeshed ? remeshed : capped; };
  volume::Volume_mesh mesh;
  bool have_mesh = false;
  nlohmann::json json;
  json["config"] = config_to_json(config);
  std::vector<Check_line> checks;
  std::string failure;
  Stage failed_stage = Stage::report;
  surface::Surface_report capped_report;
  volume::Volume_check_report volume_report;
  volume::Volume_quality_report vq;
  double size_mm = config.volume.size;

  bool have_input = false;
  auto fail_here = [&](Stage s, const std::exception& e) {
    failed_stage = s;
    failure = std::string("stage '") + stage_name(s) + "': " + e.what();
    logger.progress_end();
  };

  try {
    // The input image is always read: the report shows it, and the label image needs its grid.
    input = io::read_image(config.input);
    have_input = true;

    // ---- segment ---------------------------------------------------------------------------------
    if (runs(Stage::segment)) {
      Stage_scope scope(result.stages[0], logger, 0);
      try {
        std::string summary;
        if (config.segment.input_is_labels) {
          labels = image::to_labels(input, config.input);
          if (config.segment.label > 0)
            for (auto& v : labels.values())
              v = v == config.segment.label ? 1 : 0;
          else
            for (auto& v : labels.values())
              v = v ? 1 : 0;
          summary = "input is a label image";
        } else {
          segment::Segment_parameters sp;
          sp.operations = segment::parse_operations(config.segment.operations);
          const std::string& mode = config.segment.normalise;
          sp.normalize.mode = mode == "percentiles"  ? segment::Normalize_mode::percentiles
                              : mode == "type_range" ? segment::Normalize_mode::type_range
                              : mode == "window"     ? segment::Normalize_mode::window
                                                     : segment::Normalize_mode::data_range;
          sp.normalize.low = config.segment.window[0];
          sp.normalize.high = config.segment.window[1];
          sp.normalize.low_percentile = config.segment.low_percentile;
          sp.normalize.high_percentile = config.segment.high_percentile;
          sp.contrast.iterations = config.segment.contrast_iterations;
          sp.automatic = config.segment.automatic;
          // Voxel seeds are indices of the input file: given to the grow step in world mm, so that
          // a crop before it does not move them.
          for (const auto& s : config.segment.seeds) {
            segment::Seed seed;
            seed.units = segment::Seed::Units::mm;
            seed.position = s.voxel ? input.geometry().index_to_world(image::Vec3{s.position[0], s.position[1], s.position[2]})
                                    : image::Vec3{s.position[0], s.position[1], s.position[2]};
            seed.i_min = s.i_min;
            seed.opening = s.opening;
            sp.grow.seeds.push_back(seed);
          }
          sp.grow.alpha = config.segment.alpha;
          sp.grow.i_min = config.segment.i_min;
          sp.grow.i_max = config.segment.i_max;
          sp.grow.opening = config.segment.opening;
          if (config.segment.binarize)
            sp.binarize = segment::Binarize_parameters{(*config.segment.binarize)[0], (*config.segment.binarize)[1]};
          sp.filter.iterations = config.segment.filter_iterations;
          if (config.segment.crop_low) {
            segment::Crop_parameters crop;
            crop.box.units = segment::Crop_box::Units::voxels;
            crop.box.low = *config.segment.crop_low;
            crop.box.high = *config.segment.crop_high;
            sp.crop = crop;
          }
          if (!config.segment.paint_file.empty())
            sp.paint = segment::read_paint_file(config.segment.paint_file);
          auto seg = segment::run_segmentation(input, sp, logger);
          labels = std::move(seg.labels);
          for (const auto& line : seg.log)
            logger.verbose("      " + line);
          if (seg.automatic)
            json["segment"]["automatic"] = true;
          summary = seg.log.empty() ? "" : seg.log.back();
        }
        std::size_t inside = 0;
        for (auto v : labels.values())
          inside += v != 0;
        if (inside == 0)
          throw Invalid_input("the segmentation is empty (no voxel inside the vessel): check the seeds and the range");
        io::write_image(path_of(Stage::segment), labels);
        have_labels = true;
        json["segment"]["inside_voxels"] = inside;
        json["segment"]["volume_mm3"] = double(inside) * labels.geometry().voxel_volume();
        scope.done(std::to_string(inside) + " voxels inside (" + fmt(double(inside) * labels.geometry().voxel_volume()) +
                   " mm^3)");
      } catch (const std::exception& e) {
        fail_here(Stage::segment, e);
        throw;
      }
    } else if (needs(Stage::segment)) {
      labels = image::to_labels(io::read_image(path_of(Stage::segment)), path_of(Stage::segment).string());
      have_labels = true;
    }

    // ---- tessellate ------------------------------------------------------------------------------
    if (runs(Stage::tessellate)) {
      Stage_scope scope(result.stages[1], logger, 1);
      try {
        surface::Direct_tessellation_parameters tp;
        tp.label = 1;
        tp.four_triangles = config.tessellate.four_triangles;
        surface::Direct_tessellation_statistics ts;
        surface::tessellate_direct_mesh(labels, raw.mesh, tp, &ts);
        face_labels(raw.mesh);
        raw.names[wall_label] = "wall";
        const std::size_t dropped = keep_largest(raw.mesh);
        surface::Surface_report r;
        check_surface_or_throw(raw.mesh, "the tessellated surface", r);
        io::write_surface(path_of(Stage::tessellate), raw);
        have_raw = true;
        scope.done(std::to_string(raw.mesh.number_of_faces()) + " triangles from " + std::to_string(ts.voxel_faces) +
                   " voxel faces" + (dropped ? ", " + std::to_string(dropped) + " smaller components dropped" : ""));
      } catch (const std::exception& e) {
        fail_here(Stage::tessellate, e);
        throw;
      }
    } else if (needs(Stage::tessellate)) {
      raw = io::read_surface(path_of(Stage::tessellate));
      have_raw = true;
    }

    // ---- smooth ----------------------------------------------------------------------------------
    if (runs(Stage::smooth)) {
      Stage_scope scope(result.stages[2], logger, 2);
      try {
        smoothed = raw;
        std::string summary = "disabled";
        if (config.smooth.enabled) {
          smooth::Smoothing_parameters sp;
          sp.iterations = config.smooth.iterations;
          sp.lambda = config.smooth.lambda;
          sp.mu = config.smooth.mu;
          sp.sphere_scale_lambda = sp.sphere_scale_mu = config.smooth.sphere_scale;
          sp.keep_valid = config.smooth.untangle;
          const auto st = smooth::smooth_surface(smoothed.mesh, sp, logger);
          summary = std::to_string(st.iterations) + " lambda|mu iterations, mean displacement " +
                    fmt(st.mean_displacement) + " mm, max " + fmt(st.max_displacement) + " mm";
          const auto& ut = st.guard;
          if (st.guarded && ut.new_pairs + ut.new_degenerate > 0) {
            summary += "; untangled " + std::to_string(ut.new_pairs) + " self-intersecting pairs, " +
                       std::to_string(ut.new_degenerate) + " degenerate faces by moving " +
                       std::to_string(ut.moved_vertices) + " vertices back toward the raw surface (" +
                       std::to_string(ut.rounds) + " rounds)";
            json["smooth"]["untangle"] = {{"pairs", ut.new_pairs}, {"degenerate", ut.new_degenerate},
                                          {"moved_vertices", ut.moved_vertices}, {"rounds", ut.rounds},
                                          {"reverted_region", ut.reverted_region}, {"reverted_all", ut.reverted_all}};
          }
        }
        surface::Surface_report r;
        check_surface_or_throw(smoothed.mesh, "the smoothed surface", r);
        io::write_surface(path_of(Stage::smooth), smoothed);
        have_smoothed = true;
        scope.done(summary);
      } catch (const std::exception& e) {
        fail_here(Stage::smooth, e);
        throw;
      }
    } else if (needs(Stage::smooth)) {
      smoothed = io::read_surface(path_of(Stage::smooth));
      have_smoothed = true;
    }

    // ---- improve ---------------------------------------------------------------------------------
    if (runs(Stage::improve)) {
      Stage_scope scope(result.stages[3], logger, 3);
      try {
        improved = smoothed;
        std::string summary = "disabled";
        if (config.improve.enabled) {
          improve::Improve_parameters ip;
          ip.edge_ratio_tolerance = config.improve.edge_ratio_tolerance;
          ip.max_normal_turn_degrees = config.improve.max_normal_turn_degrees;
          ip.centroid_passes = config.improve.centroid_passes;
          const auto st = improve::improve_surface(improved.mesh, ip, logger);
          summary = std::to_string(st.collapses()) + " collapses, " + std::to_string(st.swaps()) + " swaps, " +
                    std::to_string(st.moves()) + " centroid moves; " + std::to_string(st.faces_before) + " -> " +
                    std::to_string(st.faces_after) + " triangles";
          json["improve"]["statistics"] = improve::to_string(st);
        }
        surface::Surface_report r;
        check_surface_or_throw(improved.mesh, "the improved surface", r);
        io::write_surface(path_of(Stage::improve), improved);
        have_improved = true;
        scope.done(summary);
      } catch (const std::exception& e) {
        fail_here(Stage::improve, e);
        throw;
      }
    } else if (needs(Stage::improve)) {
      improved = io::read_surface(path_of(Stage::improve));
      have_improved = true;
    }

    // ---- cut and cap -----------------------------------------------------------------------------
    if (runs(Stage::cap)) {
      Stage_scope scope(result.stages[4], logger, 4);
      try {
        capped = improved;
        std::size_t cuts = 0;
        for (const auto& at : config.cap.cuts) {
          (void)cut::cut_by_geodesic_contour(capped, Point_3(at[0], at[1], at[2]), std::nullopt, {}, logger);
          ++cuts;
        }
        std::string skipped;
        if (config.cap.end_diameters > 0) {
          // Ends narrower than min_end_diameter_edges mean edge lengths (a voxel spike, a branch stub)
          // would give caps of a few triangles: they are left closed (the rule lives in the cut stage).
          cut::Cut_params cp;
          cp.min_end_diameter_edges = config.cap.min_end_diameter_edges;
          const auto ends = cut::cut_vessel_ends(capped, config.cap.end_diameters, cp, logger);
          cuts += ends.cut;
          nlohmann::json jends = nlohmann::json::array();
          for (const auto& e : ends.ends)
            jends.push_back({{"at", {e.end_point.x(), e.end_point.y(), e.end_point.z()}},
                             {"diameter_mm", e.diameter},
                             {"outcome", e.outcome == cut::End_outcome::cut                 ? "cut"
                                         : e.outcome == cut::End_outcome::too_narrow        ? "too narrow"
                                         : e.outcome == cut::End_outcome::branch_too_short  ? "branch too short"
                                         : e.outcome == cut::End_outcome::not_separating    ? "not separating"
                                                                                            : "removed by an earlier cut"}});
          json["cap"]["ends"] = jends;
          json["cap"]["min_end_diameter_mm"] = ends.min_tip_diameter;
          const std::size_t left = ends.ends.size() - ends.cut;
          if (left)
            skipped = " (" + std::to_string(left) + " of " + std::to_string(ends.ends.size()) + " ends left closed: " +
                      std::to_string(ends.too_narrow) + " narrower than " + fmt(ends.min_tip_diameter) + " mm, " +
                      std::to_string(ends.branch_too_short) + " too short, " + std::to_string(ends.not_separating) +
                      " not separating, " + std::to_string(ends.overlaps_previous) + " removed earlier)";
        }
        const auto caps = cut::cap_holes(capped, {}, false, logger);
        cut::Label_order_params order;
        if (config.cap.inlet > 0)
          order.inlet = config.cap.inlet;
        cut::order_cap_labels(capped, order);
        check_surface_or_throw(capped.mesh, "the capped surface", capped_report);
        io::write_surface(path_of(Stage::cap), capped);
        cut::write_label_sidecar(cut::label_sidecar_path(path_of(Stage::cap)), capped, path_of(Stage::cap).filename().string());
        have_capped = true;
        if (caps.capped == 0)
          throw Algorithm_failure("no vessel end was cut and capped: the mesh would have no inlet or outlet "
                                  "(set cap.end_diameters or cap.cuts)");
        scope.done(std::to_string(cuts) + " cuts, " + std::to_string(caps.capped) + " planar caps" + skipped);
      } catch (const std::exception& e) {
        fail_here(Stage::cap, e);
        throw;
      }
    } else if (needs(Stage::cap)) {
      capped = io::read_surface(path_of(Stage::cap));
      // The names travel in the sidecar (the .vtp keeps the ids).
      if (fs::exists(cut::label_sidecar_path(path_of(Stage::cap))))
        for (const auto& l : cut::read_label_sidecar(cut::label_sidecar_path(path_of(Stage::cap))))
          capped.names[l.id] = l.name;
      capped_report = surface::check_surface(capped.mesh, {});
      have_capped = true;
    }

    // ---- remesh (section 4; off unless remesh.enabled) ---------------------------------------------
    auto read_labelled = [&](const fs::path& file) {
      auto s = io::read_surface(file);
      // The names travel in the sidecar (the .vtp keeps the ids).
      if (fs::exists(cut::label_sidecar_path(file)))
        for (const auto& l : cut::read_label_sidecar(cut::label_sidecar_path(file)))
          s.names[l.id] = l.name;
      return s;
    };
    // The remesh stage's size: remesh.size, or the mean edge length of the capped surface; and its
    // graded size field (when remesh.curvature or remesh.across_diameter asks for one), which the
    // volume mesher also gets (built again from the capped surface on --from volume).
    auto remesh_size = [&]() {
      double h = config.remesh.size;
      if (!(h > 0)) {
        double total = 0;
        for (auto e : capped.mesh.edges())
          total += std::sqrt(CGAL::squared_distance(capped.mesh.point(capped.mesh.vertex(e, 0)),
                                                    capped.mesh.point(capped.mesh.vertex(e, 1))));
        h = total / double(std::max<std::size_t>(1, capped.mesh.number_of_edges()));
      }
      return h;
    };
    const bool graded = config.remesh.enabled && (config.remesh.curvature > 0 || config.remesh.across_diameter > 0);
    std::string field_text = "uniform";
    auto build_field = [&](double h) {
      const auto& rc = config.remesh;
      sizing::Size_field_parameters sp;
      sp.background_size_mm = h;
      sp.curvature_fraction = rc.curvature;
      sp.elements_across_diameter = rc.across_diameter;
      sp.gradation = rc.gradation;
      sp.min_size_rel = rc.min_size_rel;
      const auto sf = sizing::build_size_field(capped, sp);
      field_text = "size field " + fmt(sf.statistics.min_vertex_size) + ".." + fmt(sf.statistics.max_vertex_size) +
                   " mm at the capped surface's vertices";
      json["remesh"]["size_field"] = {{"background_mm", h},
                                      {"min_vertex_mm", sf.statistics.min_vertex_size},
                                      {"max_vertex_mm", sf.statistics.max_vertex_size},
                                      {"mean_vertex_mm", sf.statistics.mean_vertex_size},
                                      {"curvature_vertices", sf.statistics.curvature_vertices},
                                      {"radius_vertices", sf.statistics.radius_vertices}};
      return Size_field_function(sf.function());
    };
    Size_field_function volume_field;
    if (runs(Stage::remesh)) {
      Stage_scope scope(result.stages[5], logger, 5);
      try {
        std::string summary = "disabled (remesh.enabled = false): the volume mesher fills the capped surface";
        if (config.remesh.enabled) {
          const double h = remesh_size();
          remesh::Remesh_parameters rp;
          rp.placement = config.remesh.placement == "linear" ? remesh::Placement::linear : remesh::Placement::quadratic;
          const auto& rc = config.remesh;
          features::Feature_parameters fp;
          fp.ridge_angle_deg = rc.ridge_angle;
          remesh::Size_function field = remesh::uniform_size(h);
          if (graded) {
            volume_field = build_field(h);
            field = volume_field;
          }
          // below 180 degrees: the ridges' small patches merged at this size, lines inside a patch dropped
          features::Feature_set fset;
          if (rc.ridge_angle >= 180.0) {
            fset = remesh::label_features(capped);
          } else {
            auto simplified = remesh::simplify_features(capped, features::detect_features(capped, fp), field);
            logger.info("remesh: " + remesh::to_string(simplified.statistics));
            fset = std::move(simplified.features);
          }
          auto r = remesh::remesh_surface(capped, fset, field, rp, logger);
          remeshed = std::move(r.surface);
          remeshed.names = capped.names;
          surface::Surface_report rr;
          check_surface_or_throw(remeshed.mesh, "the remeshed surface", rr);
          io::write_surface(path_of(Stage::remesh), remeshed);
          cut::write_label_sidecar(cut::label_sidecar_path(path_of(Stage::remesh)), remeshed,
                                   path_of(Stage::remesh).filename().string());
          have_remeshed = true;
          summary = std::to_string(capped.mesh.number_of_faces()) + " -> " + std::to_string(remeshed.mesh.number_of_faces()) +
                    " triangles at size " + fmt(h) + " mm (" + field_text + ", " + config.remesh.placement + " placement, " +
                    std::to_string(r.statistics.patches) + " patches, " + std::to_string(r.statistics.lines) +
                    " lines at ridge angle " + fmt(rc.ridge_angle) + " deg)";
          json["remesh"]["statistics"] = remesh::to_string(r.statistics);
        }
        scope.done(summary);
      } catch (const std::exception& e) {
        fail_here(Stage::remesh, e);
        throw;
      }
    } else if (needs(Stage::remesh) && config.remesh.enabled) {
      remeshed = read_labelled(path_of(Stage::remesh));
      have_remeshed = true;
    }

    // ---- volume ----------------------------------------------------------------------------------
    if (runs(Stage::volume)) {
      Stage_scope scope(result.stages[6], logger, 6);
      try {
        if (!options.mesher)
          throw Invalid_input("no volume mesher is bound (build with a mesher)");
        if (!(size_mm > 0)) {
          double total = 0;
          for (auto e : volume_input().mesh.edges())
            total += std::sqrt(CGAL::squared_distance(volume_input().mesh.point(volume_input().mesh.vertex(e, 0)),
                                                      volume_input().mesh.point(volume_input().mesh.vertex(e, 1))));
          size_mm = total / std::max<std::size_t>(1, volume_input().mesh.number_of_edges());
        }
        std::string summary;
        if (graded && !volume_field && have_capped)
          volume_field = build_field(remesh_size());
        mesh = options.mesher(volume_input(), config.volume, size_mm, volume_field, summary, logger);
        volume::Check_volume_parameters cp;
        const std::string& want = config.volume.conformity;
        cp.conformity = want == "identical"    ? volume::Conformity_requirement::identical
                        : want == "conforming" ? volume::Conformity_requirement::conforming
                        : want == "approximate" || config.volume.mesher == "mesh3"
                            ? volume::Conformity_requirement::approximate
                        : config.volume.keep_surface ? volume::Conformity_requirement::identical
                                                     : volume::Conformity_requirement::conforming;
        if (cp.conformity == volume::Conformity_requirement::approximate)
          cp.approximation_tolerance = config.volume.approximation_tolerance > 0 ? config.volume.approximation_tolerance : size_mm;
        volume_report = volume::check_volume_mesh(mesh, volume_input().mesh, cp);
        volume::Volume_quality_parameters qp;
        qp.requested_size = size_mm;
        vq = volume::volume_quality(mesh, qp);
        have_mesh = true;
        if (!volume_report.passed()) {
          std::string why;
          for (const auto& c : volume_report.checks)
            if (!c.passed)
              why += (why.empty() ? "" : "; ") + c.name + " (" + c.detail + ")";
          throw Algorithm_failure("the volume mesh failed validation, so no mesh file was written: " + why);
        }
        io::write_volume_mesh(path_of(Stage::volume), mesh);
        io::Volume_write_options mo;
        io::write_volume_mesh(out / "mesh.msh", mesh, mo);
        result.mesh = path_of(Stage::volume);
        scope.done(std::to_string(mesh.number_of_tetrahedra()) + " tetrahedra, " + summary + "; valid");
      } catch (const std::exception& e) {
        fail_here(Stage::volume, e);
        throw;
      }
    } else if (needs(Stage::volume) && runs(Stage::report) && fs::exists(path_of(Stage::volume))) {
      mesh = io::read_volume_mesh(path_of(Stage::volume));
      volume_report = volume::check_volume_mesh(mesh, volume_input().mesh, {});
      vq = volume::volume_quality(mesh, {});
      have_mesh = true;
    }
  } catch (const std::exception& e) {
    if (failure.empty()) // the input could not be read, or a --from file is missing
      failure = std::string("stage '") + stage_name(options.from) + "': " + e.what();
  }

  // ---- report (also after a failure: it says where and why) ----------------------------------------
  if (runs(Stage::report) || !failure.empty()) {
    Stage_scope scope(result.stages[7], logger, 7);
    try {
    Html_report html("cgal_vasc mesh report: " + fs::path(config.input).filename().string());
    const int px = config.report.picture_px;
    // Every picture of the report is also kept as a PNG file under pictures/ (for documents).
    // (the folder is emptied first: no picture of an earlier run survives a failure)
    fs::remove_all(out / "pictures");
    fs::create_directories(out / "pictures");
    auto picture = [&](const std::string& png, const std::string& caption, const std::string& file) {
      html.picture(png, caption);
      Atomic_output_file f(out / "pictures" / file);
      f.stream() << png;
      f.commit();
    };

    // Checks first: a person sees at a glance whether the mesh is good.
    if (!failure.empty())
      checks.push_back({"pipeline completed", false, failure});
    else
      checks.push_back({"pipeline completed", true, "every stage ran"});
    if (have_capped) {
      checks.push_back({"capped surface closed and 2-manifold", capped_report.valid(),
                        std::to_string(capped_report.border_edges) + " border edges, " +
                            std::to_string(capped_report.non_manifold_vertices) + " non-manifold vertices"});
      checks.push_back({"capped surface free of self-intersections (exact predicates)",
                        capped_report.self_intersecting_pairs == 0,
                        std::to_string(capped_report.self_intersecting_pairs) + " intersecting pairs"});
    }
    if (have_mesh)
      for (const auto& c : volume_report.checks)
        checks.push_back({"volume: " + c.name, c.passed, c.detail});
    html.checks(checks);
    nlohmann::json jchecks = nlohmann::json::array();
    for (const auto& c : checks)
      jchecks.push_back({{"name", c.name}, {"pass", c.pass}, {"detail", c.detail}});
    json["checks"] = jchecks;
    json["ok"] = failure.empty();
    if (!failure.empty())
      json["failure"] = failure;

    // Stages: time and memory.
    html.heading("Stages");
    std::vector<std::vector<std::string>> rows;
    nlohmann::json jstages = nlohmann::json::array();
    for (int i = 0; i < stage_count - 1; ++i) {
      const auto& st = result.stages[i];
      const bool failed_here = !failure.empty() && int(failed_stage) == i;
      rows.push_back({st.name, st.ran ? (st.ok ? "PASS" : "FAIL") : (failed_here ? "FAIL" : "kept"),
                      st.ran ? fmt(st.seconds, 3) + " s" : "", st.ran ? fmt(st.peak_memory_mb, 4) + " MB" : "",
                      st.ok && (Stage(i) != Stage::remesh || have_remeshed) ? stage_file(Stage(i)) : "",
                      failed_here ? failure : st.summary});
      jstages.push_back({{"stage", st.name}, {"ran", st.ran}, {"ok", st.ok}, {"seconds", st.seconds},
                         {"peak_memory_mb", st.peak_memory_mb}, {"summary", st.summary}});
    }
    html.table({"stage", "result", "time", "peak memory", "output", "what it did"}, rows);
    json["stages"] = jstages;

    // The input image and its segmentation.
    html.heading("Input image");
    if (!have_input) {
      html.paragraph("the input image " + config.input + " could not be read");
    } else {
      const auto sum = io::summarize_image(input);
      const auto& g = sum.geometry;
      html.table({"file", "voxel type", "dimensions", "spacing (mm)", "value range", "mean"},
                 {{config.input, image::voxel_type_name(sum.voxel_type),
                   std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) + " x " + std::to_string(g.dims[2]),
                   fmt(g.spacing[0]) + " x " + fmt(g.spacing[1]) + " x " + fmt(g.spacing[2]),
                   fmt(sum.min) + " .. " + fmt(sum.max), fmt(sum.mean)}});
      json["input"] = {{"file", config.input},
                       {"dims", {g.dims[0], g.dims[1], g.dims[2]}},
                       {"spacing", {g.spacing[0], g.spacing[1], g.spacing[2]}},
                       {"min", sum.min},
                       {"max", sum.max}};
      try {
        io::Mip_parameters mp;
        mp.size_px = 3 * px / 2;
        const bool same_grid = have_labels && labels.geometry().dims == g.dims;
        const auto mip = io::mip_picture(input, same_grid ? &labels : nullptr, mp);
        picture(io::encode_png(mip),
                same_grid ? "maximum-intensity projections along i, j, k with the segmentation outlined"
                          : "maximum-intensity projections along i, j, k",
                "mip.png");
        if (have_labels && !same_grid) {
          const auto lm = io::mip_picture(labels, nullptr, mp);
          picture(io::encode_png(lm), "projections of the (cropped) segmentation", "mip_labels.png");
        }
      } catch (const Error& e) {
        html.paragraph(std::string("projection not drawn: ") + e.what());
      }
    }

    // Surfaces at each stage.
    html.heading("Surfaces, from the front (anterior), the left side and above");
    const std::pair<const char*, Labelled_surface<Surface_mesh>*> surfaces[] = {
        {"raw tessellation", have_raw ? &raw : nullptr},
        {"smoothed", have_smoothed ? &smoothed : nullptr},
        {"improved", have_improved ? &improved : nullptr},
        {"cut and capped (colours = boundary labels)", have_capped ? &capped : nullptr},
        {"remeshed (section 4)", have_remeshed ? &remeshed : nullptr}};
    const char* surface_pictures[] = {"surface_raw.png", "surface_smoothed.png", "surface_improved.png",
                                      "surface_capped.png", "surface_remeshed.png"};
    for (std::size_t i = 0; i < std::size(surface_pictures); ++i)
      if (const auto* s = surfaces[i].second)
        picture(views_png(to_render_mesh(*s), px),
                std::string(surfaces[i].first) + ": " + std::to_string(s->mesh.number_of_faces()) + " triangles",
                surface_pictures[i]);
    if (have_mesh)
      picture(views_png(to_render_mesh(mesh), px),
              "volume mesh boundary: " + std::to_string(mesh.number_of_tetrahedra()) + " tetrahedra", "mesh.png");

    // Fidelity: how far smoothing and improvement moved the wall from the segmentation's voxel surface.
    if (have_raw && (have_smoothed || have_improved)) {
      html.heading("Surface fidelity (against the voxel-face surface of the segmentation)");
      quality::Fidelity_parameters fp;
      fp.voxel_size = have_labels ? labels.geometry().min_spacing() : 1.0;
      std::vector<std::vector<std::string>> frows;
      for (const auto& [name, s] : {std::pair<const char*, Labelled_surface<Surface_mesh>*>{"smoothed", have_smoothed ? &smoothed : nullptr},
                                    std::pair<const char*, Labelled_surface<Surface_mesh>*>{"improved", have_improved ? &improved : nullptr}}) {
        if (!s)
          continue;
        const auto f = quality::measure_fidelity(s->mesh, raw.mesh, fp);
        frows.push_back({name, fmt(f.a_to_b.mean) + " mm (" + fmt(f.a_to_b.mean / fp.voxel_size) + " vox)",
                         fmt(f.a_to_b.p95) + " mm (" + fmt(f.a_to_b.p95 / fp.voxel_size) + " vox)",
                         fmt(f.hausdorff) + " mm (" + fmt(f.hausdorff / fp.voxel_size) + " vox)",
                         fmt(f.volume_change_percent, 3) + " %"});
        json["fidelity"][name] = nlohmann::json::parse(quality::to_json(f));
      }
      html.table({"surface", "mean distance", "95th percentile", "symmetric Hausdorff", "volume change"}, frows);
      html.paragraph("The voxel-face surface is the segmentation's boundary itself; the paper claims smoothing keeps every "
                     "point within half a voxel of the iso-surface, which lies within half a voxel of it.");
    }

    // Quality histograms.
    html.heading("Element quality");
    html.begin_row();
    auto max_angles = [](const Surface_mesh& m) {
      std::vector<double> out;
      out.reserve(m.number_of_faces());
      for (auto f : m.faces()) {
        std::array<Point_3, 3> p;
        int k = 0;
        for (auto v : CGAL::vertices_around_face(m.halfedge(f), m))
          if (k < 3)
            p[k++] = m.point(v);
        double worst = 0;
        for (int i = 0; i < 3; ++i) {
          const Vector_3 a = p[(i + 1) % 3] - p[i], b = p[(i + 2) % 3] - p[i];
          const double c = a * b / std::sqrt(a.squared_length() * b.squared_length());
          worst = std::max(worst, std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI);
        }
        out.push_back(worst);
      }
      return out;
    };
    for (const auto& [name, s] : surfaces)
      if (s && (s == &raw || s == &capped || s == &improved || s == &remeshed)) {
        auto h = make_histogram(max_angles(s->mesh), 60, 180, 24, std::string("maximum angle: ") + name, "degrees");
        h.bad_above = 150;
        html.svg(histogram_svg(h));
      }
    if (have_mesh && !vq.dihedral_histogram.empty()) {
      Histogram h;
      h.title = "volume: dihedral angles";
      h.x_label = "degrees";
      const std::size_t bins = vq.dihedral_histogram.size();
      for (std::size_t b = 0; b <= bins; ++b)
        h.edges.push_back(180.0 * double(b) / double(bins));
      for (auto c : vq.dihedral_histogram)
        h.counts.push_back(double(c));
      h.bad_below = 10;
      h.bad_above = 165;
      html.svg(histogram_svg(h));
    }
    html.end_row();
    if (have_mesh) {
      html.table({"tetrahedra", "points", "min dihedral", "max dihedral", "slivers (< 10 deg)", "slivers on the wall",
                  "mean edge / size", "volume (mm^3)"},
                 {{std::to_string(vq.tetrahedra), std::to_string(vq.points), fmt(vq.min_dihedral) + " deg",
                   fmt(vq.max_dihedral) + " deg", std::to_string(vq.slivers), std::to_string(vq.slivers_with_wall_face),
                   fmt(vq.mean_size_ratio), fmt(vq.total_volume, 6)}});
      json["volume_quality"] = nlohmann::json::parse(volume::to_json(vq));
      json["volume_check"] = nlohmann::json::parse(volume::to_json(volume_report));
    }

    // Boundary labels.
    if (have_capped) {
      html.heading("Boundary labels");
      std::vector<std::vector<std::string>> lrows;
      nlohmann::json jl = nlohmann::json::array();
      for (const auto& l : cut::label_infos(capped)) {
        lrows.push_back({std::to_string(l.id), l.name, std::to_string(l.faces), fmt(l.area, 5),
                         fmt(l.equivalent_diameter, 4),
                         "(" + fmt(l.centroid[0], 4) + ", " + fmt(l.centroid[1], 4) + ", " + fmt(l.centroid[2], 4) + ")",
                         "(" + fmt(l.normal[0], 3) + ", " + fmt(l.normal[1], 3) + ", " + fmt(l.normal[2], 3) + ")"});
        jl.push_back({{"id", l.id}, {"name", l.name}, {"faces", l.faces}, {"area_mm2", l.area},
                      {"equivalent_diameter_mm", l.equivalent_diameter}, {"centroid", l.centroid}, {"normal", l.normal}});
      }
      html.table({"id", "name", "faces", "area (mm^2)", "equiv. diameter (mm)", "centroid (mm)", "normal"}, lrows);
      json["labels"] = jl;
    }

    {
      Atomic_output_file f(out / "report.html");
      f.stream() << html.html();
      f.commit();
    }
    {
      Atomic_output_file f(out / "report.json");
      f.stream() << json.dump(2) << '\n';
      f.commit();
    }
    result.report_html = out / "report.html";
    result.report_json = out / "report.json";
    scope.done("report.html, report.json");
    } catch (const std::exception& e) {
      // A report that cannot be drawn must not hide why the pipeline stopped.
      if (failure.empty())
        throw;
      failure += std::string(" (and the report could not be written: ") + e.what() + ")";
    }
  }

  if (!failure.empty())
    throw Error(failure);
  result.ok = true;
  return result;
}

} // namespace cgal_vasc::pipeline
