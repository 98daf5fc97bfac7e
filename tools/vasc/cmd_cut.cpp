// vasc cut / cap / labels / geodesic / bench cut: the cutting stage's subcommands (paper 3.4).
#include "command.h"
#include "surface_tool_io.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/cut/cap_holes.h>
#include <cgal_vasc/cut/cut_surface.h>
#include <cgal_vasc/cut/geodesic_distance.h>
#include <cgal_vasc/cut/labels.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/surface/check_surface.h>

#include <algorithm>
#include <cmath>
#include <queue>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace {

using namespace cgal_vasc;
namespace fs = std::filesystem;

using vasc::parse_numbers;

Point_3 parse_point(const std::string& text, const std::string& what) {
  const auto v = vasc::parse_triplet(text, what);
  return Point_3(v[0], v[1], v[2]);
}

/// Reads a surface, its labels and the names of `<surface>.labels.json`; `orient` as --orient says.
Labelled_surface<Surface_mesh> load(const fs::path& path, const std::string& orient = "keep") {
  return vasc::read_tool_surface(path.string(), orient);
}

/// Writes a surface and its sidecar.
void save(const fs::path& path, const Labelled_surface<Surface_mesh>& s, const io::Surface_write_options& options = {}) {
  cut::write_labelled_surface(path, s, true, options);
}

void print_labels(std::ostream& out, const Labelled_surface<Surface_mesh>& s) {
  out << std::left << std::setw(5) << "id" << std::setw(14) << "name" << std::right << std::setw(8) << "faces"
      << std::setw(13) << "area_mm2" << std::setw(11) << "diam_mm" << "  centroid_mm              normal\n";
  for (const auto& l : cut::label_infos(s)) {
    std::ostringstream c, n;
    c << std::fixed << std::setprecision(2) << l.centroid[0] << "," << l.centroid[1] << "," << l.centroid[2];
    n << std::fixed << std::setprecision(3) << l.normal[0] << "," << l.normal[1] << "," << l.normal[2];
    out << std::left << std::setw(5) << l.id << std::setw(14) << (l.name.empty() ? "-" : l.name) << std::right
        << std::setw(8) << l.faces << std::setw(13) << std::fixed << std::setprecision(3) << l.area << std::setw(11)
        << l.equivalent_diameter << "  " << std::left << std::setw(25) << c.str() << n.str() << "\n"
        << std::right;
  }
}

cut::Heat_variant parse_heat(const std::string& s) {
  if (s == "idt")
    return cut::Heat_variant::intrinsic_delaunay;
  if (s == "direct")
    return cut::Heat_variant::direct;
  throw Invalid_input("--heat: expected 'idt' or 'direct', got '" + s + "'");
}

