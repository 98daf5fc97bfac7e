// Volume mesh I/O: format dispatch, checks, VTK XML UnstructuredGrid (.vtu + boundary .vtp),
// Medit (.mesh) and TetGen (.node/.ele/.face).
#include "volume_internal.h"

#include <cgal_vasc/core/atomic_file.h>

#include <algorithm>
#include <limits>
#include <unordered_map>

namespace cgal_vasc::io {

using namespace internal;
using volume::Volume_mesh;
namespace fs = std::filesystem;

// ------------------------------------------------------------------------------------------------
// checks

void internal::check_volume(const Volume_mesh& m, const std::string& file) {
  const std::size_t n = m.points.size();
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(m.points[i][k])) format_fail(file, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
  for (std::size_t t = 0; t < m.tetrahedra.size(); ++t) {
    const auto& c = m.tetrahedra[t];
    for (int k = 0; k < 4; ++k)
      if (c[k] >= n)
        format_fail(file, "tetrahedron " + std::to_string(t) + " uses vertex " + std::to_string(c[k]) + ", out of range (the file has " +
                              std::to_string(n) + " vertices)");
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        if (c[a] == c[b]) format_fail(file, "tetrahedron " + std::to_string(t) + " repeats vertex " + std::to_string(c[a]));
  }
  for (std::size_t f = 0; f < m.boundary_faces.size(); ++f) {
    const auto& c = m.boundary_faces[f];
    for (int k = 0; k < 3; ++k)
      if (c[k] >= n)
        format_fail(file, "boundary triangle " + std::to_string(f) + " uses vertex " + std::to_string(c[k]) + ", out of range (the file has " +
                              std::to_string(n) + " vertices)");
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) format_fail(file, "boundary triangle " + std::to_string(f) + " repeats a vertex");
  }
  if (m.boundary_labels.size() != m.boundary_faces.size())
    format_fail(file, std::to_string(m.boundary_labels.size()) + " labels for " + std::to_string(m.boundary_faces.size()) + " boundary triangles");
  if (!m.regions.empty() && m.regions.size() != m.tetrahedra.size())
    format_fail(file, std::to_string(m.regions.size()) + " regions for " + std::to_string(m.tetrahedra.size()) + " tetrahedra");
}

void internal::check_volume_for_writing(const Volume_mesh& m, const std::string& file) {
  try {
    check_volume(m, file);
  } catch (const Format_error& e) {
    throw Invalid_input(std::string(e.what()) + " (mesh to write)");
  }
  for (const auto& [id, name] : m.label_names) check_label_name(file, name);
}

