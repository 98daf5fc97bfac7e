// vasc volume (surface -> tetrahedral mesh with TetGen, CGAL Mesh_3 or our advancing front),
// the volume part of vasc check, and vasc bench volume (TetGen and CGAL Mesh_3 side by side).
#include "command.h"
#include "volume_check_command.h"

#include <cgal_vasc/aft/advancing_front_mesh.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/io/volume_io.h>
#include <cgal_vasc/remesh/remesh_surface.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/volume/bench_volume.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/isolated_run.h>
#include <cgal_vasc/volume/mesh3_mesher.h>
#include <cgal_vasc/volume/test_surfaces.h>
#include <cgal_vasc/volume/volume_quality.h>
#include <cgal_vasc/aft/tetgen_cavity_filler.h>
#ifdef CGAL_VASC_HAVE_TETGEN
#include <cgal_vasc/volume/tetgen_mesher.h>
#endif

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <iomanip>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace {


using namespace cgal_vasc;
using namespace cgal_vasc::volume;

// ---- inputs ---------------------------------------------------------------------------------------

/// A surface file and the label names of its sidecar `<surface>.labels.json` (the cut stage's).
Labelled_surface<> read_labelled_surface(const std::string& file) {
  auto s = io::read_surface(file);
  const auto side = cut::label_sidecar_path(file);
  if (fs::exists(side))
    for (const auto& l : cut::read_label_sidecar(side))
      if (!l.name.empty())
        s.names[l.id] = l.name;
  return s;
}

/// The same surface with every triangle reversed (labels and names kept).
Labelled_surface<> reversed(const Labelled_surface<>& s, const std::string& file) {
  auto soup = io::soup_from_surface(s);
  for (auto& t : soup.triangles)
    std::swap(t[1], t[2]);
  return io::surface_from_soup(soup, file + " (reoriented)");
}

/// Refuses what no mesher can take, naming the file and the defect: open, non-manifold,
/// self-intersecting (exact predicates), degenerate faces; an inward surface is reversed only
/// with `reorient`.
void check_input_surface(Labelled_surface<>& s, const std::string& file, bool reorient, bool self_intersections,
                         Logger& log) {
  surface::Check_parameters p;
  p.self_intersections = self_intersections;
  const auto r = surface::check_surface(s.mesh, p);
  auto first = [&r]() { return r.problems.empty() ? std::string() : " (" + r.problems.front() + ")"; };
  if (r.faces == 0)
    throw Invalid_input(file + ": the surface has no triangles");
  if (!r.closed())
    throw Invalid_input(file + ": the surface is open (" + std::to_string(r.border_edges) + " border edges in " +
                        std::to_string(r.boundary_loops) + " loops): cap it first (vasc cap)");
  if (!r.manifold())
    throw Invalid_input(file + ": the surface is not 2-manifold (" + std::to_string(r.non_manifold_vertices) +
                        " non-manifold vertices)" + first());
  if (r.self_intersecting_pairs > 0)
    throw Invalid_input(file + ": the surface self-intersects (" + std::to_string(r.self_intersecting_pairs) +
                        " pairs of intersecting triangles, exact predicates)" + first());
  if (r.degenerate_faces > 0)
    throw Invalid_input(file + ": the surface has " + std::to_string(r.degenerate_faces) +
                        " degenerate (zero-area) triangles" + first());
  if (r.inward_components > 0) {
    if (!reorient)
      throw Invalid_input(file + ": the surface is inward-oriented (" + std::to_string(r.inward_components) +
                          " of " + std::to_string(r.components) +
                          " components; VMTK's STL surfaces are): pass --reorient to reverse it");
    s = reversed(s, file);
    surface::Check_parameters quick;
    quick.self_intersections = false;
    const auto again = surface::check_surface(s.mesh, quick);
    if (again.inward_components > 0)
      throw Invalid_input(file + ": the components are nested inconsistently; reversing every triangle does not orient "
                                 "them outward");
    log.info(file + ": inward-oriented, reversed (--reorient)");
  }
  const auto labels = s.mesh.property_map<Surface_mesh::Face_index, int>(face_label_property);
  if (labels.second)
    for (auto f : s.mesh.faces())
      if (labels.first[f] <= 0)
        throw Invalid_input(file + ": face " + std::to_string(std::size_t(f)) + " has label " +
                            std::to_string(labels.first[f]) + " (boundary labels must be > 0; wall = 1)");
}

double mean_edge_length(const Surface_mesh& m) {
  double total = 0.0;
  for (auto e : m.edges()) {
    const auto& a = m.point(m.vertex(e, 0));
    const auto& b = m.point(m.vertex(e, 1));
    total += std::sqrt(CGAL::squared_distance(a, b));
  }
  return m.number_of_edges() ? total / double(m.number_of_edges()) : 0.0;
}

double bbox_diagonal(const Surface_mesh& m) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (auto v : m.vertices())
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], m.point(v)[d]);
      hi[d] = std::max(hi[d], m.point(v)[d]);
    }
  double s = 0.0;
  for (int d = 0; d < 3; ++d)
    s += (hi[d] - lo[d]) * (hi[d] - lo[d]);
  return std::sqrt(s);
}

std::string fmt(double x, int precision = 4) {
  std::ostringstream s;
  s.precision(precision);
  s << x;
  return s.str();
}

// ---- running a mesher in a child process with a time limit -------------------------------------------

