// Surface I/O: format dispatch, soup <-> Surface_mesh, and the OFF and OBJ formats.
#include "surface_internal.h"

#include <cgal_vasc/core/atomic_file.h>

#include <algorithm>
#include <limits>

namespace cgal_vasc::io {

using namespace internal;

namespace {

std::string lower_extension(const std::filesystem::path& path) { return full_extension(path); }

/// Non-empty lines with '#' comments removed; label comment lines are collected.
class Line_source {
public:
  /// `comments_anywhere`: '#' starts a comment anywhere on a line (OFF, Medit); else only as the
  /// first non-blank character (OBJ, where '#' may appear in group names).
  Line_source(std::string_view text, std::string file, bool comments_anywhere = true)
      : m_text(text), m_file(std::move(file)), m_anywhere(comments_anywhere) {}
  bool next(std::string_view& line) {
    while (m_pos < m_text.size()) {
      std::size_t e = m_text.find('\n', m_pos);
      if (e == std::string_view::npos) e = m_text.size();
      std::string_view l = m_text.substr(m_pos, e - m_pos);
      m_pos = e + 1;
      ++m_line;
      std::size_t hash = l.find('#');
      if (!m_anywhere && hash != std::string_view::npos && l.find_first_not_of(" \t") != hash) hash = std::string_view::npos;
      if (hash != std::string_view::npos) {
        int id;
        std::string name;
        if (parse_label_comment(l.substr(hash + 1), id, name)) labels[id] = name;
        l = l.substr(0, hash);
      }
      while (!l.empty() && Text_cursor::is_space(l.back())) l.remove_suffix(1);
      while (!l.empty() && Text_cursor::is_space(l.front())) l.remove_prefix(1);
      if (!l.empty()) {
        line = l;
        return true;
      }
    }
    return false;
  }
  [[noreturn]] void fail(const std::string& problem) const {
    format_fail(m_file, problem + " (line " + std::to_string(m_line) + ")");
  }
  const std::string& file() const { return m_file; }
  Label_table labels;

private:
  std::string_view m_text;
  std::string m_file;
  std::size_t m_pos = 0;
  std::size_t m_line = 0;
  bool m_anywhere = true;
};

/// Splits a line into blank-separated tokens (no allocation beyond the small vector).
inline void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && Text_cursor::is_space(line[i])) ++i;
    const std::size_t b = i;
    while (i < line.size() && !Text_cursor::is_space(line[i])) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
}

