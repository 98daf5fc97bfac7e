// Surface files for the smooth/improve/quality tools (see surface_file.h).
#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/smooth/internal/surface_file.h>

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/boost/graph/IO/polygon_mesh_io.h>
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Surface_mesh/IO/PLY.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>

namespace cgal_vasc::smooth::internal {

namespace PMP = CGAL::Polygon_mesh_processing;

Labelled_surface<Surface_mesh> read_surface_file(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path))
    throw Io_error(path.string() + ": no such file");
  const std::string ext = full_extension(path);
  Labelled_surface<Surface_mesh> s;
  if (ext == ".ply") {
    std::ifstream in(path, std::ios::binary);
    if (!in)
      throw Io_error(path.string() + ": cannot open");
    if (!CGAL::IO::read_PLY(in, s.mesh))
      throw Format_error(path.string() + ": not a readable PLY surface");
  } else if (ext == ".off" || ext == ".stl" || ext == ".obj") {
    std::vector<Point_3> points;
    std::vector<std::vector<std::size_t>> polygons;
    if (!CGAL::IO::read_polygon_soup(path.string(), points, polygons))
      throw Format_error(path.string() + ": not a readable surface");
    for (const auto& p : points)
      if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
        throw Format_error(path.string() + ": non-finite coordinate");
    for (const auto& poly : polygons) {
      if (poly.size() != 3)
        throw Format_error(path.string() + ": a face has " + std::to_string(poly.size()) + " vertices (triangles only)");
      for (auto i : poly)
        if (i >= points.size())
          throw Format_error(path.string() + ": vertex index out of range");
    }
    PMP::repair_polygon_soup(points, polygons);
    // orient_polygon_soup returns false when it had to split non-manifold edges or vertices: the
    // result would have cracks there, so refuse instead of smoothing it.
    if (!PMP::orient_polygon_soup(points, polygons))
      throw Format_error(path.string() + ": non-manifold edge or vertex (or a surface that cannot be "
                         "oriented consistently); `vasc check` lists them");
    if (!PMP::is_polygon_soup_a_polygon_mesh(polygons))
      throw Format_error(path.string() + ": the triangles do not form a manifold surface");
    PMP::polygon_soup_to_polygon_mesh(points, polygons, s.mesh);
  } else
    throw Invalid_input(path.string() + ": unknown surface extension '" + ext + "' (.off .stl .ply .obj)");
  if (num_faces(s.mesh) == 0)
    throw Format_error(path.string() + ": no triangle");
  if (!CGAL::is_triangle_mesh(s.mesh))
    throw Format_error(path.string() + ": non-triangle faces");
  face_labels(s.mesh); // wall label where the file had none
  return s;
}

void write_surface_file(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& s) {
  const std::string ext = full_extension(path);
  Atomic_output_file out(path);
  bool ok = false;
  if (ext == ".ply") {
    CGAL::IO::set_binary_mode(out.stream());
    ok = CGAL::IO::write_PLY(out.stream(), s.mesh);
  } else if (ext == ".off") {
    out.stream().precision(17);
    ok = CGAL::IO::write_OFF(out.stream(), s.mesh);
  } else if (ext == ".obj") {
    out.stream().precision(17);
    ok = CGAL::IO::write_OBJ(out.stream(), s.mesh);
  } else if (ext == ".stl") {
    CGAL::IO::set_binary_mode(out.stream());
    ok = CGAL::IO::write_STL(out.stream(), s.mesh);
  } else
    throw Invalid_input(path.string() + ": unknown surface extension '" + ext + "' (.off .stl .ply .obj)");
  if (!ok)
    throw Io_error(path.string() + ": write failed");
  out.commit();
}

Surface_mesh make_icosphere(int level, double r) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                          {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::size_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                               {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                               {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                               {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<std::size_t, std::size_t>, std::size_t> mid;
    auto m = [&](std::size_t a, std::size_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end())
        return it->second;
      p.push_back({(p[a][0] + p[b][0]) / 2, (p[a][1] + p[b][1]) / 2, (p[a][2] + p[b][2]) / 2});
      mid[key] = p.size() - 1;
      return p.size() - 1;
    };
    std::vector<std::array<std::size_t, 3>> g;
    g.reserve(4 * f.size());
    for (const auto& tr : f) {
      const auto ab = m(tr[0], tr[1]), bc = m(tr[1], tr[2]), ca = m(tr[2], tr[0]);
      g.push_back({tr[0], ab, ca});
      g.push_back({tr[1], bc, ab});
      g.push_back({tr[2], ca, bc});
      g.push_back({ab, bc, ca});
    }
    f.swap(g);
  }
  Surface_mesh mesh;
  std::vector<Surface_mesh::Vertex_index> v;
  for (auto& q : p) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    v.push_back(mesh.add_vertex(Point_3(r * q[0] / n, r * q[1] / n, r * q[2] / n)));
  }
  for (const auto& tr : f)
    mesh.add_face(v[tr[0]], v[tr[1]], v[tr[2]]);
  return mesh;
}

} // namespace cgal_vasc::smooth::internal