namespace {

/// Regions that are all 0 are the same as no regions.
void normalize_regions(Volume_mesh& m) {
  if (std::all_of(m.regions.begin(), m.regions.end(), [](int r) { return r == 0; })) m.regions.clear();
}

/// Whole file with '#' comments blanked out; `cgal_vasc label` comments collected.
std::string strip_comments(const std::string& bytes, Label_table& labels) {
  std::string out = bytes;
  std::size_t pos = 0;
  while ((pos = out.find('#', pos)) != std::string::npos) {
    std::size_t e = out.find('\n', pos);
    if (e == std::string::npos) e = out.size();
    int id;
    std::string name;
    if (parse_label_comment(std::string_view(bytes).substr(pos + 1, e - pos - 1), id, name)) labels[id] = name;
    std::fill(out.begin() + static_cast<std::ptrdiff_t>(pos), out.begin() + static_cast<std::ptrdiff_t>(e), ' ');
    pos = e;
  }
  return out;
}

void append_label_comments(std::string& out, const Label_table& names) {
  for (const auto& [id, name] : names) {
    out += "# ";
    out += label_comment_key;
    out += ' ' + std::to_string(id) + ' ' + name + '\n';
  }
}

std::uint32_t to_index(Text_cursor& in, std::int64_t v, std::int64_t base, std::size_t n, const char* what, std::size_t element) {
  const std::int64_t i = v - base;
  if (i < 0 || static_cast<std::uint64_t>(i) >= n)
    in.fail(std::string(what) + " " + std::to_string(element) + " uses vertex " + std::to_string(v) + ", out of range (the file has " +
            std::to_string(n) + " vertices numbered from " + std::to_string(base) + ")");
  return static_cast<std::uint32_t>(i);
}

// ------------------------------------------------------------------------------------------------
// VTU

constexpr const char* region_arrays[] = {"ModelRegionID", "RegionId", "gmsh:physical", "CellEntityIds"};
constexpr const char* label_arrays[] = {"CellEntityIds", "ModelFaceID", "gmsh:physical"};

std::string write_vtu(const Volume_mesh& m, const Volume_write_options& o) {
  Vtk_xml_writer w(o.binary, o.vtk_encoding, o.compress, false, 32768);
  const std::size_t np = m.points.size(), nt = m.tetrahedra.size();
  std::string x = "  <UnstructuredGrid>\n";
  if (!m.label_names.empty()) {
    std::vector<std::int32_t> ids;
    std::vector<std::string> names;
    for (const auto& [id, name] : m.label_names) {
      ids.push_back(id);
      names.push_back(name);
    }
    x += "    <FieldData>\n";
    w.data_array(x, "      ", "Int32", "LabelIds", 1, ids.data(), ids.size(), 4, " NumberOfTuples=\"" + std::to_string(ids.size()) + "\"");
    w.string_array(x, "      ", "LabelNames", names);
    x += "    </FieldData>\n";
  }
  x += "    <Piece NumberOfPoints=\"" + std::to_string(np) + "\" NumberOfCells=\"" + std::to_string(nt) + "\">\n";
  std::vector<std::int32_t> node_ids(np), element_ids(nt), regions(nt, 0);
  for (std::size_t i = 0; i < np; ++i) node_ids[i] = static_cast<std::int32_t>(i + 1);
  for (std::size_t t = 0; t < nt; ++t) element_ids[t] = static_cast<std::int32_t>(t + 1);
  if (!m.regions.empty()) std::copy(m.regions.begin(), m.regions.end(), regions.begin());
  x += "      <PointData Scalars=\"GlobalNodeID\">\n";
  w.data_array(x, "        ", "Int32", "GlobalNodeID", 1, node_ids.data(), np, 4);
  x += "      </PointData>\n      <CellData Scalars=\"ModelRegionID\">\n";
  w.data_array(x, "        ", "Int32", "ModelRegionID", 1, regions.data(), nt, 4);
  w.data_array(x, "        ", "Int32", "GlobalElementID", 1, element_ids.data(), nt, 4);
  x += "      </CellData>\n      <Points>\n";
  std::vector<double> xyz(3 * np);
  for (std::size_t i = 0; i < np; ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = m.points[i][k];
  w.data_array(x, "        ", "Float64", "Points", 3, xyz.data(), xyz.size(), 8);
  x += "      </Points>\n      <Cells>\n";
  std::vector<std::int64_t> conn(4 * nt), offs(nt);
  std::vector<std::uint8_t> types(nt, 10);
  for (std::size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 4; ++k) conn[4 * t + k] = m.tetrahedra[t][k];
    offs[t] = static_cast<std::int64_t>(4 * (t + 1));
  }
  w.data_array(x, "        ", "Int64", "connectivity", 1, conn.data(), conn.size(), 8);
  w.data_array(x, "        ", "Int64", "offsets", 1, offs.data(), offs.size(), 8);
  w.data_array(x, "        ", "UInt8", "types", 1, types.data(), types.size(), 1);
  x += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n";
  return w.finish(x, "UnstructuredGrid");
}

std::string write_boundary_vtp(const Volume_mesh& m, const Volume_write_options& o) {
  Triangle_soup soup;
  std::vector<std::uint32_t> local(m.points.size(), std::numeric_limits<std::uint32_t>::max());
  std::vector<std::uint32_t> used;
  for (const auto& f : m.boundary_faces)
    for (auto v : f) used.push_back(v);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::vector<std::int32_t> global(used.size());
  for (std::size_t i = 0; i < used.size(); ++i) {
    local[used[i]] = static_cast<std::uint32_t>(i);
    soup.points.push_back(m.points[used[i]]);
    global[i] = static_cast<std::int32_t>(used[i] + 1);
  }
  for (const auto& f : m.boundary_faces) soup.triangles.push_back({local[f[0]], local[f[1]], local[f[2]]});
  soup.labels = m.boundary_labels;
  soup.names = m.label_names;
  Surface_write_options so;
  so.binary = o.binary;
  so.compress = o.compress;
  so.vtk_encoding = o.vtk_encoding;
  std::vector<std::int32_t> face_ids(m.boundary_labels.begin(), m.boundary_labels.end());
  return write_vtp(soup, so, {{"GlobalNodeID", global}}, {{"ModelFaceID", face_ids}});
}

Volume_mesh read_vtu(const std::string& bytes, const fs::path& path) {
  const std::string file = path.string();
  const Vtk_xml_file vtk(bytes, file);
  if (const auto* t = vtk.root().attribute("type"); !t || *t != "UnstructuredGrid")
    format_fail(file, "a .vtu file must hold an UnstructuredGrid, this one holds '" + (t ? *t : std::string()) + "'");
  Volume_mesh m;
  if (const auto* fd = vtk.dataset().child("FieldData")) {
    const Xml_element *ids = nullptr, *names = nullptr;
    for (const auto& a : fd->children) {
      const auto* n = a.attribute("Name");
      if (a.name == "DataArray" && n && *n == "LabelIds") ids = &a;
      if (a.name == "DataArray" && n && *n == "LabelNames") names = &a;
    }
    if (ids && names) {
      const auto iv = vtk.read_ints(*ids, std::size_t(-1), 1);
      const auto nv = vtk.read_strings(*names);
      if (iv.size() != nv.size()) format_fail(file, "field data LabelIds and LabelNames differ in length");
      for (std::size_t i = 0; i < iv.size(); ++i) m.label_names[static_cast<int>(iv[i])] = nv[i];
    }
  }
  bool any_region_array = false;
  for (const Xml_element* piece : vtk.pieces()) {
    const std::size_t np = vtk.count_attribute(*piece, "NumberOfPoints");
    const std::size_t nc = vtk.count_attribute(*piece, "NumberOfCells");
    const std::uint32_t base = static_cast<std::uint32_t>(m.points.size());
    if (np > 0) {
      const Xml_element* pts = piece->child("Points");
      if (!pts || !pts->child("DataArray")) format_fail(file, "<Piece> has " + std::to_string(np) + " points but no <Points> array");
      const auto xyz = vtk.read_doubles(*pts->child("DataArray"), np, 3);
      for (std::size_t i = 0; i < np; ++i) m.points.push_back({xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]});
    }
    if (nc == 0) continue;
    const Xml_element* cells = piece->child("Cells");
    if (!cells) format_fail(file, "<Piece> announces " + std::to_string(nc) + " cells but has no <Cells>");
    const Xml_element *c = nullptr, *o = nullptr, *ty = nullptr;
    for (const auto& a : cells->children) {
      const auto* n = a.attribute("Name");
      if (a.name != "DataArray" || !n) continue;
      if (*n == "connectivity") c = &a;
      if (*n == "offsets") o = &a;
      if (*n == "types") ty = &a;
    }
    if (!c || !o || !ty) format_fail(file, "<Cells> needs 'connectivity', 'offsets' and 'types' arrays");
    const auto offs = vtk.read_ints(*o, nc, 1);
    const auto types = vtk.read_ints(*ty, nc, 1);
    const auto conn = vtk.read_ints(*c, std::size_t(-1), 1);
    std::vector<std::int64_t> regions, labels;
    if (const auto* cd = piece->child("CellData")) {
      auto find = [&](const auto& names) -> const Xml_element* {
        for (const char* want : names)
          for (const auto& a : cd->children)
            if (a.name == "DataArray" && a.attribute("Name") && *a.attribute("Name") == want) return &a;
        return nullptr;
      };
      if (const auto* r = find(region_arrays)) {
        regions = vtk.read_ints(*r, nc, 1);
        any_region_array = true;
      }
      if (const auto* l = find(label_arrays)) labels = vtk.read_ints(*l, nc, 1);
    }
    std::int64_t prev = 0;
    for (std::size_t i = 0; i < nc; ++i) {
      const std::int64_t b = prev, e = offs[i];
      if (e < b || static_cast<std::size_t>(e) > conn.size())
        format_fail(file, "cell " + std::to_string(i) + ": offsets decrease or point past the connectivity (" + std::to_string(conn.size()) + " entries)");
      prev = e;
      const std::size_t count = static_cast<std::size_t>(e - b);
      auto vertex = [&](std::int64_t k) {
        const std::int64_t v = conn[static_cast<std::size_t>(b + k)];
        if (v < 0 || static_cast<std::size_t>(v) >= np)
          format_fail(file, "cell " + std::to_string(i) + " uses vertex " + std::to_string(v) + ", out of range (the piece has " + std::to_string(np) + " points)");
        return base + static_cast<std::uint32_t>(v);
      };
      const std::int64_t type = types[i];
      if (type == 10) {
        if (count != 4) format_fail(file, "tetrahedron cell " + std::to_string(i) + " has " + std::to_string(count) + " vertices");
        m.tetrahedra.push_back({vertex(0), vertex(1), vertex(2), vertex(3)});
        m.regions.push_back(regions.empty() ? 0 : static_cast<int>(regions[i]));
      } else if (type == 5) {
        if (count != 3) format_fail(file, "triangle cell " + std::to_string(i) + " has " + std::to_string(count) + " vertices");
        m.boundary_faces.push_back({vertex(0), vertex(1), vertex(2)});
        m.boundary_labels.push_back(labels.empty() ? wall_label : static_cast<int>(labels[i]));
      } else if (type == 1 || type == 3) {
        // vertices and lines: not part of a tetrahedral mesh; skipped
      } else {
        format_fail(file, "cell " + std::to_string(i) + " has VTK type " + std::to_string(type) +
                              ", not supported (a Volume_mesh holds tetrahedra, type 10, and boundary triangles, type 5)");
      }
    }
    if (static_cast<std::size_t>(prev) != conn.size())
      format_fail(file, "the last cell offset is " + std::to_string(prev) + " but the connectivity has " + std::to_string(conn.size()) + " entries");
  }
  (void)any_region_array;
  // the companion boundary file
  const fs::path companion = boundary_vtp_path(path);
  if (m.boundary_faces.empty() && fs::exists(companion)) {
    const Triangle_soup soup = read_triangle_soup(companion);
    const std::string cfile = companion.string();
    std::vector<std::uint32_t> map(soup.points.size());
    const auto it = soup.point_fields.find("GlobalNodeID");
    if (it != soup.point_fields.end()) {
      for (std::size_t i = 0; i < map.size(); ++i) {
        const double g = it->second[i];
        if (!(g >= 1) || g > double(m.points.size()) || g != std::floor(g))
          format_fail(cfile, "GlobalNodeID " + std::to_string(g) + " of point " + std::to_string(i) + " is not a node of '" + file + "'");
        map[i] = static_cast<std::uint32_t>(g - 1);
        const auto& p = m.points[map[i]];
        if (p != soup.points[i])
          format_fail(cfile, "point " + std::to_string(i) + " is not at the position of node " + std::to_string(map[i] + 1) + " of '" + file + "'");
      }
    } else {
      // no ids: match exact coordinates
      std::map<std::array<double, 3>, std::uint32_t> at;
      for (std::size_t i = 0; i < m.points.size(); ++i) at.emplace(m.points[i], static_cast<std::uint32_t>(i));
      for (std::size_t i = 0; i < map.size(); ++i) {
        const auto f = at.find(soup.points[i]);
        if (f == at.end()) format_fail(cfile, "point " + std::to_string(i) + " is not a node of '" + file + "' (and the file has no GlobalNodeID)");
        map[i] = f->second;
      }
    }
    for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
      const auto& t = soup.triangles[f];
      m.boundary_faces.push_back({map[t[0]], map[t[1]], map[t[2]]});
      m.boundary_labels.push_back(soup.labels[f]);
    }
    for (const auto& [id, name] : soup.names) m.label_names.emplace(id, name);
  }
  return m;
}