/// Runs `work` in a forked child (isolated_run.h) so that a time limit holds for every mesher and a
/// crash cannot take vasc down; exception types survive the trip (tag byte in the payload).
/// `note` (optional): a text `work` writes (e.g. the mesher's statistics), carried back from the child.
Volume_mesh run_limited(const std::function<Volume_mesh()>& work, double time_limit, bool isolate,
                        const std::string& what, std::uint64_t* peak_rss, std::string* note = nullptr) {
  if (!isolate)
    return work();
  const auto r = run_isolated(
      [&work, note]() -> std::string {
        try {
          Volume_mesh m = work();
          if (note) { // "N" + 20-digit length + note, then the mesh
            char len[32];
            std::snprintf(len, sizeof len, "%020zu", note->size());
            return "N" + std::string(len) + *note + "M" + serialize_volume_mesh(m);
          }
          return "M" + serialize_volume_mesh(m);
        } catch (const Invalid_input& e) {
          return std::string("I") + e.what();
        } catch (const Resource_error& e) {
          return std::string("R") + e.what();
        } catch (const std::exception& e) {
          return std::string("A") + e.what();
        }
      },
      time_limit);
  if (peak_rss)
    *peak_rss = r.peak_rss_bytes;
  if (r.status == Isolated_result::Status::timed_out)
    throw Algorithm_failure(what + " did not finish within " + fmt(time_limit) + " s (--time-limit)");
  if (r.status != Isolated_result::Status::finished || r.exit_code != 0 || r.payload.empty())
    throw Algorithm_failure(what + " failed: " + (r.message.empty() ? std::string("no result") : r.message));
  std::size_t at = 0;
  if (r.payload[0] == 'N') {
    const std::size_t n = r.payload.size() >= 21 ? std::stoull(r.payload.substr(1, 20)) : 0;
    if (r.payload.size() < 22 + n)
      throw Algorithm_failure(what + " failed: truncated result from the child process");
    if (note)
      *note = r.payload.substr(21, n);
    at = 21 + n;
  }
  const std::string body = r.payload.substr(at + 1);
  switch (r.payload[at]) {
  case 'M': return deserialize_volume_mesh(body);
  case 'I': throw Invalid_input(body);
  case 'R': throw Resource_error(body);
  default: throw Algorithm_failure(body);
  }
}

// ---- vasc volume --------------------------------------------------------------------------------------

struct Volume_cli {
  std::string input, output, mesher =
#ifdef CGAL_VASC_HAVE_TETGEN
      "tetgen";
#else
      "mesh3";
#endif
  double size = 0.0;
  // TetGen
  bool keep_surface = true;
  double radius_edge = 1.414, min_dihedral = 10.0;
  std::string tetgen_switches;
  // Mesh_3
  Mesh3_parameters mesh3;
  bool serial = false, no_perturb = false, no_exude = false;
  // mesh3-image
  std::string label_surface;
  double threshold = std::nan("");
  bool below = false;
  int label = 0;
  // aft
  int improve_passes = 4;
  bool no_tetgen_cavity_fill = false;
  int aft_regions = 1, aft_threads = 0;
  std::string aft_region_split; // "boundary" / "volume" ("": the library's default)
  // common
  double time_limit = 600.0;
  bool in_process = false;
  bool reorient = false;
  bool no_self_intersection_check = false;
  double tolerance = 0.0;
  bool ascii = false;
  int msh_version = 41;
  bool keep_invalid = false;
  bool json = false;
};

image::Label_image read_label_input(const Volume_cli& o) {
  const auto any = io::read_image(o.input);
  image::Label_image labels;
  if (!std::isnan(o.threshold)) {
    const auto f = image::to_float(any);
    labels = image::Label_image(f.geometry(), 0);
    for (std::size_t n = 0; n < f.size(); ++n)
      labels[n] = (o.below ? f[n] < o.threshold : f[n] >= o.threshold) ? 1 : 0;
  } else {
    labels = image::to_labels(any, o.input);
  }
  if (o.label > 0)
    for (auto& v : labels.values())
      v = v == o.label ? 1 : 0;
  return labels;
}

