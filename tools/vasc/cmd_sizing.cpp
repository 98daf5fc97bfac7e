// vasc sizing / bench sizing: the element size field (paper 4), written as an image for viewing.
#include "command.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/sizing/size_field.h>
#include <cgal_vasc/volume/test_surfaces.h>

#include <CGAL/bounding_box.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>

namespace {

using namespace cgal_vasc;

struct Sizing_options {
  sizing::Size_field_parameters params;
  std::vector<std::string> point_sources, line_sources;
};

void add_sizing_options(CLI::App& app, Sizing_options& o) {
  auto& p = o.params;
  app.add_option("--size", p.background_size_mm, "uniform background size, mm (0: the mean edge length of the surface)")
      ->capture_default_str();
  app.add_option("--point-source", o.point_sources,
                 "Löhner point source x,y,z,h0,r0,rate: size h0 (mm) within r0 (mm) of the point, growing by rate "
                 "(mm per mm) beyond; repeatable");
  app.add_option("--line-source", o.line_sources,
                 "line source ax,ay,az,bx,by,bz,h0,r0,rate around the segment a-b (mm, mm, mm, mm/mm); repeatable");
  app.add_option("--curvature", p.curvature_fraction,
                 "paper 4: size = this fraction of the radius of curvature where smaller (0: off; 0.5 = 12.6 elements "
                 "around a circle)")
      ->capture_default_str();
  app.add_option("--crease-angle", p.curvature_crease_angle_deg,
                 "edges folding more than this (degrees) give no curvature estimate (creases, cap rims)")
      ->capture_default_str();
  app.add_option("--curvature-median", p.curvature_median_passes,
                 "median filter passes over the radius of curvature (0: the paper's raw per-edge estimate)")
      ->capture_default_str();
  app.add_option("--across-diameter", p.elements_across_diameter,
                 "local vessel radius as a source: elements across the local diameter (0: off; CFD uses 10-20)")
      ->capture_default_str();
  app.add_option("--gradation", p.gradation, "largest growth of the size, mm per mm (0.3 = MMG's hgrad 1.3)")
      ->capture_default_str();
  app.add_option("--min-size-rel", p.min_size_rel, "smallest surface-derived size, relative to the background size")
      ->capture_default_str();
  app.add_option("--grid-spacing", p.grid_spacing_mm, "background grid spacing, mm (0: automatic)")->capture_default_str();
  app.add_option("--max-grid-nodes", p.max_grid_nodes, "largest number of background grid nodes")->capture_default_str();
}

void parse_sources(Sizing_options& o) {
  for (const auto& t : o.point_sources) {
    const auto v = vasc::parse_numbers(t, 6, "--point-source");
    o.params.point_sources.push_back({Point_3(v[0], v[1], v[2]), v[3], v[4], v[5]});
  }
  for (const auto& t : o.line_sources) {
    const auto v = vasc::parse_numbers(t, 9, "--line-source");
    o.params.line_sources.push_back({Point_3(v[0], v[1], v[2]), Point_3(v[3], v[4], v[5]), v[6], v[7], v[8]});
  }
}

std::string report(const sizing::Size_field& f) {
  const auto& s = f.statistics;
  std::ostringstream o;
  o << std::setprecision(4) << "background " << f.background_size() << " mm; at the vertices: min " << s.min_vertex_size
    << " mean " << s.mean_vertex_size << " max " << s.max_vertex_size << " mm; " << s.curvature_vertices
    << " vertices sized by curvature (min radius " << s.min_radius_of_curvature << " mm), " << s.radius_vertices
    << " by the local radius";
  if (s.radius_vertices || s.radius_rays_missed)
    o << " (diameters " << s.min_local_diameter << ".." << s.max_local_diameter << " mm, " << s.radius_rays_missed
      << " rays missed)";
  o << ", " << s.clamped_vertices << " raised to the minimum " << f.min_size() << " mm; ";
  if (f.has_grid()) {
    const auto& g = f.grid_geometry();
    o << "grid " << g.dims[0] << "x" << g.dims[1] << "x" << g.dims[2] << " at " << g.spacing[0] << " mm";
  } else {
    o << "no grid (uniform + sources)";
  }
  o << "; " << s.seconds << " s";
  return o.str();
}

void setup_sizing(CLI::App& app) {
  struct Options : Sizing_options {
    std::string in, out;
    double spacing = 0;
  };
  auto o = std::make_shared<Options>();
  app.add_option("input", o->in, "surface (.vtp .stl .ply .off .obj)")->required();
  app.add_option("output", o->out, "the field sampled on a grid: .vti, .vtk, .mha or .nii (mm)")->required();
  add_sizing_options(app, *o);
  app.add_option("--sample-spacing", o->spacing,
                 "spacing of the written grid, mm (0: the background grid itself, or the background size without one)")
      ->capture_default_str();
  app.callback([o] {
    parse_sources(*o);
    const auto s = io::read_surface(o->in);
    const auto f = sizing::build_size_field(s, o->params);
    image::Image_f out;
    if (f.has_grid() && o->spacing <= 0.0) {
      out = f.sample_grid();
    } else {
      const auto box = CGAL::bounding_box(s.mesh.points().begin(), s.mesh.points().end());
      const double step = o->spacing > 0 ? o->spacing : f.background_size();
      out = f.sample({box.xmin() - 2 * step, box.ymin() - 2 * step, box.zmin() - 2 * step},
                     {box.xmax() + 2 * step, box.ymax() + 2 * step, box.zmax() + 2 * step}, step);
    }
    io::write_image(o->out, out);
    vasc::logger().info(o->in + ": " + report(f) + "; wrote " + o->out);
    std::cout << std::setprecision(5) << "size min " << f.statistics.min_vertex_size << " mean "
              << f.statistics.mean_vertex_size << " max " << f.statistics.max_vertex_size << " mm\n";
  });
}
VASC_COMMAND("sizing", 66, "element size field (paper 4): background grid, sources, curvature, local radius", setup_sizing);

void setup_bench(CLI::App& app) {
  struct Options : Sizing_options {
    std::string in;
    std::size_t queries = 2000000;
  };
  auto o = std::make_shared<Options>();
  app.add_option("--surface", o->in, "also time this surface file");
  app.add_option("--queries", o->queries, "random queries per field")->capture_default_str();
  add_sizing_options(app, *o);
  app.callback([o] {
    parse_sources(*o);
    std::vector<std::pair<std::string, Labelled_surface<>>> inputs;
    inputs.emplace_back("sphere r 5, 20,480 faces", volume::make_sphere_surface(5.0, 5));
    inputs.emplace_back("capped cylinder r 3 x 60, 128 around", volume::make_capped_cylinder(3.0, 60.0, 128));
    if (!o->in.empty())
      inputs.emplace_back(o->in, io::read_surface(o->in));
    std::cout << std::left << std::setw(40) << "input" << std::right << std::setw(10) << "build s" << std::setw(16)
              << "grid" << std::setw(14) << "queries/s" << std::setw(16) << "fn queries/s\n";
    for (auto& [name, s] : inputs) {
      auto params = o->params;
      if (params.elements_across_diameter == 0)
        params.elements_across_diameter = 10;
      const auto f = sizing::build_size_field(s, params);
      const auto box = CGAL::bounding_box(s.mesh.points().begin(), s.mesh.points().end());
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> ux(box.xmin(), box.xmax()), uy(box.ymin(), box.ymax()),
          uz(box.zmin(), box.zmax());
      std::vector<Point_3> q(std::min<std::size_t>(o->queries, 1u << 22));
      for (auto& p : q)
        p = Point_3(ux(rng), uy(rng), uz(rng));
      double sum = 0;
      auto t0 = std::chrono::steady_clock::now();
      for (const auto& p : q)
        sum += f(p);
      const double direct = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const sizing::Size_function fn = f.function();
      t0 = std::chrono::steady_clock::now();
      for (const auto& p : q)
        sum += fn(p);
      const double through = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::ostringstream grid;
      if (f.has_grid())
        grid << f.grid_geometry().dims[0] << "x" << f.grid_geometry().dims[1] << "x" << f.grid_geometry().dims[2];
      else
        grid << "none";
      std::cout << std::left << std::setw(40) << name << std::right << std::setw(10) << std::setprecision(3)
                << f.statistics.seconds << std::setw(16) << grid.str() << std::setw(14) << std::scientific
                << double(q.size()) / direct << std::setw(15) << double(q.size()) / through << std::defaultfloat
                << "   (checksum " << sum << ")\n";
    }
  });
}
VASC_COMMAND("bench sizing", 966, "size field build time and queries per second (direct and through std::function)",
             setup_bench);

} // namespace