// ------------------------------------------------------------------------------------------------
// Medit .mesh

std::string write_medit(const Volume_mesh& m) {
  std::string out = "MeshVersionFormatted 2\nDimension 3\n";
  append_label_comments(out, m.label_names);
  out.reserve(m.points.size() * 64 + (m.tetrahedra.size() + m.boundary_faces.size()) * 40 + 256);
  out += "Vertices\n" + std::to_string(m.points.size()) + "\n";
  for (const auto& p : m.points) {
    append_xyz(out, p);
    out += " 0\n";
  }
  out += "Triangles\n" + std::to_string(m.boundary_faces.size()) + "\n";
  for (std::size_t f = 0; f < m.boundary_faces.size(); ++f) {
    for (auto v : m.boundary_faces[f]) {
      append_int(out, v + 1);
      out += ' ';
    }
    append_int(out, m.boundary_labels[f]);
    out += '\n';
  }
  out += "Tetrahedra\n" + std::to_string(m.tetrahedra.size()) + "\n";
  for (std::size_t t = 0; t < m.tetrahedra.size(); ++t) {
    for (auto v : m.tetrahedra[t]) {
      append_int(out, v + 1);
      out += ' ';
    }
    append_int(out, m.regions.empty() ? 0 : m.regions[t]);
    out += '\n';
  }
  out += "End\n";
  return out;
}