void volume_command(const Volume_cli& o) {
  auto& log = vasc::logger();
  const Stopwatch clock;
  const bool image_form = o.mesher == "mesh3-image";
  if (!(o.mesher == "tetgen" || o.mesher == "mesh3" || image_form || o.mesher == "aft"))
    throw Invalid_input("--mesher must be tetgen, mesh3, mesh3-image or aft, not '" + o.mesher + "'");
#ifndef CGAL_VASC_HAVE_TETGEN
  if (o.mesher == "tetgen")
    throw Invalid_input("--mesher tetgen: this vasc was built without TetGen (CGAL_VASC_WITH_TETGEN, libtet1.5-dev)");
#endif
  if (!io::is_volume_mesh_path(o.output))
    throw Invalid_input(o.output + ": unknown volume mesh format (use .vtu, .msh, .mesh or .ele/.node/.face)");
  if (!(o.size >= 0.0) || !std::isfinite(o.size))
    throw Invalid_input("--size must be >= 0 mm");

  // Inputs: a closed labelled surface (every mesher but mesh3-image, which reads an image and
  // takes an optional labelled surface for the boundary labels).
  Labelled_surface<> surface;
  bool have_surface = false;
  image::Label_image labels;
  if (image_form) {
    labels = read_label_input(o);
    if (!o.label_surface.empty()) {
      surface = read_labelled_surface(o.label_surface);
      check_input_surface(surface, o.label_surface, o.reorient, false, log);
      have_surface = true;
    }
  } else {
    surface = read_labelled_surface(o.input);
    check_input_surface(surface, o.input, o.reorient, !o.no_self_intersection_check, log);
    have_surface = true;
  }
  double size = o.size;
  if (size == 0.0) {
    if (have_surface) {
      size = mean_edge_length(surface.mesh);
    } else {
      const auto& sp = labels.geometry().spacing;
      size = 2.0 * (sp[0] + sp[1] + sp[2]) / 3.0;
    }
    log.info("size: " + fmt(size) + " mm (" +
             (have_surface ? "the surface's mean edge length" : "twice the mean voxel spacing") + "; --size to set)");
  }

  Check_volume_parameters cp;
  std::string summary;
  std::uint64_t peak = 0;
  Volume_mesh mesh;
  const Stopwatch mesh_clock;
  if (o.mesher == "tetgen") {
#ifdef CGAL_VASC_HAVE_TETGEN
    Tetgen_parameters tp;
    tp.keep_surface = o.keep_surface;
    tp.max_radius_edge_ratio = o.radius_edge;
    tp.min_dihedral_angle = o.min_dihedral;
    tp.target_edge_length = size;
    tp.time_limit = o.time_limit;
    tp.isolate = !o.in_process;
    tp.check_self_intersections = false; // done above with the same exact predicates
    tp.extra_switches = o.tetgen_switches;
    Tetgen_statistics st;
    mesh = tetgen_mesh(surface, tp, &st, log);
    peak = st.peak_memory_bytes;
    summary = "TetGen -" + st.switches + (st.surface_kept ? ": surface kept (-Y), boundary = the input triangles"
                                                           : ": surface may be split (no -Y)") +
              ", " + std::to_string(st.steiner_points) + " Steiner points";
    cp.conformity = o.keep_surface ? Conformity_requirement::identical : Conformity_requirement::conforming;
#endif
  } else if (o.mesher == "mesh3" || image_form) {
    Mesh3_parameters mp = o.mesh3;
    mp.size = size;
    mp.parallel = !o.serial;
    mp.perturb = !o.no_perturb;
    mp.exude = !o.no_exude;
    const Labelled_surface<>* source = have_surface ? &surface : nullptr;
    Mesh3_statistics st;
    mesh = run_limited(
        [&]() {
          return image_form ? mesh3_from_image(labels, mp, source, &st, log) : mesh3_from_surface(surface, mp, &st, log);
        },
        o.time_limit, !o.in_process, "CGAL Mesh_3", &peak);
    std::string opt;
    for (auto [on, name] : {std::pair<bool, const char*>{mp.lloyd, "lloyd"}, {mp.odt, "odt"}, {mp.perturb, "perturb"},
                            {mp.exude, "exude"}})
      if (on)
        opt += (opt.empty() ? "" : "+") + std::string(name);
    summary = std::string("CGAL Mesh_3 ") + (image_form ? "image" : "surface") + " form (" +
              (mp.parallel && mesh3_parallel_available() ? "parallel" : "serial") + ", optimisers " +
              (opt.empty() ? "none" : opt) + "): the boundary approximates the " + (image_form ? "image" : "surface");
    cp.conformity = image_form ? Conformity_requirement::report_only : Conformity_requirement::approximate;
    cp.approximation_tolerance = o.tolerance > 0 ? o.tolerance : 0.5 * size;
    // image form with a label surface: labels are the nearest triangle's, not necessarily equal
    cp.require_input_labels = !image_form;
  } else { // aft
    aft::Aft_parameters ap;
    ap.size_mm = size;
    ap.improve_passes = o.improve_passes;
    ap.regions = o.aft_regions;
    ap.threads = o.aft_threads;
    if (!o.aft_region_split.empty())
      ap.region_split_rule = o.aft_region_split == "volume" ? aft::Region_split::volume_median : aft::Region_split::boundary_median;
    ap.check_input = false; // done above
    // Last resort for a cavity neither our star fill nor the retreats could fill (TetGen -pY on the
    // cavity, its result verified exactly by the mesher): the same default as `vasc bench aft`.
    const aft::Tool_cavity_filler last_resort = aft::tool_cavity_filler(o.no_tetgen_cavity_fill);
    ap.cavity_filler = last_resort.filler;
    std::string note;
    mesh = run_limited(
        [&]() {
          aft::Aft_statistics st;
          auto m = aft::advancing_front_mesh(surface.mesh, ap, &st, log);
          m.label_names = surface.names;
          std::ostringstream s;
          s << st.retreats << " retreats, " << st.star_fills << " star fills (" << st.tetrahedra_by_star_fill
            << " tetrahedra), " << st.cavity_fills << " cavity fills by the last-resort filler ("
            << st.tetrahedra_by_cavity_filler << " tetrahedra)";
          if (ap.regions > 1)
            s << "; two regions on " << st.threads_used << " thread" << (st.threads_used == 1 ? "" : "s") << " ("
              << st.region_tetrahedra << " tetrahedra by the regions, " << st.seam_tetrahedra << " by the seam)";
          note = s.str();
          return m;
        },
        o.time_limit, !o.in_process, "the advancing-front mesher", &peak, &note);
    summary = "advancing front: boundary = the input triangles; " + note + "; cavity filler: " + last_resort.name;
    cp.conformity = Conformity_requirement::identical;
  }
  const double mesh_seconds = mesh_clock.seconds();
  if (mesh.label_names.empty() && have_surface)
    mesh.label_names = surface.names;

  // Validate before writing: an invalid mesh never appears under the output name.
  const auto report = have_surface ? check_volume_mesh(mesh, surface.mesh, cp) : check_volume_mesh(mesh, cp);
  Volume_quality_parameters qp;
  qp.requested_size = size;
  const auto quality = volume_quality(mesh, qp);
  io::Volume_write_options wo;
  wo.binary = !o.ascii;
  wo.msh_version = o.msh_version;
  if (!report.passed()) {
    std::string why;
    for (const auto& c : report.checks)
      if (!c.passed)
        why += (why.empty() ? "" : "; ") + c.name + ": " + c.detail;
    std::string kept;
    if (o.keep_invalid) {
      const fs::path out(o.output);
      const fs::path bad = out.parent_path() / (out.stem().string() + ".invalid" + out.extension().string());
      io::write_volume_mesh(bad, mesh, wo);
      kept = "; the invalid mesh is in " + bad.string();
    }
    std::cerr << to_text(report);
    throw Algorithm_failure(o.output + " not written: the " + o.mesher + " mesh failed validation (" + why + ")" + kept);
  }
  io::write_volume_mesh(o.output, mesh, wo);

  if (o.json) {
    nlohmann::json j;
    j["output"] = o.output;
    j["mesher"] = o.mesher;
    j["summary"] = summary;
    j["size_mm"] = size;
    j["mesher_seconds"] = mesh_seconds;
    j["total_seconds"] = clock.seconds();
    j["mesher_peak_rss_bytes"] = peak;
    j["check"] = nlohmann::json::parse(to_json(report));
    j["quality"] = nlohmann::json::parse(to_json(quality));
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << o.output << ": " << mesh.tetrahedra.size() << " tetrahedra, " << mesh.points.size() << " points, "
            << mesh.boundary_faces.size() << " boundary faces; " << summary << "\n";
  std::cout << "  size " << fmt(size) << " mm, mesher " << fmt(mesh_seconds, 3) << " s"
            << (peak ? " (peak " + std::to_string(peak / 1048576) + " MiB)" : std::string()) << ", "
            << fmt(mesh_seconds > 0 ? double(mesh.tetrahedra.size()) / mesh_seconds : 0.0, 3) << " tets/s\n";
  std::cout << "  check: passed (conformity " << to_string(report.conformity) << ", volume difference "
            << fmt(report.volume_difference_rel, 3) << " relative";
  if (report.conformity == Conformity::approximating)
    std::cout << ", distance to the input <= " << fmt(report.max_distance_to_input, 3) << " mm, from it <= "
              << fmt(report.max_distance_to_boundary, 3) << " mm";
  std::cout << ")\n  quality: dihedral " << fmt(quality.min_dihedral, 4) << " .. " << fmt(quality.max_dihedral, 4)
            << " deg, slivers (< " << quality.sliver_angle << " deg) " << quality.slivers << " ("
            << quality.slivers_with_wall_vertex << " touching the wall), mean radius ratio "
            << fmt(quality.mean_radius_ratio, 3) << ", edges within [l/sqrt2, l sqrt2]: "
            << fmt(100.0 * quality.fraction_within_sqrt2, 3) << "%\n  faces per label:";
  for (const auto& [id, n] : report.faces_per_label) {
    const auto name = mesh.label_names.find(id);
    std::cout << " " << id << (name != mesh.label_names.end() ? " " + name->second : std::string()) << " " << n << ";";
  }
  std::cout << "\n";
}

void setup_volume(CLI::App& app) {
  auto o = std::make_shared<Volume_cli>();
  app.add_option("SURFACE", o->input,
                 "closed labelled surface (.vtp .stl .ply .off .obj, labels sidecar <surface>.labels.json read when "
                 "present); for --mesher mesh3-image: a label image (or a gray image with --threshold)")
      ->required();
  app.add_option("MESH", o->output,
                 "output volume mesh, format by extension: .vtu (+ _boundary.vtp), .msh, .mesh, .ele/.node/.face; "
                 "written only if it passes check_volume_mesh")
      ->required();
  app.add_option("--mesher", o->mesher,
                 "tetgen (TetGen 1.5, boundary conforming) | mesh3 (CGAL Mesh_3 from the surface) | mesh3-image "
                 "(CGAL Mesh_3 from a label image) | aft (our advancing front)")
      ->capture_default_str();
  app.add_option("--size", o->size,
                 "target edge length, mm (0: the surface's mean edge length; mesh3-image without a surface: twice "
                 "the mean voxel spacing)")
      ->capture_default_str();
  app.add_option("--time-limit", o->time_limit, "wall-clock limit of the mesher, s (0: none)")->capture_default_str();
  app.add_flag("--in-process", o->in_process, "run the mesher in this process (no time limit, no crash isolation)");
  app.add_flag("--reorient", o->reorient, "reverse an inward-oriented surface (VMTK's STL) instead of refusing it");
  app.add_flag("--no-self-intersection-check", o->no_self_intersection_check,
               "skip the exact self-intersection test of the input (large surfaces you know are clean)");
  // TetGen
  app.add_flag("--keep-surface,!--split-surface", o->keep_surface,
               "tetgen: -Y, keep the surface triangles exactly (default); --split-surface lets TetGen add Steiner "
               "points on the boundary");
  app.add_option("--radius-edge", o->radius_edge,
                 "tetgen: -q bound on the radius-edge ratio (dimensionless; 0: no quality refinement)")
      ->capture_default_str();
  app.add_option("--min-dihedral", o->min_dihedral, "tetgen: -q/ minimum dihedral angle target, degrees")
      ->capture_default_str();
  app.add_option("--tetgen-switches", o->tetgen_switches, "tetgen: extra switches appended verbatim (e.g. T1e-10)");
  // Mesh_3
  app.add_option("--facet-angle", o->mesh3.facet_angle, "mesh3: lower bound on surface facet angles, degrees")
      ->capture_default_str();
  app.add_option("--facet-size", o->mesh3.facet_size, "mesh3: surface Delaunay ball radius bound, mm (0: size/sqrt3)")
      ->capture_default_str();
  app.add_option("--facet-distance", o->mesh3.facet_distance,
                 "mesh3: facet circumcentre to surface distance bound, mm (0: size/10)")
      ->capture_default_str();
  app.add_option("--cell-radius-edge", o->mesh3.cell_radius_edge_ratio,
                 "mesh3: cell circumradius / shortest edge bound (dimensionless, >= 2 terminates)")
      ->capture_default_str();
  app.add_option("--cell-size", o->mesh3.cell_size, "mesh3: cell circumradius bound, mm (0: size sqrt6/4)")
      ->capture_default_str();
  app.add_option("--edge-size", o->mesh3.edge_size, "mesh3: sampling of the protected rims, mm (0: size)")
      ->capture_default_str();
  app.add_option("--feature-angle", o->mesh3.feature_angle,
                 "mesh3: also protect edges sharper than this, degrees (0: only the label boundaries)")
      ->capture_default_str();
  app.add_flag("--lloyd", o->mesh3.lloyd, "mesh3: run the Lloyd optimiser");
  app.add_flag("--odt", o->mesh3.odt, "mesh3: run the ODT optimiser");
  app.add_flag("--no-perturb", o->no_perturb, "mesh3: skip the sliver perturber");
  app.add_flag("--no-exude", o->no_exude, "mesh3: skip the sliver exuder");
  app.add_option("--optimiser-time", o->mesh3.optimiser_time_limit, "mesh3: time limit of each optimiser, s (0: none)")
      ->capture_default_str();
  app.add_flag("--serial", o->serial, "mesh3: serial even when TBB is available");
  app.add_option("--seed", o->mesh3.seed, "mesh3: seed of CGAL's random generator")->capture_default_str();
  app.add_option("--tolerance", o->tolerance,
                 "mesh3: accepted two-sided distance between the boundary and the surface, mm (0: size/2)")
      ->capture_default_str();
  // mesh3-image
  app.add_option("--label-surface", o->label_surface,
                 "mesh3-image: labelled surface whose nearest triangle gives each boundary face its label (else wall)");
  app.add_option("--threshold", o->threshold,
                 "mesh3-image: binarize a gray image: inside where value >= THRESHOLD (image units)");
  app.add_flag("--below", o->below, "mesh3-image with --threshold: inside where value < THRESHOLD (level sets)");
  app.add_option("--label", o->label, "mesh3-image: mesh only this label (0: every non-zero label, as regions)")
      ->capture_default_str();
  // aft
  app.add_option("--improve-passes", o->improve_passes, "aft: quality improvement passes (swaps + smoothing)")
      ->capture_default_str();
  app.add_flag("--no-tetgen-cavity-fill", o->no_tetgen_cavity_fill, aft::tool_cavity_filler_flag_help());
  app.add_option("--aft-regions", o->aft_regions,
                 "aft: 1 = serial front; 2 = two regions advanced independently, then the seam (same mesh for any --threads)")
      ->capture_default_str();
  app.add_option("--threads", o->aft_threads, "aft with --aft-regions 2: regions run at once (0 = automatic, 1 = one after the other)")
      ->capture_default_str();
  app.add_option("--aft-region-split", o->aft_region_split,
                 "aft with --aft-regions 2: the regions' plane through the median of the boundary points (boundary) or of the enclosed volume (volume); default the library's")
      ->check(CLI::IsMember({"boundary", "volume"}));
  // output
  app.add_flag("--ascii", o->ascii, "write ASCII (.vtu, .msh 4.1) instead of binary");
  app.add_option("--msh-version", o->msh_version, "Gmsh format: 41 or 22")->capture_default_str();
  app.add_flag("--keep-invalid", o->keep_invalid,
               "when the mesh fails validation, write it as NAME.invalid.EXT for inspection (never under MESH)");
  app.add_flag("--json", o->json, "print the check and quality reports as JSON");
  app.callback([o] { volume_command(*o); });
}

} // namespace

