// vasc patch output: the surface with patch ids and the feature lines as polylines (VTK files).
#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/features/write_features.h>

#include <iomanip>
#include <limits>
#include <ostream>
#include <string>
#include <unordered_map>
#include <vector>

namespace cgal_vasc::features {

namespace {

using V = Surface_mesh::Vertex_index;
using F = Surface_mesh::Face_index;

void check_sizes(const Surface_mesh& m, const Feature_set& fs, const std::filesystem::path& path) {
  if (m.has_garbage())
    throw Invalid_input(path.string() + ": the mesh has removed elements (call collect_garbage() first)");
  if (fs.face_patch.size() != m.number_of_faces() || fs.corner_vertex.size() != m.number_of_vertices() ||
      fs.ridge_edge.size() != m.number_of_edges())
    throw Invalid_input(path.string() + ": the feature set does not belong to this mesh (element counts differ)");
  for (const auto& l : fs.lines)
    for (V v : l.vertices)
      if (std::size_t(v) >= m.number_of_vertices())
        throw Invalid_input(path.string() + ": a feature line has a vertex outside the mesh");
}

template <class Range>
void write_ints(std::ostream& out, const Range& values) {
  std::size_t n = 0;
  for (auto v : values) {
    out << v << ((++n % 16 == 0) ? '\n' : ' ');
  }
  out << '\n';
}

void write_point(std::ostream& out, const Point_3& p) {
  out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  for (char& c : e)
    c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

} // namespace

void write_patches(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface,
                   const Feature_set& features) {
  const Surface_mesh& m = surface.mesh;
  if (lower_extension(path) != ".vtp")
    throw Invalid_input(path.string() + ": the patch file must be a .vtp (VTK XML PolyData)");
  check_sizes(m, features, path);
  std::vector<int> labels(m.number_of_faces(), wall_label);
  if (auto found = m.property_map<F, int>(face_label_property); found.second)
    for (F f : m.faces())
      labels[std::size_t(f)] = found.first[f];

  Atomic_output_file file(path);
  std::ostream& out = file.stream();
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
      << "<PolyData>\n<Piece NumberOfPoints=\"" << m.number_of_vertices() << "\" NumberOfPolys=\""
      << m.number_of_faces() << "\">\n";
  out << "<PointData>\n<DataArray type=\"Int32\" Name=\"corner\" format=\"ascii\">\n";
  std::vector<int> corner(features.corner_vertex.begin(), features.corner_vertex.end());
  write_ints(out, corner);
  out << "</DataArray>\n</PointData>\n";
  out << "<CellData Scalars=\"patch\">\n<DataArray type=\"Int32\" Name=\"patch\" format=\"ascii\">\n";
  write_ints(out, features.face_patch);
  out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"CellEntityIds\" format=\"ascii\">\n";
  write_ints(out, labels);
  out << "</DataArray>\n</CellData>\n";
  out << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (V v : m.vertices())
    write_point(out, m.point(v));
  out << "</DataArray>\n</Points>\n<Polys>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  std::vector<std::size_t> conn, offsets;
  conn.reserve(3 * m.number_of_faces());
  for (F f : m.faces()) {
    for (V v : CGAL::vertices_around_face(m.halfedge(f), m))
      conn.push_back(std::size_t(v));
    offsets.push_back(conn.size());
  }
  write_ints(out, conn);
  out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  write_ints(out, offsets);
  out << "</DataArray>\n</Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  file.commit();
}

void write_feature_lines(const std::filesystem::path& path, const Surface_mesh& m, const Feature_set& features) {
  const std::string ext = lower_extension(path);
  if (ext != ".vtp" && ext != ".vtk")
    throw Invalid_input(path.string() + ": the line file must be a .vtp (VTK XML) or .vtk (legacy) file");
  check_sizes(m, features, path);

  // Compact point numbering: only the vertices on lines.
  std::unordered_map<std::size_t, std::size_t> index;
  std::vector<V> points;
  std::vector<std::size_t> conn, offsets;
  for (const auto& l : features.lines) {
    for (V v : l.vertices) {
      auto [it, inserted] = index.emplace(std::size_t(v), points.size());
      if (inserted)
        points.push_back(v);
      conn.push_back(it->second);
    }
    if (l.closed && !l.vertices.empty())
      conn.push_back(index[std::size_t(l.vertices.front())]);
    offsets.push_back(conn.size());
  }
  std::vector<int> line_id, closed, left, right, corner, vertex;
  for (std::size_t i = 0; i < features.lines.size(); ++i) {
    line_id.push_back(int(i));
    closed.push_back(features.lines[i].closed ? 1 : 0);
    left.push_back(features.lines[i].left_patch);
    right.push_back(features.lines[i].right_patch);
  }
  for (V v : points) {
    corner.push_back(features.corner_vertex[std::size_t(v)]);
    vertex.push_back(int(std::size_t(v)));
  }

  Atomic_output_file file(path);
  std::ostream& out = file.stream();
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  if (ext == ".vtp") {
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
        << "<PolyData>\n<Piece NumberOfPoints=\"" << points.size() << "\" NumberOfLines=\"" << features.lines.size()
        << "\">\n";
    out << "<PointData>\n<DataArray type=\"Int32\" Name=\"corner\" format=\"ascii\">\n";
    write_ints(out, corner);
    out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"vertex\" format=\"ascii\">\n";
    write_ints(out, vertex);
    out << "</DataArray>\n</PointData>\n<CellData Scalars=\"line\">\n";
    const std::pair<const char*, const std::vector<int>*> arrays[] = {
        {"line", &line_id}, {"closed", &closed}, {"left_patch", &left}, {"right_patch", &right}};
    for (const auto& [name, values] : arrays) {
      out << "<DataArray type=\"Int32\" Name=\"" << name << "\" format=\"ascii\">\n";
      write_ints(out, *values);
      out << "</DataArray>\n";
    }
    out << "</CellData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (V v : points)
      write_point(out, m.point(v));
    out << "</DataArray>\n</Points>\n<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    write_ints(out, conn);
    out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    write_ints(out, offsets);
    out << "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  } else {
    out << "# vtk DataFile Version 3.0\ncgal_vasc feature lines\nASCII\nDATASET POLYDATA\nPOINTS " << points.size()
        << " double\n";
    for (V v : points)
      write_point(out, m.point(v));
    out << "LINES " << features.lines.size() << ' ' << (conn.size() + features.lines.size()) << '\n';
    std::size_t begin = 0;
    for (std::size_t end : offsets) {
      out << (end - begin);
      for (std::size_t k = begin; k < end; ++k)
        out << ' ' << conn[k];
      out << '\n';
      begin = end;
    }
    out << "CELL_DATA " << features.lines.size() << "\nFIELD line_data 4\n";
    const std::pair<const char*, const std::vector<int>*> arrays[] = {
        {"line", &line_id}, {"closed", &closed}, {"left_patch", &left}, {"right_patch", &right}};
    for (const auto& [name, values] : arrays) {
      out << name << " 1 " << values->size() << " int\n";
      write_ints(out, *values);
    }
    out << "POINT_DATA " << points.size() << "\nFIELD point_data 2\ncorner 1 " << points.size() << " int\n";
    write_ints(out, corner);
    out << "vertex 1 " << points.size() << " int\n";
    write_ints(out, vertex);
  }
  file.commit();
}

} // namespace cgal_vasc::features