Volume_mesh read_medit(const std::string& raw, const std::string& file) {
  Volume_mesh m;
  const std::string bytes = strip_comments(raw, m.label_names);
  Text_cursor in(bytes, file);
  bool seen_version = false;
  for (;;) {
    const std::string_view key = in.token();
    if (key.empty()) break;
    if (key == "End") break;
    if (key == "MeshVersionFormatted") {
      const auto v = in.read_int("the mesh version");
      if (v < 1 || v > 4) in.fail("unsupported MeshVersionFormatted " + std::to_string(v));
      seen_version = true;
      continue;
    }
    if (!seen_version) in.fail("not a Medit file: expected 'MeshVersionFormatted', found '" + std::string(key.substr(0, 40)) + "'");
    if (key == "Dimension") {
      const auto d = in.read_int("the dimension");
      if (d != 3) in.fail("Dimension " + std::to_string(d) + ": only 3D meshes are supported");
      continue;
    }
    const std::size_t n = in.read_count(key == "Vertices" ? "the number of vertices" : "an element count", bytes.size());
    if (key == "Vertices") {
      m.points.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) m.points[i][k] = in.read_double("a coordinate");
        in.read_int("a vertex reference");
      }
    } else if (key == "Triangles") {
      for (std::size_t f = 0; f < n; ++f) {
        std::array<std::uint32_t, 3> t{};
        for (int k = 0; k < 3; ++k) t[k] = to_index(in, in.read_int("a vertex index"), 1, m.points.size(), "triangle", f);
        m.boundary_faces.push_back(t);
        m.boundary_labels.push_back(static_cast<int>(in.read_int("a triangle reference")));
      }
    } else if (key == "Tetrahedra") {
      for (std::size_t e = 0; e < n; ++e) {
        std::array<std::uint32_t, 4> t{};
        for (int k = 0; k < 4; ++k) t[k] = to_index(in, in.read_int("a vertex index"), 1, m.points.size(), "tetrahedron", e);
        m.tetrahedra.push_back(t);
        m.regions.push_back(static_cast<int>(in.read_int("a tetrahedron reference")));
      }
    } else {
      // sections Volume_mesh has no use for: skip their records (count x values)
      static const std::map<std::string, int, std::less<>> skip = {
          {"Edges", 3}, {"Corners", 1}, {"RequiredVertices", 1}, {"Ridges", 1}, {"RequiredEdges", 1}, {"RequiredTriangles", 1},
          {"Normals", 3}, {"NormalAtVertices", 2}, {"Tangents", 3}, {"TangentAtVertices", 2}, {"RequiredTetrahedra", 1}};
      const auto it = skip.find(key);
      if (it == skip.end()) {
        if ((key == "Quadrilaterals" || key == "Hexahedra" || key == "Prisms" || key == "Pyramids") && n == 0) continue;
        in.fail("section '" + std::string(key.substr(0, 40)) + "' is not supported (a Volume_mesh holds tetrahedra and triangles)");
      }
      for (std::size_t i = 0; i < n * static_cast<std::size_t>(it->second); ++i) in.read_double("a value");
    }
  }
  if (!seen_version) format_fail(file, "not a Medit file: empty, or no 'MeshVersionFormatted'");
  return m;
}