// ---- vasc check MESH (volume meshes; the command is in cmd_surface.cpp) -----------------------------------

namespace vasc {

void add_volume_check_options(CLI::App& app, Volume_check_options& o) {
  app.add_option("--surface", o.surface,
                 "volume mesh: the surface it was made from (conformity of the boundary, its labels, cell volume vs "
                 "the volume it encloses)");
  app.add_option("--conformity", o.conformity,
                 "volume mesh with --surface: identical (TetGen -Y, aft) | conforming (split allowed) | approximate "
                 "(Mesh_3, within --tolerance) | report | auto (identical or split, else approximate)")
      ->capture_default_str();
  app.add_option("--tolerance", o.tolerance,
                 "volume mesh, --conformity approximate: accepted two-sided distance, mm (0: 1% of the surface's "
                 "bounding-box diagonal)")
      ->capture_default_str();
}

void check_volume_file(const std::string& file, bool json, const Volume_check_options& o) {
  const Volume_mesh mesh = io::read_volume_mesh(file);
  Check_volume_parameters cp;
  Volume_check_report report;
  double surface_volume = 0.0;
  if (o.surface.empty()) {
    report = check_volume_mesh(mesh, cp);
  } else {
    auto surface = read_labelled_surface(o.surface);
    const double tolerance = o.tolerance > 0 ? o.tolerance : 0.01 * bbox_diagonal(surface.mesh);
    if (o.conformity == "identical")
      cp.conformity = Conformity_requirement::identical;
    else if (o.conformity == "conforming")
      cp.conformity = Conformity_requirement::conforming;
    else if (o.conformity == "approximate")
      cp.conformity = Conformity_requirement::approximate;
    else if (o.conformity == "report")
      cp.conformity = Conformity_requirement::report_only;
    else if (o.conformity != "auto")
      throw Invalid_input("--conformity must be auto, identical, conforming, approximate or report, not '" +
                          o.conformity + "'");
    cp.approximation_tolerance = tolerance;
    report = check_volume_mesh(mesh, surface.mesh, cp);
    if (o.conformity == "auto" && !report.passed("conformity")) {
      cp.conformity = Conformity_requirement::approximate; // not conforming: is it at least close?
      report = check_volume_mesh(mesh, surface.mesh, cp);
    }
    // The cells' volume against the volume the input surface encloses: equal (1e-9) for a
    // conforming mesh, reported for an approximating one.
    surface_volume = cgal_vasc::volume::enclosed_volume(surface.mesh);
    Check_item item;
    item.name = "volume_vs_surface";
    const double rel = std::abs(report.cells_volume - surface_volume) / std::abs(surface_volume);
    const bool conforming = report.conformity == Conformity::identical || report.conformity == Conformity::split;
    item.passed = !conforming || rel <= cp.volume_tolerance_rel;
    item.failures = item.passed ? 0 : 1;
    std::ostringstream d;
    d.precision(17);
    d << "cells " << report.cells_volume << " mm^3, enclosed by " << o.surface << " " << surface_volume
      << " mm^3, relative difference " << std::setprecision(3) << rel
      << (conforming ? " (conforming: must be <= " + fmt(cp.volume_tolerance_rel, 3) + ")" : " (approximating: reported)");
    item.detail = d.str();
    report.checks.push_back(item);
  }
  if (json) {
    auto j = nlohmann::json::parse(to_json(report));
    j["file"] = file;
    j["passed"] = report.passed();
    if (!o.surface.empty())
      j["surface_enclosed_volume"] = surface_volume;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << file << "\n" << to_text(report);
  }
  if (!report.passed()) {
    std::string failed;
    for (const auto& c : report.checks)
      if (!c.passed)
        failed += (failed.empty() ? "" : ", ") + c.name;
    throw Algorithm_failure(file + " is not a valid volume mesh: failed " + failed);
  }
}

} // namespace vasc