template <class T>
bool parse_number(std::string_view t, T& v) {
  const char* b = t.data();
  const char* e = t.data() + t.size();
  if (b < e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

double parse_coordinate(const Line_source& src, std::string_view t) {
  double v;
  {
    const char* b = t.data();
    if (b < t.data() + t.size() && *b == '+') ++b;
    if (std::from_chars(b, t.data() + t.size(), v).ec == std::errc::result_out_of_range)
      src.fail("coordinate '" + std::string(t.substr(0, 40)) + "' is out of the range of a double (not finite)");
  }
  if (!parse_number(t, v)) {
    if (iequals(t, "nan") || iequals(t, "inf") || iequals(t, "-inf") || iequals(t, "-nan") || iequals(t, "infinity"))
      src.fail("coordinate is not finite ('" + std::string(t) + "')");
    src.fail("expected a coordinate, found '" + std::string(t.substr(0, 40)) + "'");
  }
  if (!std::isfinite(v)) src.fail("coordinate is not finite ('" + std::string(t) + "')");
  return v;
}

} // namespace

// ------------------------------------------------------------------------------------------------
// OFF

Triangle_soup internal::read_off(const std::string& bytes, const std::string& file) {
  Line_source src(bytes, file);
  std::string_view line;
  std::vector<std::string_view> tok;
  if (!src.next(line)) format_fail(file, "empty file, expected the 'OFF' header");
  split(line, tok);
  const std::string_view magic = tok[0];
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "OFF")
    src.fail("not an OFF file: the first word is '" + std::string(magic.substr(0, 40)) + "', expected OFF");
  const std::string_view prefix = magic.substr(0, magic.size() - 3);
  if (prefix.find('4') != std::string_view::npos || prefix.find('n') != std::string_view::npos)
    src.fail("'" + std::string(magic) + "' (4D or n-dimensional OFF) is not supported, only 3D");
  std::size_t first = 1;
  if (tok.size() > 1 && tok[1] == "BINARY") src.fail("binary OFF is not supported, only ASCII");
  std::vector<std::string_view> counts(tok.begin() + static_cast<std::ptrdiff_t>(first), tok.end());
  if (counts.empty()) {
    if (!src.next(line)) format_fail(file, "truncated: no vertex and face counts after the header");
    split(line, tok);
    counts = tok;
  }
  if (counts.size() < 2) src.fail("expected 'vertices faces edges' counts");
  std::int64_t nv = 0, nf = 0;
  if (!parse_number(counts[0], nv) || !parse_number(counts[1], nf) || nv < 0 || nf < 0)
    src.fail("bad vertex/face counts '" + std::string(counts[0]) + " " + std::string(counts[1]) + "'");
  if (static_cast<std::uint64_t>(nv) > bytes.size() || static_cast<std::uint64_t>(nf) > bytes.size())
    src.fail("counts " + std::to_string(nv) + " vertices, " + std::to_string(nf) + " faces are larger than the file can hold");
  Triangle_soup soup;
  soup.points.resize(static_cast<std::size_t>(nv));
  for (std::int64_t i = 0; i < nv; ++i) {
    if (!src.next(line))
      format_fail(file, "truncated: the header announces " + std::to_string(nv) + " vertices, the file has " + std::to_string(i));
    split(line, tok);
    if (tok.size() < 3) src.fail("vertex " + std::to_string(i) + " has fewer than 3 coordinates");
    for (int k = 0; k < 3; ++k) soup.points[static_cast<std::size_t>(i)][k] = parse_coordinate(src, tok[static_cast<std::size_t>(k)]);
  }
  soup.triangles.reserve(static_cast<std::size_t>(nf));
  soup.labels.reserve(static_cast<std::size_t>(nf));
  std::vector<std::uint32_t> poly;
  for (std::int64_t f = 0; f < nf; ++f) {
    if (!src.next(line))
      format_fail(file, "truncated: the header announces " + std::to_string(nf) + " faces, the file has " + std::to_string(f));
    split(line, tok);
    std::int64_t n = 0;
    if (!parse_number(tok[0], n) || n < 0) src.fail("face " + std::to_string(f) + ": bad vertex count '" + std::string(tok[0]) + "'");
    if (n < 3) src.fail("face " + std::to_string(f) + " has " + std::to_string(n) + " vertices (a face needs at least 3)");
    if (tok.size() < static_cast<std::size_t>(n) + 1)
      src.fail("face " + std::to_string(f) + " announces " + std::to_string(n) + " vertices but lists " + std::to_string(tok.size() - 1));
    poly.resize(static_cast<std::size_t>(n));
    for (std::int64_t k = 0; k < n; ++k) {
      std::int64_t v;
      if (!parse_number(tok[static_cast<std::size_t>(k + 1)], v)) src.fail("face " + std::to_string(f) + ": bad vertex index '" + std::string(tok[static_cast<std::size_t>(k + 1)]) + "'");
      if (v < 0 || v >= nv) src.fail("face " + std::to_string(f) + " uses vertex " + std::to_string(v) + ", out of range (the file has " + std::to_string(nv) + " vertices)");
      poly[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(v);
    }
    const std::size_t extra = tok.size() - static_cast<std::size_t>(n) - 1;
    int label = wall_label;
    if (extra == 1) {
      if (!parse_number(tok.back(), label)) src.fail("face " + std::to_string(f) + ": the label (colour-map index) '" + std::string(tok.back()) + "' is not an integer");
    } else if (extra != 0 && extra != 3 && extra != 4) {
      src.fail("face " + std::to_string(f) + " has " + std::to_string(extra) + " values after its vertices (expected 0, 1 label, or 3-4 colour components)");
    }
    add_polygon(soup, poly.data(), poly.size(), label);
  }
  soup.names = src.labels;
  check_soup(soup, file);
  return soup;
}

std::string internal::write_off(const Triangle_soup& soup, const std::string& file) {
  (void)file;
  std::string out;
  out.reserve(soup.points.size() * 60 + soup.triangles.size() * 30 + 256);
  out += "OFF\n";
  for (const auto& [id, name] : soup.names) {
    out += "# ";
    out += label_comment_key;
    out += ' ';
    append_int(out, id);
    out += ' ';
    out += name;
    out += '\n';
  }
  append_int(out, soup.points.size());
  out += ' ';
  append_int(out, soup.triangles.size());
  out += " 0\n";
  for (const auto& p : soup.points) {
    append_xyz(out, p);
    out += '\n';
  }
  for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
    const auto& t = soup.triangles[f];
    append_labelled_triangle_line(out, t, soup.labels.empty() ? wall_label : soup.labels[f]);
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
// OBJ

Triangle_soup internal::read_obj(const std::string& bytes, const std::string& file) {
  // First pass over comments: the explicit label table, so that groups map to their ids.
  Label_table explicit_ids;
  {
    Line_source comments(bytes, file, false);
    std::string_view l;
    while (comments.next(l)) {
    }
    explicit_ids = comments.labels;
  }
  Group_label_resolver resolver(explicit_ids);
  Line_source src(bytes, file, false);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<std::uint32_t> poly;
  Triangle_soup soup;
  int label = wall_label;
  std::size_t face_count = 0;
  while (src.next(line)) {
    if (line.size() < 2) continue;
    const char c0 = line[0], c1 = line[1];
    if (c0 == 'v' && (c1 == ' ' || c1 == '\t')) {
      split(line, tok);
      if (tok.size() < 4) src.fail("vertex " + std::to_string(soup.points.size()) + " has fewer than 3 coordinates");
      soup.points.push_back({parse_coordinate(src, tok[1]), parse_coordinate(src, tok[2]), parse_coordinate(src, tok[3])});
    } else if (c0 == 'f' && (c1 == ' ' || c1 == '\t')) {
      split(line, tok);
      if (tok.size() < 4) src.fail("face " + std::to_string(face_count) + " has " + std::to_string(tok.size() - 1) + " vertices (a face needs at least 3)");
      poly.clear();
      for (std::size_t k = 1; k < tok.size(); ++k) {
        std::string_view t = tok[k];
        t = t.substr(0, t.find('/'));
        std::int64_t v;
        if (!parse_number(t, v) || v == 0) src.fail("face " + std::to_string(face_count) + ": bad vertex index '" + std::string(tok[k]) + "'");
        const std::int64_t n = static_cast<std::int64_t>(soup.points.size());
        const std::int64_t index = v > 0 ? v - 1 : n + v;
        if (index < 0 || index >= n)
          src.fail("face " + std::to_string(face_count) + " uses vertex " + std::to_string(v) + ", out of range (" + std::to_string(n) + " vertices so far)");
        poly.push_back(static_cast<std::uint32_t>(index));
      }
      add_polygon(soup, poly.data(), poly.size(), label);
      ++face_count;
    } else if (c0 == 'g' && (c1 == ' ' || c1 == '\t')) {
      std::string_view name = line.substr(2);
      while (!name.empty() && Text_cursor::is_space(name.front())) name.remove_prefix(1);
      label = name.empty() ? wall_label : resolver.resolve(std::string(name));
    }
    // vn, vt, o, s, usemtl, mtllib, l, p: not part of a labelled triangle surface; ignored.
  }
  soup.names = resolver.names();
  const Group_label_resolver table(explicit_ids);
  for (const auto& [id, name] : table.names()) soup.names[id] = name;
  check_soup(soup, file);
  return soup;
}

std::string internal::write_obj(const Triangle_soup& soup, const std::string& file) {
  (void)file;
  std::string out;
  out.reserve(soup.points.size() * 60 + soup.triangles.size() * 30 + 256);
  out += "# written by cgal_vasc: one group per boundary label\n";
  std::map<int, bool> used;
  for (int l : soup.labels) used[l] = true;
  if (soup.labels.empty() && !soup.triangles.empty()) used[wall_label] = true;
  for (const auto& [id, name] : soup.names) used[id] = true;
  for (const auto& [id, u] : used) {
    (void)u;
    out += "# ";
    out += label_comment_key;
    out += ' ';
    append_int(out, id);
    out += ' ';
    out += group_name(id, soup.names, false);
    out += '\n';
  }
  for (const auto& p : soup.points) {
    out += "v ";
    append_xyz(out, p);
    out += '\n';
  }
  int current = std::numeric_limits<int>::min();
  for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
    const int label = soup.labels.empty() ? wall_label : soup.labels[f];
    if (label != current) {
      out += "g ";
      out += group_name(label, soup.names, false);
      out += '\n';
      current = label;
    }
    const auto& t = soup.triangles[f];
    out += "f ";
    append_int(out, t[0] + 1);
    out += ' ';
    append_int(out, t[1] + 1);
    out += ' ';
    append_int(out, t[2] + 1);
    out += '\n';
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
// Dispatch

bool is_surface_path(const std::filesystem::path& path) {
  const std::string e = lower_extension(path);
  return e == ".off" || e == ".stl" || e == ".ply" || e == ".obj" || e == ".vtp";
}

Triangle_soup read_triangle_soup(const std::filesystem::path& path, const Surface_read_options& options) {
  const std::string file = path.string();
  const std::string e = lower_extension(path);
  if (!is_surface_path(path))
    throw Invalid_input("'" + file + "': unknown surface format '" + e + "' (expected .off .stl .ply .obj .vtp)");
  const std::string bytes = read_file_bytes(path);
  if (e == ".off") return read_off(bytes, file);
  if (e == ".stl") return read_stl(bytes, file);
  if (e == ".ply") return read_ply(bytes, file, options);
  if (e == ".obj") return read_obj(bytes, file);
  return read_vtp(bytes, file, options);
}

void write_triangle_soup(const std::filesystem::path& path, const Triangle_soup& soup, const Surface_write_options& options) {
  const std::string file = path.string();
  const std::string e = lower_extension(path);
  if (!is_surface_path(path))
    throw Invalid_input("'" + file + "': unknown surface format '" + e + "' (expected .off .stl .ply .obj .vtp)");
  check_soup_for_writing(soup, file);
  std::string bytes;
  if (e == ".off") bytes = write_off(soup, file);
  else if (e == ".stl") bytes = write_stl(soup, options, file);
  else if (e == ".ply") bytes = write_ply(soup, options, file);
  else if (e == ".obj") bytes = write_obj(soup, file);
  else bytes = write_vtp(soup, options);
  write_file_atomically(path, bytes);
}

Triangle_soup soup_from_surface(const Labelled_surface<Surface_mesh>& surface) {
  const Surface_mesh& m = surface.mesh;
  Triangle_soup soup;
  soup.names = surface.names;
  std::vector<std::uint32_t> index(m.num_vertices(), std::numeric_limits<std::uint32_t>::max());
  soup.points.reserve(m.number_of_vertices());
  for (const auto v : m.vertices()) {
    index[v.idx()] = static_cast<std::uint32_t>(soup.points.size());
    const auto& p = m.point(v);
    soup.points.push_back({p.x(), p.y(), p.z()});
  }
  const auto labels = m.property_map<Surface_mesh::Face_index, int>(face_label_property);
  soup.triangles.reserve(m.number_of_faces());
  soup.labels.reserve(m.number_of_faces());
  for (const auto f : m.faces()) {
    std::array<std::uint32_t, 3> t{};
    std::size_t k = 0;
    for (const auto h : CGAL::halfedges_around_face(m.halfedge(f), m)) {
      if (k == 3) throw Invalid_input("the surface has a face with more than 3 vertices (face " + std::to_string(f.idx()) + "); triangulate it first");
      t[k++] = index[m.target(h).idx()];
    }
    if (k != 3) throw Invalid_input("the surface has a face with fewer than 3 vertices (face " + std::to_string(f.idx()) + ")");
    soup.triangles.push_back(t);
    soup.labels.push_back(labels.second ? labels.first[f] : wall_label);
  }
  return soup;
}

Labelled_surface<Surface_mesh> surface_from_soup(const Triangle_soup& soup_in, const std::string& what) {
  Triangle_soup soup = soup_in;
  check_soup(soup, what);
  if (soup.triangles.empty()) // no stage can work on it, and writing it back would look like a result
    throw Format_error("'" + what + "': the surface has no triangle");
  Labelled_surface<Surface_mesh> s;
  s.names = soup.names;
  Surface_mesh& m = s.mesh;
  m.reserve(soup.points.size(), soup.triangles.size() * 3 / 2 + 16, soup.triangles.size());
  for (const auto& p : soup.points) m.add_vertex(Point_3(p[0], p[1], p[2]));
  auto labels = face_labels(m);
  for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
    const auto& t = soup.triangles[f];
    const auto face = m.add_face(Surface_mesh::Vertex_index(t[0]), Surface_mesh::Vertex_index(t[1]), Surface_mesh::Vertex_index(t[2]));
    if (face == Surface_mesh::null_face())
      throw Format_error("'" + what + "': triangle " + std::to_string(f) + " (" + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " +
                         std::to_string(t[2]) + ") cannot be added to a halfedge mesh: an edge already has a face on that side "
                         "(non-manifold edge, duplicated triangle or inconsistent orientation); read_triangle_soup() gives the raw triangles");
    labels[face] = soup.labels[f];
  }
  for (const auto& [name, values] : soup.point_fields) {
    auto pm = m.add_property_map<Surface_mesh::Vertex_index, double>("v:" + name, 0.0).first;
    for (std::size_t i = 0; i < values.size(); ++i) pm[Surface_mesh::Vertex_index(static_cast<std::uint32_t>(i))] = values[i];
  }
  return s;
}

Labelled_surface<Surface_mesh> read_surface(const std::filesystem::path& path, const Surface_read_options& options) {
  return surface_from_soup(read_triangle_soup(path, options), path.string());
}

void write_surface(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface,
                   const Surface_write_options& options) {
  Triangle_soup soup = soup_from_surface(surface);
  for (const auto& [name, values] : options.point_fields) {
    if (values.size() != soup.points.size())
      throw Invalid_input("'" + path.string() + "': point field '" + name + "' has " + std::to_string(values.size()) +
                          " values for " + std::to_string(soup.points.size()) + " vertices");
    soup.point_fields[name] = values;
  }
  write_triangle_soup(path, soup, options);
}

} // namespace cgal_vasc::io