// ---------------------------------------------------------------------------------------------- cut
void setup_cut(CLI::App& app) {
  struct Options {
    std::string in, out, at, source, plane, box, heat = "idt", distance_field, orient = "keep";
    double auto_ends = 0;
    cut::Cut_params params;
  };
  auto o = std::make_shared<Options>();
  app.add_option("input", o->in, "input surface (.vtp .stl .ply .off .obj)")->required();
  app.add_option("output", o->out, "output surface (open at the cuts; `vasc cap` closes them)")->required();
  auto* at = app.add_option("--at", o->at, "geodesic cut (paper 3.4): world point x,y,z near the surface where to cut, mm");
  app.add_option("--source", o->source,
                 "geodesic cut: the far source point x,y,z, mm (default: the vertex geodesically farthest from --at); "
                 "the part beyond the contour away from it is removed")
      ->needs(at);
  auto* plane = app.add_option("--plane", o->plane,
                               "plane cut: px,py,pz,nx,ny,nz (point mm, normal); the side the normal points to is removed");
  app.add_option("--box", o->box,
                 "plane cut: only elements whose centroid is in xmin,ymin,zmin,xmax,ymax,zmax (mm) are cut "
                 "(default: the whole surface)")
      ->needs(plane);
  auto* ends = app.add_option("--auto-ends", o->auto_ends,
                              "cut every vessel end at this many vessel diameters from the end (open loop or tip)");
  at->excludes(plane)->excludes(ends);
  plane->excludes(ends);
  app.add_option("--snap-fraction", o->params.snap_fraction,
                 "Fig. 9: vertices closer to the cut plane than this fraction of their mean edge length are moved onto it")
      ->capture_default_str();
  app.add_option("--axis-band", o->params.axis_band_diameters,
                 "half-width of the band around the contour whose element normals give the cut normal, contour diameters")
      ->capture_default_str();
  app.add_option("--min-diameter", o->params.min_end_diameter,
                 "--auto-ends: leave ends whose estimated diameter is below this (mm) closed, part of the wall (0: no absolute bound)")
      ->capture_default_str();
  app.add_option("--min-diameter-edges", o->params.min_end_diameter_edges,
                 "--auto-ends: leave closed tips narrower than this many mean edge lengths closed too (voxel spikes; "
                 "0: cut every tip; open loops are always cut)")
      ->capture_default_str();
  app.add_option("--heat", o->heat, "heat method variant: idt (intrinsic Delaunay) or direct")->capture_default_str();
  app.add_option("--distance-field", o->distance_field,
                 "geodesic cut: also write the input surface with the geodesic distance from the source (point data "
                 "'GeodesicDistance', mm; -1 where unreachable) to this .vtp");
  vasc::add_orient_option(app, o->orient);
  app.callback([o] {
    o->params.geodesic.variant = parse_heat(o->heat);
    auto s = load(o->in, o->orient);
    auto& log = vasc::logger();
    std::ostringstream report;
    if (!o->at.empty()) {
      const Point_3 at = parse_point(o->at, "--at");
      std::optional<Point_3> src;
      if (!o->source.empty())
        src = parse_point(o->source, "--source");
      const auto input = s;
      const auto r = cut::cut_by_geodesic_contour(s, at, src, o->params, log);
      if (!o->distance_field.empty()) {
        const auto d = cut::geodesic_distance(input.mesh, {Surface_mesh::Vertex_index(r.source_vertex)}, o->params.geodesic);
        io::Surface_write_options w;
        w.point_fields["GeodesicDistance"] = cut::to_point_field(d);
        io::write_surface(o->distance_field, input, w);
      }
      report << "geodesic cut: level " << r.level << " mm, plane point " << r.plane.point << ", normal " << r.plane.normal
             << ", " << r.faces_removed << " faces removed";
    } else if (!o->plane.empty()) {
      const auto p = parse_numbers(o->plane, 6, "--plane");
      cut::Box box{{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, {HUGE_VAL, HUGE_VAL, HUGE_VAL}};
      if (!o->box.empty()) {
        const auto b = parse_numbers(o->box, 6, "--box");
        box = cut::Box{{b[0], b[1], b[2]}, {b[3], b[4], b[5]}};
      }
      const auto r = cut::cut_by_plane(s, cut::Cut_plane{Point_3(p[0], p[1], p[2]), Vector_3(p[3], p[4], p[5])}, box,
                                       o->params, log);
      report << "plane cut: " << r.loops_cut << " loop(s), " << r.faces_removed << " faces removed";
    } else if (o->auto_ends != 0) {
      const auto st = cut::cut_vessel_ends(s, o->auto_ends, o->params, log);
      report << "auto-ends cut: " << st.ends.size() << " ends, " << st.cut << " cut, " << st.branch_too_short
             << " branch too short, " << st.not_separating << " not separating, " << st.overlaps_previous
             << " removed by an earlier cut, " << st.too_narrow << " narrower than --min-diameter";
      if (st.cut == 0)
        throw Algorithm_failure("auto-ends cut: no end of " + o->in + " could be cut at " +
                                std::to_string(o->auto_ends) + " diameters");
    } else {
      throw Invalid_input("give one of --at, --plane or --auto-ends");
    }
    save(o->out, s);
    log.info(report.str());
  });
}
VASC_COMMAND("cut", 50, "cut vessel branches: geodesic contour (--at), plane + box, or every end (--auto-ends)", setup_cut);

// ---------------------------------------------------------------------------------------------- cap
void setup_cap(CLI::App& app) {
  struct Options {
    std::string in, out, inlet = "largest", orient = "keep";
    cut::Cap_params params;
    bool allow_refusals = false;
  };
  auto o = std::make_shared<Options>();
  app.add_option("input", o->in, "input surface with open boundary loops")->required();
  app.add_option("output", o->out, "closed output surface; labels also go to <output>.labels.json")->required();
  app.add_option("--inlet", o->inlet, "the cap that becomes the inlet: 'largest' (by area) or a cap label id of the capped surface")
      ->capture_default_str();
  app.add_option("--size-factor", o->params.size_factor, "longest interior cap edge, in mean rim edge lengths")
      ->capture_default_str();
  app.add_option("--shape-bound", o->params.shape_bound,
                 "Delaunay refinement bound B = 1/(4 sin^2 min_angle); 0.125 = 20.7 degrees")
      ->capture_default_str();
  app.add_option("--max-nonplanarity", o->params.max_nonplanarity_rel,
                 "refuse rims farther than this fraction of their diameter from their plane")
      ->capture_default_str();
  app.add_flag("--allow-refusals", o->allow_refusals, "write the surface even if some loops could not be capped");
  vasc::add_orient_option(app, o->orient);
  app.callback([o] {
    auto s = load(o->in, o->orient);
    // Pre-condition: a self-intersecting or degenerate input would stay so under its caps.
    vasc::require_no_defects(s.mesh, o->in, "cap");
    const auto st = cut::cap_holes(s, o->params, o->allow_refusals, vasc::logger());
    // Post-condition (exact predicates): a cap may cross the wall or close a sheet into a
    // zero-volume or inward shell (a plane, a quad, a single triangle: CGAL's corpus); such a
    // "closed surface" is refused, never written.
    if (st.capped == st.loops.size()) {
      const auto r = surface::check_surface(s.mesh, surface::Check_parameters{true, false, 1});
      if (!r.valid()) {
        std::string why = r.problems.empty() ? std::string("not a valid closed surface") : r.problems.front();
        if (r.inward_components)
          why = std::to_string(r.inward_components) + " component(s) facing inward (an inward-oriented input: "
                "try --orient outward; or caps closing a sheet around no volume)" +
                (r.problems.empty() ? "" : "; " + r.problems.front());
        throw Algorithm_failure("cap of '" + o->in + "' gives an invalid closed surface: " + why +
                                " (nothing written; vasc check lists the defects of the input)");
      }
    } else {
      vasc::require_no_defects(s.mesh, o->in, "cap", true);
    }
    cut::Label_order_params lp;
    if (o->inlet != "largest") {
      try {
        std::size_t pos = 0;
        lp.inlet = std::stoi(o->inlet, &pos);
        if (pos != o->inlet.size())
          throw std::invalid_argument("trailing");
      } catch (const std::exception&) {
        throw Invalid_input("--inlet: expected 'largest' or a label id, got '" + o->inlet + "'");
      }
    }
    cut::order_cap_labels(s, lp);
    save(o->out, s);
    double min_angle = 180;
    for (const auto& l : st.loops)
      if (l.outcome == cut::Cap_outcome::capped)
        min_angle = std::min(min_angle, l.min_angle_deg);
    std::cout << "capped " << st.capped << " of " << st.loops.size() << " loops (smallest cap angle " << min_angle
              << " deg)\n";
    print_labels(std::cout, s);
  });
}
VASC_COMMAND("cap", 51, "close every open boundary loop with a planar cap and number the caps (inlet, outlet_1, ...)", setup_cap);

// ------------------------------------------------------------------------------------------- labels
void setup_labels(CLI::App& app) {
  struct Options {
    std::string surface;
    std::vector<std::string> renames;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  app.add_option("surface", o->surface, "labelled surface (names from <surface>.labels.json when present)")->required();
  app.add_option("--rename", o->renames, "ID=NAME: rename a label (rewrites the sidecar)");
  app.add_flag("--json", o->json, "print the sidecar JSON instead of a table");
  app.callback([o] {
    auto s = load(o->surface);
    for (const auto& r : o->renames) {
      const auto eq = r.find('=');
      int id = 0;
      try {
        std::size_t pos = 0;
        id = std::stoi(r.substr(0, eq), &pos);
        if (eq == std::string::npos || pos != eq)
          throw std::invalid_argument("no =");
      } catch (const std::exception&) {
        throw Invalid_input("--rename: expected ID=NAME, got '" + r + "'");
      }
      cut::rename_label(s, id, r.substr(eq + 1));
    }
    if (!o->renames.empty()) {
      const fs::path p(o->surface);
      if (full_extension(p) == ".stl") // STL keeps names as solid names
        io::write_surface(p, s);
      cut::write_label_sidecar(cut::label_sidecar_path(p), s, p.filename().string());
    }
    if (o->json)
      std::cout << cut::label_sidecar_json(cut::label_infos(s), fs::path(o->surface).filename().string());
    else
      print_labels(std::cout, s);
  });
}
VASC_COMMAND("labels", 52, "list the boundary labels of a surface (id, name, area, centroid, normal), rename them", setup_labels);

// ----------------------------------------------------------------------------------------- geodesic
void setup_geodesic(CLI::App& app) {
  struct Options {
    std::string in, out, source, heat = "idt";
  };
  auto o = std::make_shared<Options>();
  app.add_option("input", o->in, "input surface")->required();
  app.add_option("output", o->out, "output .vtp with point data 'GeodesicDistance' (mm; -1 where unreachable)")->required();
  app.add_option("--source", o->source, "source point x,y,z, mm (its nearest vertex is the source)")->required();
  app.add_option("--heat", o->heat, "heat method variant: idt (intrinsic Delaunay) or direct")->capture_default_str();
  app.callback([o] {
    auto s = load(o->in);
    const auto v = cut::nearest_vertex(s.mesh, parse_point(o->source, "--source"));
    const auto d = cut::geodesic_distance(s.mesh, {v}, cut::Geodesic_params{parse_heat(o->heat)});
    io::Surface_write_options w;
    w.point_fields["GeodesicDistance"] = cut::to_point_field(d);
    io::write_surface(o->out, s, w);
    double dmax = 0;
    for (double x : d)
      if (std::isfinite(x))
        dmax = std::max(dmax, x);
    std::cout << "geodesic distance from vertex " << std::size_t(v) << ": max " << dmax << " mm\n";
  });
}
VASC_COMMAND("geodesic", 53, "geodesic distance on a surface from a point (heat method), written as .vtp point data", setup_geodesic);

// --------------------------------------------------------------------------------------- bench cut
/// Open tube along z (radius r, n_theta x n_z), rings shifted by `shear` of a step per ring: 0.5
/// gives near-equilateral triangles, 0 right triangles, larger values obtuse slivers.
Surface_mesh bench_tube(double r, double length, int n_theta, int n_z, double shear) {
  Surface_mesh m;
  std::vector<std::vector<Surface_mesh::Vertex_index>> ring(n_z + 1);
  for (int j = 0; j <= n_z; ++j)
    for (int i = 0; i < n_theta; ++i) {
      const double t = 2 * M_PI * (i + shear * j) / n_theta;
      ring[j].push_back(m.add_vertex(Point_3(r * std::cos(t), r * std::sin(t), length * j / n_z)));
    }
  for (int j = 0; j < n_z; ++j)
    for (int i = 0; i < n_theta; ++i) {
      auto a = ring[j][i], b = ring[j][(i + 1) % n_theta], c = ring[j + 1][(i + 1) % n_theta], d = ring[j + 1][i];
      m.add_face(a, b, d);
      m.add_face(b, c, d);
    }
  return m;
}

/// Exact geodesic on the unrolled cylinder from vertex 0 (angle 0, z 0).
double cylinder_geodesic(const Point_3& p, double r) {
  return std::hypot(r * std::abs(std::atan2(p.y(), p.x())), p.z());
}

std::vector<double> dijkstra(const Surface_mesh& m, Surface_mesh::Vertex_index s) {
  std::vector<double> d(m.num_vertices(), HUGE_VAL);
  using Q = std::pair<double, Surface_mesh::Vertex_index>;
  std::priority_queue<Q, std::vector<Q>, std::greater<>> q;
  d[s] = 0;
  q.push({0, s});
  while (!q.empty()) {
    auto [du, u] = q.top();
    q.pop();
    if (du > d[u])
      continue;
    for (auto w : m.vertices_around_target(m.halfedge(u))) {
      const double nd = du + std::sqrt(CGAL::squared_distance(m.point(u), m.point(w)));
      if (nd < d[w]) {
        d[w] = nd;
        q.push({nd, w});
      }
    }
  }
  return d;
}

void setup_bench(CLI::App& app) {
  app.callback([] {
    const double r = 3.0, length = 60.0;
    std::cout << "vasc bench cut: geodesic distance from one vertex of an open tube (r 3 mm, length 60 mm) vs the "
                 "exact geodesic of the unrolled cylinder (vertices farther than 5 mm)\n";
    std::cout << std::left << std::setw(34) << "mesh" << std::setw(26) << "method" << std::right << std::setw(10)
              << "vertices" << std::setw(14) << "max_rel_err" << std::setw(14) << "mean_rel_err" << std::setw(10)
              << "time_s" << "\n";
    struct Mesh_case {
      const char* name;
      int n_theta, n_z;
      double shear;
    };
    for (const Mesh_case mc : {Mesh_case{"regular (shear 0.5)", 64, 400, 0.5}, Mesh_case{"right triangles (shear 0)", 64, 400, 0.0},
                               Mesh_case{"obtuse slivers (shear 3, z x1/4)", 64, 100, 3.0}}) {
      const Surface_mesh m = bench_tube(r, length, mc.n_theta, mc.n_z, mc.shear);
      auto report = [&](const char* method, const std::vector<double>& d, double secs) {
        double mx = 0, sum = 0;
        std::size_t n = 0;
        for (auto v : m.vertices()) {
          const double e = cylinder_geodesic(m.point(v), r);
          if (e > 5.0) {
            const double rel = std::abs(d[v] - e) / e;
            mx = std::max(mx, rel);
            sum += rel;
            ++n;
          }
        }
        std::cout << std::left << std::setw(34) << mc.name << std::setw(26) << method << std::right << std::setw(10)
                  << m.number_of_vertices() << std::setw(14) << std::setprecision(4) << mx << std::setw(14)
                  << sum / n << std::setw(10) << std::setprecision(3) << secs << "\n";
      };
      Stopwatch w;
      auto d = cut::geodesic_distance(m, {Surface_mesh::Vertex_index(0)}, {cut::Heat_variant::intrinsic_delaunay});
      report("heat, intrinsic Delaunay", d, w.seconds());
      w.restart();
      d = cut::geodesic_distance(m, {Surface_mesh::Vertex_index(0)}, {cut::Heat_variant::direct});
      report("heat, direct", d, w.seconds());
      w.restart();
      d = dijkstra(m, Surface_mesh::Vertex_index(0));
      report("Dijkstra on edges (ref)", d, w.seconds());
    }
    std::cout << "\ncut + cap of an open tube at 2 diameters from both ends (auto-ends), timing and cap quality\n";
    for (int n_theta : {64, 256}) {
      Labelled_surface<Surface_mesh> s;
      s.mesh = bench_tube(r, length, n_theta, n_theta * 2, 0.5);
      Stopwatch w;
      const auto st = cut::cut_vessel_ends(s, 2.0);
      const double t_cut = w.seconds();
      w.restart();
      const auto cs = cut::cap_holes(s);
      const double t_cap = w.seconds();
      cut::order_cap_labels(s);
      double worst_angle = 180, worst_area = 0;
      for (const auto& l : cs.loops) {
        worst_angle = std::min(worst_angle, l.min_angle_deg);
        worst_area = std::max(worst_area, std::abs(l.area / (M_PI * r * r) - 1));
      }
      std::cout << "  " << s.mesh.number_of_faces() << " faces: " << st.cut << " ends cut in " << t_cut << " s, "
                << cs.capped << " caps in " << t_cap << " s, smallest cap angle " << worst_angle
                << " deg, worst cap area error " << 100 * worst_area << " %\n";
    }
  });
}
VASC_COMMAND("bench cut", 900, "geodesic distance accuracy (heat IDT / direct / Dijkstra) and cut + cap timing", setup_bench);

} // namespace