// ------------------------------------------------------------------------------------------------
// TetGen .node/.ele/.face

fs::path with_extension(const fs::path& p, const char* ext) {
  fs::path q = p;
  q.replace_extension(ext);
  return q;
}

Volume_mesh read_tetgen(const fs::path& path) {
  Volume_mesh m;
  const fs::path node = with_extension(path, ".node"), ele = with_extension(path, ".ele"), face = with_extension(path, ".face");
  std::int64_t base = 0;
  {
    const std::string bytes = strip_comments(read_file_bytes(node), m.label_names);
    Text_cursor in(bytes, node.string());
    const std::size_t n = in.read_count("the number of points", bytes.size());
    const auto dim = in.read_int("the dimension");
    if (dim != 3) in.fail("dimension " + std::to_string(dim) + ": only 3D .node files are supported");
    const std::size_t attributes = in.read_count("the number of attributes", 1000);
    const auto markers = in.read_int("the boundary marker flag");
    if (markers != 0 && markers != 1) in.fail("the boundary marker flag must be 0 or 1");
    m.points.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto index = in.read_int("a point index");
      if (i == 0) {
        base = index;
        if (base != 0 && base != 1) in.fail("the first point index is " + std::to_string(base) + ", expected 0 or 1");
      } else if (index != base + static_cast<std::int64_t>(i)) {
        in.fail("point " + std::to_string(i) + " has index " + std::to_string(index) + ", expected " + std::to_string(base + std::int64_t(i)));
      }
      for (int k = 0; k < 3; ++k) m.points[i][k] = in.read_double("a coordinate");
      for (std::size_t a = 0; a < attributes; ++a) in.read_double("a point attribute");
      if (markers) in.read_int("a boundary marker");
    }
  }
  {
    const std::string bytes = strip_comments(read_file_bytes(ele), m.label_names);
    Text_cursor in(bytes, ele.string());
    const std::size_t n = in.read_count("the number of tetrahedra", bytes.size());
    const auto per = in.read_int("the number of nodes per tetrahedron");
    if (per != 4) in.fail(std::to_string(per) + " nodes per tetrahedron: only linear tetrahedra (4) are supported");
    const std::size_t attributes = in.read_count("the number of attributes", 1000);
    m.tetrahedra.resize(n);
    for (std::size_t t = 0; t < n; ++t) {
      in.read_int("a tetrahedron index");
      for (int k = 0; k < 4; ++k) m.tetrahedra[t][k] = to_index(in, in.read_int("a vertex index"), base, m.points.size(), "tetrahedron", t);
      for (std::size_t a = 0; a < attributes; ++a) {
        const double r = in.read_double("a region attribute");
        if (a == 0) m.regions.push_back(static_cast<int>(std::lround(r)));
      }
    }
  }
  if (fs::exists(face)) {
    const std::string bytes = strip_comments(read_file_bytes(face), m.label_names);
    Text_cursor in(bytes, face.string());
    const std::size_t n = in.read_count("the number of faces", bytes.size());
    const auto markers = in.read_int("the boundary marker flag");
    if (markers != 0 && markers != 1) in.fail("the boundary marker flag must be 0 or 1");
    for (std::size_t f = 0; f < n; ++f) {
      in.read_int("a face index");
      std::array<std::uint32_t, 3> t{};
      for (int k = 0; k < 3; ++k) t[k] = to_index(in, in.read_int("a vertex index"), base, m.points.size(), "face", f);
      m.boundary_faces.push_back(t);
      m.boundary_labels.push_back(markers ? static_cast<int>(in.read_int("a boundary marker")) : wall_label);
    }
  }
  return m;
}

