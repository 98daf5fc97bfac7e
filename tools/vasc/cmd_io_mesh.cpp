// vasc bench io-mesh: read speed of the surface mesh readers on a generated surface of about N
// triangles, beside the time to load the same file's bytes into memory (the plain read).
#include "command.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/io/surface_io.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <random>
#include <unistd.h>

namespace {

using namespace cgal_vasc;
namespace fs = std::filesystem;

struct Bench_options {
  std::size_t triangles = 1000000;
  std::string folder;
  int repeats = 3;
};

/// A closed box surface, n x n quads per side, corners jittered (float-representable coordinates).
io::Triangle_soup box(std::size_t target) {
  const int n = std::max(1, static_cast<int>(std::lround(std::sqrt(double(target) / 12.0))));
  io::Triangle_soup s;
  std::map<std::array<int, 3>, std::uint32_t> index;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  auto vertex = [&](std::array<int, 3> c) {
    auto it = index.find(c);
    if (it != index.end()) return it->second;
    std::array<double, 3> p{};
    for (int k = 0; k < 3; ++k) {
      volatile float f = static_cast<float>((c[k] + ((c[k] > 0 && c[k] < n) ? jitter(rng) : 0.0)) * 0.1);
      p[k] = f;
    }
    const auto id = static_cast<std::uint32_t>(s.points.size());
    s.points.push_back(p);
    index.emplace(c, id);
    return id;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int u = 0; u < n; ++u)
        for (int v = 0; v < n; ++v) {
          auto at = [&](int uu, int vv) {
            std::array<int, 3> c{};
            c[axis] = side * n;
            c[(axis + 1) % 3] = uu;
            c[(axis + 2) % 3] = vv;
            return vertex(c);
          };
          std::uint32_t a = at(u, v), b = at(u + 1, v), c = at(u + 1, v + 1), d = at(u, v + 1);
          if (side == 0) std::swap(b, d);
          const int label = axis == 0 ? 2 + side : 1;
          s.triangles.push_back({a, b, c});
          s.triangles.push_back({a, c, d});
          s.labels.push_back(label);
          s.labels.push_back(label);
        }
  s.names = {{1, "wall"}, {2, "inlet"}, {3, "outlet"}};
  return s;
}

void run(const Bench_options& o) {
  if (o.triangles < 12 || o.triangles > 200000000) throw Invalid_input("--triangles must be between 12 and 2e8");
  const fs::path dir = o.folder.empty() ? fs::temp_directory_path() / ("vasc_bench_io_mesh_" + std::to_string(::getpid())) : fs::path(o.folder);
  fs::create_directories(dir);
  const io::Triangle_soup soup = box(o.triangles);
  std::printf("surface: %zu triangles, %zu vertices (closed box, 3 labels), files in %s\n", soup.triangles.size(), soup.points.size(),
              dir.string().c_str());
  struct Case {
    const char* name;
    const char* file;
    io::Surface_write_options options;
  };
  std::vector<Case> cases;
  io::Surface_write_options w;
  cases.push_back({"STL binary", "b.stl", w});
  cases.push_back({"PLY binary", "b.ply", w});
  w.compress = false;
  cases.push_back({"VTP appended raw", "raw.vtp", w});
  w.compress = true;
  cases.push_back({"VTP appended raw zlib", "zlib.vtp", w});
  w.vtk_encoding = io::Vtk_encoding::inline_base64;
  cases.push_back({"VTP inline base64 zlib", "b64.vtp", w});
  w.binary = false;
  cases.push_back({"PLY ASCII", "a.ply", w});
  cases.push_back({"STL ASCII", "a.stl", w});
  std::printf("%-24s %10s %10s %12s %12s %14s %10s\n", "format", "MB", "bytes s", "soup s", "Surface_mesh s", "Mtriangles/s", "soup/bytes");
  for (const auto& c : cases) {
    const fs::path p = dir / c.file;
    io::write_triangle_soup(p, soup, c.options);
    double t_bytes = 1e30, t_soup = 1e30, t_mesh = 1e30;
    for (int r = 0; r < o.repeats; ++r) {
      Stopwatch sw;
      const std::string bytes = read_file_bytes(p);
      t_bytes = std::min(t_bytes, sw.seconds());
      sw.restart();
      const io::Triangle_soup back = io::read_triangle_soup(p);
      t_soup = std::min(t_soup, sw.seconds());
      if (back.triangles.size() != soup.triangles.size()) throw Algorithm_failure(std::string(c.name) + ": triangle count changed");
      sw.restart();
      const auto mesh = io::surface_from_soup(back, p.string());
      t_mesh = std::min(t_mesh, sw.seconds());
    }
    std::printf("%-24s %10.1f %10.4f %12.4f %12.4f %14.2f %10.1f\n", c.name, double(fs::file_size(p)) / 1e6, t_bytes, t_soup, t_mesh,
                double(soup.triangles.size()) / t_soup / 1e6, t_soup / t_bytes);
    fs::remove(p);
  }
  if (o.folder.empty()) fs::remove_all(dir);
  std::printf("(best of %d; 'bytes' = loading the file into memory, the floor for any reader; 'soup' = read_triangle_soup, "
              "'Surface_mesh' = building the halfedge mesh from the soup)\n", o.repeats);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("--triangles", o->triangles, "Approximate number of triangles of the generated surface (count)");
  app.add_option("--dir", o->folder, "Folder for the temporary files (default: the system temporary folder)");
  app.add_option("--repeats", o->repeats, "Timed repetitions; the best is printed (count)");
  app.callback([o] { run(*o); });
}

} // namespace

VASC_COMMAND("bench io-mesh", 900, "Read speed of the surface mesh readers (STL, PLY, VTP) beside a plain file read", setup);
