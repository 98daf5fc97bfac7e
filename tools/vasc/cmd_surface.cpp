// vasc tessellate / vasc check / vasc bench surface: the surface stage's subcommands (thin wrappers).
#include "command.h"
#include "volume_check_command.h"

#include <cgal_vasc/core/cpu_time.h>
#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/volume_io.h>
#include <cgal_vasc/surface/check_surface.h>
#include <cgal_vasc/surface/marching_tetrahedra.h>
#include <cgal_vasc/surface/tessellate_direct.h>
#include <cgal_vasc/surface/topology.h>


#include <cmath>
#include <cstring>
#include <iostream>
#include <memory>
#include <sstream>

namespace {

using namespace cgal_vasc;
namespace fs = std::filesystem;

// ---- vasc check: one function per file kind (surfaces here; volume meshes can be added) -------------

struct Check_options {
  std::string file;
  bool json = false;
  bool allow_open = false;
  bool no_self_intersections = false;
  std::string fix;
};

int check_surface_file(const Check_options& o) {
  auto soup = surface::read_triangle_soup(o.file);
  if (!o.fix.empty()) {
    // --fix: every component outward (closed: signed volume and nesting; open: fan-closed loops),
    // written with its labels, then checked
    const auto st = surface::orient_outward(soup);
    surface::write_triangle_soup(o.fix, soup);
    vasc::logger().info(o.fix + ": " + std::to_string(st.reversed) + " of " + std::to_string(st.components) +
                        " component(s) reoriented outward" +
                        (st.undecided ? ", " + std::to_string(st.undecided) + " not consistently oriented (left as they were)"
                                      : std::string()));
  }
  surface::Check_parameters p;
  p.allow_open = o.allow_open;
  p.self_intersections = !o.no_self_intersections;
  const auto report = surface::check_soup(soup, p);
  if (o.json)
    std::cout << surface::to_json(report) << "\n";
  else
    std::cout << (o.fix.empty() ? o.file : o.fix) << "\n" << surface::to_text(report, o.allow_open);
  if (!report.valid(o.allow_open))
    throw Algorithm_failure((o.fix.empty() ? o.file : o.fix) + " is not a valid " + std::string(o.allow_open ? "" : "closed ") +
                            "2-manifold oriented surface without self-intersections" +
                            (report.problems.empty() ? std::string() : ": " + report.problems.front()));
  return 0;
}

void setup_check(CLI::App& app) {
  auto o = std::make_shared<Check_options>();
  app.add_option("SURFACE", o->file,
                 "surface file (.off, .stl, .ply, .obj, .vtp), or volume mesh (.vtu .msh .mesh .node/.ele)")
      ->required();
  app.add_flag("--json", o->json, "print the report as JSON");
  app.add_flag("--allow-open", o->allow_open, "accept open boundaries (still 2-manifold, oriented, no self-intersection)");
  app.add_flag("--no-self-intersections", o->no_self_intersections, "skip the self-intersection test (large surfaces)");
  app.add_option("--fix", o->fix,
                 "surfaces: write a copy with every component oriented outward to this file (labels kept; e.g. "
                 "VMTK's inward aorta-surface.stl), and report on that copy");
  auto volume = std::make_shared<vasc::Volume_check_options>(); // volume meshes: cmd_volume.cpp
  vasc::add_volume_check_options(app, *volume);
  app.callback([o, volume] {
    if (io::is_volume_mesh_path(o->file))
      vasc::check_volume_file(o->file, o->json, *volume);
    else
      check_surface_file(*o);
  });
}

// ---- vasc tessellate ----------------------------------------------------------------------------------

struct Tessellate_options {
  std::string image, surface;
  std::string method = "direct";
  double iso = 0.5;
  bool iso_below = false;
  int label = 0;
  double threshold = std::nan("");
  bool four = false;
  std::string keep = "all";
  std::string keep_point;
  std::size_t min_faces = 0;
  bool paper_orientation = false;
  bool no_check = false;
};

void tessellate(const Tessellate_options& o) {
  Stopwatch clock;
  auto& log = vasc::logger();
  const image::Any_image any = io::read_image(o.image);
  surface::Indexed_triangles soup;
  const auto orientation = o.paper_orientation ? surface::Orientation::toward_increasing_label : surface::Orientation::outward;
  if (o.method == "direct") {
    image::Label_image labels;
    if (!std::isnan(o.threshold)) {
      const image::Image_f f = image::to_float(any);
      labels = image::Label_image(f.geometry(), 0);
      for (std::size_t n = 0; n < f.size(); ++n)
        labels[n] = f[n] >= o.threshold ? 1 : 0;
    } else {
      labels = image::to_labels(any, o.image);
    }
    surface::Direct_tessellation_parameters p;
    p.label = o.label;
    p.four_triangles = o.four;
    p.orientation = orientation;
    surface::Direct_tessellation_statistics s;
    soup = surface::tessellate_direct(labels, p, &s);
    log.info("direct tessellation: " + std::to_string(s.inside_voxels) + " inside voxels, " + std::to_string(s.voxel_faces) +
             " voxel faces, " + std::to_string(s.split_vertices) + " split vertices, " + std::to_string(s.split_edges) +
             " split edges, " + std::to_string(s.seconds) + " s");
  } else if (o.method == "iso") {
    image::Image_f f = image::to_float(any);
    if (o.label > 0)
      for (auto& v : f.values())
        v = v == float(o.label) ? 1.0f : 0.0f;
    surface::Marching_tetrahedra_parameters p;
    p.iso_value = std::isnan(o.threshold) ? o.iso : o.threshold;
    p.inside_above = !o.iso_below;
    p.orientation = orientation;
    surface::Marching_tetrahedra_statistics s;
    soup = surface::marching_tetrahedra(f, p, &s);
    log.info("marching tetrahedra: " + std::to_string(s.cells_crossed) + " cells crossed, " + std::to_string(s.values_on_iso) +
             " voxels on the iso-value, " + std::to_string(s.seconds) + " s");
  } else {
    throw Invalid_input("--method must be 'direct' or 'iso', not '" + o.method + "'");
  }
  surface::Component_selection sel;
  if (o.keep == "largest")
    sel.keep_largest = 1;
  else if (o.keep != "all") {
    std::size_t pos = 0;
    unsigned long n = 0;
    try {
      n = std::stoul(o.keep, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos != o.keep.size() || n == 0)
      throw Invalid_input("--keep must be 'largest', 'all' or a positive number, not '" + o.keep + "'");
    sel.keep_largest = n;
  }
  if (!o.keep_point.empty())
    sel.keep_point = vasc::parse_triplet(o.keep_point, "--keep-point");
  sel.min_triangles = o.min_faces;
  const auto cs = surface::select_components(soup, sel);
  log.info("components: " + std::to_string(cs.components_before) + " -> " + std::to_string(cs.components_after) +
           (sel.keep_point ? (cs.point_enclosed ? " (the point is inside the kept one)" : " (the closest one to the point)") : ""));
  if (soup.triangles.empty())
    throw Algorithm_failure(o.image + ": the surface is empty (no inside voxel, or every component was dropped)");
  if (!o.no_check) {
    surface::Check_parameters cp;
    const auto r = surface::check_soup(soup, cp);
    if (!r.valid()) {
      std::string why;
      for (std::size_t q = 0; q < r.problems.size() && q < 3; ++q)
        why += (q ? "; " : "") + r.problems[q];
      throw Algorithm_failure(o.image + ": the tessellated surface is not a valid closed manifold (" + why + ")");
    }
    log.info("check: closed, 2-manifold, outward, no self-intersection; " + std::to_string(r.components) +
             " components, volume " + std::to_string(r.volume) + " mm^3, area " + std::to_string(r.area) + " mm^2");
  }
  surface::write_triangle_soup(o.surface, soup);
  std::cout << o.surface << ": " << soup.triangles.size() << " triangles, " << soup.points.size() << " vertices, "
            << cs.components_after << " components, " << clock.seconds() << " s\n";
}

void setup_tessellate(CLI::App& app) {
  auto o = std::make_shared<Tessellate_options>();
  app.add_option("IMAGE", o->image, "input image (label image for --method direct, any image for iso)")->required();
  app.add_option("SURFACE", o->surface, "output surface (.off, .stl, .ply, .obj, .vtp; labels kept)")->required();
  app.add_option("--method", o->method, "direct: voxel faces (paper 3.1 Fig. 4c); iso: marching tetrahedra (Fig. 4a-b)")
      ->capture_default_str();
  app.add_option("--iso", o->iso, "iso-value for --method iso (image units; 0.5 for binary images)")->capture_default_str();
  app.add_flag("--iso-below", o->iso_below, "--method iso: inside is below the iso-value (dark vessels)");
  app.add_option("--label", o->label, "label to surround (0: every non-zero voxel)")->capture_default_str();
  app.add_option("--threshold", o->threshold,
                 "binarize a gray image first: inside where the real value >= THRESHOLD (image units); "
                 "with --method iso it is the iso-value");
  app.add_flag("--four-triangles", o->four, "4 triangles per voxel face around its centre (paper Fig. 4c) instead of 2");
  app.add_option("--keep", o->keep, "components to keep: all, largest, or the N largest")->capture_default_str();
  app.add_option("--keep-point", o->keep_point, "keep the component enclosing (or closest to) this world point x,y,z (mm)");
  app.add_option("--min-faces", o->min_faces, "drop components with fewer triangles (count)")->capture_default_str();
  app.add_flag("--paper-orientation", o->paper_orientation, "normals toward increasing intensity (paper 3.1) instead of outward");
  app.add_flag("--no-check", o->no_check, "skip the validity check of the result (closed, manifold, no self-intersection)");
  app.callback([o] { tessellate(*o); });
}

// ---- vasc bench surface ------------------------------------------------------------------------------

image::Label_image bench_image(std::size_t nx, std::size_t ny, std::size_t nz) {
  image::Image_geometry g;
  g.dims = {nx, ny, nz};
  image::Label_image im(g, 0);
  // a vessel-like phantom: a tube along k, two oblique branches, a sphere (an aneurysm)
  const double s = double(nx) / 256.0;
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        const double x = double(i), y = double(j), z = double(k);
        const double cx = 0.5 * nx, cy = 0.5 * ny;
        bool in = (x - cx) * (x - cx) + (y - cy) * (y - cy) < 400 * s * s;
        const double t = z / nz;
        const double bx = cx + (t - 0.5) * nx * 0.6, by = cy + 0.15 * ny * std::sin(6 * t);
        in = in || ((x - bx) * (x - bx) + (y - by) * (y - by) < 100 * s * s && z > 0.5 * nz);
        in = in || ((x - (2 * cx - bx)) * (x - (2 * cx - bx)) + (y - cy) * (y - cy) < 64 * s * s && z > 0.5 * nz);
        const double sx = x - 0.7 * nx, sy = y - 0.3 * ny, sz = z - 0.4 * nz;
        in = in || sx * sx + sy * sy + sz * sz < 900 * s * s;
        im(i, j, k) = in ? 1 : 0;
      }
  return im;
}

void bench(std::size_t repeats) {
  std::cout << "vasc bench surface: direct tessellation (with welding) vs a plain memory scan of the image\n"
               "(best of the repeats, thread CPU time: page faults on the output included, time descheduled not)\n";
  for (const auto dims : {std::array<std::size_t, 3>{256, 256, 128}, std::array<std::size_t, 3>{512, 512, 256}}) {
    const auto im = bench_image(dims[0], dims[1], dims[2]);
    const double nvox = double(im.size());
    double scan = 1e300, byte_scan = 1e300, tess = 1e300, tess_reused = 1e300, mesh_time = 1e300, mt = 1e300;
    surface::Indexed_triangles reused; // the output-reusing form: its storage is kept between the repeats
    std::uint64_t sum = 0;
    std::size_t triangles = 0, mt_triangles = 0;
    for (std::size_t r = 0; r < repeats; ++r) {
      Cpu_stopwatch c;
      const std::uint8_t* d = im.data();
      std::uint64_t acc = 0;
      const std::size_t n8 = im.size() / 8;
      for (std::size_t w = 0; w < n8; ++w) {
        std::uint64_t x;
        std::memcpy(&x, d + 8 * w, 8);
        acc += x;
      }
      for (std::size_t q = n8 * 8; q < im.size(); ++q)
        acc += d[q];
      scan = std::min(scan, c.seconds());
      sum += acc;
      c.restart();
      // the "plain memory scan": one pass, one voxel at a time, counting non-zero voxels
      std::size_t nonzero = 0;
      for (std::size_t q = 0; q < im.size(); ++q)
        nonzero += d[q] != 0 ? 1 : 0;
      byte_scan = std::min(byte_scan, c.seconds());
      sum += nonzero;
      c.restart();
      const auto soup = surface::tessellate_direct(im);
      tess = std::min(tess, c.seconds());
      triangles = soup.triangles.size();
      c.restart();
      surface::tessellate_direct(im, reused);
      tess_reused = std::min(tess_reused, c.seconds());
      if (reused.triangles != soup.triangles || reused.points != soup.points)
        throw Error("bench surface: the output-reusing tessellation differs from the other");
      c.restart();
      Surface_mesh m;
      surface::to_mesh(soup, m);
      mesh_time = std::min(mesh_time, c.seconds());
    }
    {
      image::Image_f f(im.geometry(), 0.0f);
      for (std::size_t n = 0; n < im.size(); ++n)
        f[n] = im[n];
      Cpu_stopwatch c;
      const auto soup = surface::marching_tetrahedra(f);
      mt = c.seconds();
      mt_triangles = soup.triangles.size();
    }
    std::printf("%zux%zux%zu (%.3g voxels): word scan (64-bit sums) %.4f s (%.3g voxels/s); voxel scan (count non-zero) "
                "%.4f s (%.3g voxels/s); checksum %llu\n",
                dims[0], dims[1], dims[2], nvox, scan, nvox / scan, byte_scan, nvox / byte_scan,
                (unsigned long long)(sum % 1000));
    std::printf("  direct tessellation to welded triangles: %.4f s, %zu triangles, %.3g triangles/s, %.3g voxels/s, "
                "ratio to the voxel scan %.3f (target 0.1), to the word scan %.3f\n",
                tess, triangles, triangles / tess, nvox / tess, byte_scan / tess, scan / tess);
    std::printf("  the same into reused output storage (no fresh memory): %.4f s, %.3g triangles/s, ratio to the voxel scan "
                "%.3f, to the word scan %.3f\n",
                tess_reused, triangles / tess_reused, byte_scan / tess_reused, scan / tess_reused);
    std::printf("  + building the CGAL Surface_mesh: %.4f s (ratio to the voxel scan including it: %.3f)\n", mesh_time,
                byte_scan / (tess + mesh_time));
    std::printf("  marching tetrahedra (float image, iso 0.5): %.4f s, %zu triangles, %.3g voxels/s, ratio to the voxel scan %.3f\n",
                mt, mt_triangles, nvox / mt, byte_scan / mt);
  }
}

void setup_bench(CLI::App& app) {
  auto repeats = std::make_shared<std::size_t>(3);
  app.add_option("--repeats", *repeats, "timed repetitions (the best is reported)")->capture_default_str();
  app.callback([repeats] { bench(std::max<std::size_t>(1, *repeats)); });
}

} // namespace

VASC_COMMAND("tessellate", 30, "image -> closed surface: direct voxel faces or marching tetrahedra (paper 3.1)", setup_tessellate);
VASC_COMMAND("check", 31, "validity report of a surface: closed, manifold, oriented, self-intersections, genus", setup_check);
VASC_COMMAND("bench surface", 930, "time tessellation beside a memory scan of the image", setup_bench);