void write_tetgen(const fs::path& path, const Volume_mesh& m) {
  std::string node = "# written by cgal_vasc\n" + std::to_string(m.points.size()) + " 3 0 0\n";
  for (std::size_t i = 0; i < m.points.size(); ++i) {
    append_int(node, i + 1);
    for (int k = 0; k < 3; ++k) {
      node += ' ';
      append_double(node, m.points[i][k]);
    }
    node += '\n';
  }
  std::string ele = std::to_string(m.tetrahedra.size()) + " 4 " + (m.regions.empty() ? "0" : "1") + "\n";
  for (std::size_t t = 0; t < m.tetrahedra.size(); ++t) {
    append_int(ele, t + 1);
    for (auto v : m.tetrahedra[t]) {
      ele += ' ';
      append_int(ele, v + 1);
    }
    if (!m.regions.empty()) {
      ele += ' ';
      append_int(ele, m.regions[t]);
    }
    ele += '\n';
  }
  std::string face;
  append_label_comments(face, m.label_names);
  face += std::to_string(m.boundary_faces.size()) + " 1\n";
  for (std::size_t f = 0; f < m.boundary_faces.size(); ++f) {
    append_int(face, f + 1);
    for (auto v : m.boundary_faces[f]) {
      face += ' ';
      append_int(face, v + 1);
    }
    face += ' ';
    append_int(face, m.boundary_labels[f]);
    face += '\n';
  }
  // all three built before any is written; each written atomically
  write_file_atomically(with_extension(path, ".node"), node);
  write_file_atomically(with_extension(path, ".ele"), ele);
  write_file_atomically(with_extension(path, ".face"), face);
}

} // namespace