namespace {
using namespace cgal_vasc;
using namespace cgal_vasc::volume;

// The meshers of the benchmark table (the advancing-front mesher registers itself elsewhere).
// Which Mesh_3 optimisers the Mesh_3 rows run after refinement; set by the bench per target in the
// parent before its children fork.
struct Bench_optimisers {
  bool perturb = true, exude = true;
};
Bench_optimisers bench_mesh3_optimisers;

/// "none", "exude", "perturb", "perturb+exude" (Mesh_3's default).
Bench_optimisers parse_bench_optimisers(const std::string& text, const char* option) {
  if (text == "none")
    return {false, false};
  if (text == "exude")
    return {false, true};
  if (text == "perturb")
    return {true, false};
  if (text == "perturb+exude")
    return {true, true};
  throw Invalid_input(std::string("bench volume: ") + option + " must be none, exude, perturb or perturb+exude, not '" +
                      text + "'");
}
std::string to_text(const Bench_optimisers& b) {
  return b.perturb ? (b.exude ? "perturb+exude" : "perturb") : (b.exude ? "exude" : "none");
}
#ifdef CGAL_VASC_HAVE_TETGEN
[[maybe_unused]] const int tetgen_registration = register_volume_bench_mesher(
    {"tetgen",
     [](const Volume_bench_case& c, double size) {
       Tetgen_parameters p;
       p.target_edge_length = size;
       p.isolate = false; // the benchmark already runs each mesher in its own process
       p.time_limit = 0;
       return tetgen_mesh(c.surface, p);
     },
     true});
[[maybe_unused]] const int tetgen_y_registration = register_volume_bench_mesher(
    {"tetgen -Y",
     [](const Volume_bench_case& c, double size) {
       Tetgen_parameters p;
       p.keep_surface = true;
       p.target_edge_length = size;
       p.isolate = false;
       p.time_limit = 0;
       return tetgen_mesh(c.surface, p);
     },
     true});
#endif
/// The benchmark's Mesh_3 parameters at `size`: the optimisers of the current target; serial when asked
/// (otherwise Mesh3_parameters' default, parallel where TBB is available).
Mesh3_parameters bench_mesh3_parameters(double size, bool serial) {
  Mesh3_parameters p;
  p.size = size;
  if (serial)
    p.parallel = false;
  p.perturb = bench_mesh3_optimisers.perturb;
  p.exude = bench_mesh3_optimisers.exude;
  return p;
}
[[maybe_unused]] const int mesh3_surface_registration = register_volume_bench_mesher(
    {mesh3_parallel_available() ? "mesh3 surface (parallel)" : "mesh3 surface (serial)",
     [](const Volume_bench_case& c, double size) { return mesh3_from_surface(c.surface, bench_mesh3_parameters(size, false)); },
     false});
[[maybe_unused]] const int mesh3_surface_serial_registration =
    mesh3_parallel_available()
        ? register_volume_bench_mesher({"mesh3 surface (serial)",
                                        [](const Volume_bench_case& c, double size) {
                                          return mesh3_from_surface(c.surface, bench_mesh3_parameters(size, true));
                                        },
                                        false})
        : 0;
[[maybe_unused]] const int mesh3_image_registration = register_volume_bench_mesher(
    {mesh3_parallel_available() ? "mesh3 image (parallel)" : "mesh3 image (serial)",
     [](const Volume_bench_case& c, double size) {
       return mesh3_from_image(c.labels, bench_mesh3_parameters(size, false), &c.surface);
     },
     false});
[[maybe_unused]] const int mesh3_image_serial_registration =
    mesh3_parallel_available()
        ? register_volume_bench_mesher({"mesh3 image (serial)",
                                        [](const Volume_bench_case& c, double size) {
                                          return mesh3_from_image(c.labels, bench_mesh3_parameters(size, true), &c.surface);
                                        },
                                        false})
        : 0;

/// The edge of the regular tetrahedron of volume `volume` / `tets`, mm: the size at which a mesh
/// of regular tetrahedra would fill the volume with `tets` of them.
double regular_tet_edge(double volume, double tets) { return std::cbrt(6.0 * std::sqrt(2.0) * volume / tets); }

/// The case's surface re-triangulated by our remesher at a uniform size `h` (labels and caps
/// kept: label boundaries are the feature lines; what `vasc remesh --size h` does), voxelised at
/// `voxel`. Throws what the remesher or the input check throws.
Volume_bench_case coarsened_case(const Volume_bench_case& c, double h, double voxel, Logger& log) {
  Volume_bench_case r;
  std::ostringstream name;
  name << c.name << " remeshed H=" << std::setprecision(3) << h;
  r.name = name.str();
  const auto result = remesh::remesh_surface(c.surface, remesh::label_features(c.surface), remesh::uniform_size(h));
  r.surface = result.surface;
  r.surface.names = c.surface.names;
  check_input_surface(r.surface, r.name, false, true, log);
  r.labels = voxelize_surface(r.surface.mesh, voxel);
  r.nominal_size = 2.0 * h;
  return r;
}

/// The machine state beside the figures: 1, 5 and 15 minute load averages and the core count.
std::string load_average() {
  double l[3] = {0, 0, 0};
  if (getloadavg(l, 3) != 3)
    return "unknown";
  std::ostringstream s;
  s.precision(3);
  s << l[0] << " " << l[1] << " " << l[2] << " on " << std::thread::hardware_concurrency() << " cores";
  return s.str();
}

void setup_bench_volume(CLI::App& app) {
  struct Options {
    std::size_t tets = 100000;
    bool large = false;
    std::size_t large_tets = 1500000;
    std::vector<std::string> only;
    double time_limit = 1800.0;
    std::vector<std::string> surfaces;
    bool no_phantoms = false, reorient = false;
    double voxel = 0.0;
    double tolerance_low = 0.7, tolerance_high = 1.4;
    int max_runs = 3;
    std::string optimise = "perturb+exude", large_optimise = "none";
    std::vector<std::string> large_only;
    bool coarsen = false, coarsen_large = false;
    double coarsen_size = 0.0, coarsen_factor = 1.6;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--tets", o->tets, "Target number of tetrahedra of each measured run (count)");
  app.add_flag("--large", o->large, "Also run at --large-tets (the paper's carotid size; slow)");
  app.add_option("--large-tets", o->large_tets, "Target number of tetrahedra of the large runs (count)");
  app.add_option("--only", o->only, "Run only these meshers (names as printed)");
  app.add_option("--large-only", o->large_only,
                 "At --large-tets run only these meshers (names as printed; default: those of --only), e.g. to "
                 "leave the serial Mesh_3 rows at --tets only");
  app.add_flag("--coarsen", o->coarsen,
               "Also run every case on its surface re-triangulated by our remesher (vasc remesh: labels and caps "
               "kept) at a uniform size H, all meshers on that same surface: TetGen's count has a floor set by the "
               "boundary triangles, so a surface finer than the target's element size cannot give a comparable "
               "TetGen row; at --tets only unless --coarsen-large");
  app.add_option("--coarsen-size", o->coarsen_size,
                 "H of --coarsen, mm (0: --coarsen-factor x the edge of the regular tetrahedron of volume V / --tets, "
                 "V the case's enclosed volume, per case)");
  app.add_option("--coarsen-factor", o->coarsen_factor,
                 "H of --coarsen without --coarsen-size, times the regular-tetrahedron edge at --tets (ratio; "
                 "1.6: Mesh_3's and TetGen's sizes at 100 K measured 1.3-1.6 x it)");
  app.add_flag("--coarsen-large", o->coarsen_large, "Also run the --coarsen cases at --large-tets");
  app.add_option("--time-limit", o->time_limit, "Wall-clock limit of each run (pilots and measured runs), s");
  app.add_option("--tolerance-low", o->tolerance_low, "Accepted tetrahedra / target, lower end (ratio)");
  app.add_option("--tolerance-high", o->tolerance_high, "Accepted tetrahedra / target, upper end (ratio)");
  app.add_option("--max-runs", o->max_runs, "Measured runs per mesher and target while off the tolerance (count)");
  app.add_option("--optimise", o->optimise,
                 "Mesh_3 optimisers after refinement at --tets: none, exude, perturb, perturb+exude (Mesh_3's default)");
  app.add_option("--large-optimise", o->large_optimise,
                 "Mesh_3 optimisers at --large-tets (default none: exude and perturb without a sliver bound or time limit take longer than the refinement)");
  app.add_option("--surface", o->surfaces,
                 "Also a closed labelled surface file (e.g. the capped aorta; sidecar labels read), voxelised for the "
                 "image form; repeatable");
  app.add_flag("--no-phantoms", o->no_phantoms, "Leave out the capped cylinder and Y-bifurcation phantoms");
  app.add_flag("--reorient", o->reorient, "Reverse inward-oriented --surface files");
  app.add_option("--voxel", o->voxel,
                 "Voxel size of the --surface voxelisations, mm (0: min(diagonal / 400, (enclosed volume / largest "
                 "target)^(1/3)))");
  app.callback([o]() {
    auto& log = vasc::logger();
    const Bench_optimisers small_optimisers = parse_bench_optimisers(o->optimise, "--optimise");
    const Bench_optimisers large_optimisers = parse_bench_optimisers(o->large_optimise, "--large-optimise");
    std::vector<std::size_t> targets{o->tets};
    if (o->large)
      targets.push_back(o->large_tets);
    const std::size_t largest = *std::max_element(targets.begin(), targets.end());
    std::vector<Volume_bench_case> cases;
    if (!o->no_phantoms)
      cases = standard_volume_bench_cases(largest);
    for (const auto& file : o->surfaces) {
      Volume_bench_case c;
      c.name = fs::path(file).filename().string();
      c.surface = read_labelled_surface(file);
      check_input_surface(c.surface, file, o->reorient, true, log);
      const double voxel = o->voxel > 0 ? o->voxel
                                        : bench_voxel_size(enclosed_volume(c.surface.mesh), largest,
                                                           bbox_diagonal(c.surface.mesh) / 400.0);
      c.labels = voxelize_surface(c.surface.mesh, voxel);
      c.nominal_size = 2.0 * mean_edge_length(c.surface.mesh);
      log.info("bench volume: " + c.name + ": " + std::to_string(c.surface.mesh.number_of_faces()) + " triangles, " +
               std::to_string(c.labels.size()) + " voxels of " + fmt(voxel) + " mm");
      cases.push_back(std::move(c));
    }
    if (cases.empty())
      throw Invalid_input("bench volume: no case (--no-phantoms without --surface)");
    if (o->coarsen_size < 0 || !std::isfinite(o->coarsen_size))
      throw Invalid_input("bench volume: --coarsen-size must be >= 0 mm");
    if (!(o->coarsen_factor > 0) || !std::isfinite(o->coarsen_factor))
      throw Invalid_input("bench volume: --coarsen-factor must be > 0");
    std::vector<std::string> coarsened; // names of the coarsened cases
    std::string coarsen_text;
    if (o->coarsen) {
      const std::size_t n = cases.size();
      for (std::size_t i = 0; i < n; ++i) {
        const auto& c = cases[i];
        const double volume = enclosed_volume(c.surface.mesh);
        const double h =
            o->coarsen_size > 0 ? o->coarsen_size : o->coarsen_factor * regular_tet_edge(volume, double(o->tets));
        const double voxel = c.labels.geometry().spacing[0];
        try {
          const Stopwatch clock;
          auto r = coarsened_case(c, h, voxel, log);
          std::ostringstream t;
          t << "  " << r.name << ": " << c.surface.mesh.number_of_faces() << " -> " << r.surface.mesh.number_of_faces()
            << " triangles (mean edge " << fmt(mean_edge_length(c.surface.mesh)) << " -> "
            << fmt(mean_edge_length(r.surface.mesh)) << " mm), enclosed volume " << fmt(volume) << " -> "
            << fmt(enclosed_volume(r.surface.mesh)) << " mm^3, remeshed in " << fmt(clock.seconds()) << " s\n";
          coarsen_text += t.str();
          coarsened.push_back(r.name);
          cases.push_back(std::move(r));
        } catch (const Error& e) {
          coarsen_text += "  " + c.name + ": coarsening at H=" + fmt(h) + " mm FAILED: " + e.what() + "\n";
        }
      }
    }
    std::cout << "vasc bench volume: meshers at a comparable number of tetrahedra; each run in a forked child\n"
                 "(time = the mesher call; peak = the child's peak resident set during the mesher call, VmHWM reset\n"
                 "just before it, the resident set at the reset in brackets; the parent holds "
              << (peak_memory_bytes() / 1048576) << " MiB at peak). Mesh_3 parallel available: "
              << (mesh3_parallel_available() ? "yes (TBB, CGAL::Parallel_tag)" : "no") << ".\n"
              << "Sizes calibrated per mesher by iteration (pilots, then measured runs until tets / target is in ["
              << fmt(o->tolerance_low) << ", " << fmt(o->tolerance_high) << "], at most " << o->max_runs
              << "). Mesh_3 optimisers after refinement: " << to_text(small_optimisers) << " at " << o->tets;
    if (o->large)
      std::cout << ", " << to_text(large_optimisers) << " at " << o->large_tets;
    std::cout << ".\nImage form voxels:";
    for (const auto& c : cases)
      std::cout << " " << c.name << " " << fmt(c.labels.geometry().spacing[0]) << " mm ("
                << c.labels.size() << ");";
    std::cout << "\nSliver: min dihedral < 10 degrees; (wall) = with a vertex on the wall. check = check_volume_mesh "
                 "against the surface (conforming for TetGen, within size/2 for Mesh_3).\n";
    if (o->coarsen)
      std::cout << "Coarsened surfaces (remesh::remesh_surface at a uniform size H, label boundaries kept; "
                << (o->coarsen_size > 0 ? "H = --coarsen-size" : "H = " + fmt(o->coarsen_factor) +
                                                                   " x the regular-tetrahedron edge of V / " +
                                                                   std::to_string(o->tets))
                << "; run at " << (o->coarsen_large ? "every target" : std::to_string(o->tets) + " only")
                << "):\n"
                << coarsen_text;
    std::cout << "load average before: " << load_average() << "\n";
    Volume_bench_options options;
    options.targets = targets;
    options.only = o->only;
    options.time_limit = o->time_limit;
    options.tolerance_low = o->tolerance_low;
    options.tolerance_high = o->tolerance_high;
    options.max_measured_runs = o->max_runs;
    options.run_if = [o, coarsened](std::size_t target, const Volume_bench_case& c, const Volume_bench_mesher& m) {
      if (target == o->tets)
        return true;
      if (!o->coarsen_large && std::find(coarsened.begin(), coarsened.end(), c.name) != coarsened.end())
        return false;
      return o->large_only.empty() || std::find(o->large_only.begin(), o->large_only.end(), m.name) != o->large_only.end();
    };
    options.before_target = [o, small_optimisers, large_optimisers](std::size_t target) {
      bench_mesh3_optimisers = target == o->tets ? small_optimisers : large_optimisers;
      std::cout << "target " << target << ": start " << load_average() << ", Mesh_3 optimisers "
                << to_text(bench_mesh3_optimisers) << "\n" << std::flush;
    };
    const auto rows = run_volume_bench(cases, volume_bench_meshers(), options, log);
    std::cout << "\n";
    print_volume_bench(std::cout, rows);
    std::cout << "load average after: " << load_average() << "\n";
  });
}

} // namespace

VASC_COMMAND("volume", 70, "closed labelled surface (or label image) -> validated tetrahedral mesh: TetGen, CGAL Mesh_3, advancing front", setup_volume);
VASC_COMMAND("bench volume", 900, "Benchmark TetGen and CGAL Mesh_3 (surface, image) on capped phantoms", setup_bench_volume);
