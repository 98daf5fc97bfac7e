// vasc remesh / bench remesh: advancing-front surface re-triangulation on discrete patches (paper 4).
#include "command.h"

#include <cgal_vasc/aft/test_surfaces.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/features/features.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/quality/quality.h>
#include <cgal_vasc/remesh/remesh_surface.h>
#include <cgal_vasc/surface/check_surface.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

namespace {

using namespace cgal_vasc;
namespace fs = std::filesystem;

Labelled_surface<Surface_mesh> load(const fs::path& path) {
  auto s = io::read_surface(path);
  const auto side = cut::label_sidecar_path(path);
  if (fs::exists(side))
    for (const auto& l : cut::read_label_sidecar(side))
      if (!l.name.empty()) s.names[l.id] = l.name;
  return s;
}

// Below 180 degrees: detect_features, then small patches merged and lines inside a patch dropped
// at the size the remesher will use (simplify_features).
features::Feature_set features_of(const Labelled_surface<Surface_mesh>& s, double ridge_angle_deg, double size_mm,
                                  bool report = false) {
  if (ridge_angle_deg >= 180.0) return remesh::label_features(s);
  if (!(ridge_angle_deg >= 0) || !std::isfinite(ridge_angle_deg))
    throw Invalid_input("--ridge-angle must be a number of degrees in [0, 180]");
  features::Feature_parameters fp;
  fp.ridge_angle_deg = ridge_angle_deg;
  const auto simplified = remesh::simplify_features(s, features::detect_features(s, fp), remesh::uniform_size(size_mm));
  if (report) std::cout << remesh::to_string(simplified.statistics);
  return simplified.features;
}

struct Remesh_options {
  std::string in, out;
  double size = 0;
  double ridge_angle = 180.0;
  std::string placement = "quadratic";
  remesh::Remesh_parameters p;
  bool report = false;
};

remesh::Placement parse_placement(const std::string& s) {
  if (s == "quadratic") return remesh::Placement::quadratic;
  if (s == "linear") return remesh::Placement::linear;
  throw Invalid_input("--placement must be quadratic or linear, not '" + s + "'");
}

void setup_remesh(CLI::App& app) {
  auto o = std::make_shared<Remesh_options>();
  app.add_option("SURFACE", o->in, "input closed surface (.off .stl .ply .obj .vtp), labels kept")->required();
  app.add_option("OUT", o->out, "output surface (.vtp and .ply keep the labels; a .labels.json sidecar is written)")
      ->required();
  app.add_option("--size", o->size, "element size, mm (uniform; section 4)")->required();
  app.add_option("--ridge-angle", o->ridge_angle,
                 "degrees: an edge is a ridge when its face normals differ by more (section 4: 10 keeps detail); "
                 "180 = only label boundaries (cap rims) and borders");
  app.add_option("--placement", o->placement, "new points on a local quadratic surface (paper default) or linear");
  app.add_option("--swap-passes", o->p.swap_passes, "cleanup: diagonal swap sweeps");
  app.add_option("--smoothing-passes", o->p.smoothing_passes, "cleanup: smoothing sweeps of interior points");
  app.add_option("--fold-repair", o->p.fold_repair_deg,
                 "degrees: two triangles meeting below this angle (a fin) are repaired by collapsing a short side; 0 = off");
  app.add_flag("--report", o->report, "print statistics, quality and distance to the input");
  app.callback([o]() {
    if (!(o->size > 0) || !std::isfinite(o->size)) throw Invalid_input("--size must be a positive number of mm");
    if (!(o->p.fold_repair_deg >= 0 && o->p.fold_repair_deg < 90))
      throw Invalid_input("--fold-repair must be in [0, 90) degrees");
    o->p.placement = parse_placement(o->placement);
    const auto input = load(o->in);
    const auto fset = features_of(input, o->ridge_angle, o->size, o->report);
    const auto r = remesh::remesh_surface(input, fset, remesh::uniform_size(o->size), o->p, vasc::logger());
    io::write_surface(o->out, r.surface);
    cut::write_label_sidecar(cut::label_sidecar_path(o->out), r.surface, fs::path(o->out).filename().string());
    std::cout << "remesh: " << r.statistics.patches << " patches, " << r.statistics.lines << " lines, "
              << r.statistics.faces << " triangles, " << r.statistics.vertices << " vertices in "
              << r.statistics.seconds_total << " s\n";
    if (o->report) {
      std::cout << remesh::to_string(r.statistics);
      std::cout << quality::to_string(quality::measure_quality(r.surface.mesh));
      std::cout << quality::to_string(quality::measure_fidelity(r.surface.mesh, input.mesh));
    }
  });
}

// ----------------------------------------------------------------------------------- bench remesh
struct Bench_options {
  std::string in;
  std::vector<double> sizes;
  double ridge_angle = 180.0;
  unsigned iterations = 5;
};

struct Row {
  std::string method;
  double seconds = 0;
  std::size_t faces = 0;
  double min_angle = 0, share30 = 0, within = 0, dist_mean = 0, dist_max = 0;
  bool valid = false;
};

Row measure(const std::string& method, double seconds, const Labelled_surface<Surface_mesh>& out,
            const Surface_mesh& input, double size) {
  Row r;
  r.method = method;
  r.seconds = seconds;
  r.faces = out.mesh.number_of_faces();
  const auto q = quality::measure_quality(out.mesh);
  r.min_angle = q.min_angle.min;
  std::size_t above = 0;
  for (auto f : out.mesh.faces()) {
    std::vector<Point_3> p;
    for (auto v : CGAL::vertices_around_face(out.mesh.halfedge(f), out.mesh)) p.push_back(out.mesh.point(v));
    double m = 180;
    for (int i = 0; i < 3; ++i) {
      const Vector_3 a = p[(i + 1) % 3] - p[i], b = p[(i + 2) % 3] - p[i];
      m = std::min(m, std::acos(std::clamp(a * b / std::sqrt(a.squared_length() * b.squared_length()), -1.0, 1.0)) *
                          180.0 / M_PI);
    }
    if (m > 30.0) ++above;
  }
  r.share30 = double(above) / double(std::max<std::size_t>(1, r.faces));
  const auto ratios = remesh::edge_size_ratios(out.mesh, remesh::uniform_size(size));
  std::size_t k = 0;
  for (double x : ratios)
    if (x >= 0.7 && x <= 1.4) ++k;
  r.within = double(k) / double(std::max<std::size_t>(1, ratios.size()));
  const auto fid = quality::measure_fidelity(out.mesh, input);
  r.dist_mean = fid.a_to_b.mean;
  r.dist_max = fid.hausdorff;
  r.valid = remesh::valid_like_input(out.mesh, input);
  return r;
}

void setup_bench(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("SURFACE", o->in, "input closed surface; default: a capped cylinder r = 5 mm, length 20 mm");
  app.add_option("--size", o->sizes, "element sizes, mm (one row pair per size)");
  app.add_option("--ridge-angle", o->ridge_angle, "degrees, as in vasc remesh (180 = label boundaries only)");
  app.add_option("--iterations", o->iterations, "isotropic_remeshing iterations");
  app.callback([o]() {
    Labelled_surface<Surface_mesh> input;
    if (o->in.empty()) {
      input.mesh = aft::make_capped_cylinder(5.0, 20.0, 128);
      face_labels(input.mesh);
    } else {
      input = load(o->in);
    }
    if (o->sizes.empty()) o->sizes = {0.5, 0.25};
    std::cout << "input: " << input.mesh.number_of_faces() << " triangles\n";
    std::cout << std::left << std::setw(26) << "method" << std::right << std::setw(8) << "size" << std::setw(10)
              << "triangles" << std::setw(9) << "seconds" << std::setw(11) << "tri/s" << std::setw(9) << "min ang"
              << std::setw(8) << ">30deg" << std::setw(9) << "in size" << std::setw(11) << "dist mean" << std::setw(11)
              << "Hausdorff" << std::setw(7) << "valid" << "\n";
    for (double h : o->sizes) {
      const auto fset = features_of(input, o->ridge_angle, h);
      std::cout << "size " << h << " mm: " << fset.patch_count << " patches, " << fset.lines.size() << " lines\n";
      std::vector<Row> rows;
      for (auto pl : {remesh::Placement::quadratic, remesh::Placement::linear}) {
        remesh::Remesh_parameters p;
        p.placement = pl;
        Stopwatch sw;
        const auto r = remesh::remesh_surface(input, fset, remesh::uniform_size(h), p, vasc::logger());
        rows.push_back(measure(pl == remesh::Placement::quadratic ? "cgal_vasc AFT quadratic" : "cgal_vasc AFT linear",
                               sw.seconds(), r.surface, input.mesh, h));
      }
      {
        Stopwatch sw;
        const auto r = remesh::isotropic_reference(input, h, o->iterations);
        rows.push_back(measure("CGAL isotropic_remeshing", sw.seconds(), r, input.mesh, h));
      }
      for (const auto& r : rows)
        std::cout << std::left << std::setw(26) << r.method << std::right << std::fixed << std::setprecision(3)
                  << std::setw(8) << h << std::setw(10) << r.faces << std::setw(9) << std::setprecision(2) << r.seconds
                  << std::setw(11) << std::setprecision(0) << double(r.faces) / r.seconds << std::setw(9)
                  << std::setprecision(1) << r.min_angle << std::setw(8) << std::setprecision(3) << r.share30
                  << std::setw(9) << r.within << std::setw(11) << std::setprecision(4) << r.dist_mean << std::setw(11)
                  << r.dist_max << std::setw(7) << (r.valid ? "yes" : "NO") << "\n";
    }
  });
}

} // namespace

VASC_COMMAND("remesh", 75, "re-triangulate a surface by advancing front on its feature patches (paper 4)", setup_remesh);
VASC_COMMAND("bench remesh", 75, "triangles/s and quality of the AFT remesher beside CGAL isotropic_remeshing",
             setup_bench);