// ------------------------------------------------------------------------------------------------

bool is_volume_mesh_path(const fs::path& path) {
  const std::string e = full_extension(path);
  return e == ".vtu" || e == ".msh" || e == ".mesh" || e == ".ele" || e == ".node" || e == ".face";
}

fs::path boundary_vtp_path(const fs::path& vtu_path) {
  fs::path p = vtu_path;
  p.replace_filename(vtu_path.stem().string() + "_boundary.vtp");
  return p;
}

Volume_mesh read_volume_mesh(const fs::path& path) {
  const std::string file = path.string();
  const std::string e = full_extension(path);
  if (!is_volume_mesh_path(path))
    throw Invalid_input("'" + file + "': unknown volume mesh format '" + e + "' (expected .vtu .msh .mesh .ele .node .face)");
  Volume_mesh m;
  std::string checked = file;
  if (e == ".vtu") m = read_vtu(read_file_bytes(path), path);
  else if (e == ".msh") m = read_msh(read_file_bytes(path), file);
  else if (e == ".mesh") m = read_medit(read_file_bytes(path), file);
  else {
    m = read_tetgen(path);
    checked = with_extension(path, ".node").string() + " (.ele/.face)";
  }
  check_volume(m, checked);
  normalize_regions(m);
  return m;
}

void write_volume_mesh(const fs::path& path, const Volume_mesh& mesh, const Volume_write_options& options) {
  const std::string file = path.string();
  const std::string e = full_extension(path);
  if (!is_volume_mesh_path(path))
    throw Invalid_input("'" + file + "': unknown volume mesh format '" + e + "' (expected .vtu .msh .mesh .ele .node .face)");
  check_volume_for_writing(mesh, file);
  if (e == ".vtu") {
    const std::string vtu = write_vtu(mesh, options);
    const std::string vtp = options.write_boundary_vtp ? write_boundary_vtp(mesh, options) : std::string();
    write_file_atomically(path, vtu);
    if (options.write_boundary_vtp) write_file_atomically(boundary_vtp_path(path), vtp);
  } else if (e == ".msh") {
    write_file_atomically(path, write_msh(mesh, options, file));
  } else if (e == ".mesh") {
    write_file_atomically(path, write_medit(mesh));
  } else {
    write_tetgen(path, mesh);
  }
}

} // namespace cgal_vasc::io
