// Internal helpers shared by the mesh readers and writers of src/io/surface_*.cpp and
// src/io/volume_*.cpp: a fast text cursor, number formatting, label-name rules, soup checks and
// welding, and the VTK XML data-array reader/writer. Not installed.
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/byte_order.h>
#include <cgal_vasc/io/surface_io.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cgal_vasc::io::internal {

/// "'file': problem"
[[noreturn]] inline void format_fail(const std::string& file, const std::string& problem) {
  throw Format_error("'" + file + "': " + problem);
}
[[noreturn]] inline void invalid(const std::string& file, const std::string& problem) {
  throw Invalid_input("'" + file + "': " + problem);
}

// ------------------------------------------------------------------------------------------------
// Text parsing over a whole file held in memory. No iostreams: from_chars on the buffer.
class Text_cursor {
public:
  Text_cursor(std::string_view text, std::string file) : m_p(text.data()), m_end(text.data() + text.size()), m_file(std::move(file)) {}

  const std::string& file() const { return m_file; }
  std::size_t line() const { return m_line; }
  bool at_end() { skip_space(); return m_p >= m_end; }
  const char* position() const { return m_p; }
  const char* end() const { return m_end; }
  void set_position(const char* p) { m_p = p; }

  [[noreturn]] void fail(const std::string& problem) const {
    format_fail(m_file, problem + " (line " + std::to_string(m_line) + ")");
  }

  /// Skips blanks and line breaks (counting lines).
  void skip_space() {
    while (m_p < m_end) {
      const char c = *m_p;
      if (c == '\n') { ++m_line; ++m_p; }
      else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') ++m_p;
      else break;
    }
  }
  /// Skips blanks on the current line only.
  void skip_blanks() {
    while (m_p < m_end && (*m_p == ' ' || *m_p == '\t' || *m_p == '\r')) ++m_p;
  }
  /// True if only blanks remain on the current line (does not consume the line break).
  bool at_line_end() {
    skip_blanks();
    return m_p >= m_end || *m_p == '\n';
  }
  /// Consumes the rest of the current line including its break; returns it without the break.
  std::string_view rest_of_line() {
    const char* b = m_p;
    const char* e = static_cast<const char*>(std::memchr(m_p, '\n', static_cast<std::size_t>(m_end - m_p)));
    if (!e) e = m_end;
    m_p = e < m_end ? e + 1 : m_end;
    if (e < m_end) ++m_line;
    std::string_view s(b, static_cast<std::size_t>(e - b));
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    return s;
  }
  /// Next whitespace-separated token (empty at end of input).
  std::string_view token() {
    skip_space();
    const char* b = m_p;
    while (m_p < m_end && !is_space(*m_p)) ++m_p;
    return std::string_view(b, static_cast<std::size_t>(m_p - b));
  }
  /// Next token on the current line (empty if the line has no more tokens).
  std::string_view token_on_line() {
    skip_blanks();
    if (m_p >= m_end || *m_p == '\n') return {};
    const char* b = m_p;
    while (m_p < m_end && !is_space(*m_p)) ++m_p;
    return std::string_view(b, static_cast<std::size_t>(m_p - b));
  }
  double read_double(const char* what) {
    const std::string_view t = token();
    return parse_double(t, what);
  }
  double parse_double(std::string_view t, const char* what) const {
    if (t.empty()) fail(std::string("truncated: expected ") + what + ", found the end of the file");
    const char* b = t.data();
    const char* e = t.data() + t.size();
    if (*b == '+') ++b;
    double v = 0;
    const auto r = std::from_chars(b, e, v);
    if (r.ec == std::errc::result_out_of_range) fail(std::string(what) + " '" + std::string(t) + "' is out of the range of a double");
    if (r.ec != std::errc() || r.ptr != e) fail(std::string("expected ") + what + ", found '" + std::string(t.substr(0, 40)) + "'");
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite ('" + std::string(t) + "')");
    return v;
  }
  std::int64_t read_int(const char* what) { return parse_int(token(), what); }
  std::int64_t parse_int(std::string_view t, const char* what) const {
    if (t.empty()) fail(std::string("truncated: expected ") + what + ", found the end of the file");
    const char* b = t.data();
    const char* e = t.data() + t.size();
    if (*b == '+') ++b;
    std::int64_t v = 0;
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e) fail(std::string("expected ") + what + " (an integer), found '" + std::string(t.substr(0, 40)) + "'");
    return v;
  }
  /// A count: a non-negative integer not above `max`.
  std::size_t read_count(const char* what, std::uint64_t max = std::uint64_t(1) << 32) {
    const std::int64_t v = read_int(what);
    if (v < 0) fail(std::string(what) + " is negative (" + std::to_string(v) + ")");
    if (static_cast<std::uint64_t>(v) > max) fail(std::string(what) + " " + std::to_string(v) + " is larger than the file can hold");
    return static_cast<std::size_t>(v);
  }
  void expect(std::string_view word) {
    const std::string_view t = token();
    if (t != word) {
      if (t.empty()) fail("truncated: expected '" + std::string(word) + "', found the end of the file");
      fail("expected '" + std::string(word) + "', found '" + std::string(t.substr(0, 40)) + "'");
    }
  }
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

private:
  const char* m_p;
  const char* m_end;
  std::string m_file;
  std::size_t m_line = 1;
};

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

// ------------------------------------------------------------------------------------------------
// Number output: shortest representation that reads back to the same double (round-trip exact).
inline void append_double(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}
inline void append_float(std::string& out, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}
template <class I>
inline void append_int(std::string& out, I v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}
/// "x y z" of a point (any type indexable by 0..2), no line end.
template <class P>
inline void append_xyz(std::string& out, const P& p) {
  append_double(out, p[0]);
  out += ' ';
  append_double(out, p[1]);
  out += ' ';
  append_double(out, p[2]);
}
/// "3 a b c label\n": an OFF/PLY ASCII face line of a labelled triangle.
template <class T>
inline void append_labelled_triangle_line(std::string& out, const T& t, int label) {
  out += "3 ";
  append_int(out, t[0]);
  out += ' ';
  append_int(out, t[1]);
  out += ' ';
  append_int(out, t[2]);
  out += ' ';
  append_int(out, label);
  out += '\n';
}
template <class T>
inline void append_binary(std::string& out, T v, Endian order = Endian::little) {
  append_value<T>(out, v, order);
}

/// Writes `bytes` to `path` atomically. \throw Io_error.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

// ------------------------------------------------------------------------------------------------
// Label names in formats that store a name per group (STL solids, OBJ groups).

/// The line `cgal_vasc label ID NAME` used in comments (OFF, OBJ, PLY, Medit, TetGen, MSH).
inline const char* label_comment_key = "cgal_vasc label";
/// Parses "cgal_vasc label ID NAME"; returns false if `text` is not such a line.
bool parse_label_comment(std::string_view text, int& id, std::string& name);
/// Checks that a label name can be written on one line. \throw Invalid_input naming `file`.
void check_label_name(const std::string& file, const std::string& name);

/// Maps group names (STL solid names, OBJ group names) back to label ids:
/// 1. an id given by an explicit table (OBJ comment lines);
/// 2. `label_K` -> K (an unnamed label);
/// 3. `NAME#K` -> K, name NAME (STL, when ids are not consecutive);
/// 4. a name seen before -> its id; otherwise the smallest unused id above the last one assigned.
class Group_label_resolver {
public:
  explicit Group_label_resolver(const Label_table& explicit_ids = {});
  int resolve(const std::string& group_name);
  const Label_table& names() const { return m_names; }

private:
  std::map<std::string, int> m_explicit;
  std::map<std::string, int> m_seen;
  std::map<int, bool> m_used;
  Label_table m_names;
  int m_last = 0;
};
/// The group name of label `id` written by STL (with `#id` if `needs_suffix`) and OBJ.
std::string group_name(int id, const Label_table& names, bool needs_suffix);

// ------------------------------------------------------------------------------------------------
// Soup helpers.

/// Appends the fan triangulation of a polygon (n >= 3) with one label. \throw via cursor when n < 3.
void add_polygon(Triangle_soup& soup, const std::uint32_t* vertices, std::size_t n, int label);
/// Checks indices, labels size, finite points, repeated vertices; fills missing labels with wall.
/// \throw Format_error naming `file`.
void check_soup(Triangle_soup& soup, const std::string& file);
/// Same checks before writing. \throw Invalid_input naming `file`.
void check_soup_for_writing(const Triangle_soup& soup, const std::string& file);
/// Merges corners with exactly equal coordinates (+0 and -0 are equal). `corners` holds 3 points per
/// triangle. Returns points in order of first appearance and fills `triangles`.
void weld_corners(const std::vector<std::array<float, 3>>& corners, Triangle_soup& soup);
void weld_corners(const std::vector<std::array<double, 3>>& corners, Triangle_soup& soup);

// ------------------------------------------------------------------------------------------------
// VTK XML (.vtp, .vtu): a minimal reader of the element tree before <AppendedData> and of the
// data arrays in every encoding; a writer of data arrays in every encoding.

struct Xml_element {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<Xml_element> children;
  std::string_view text; ///< character content (for DataArray: the inline data)
  const std::string* attribute(const std::string& key) const {
    const auto it = attributes.find(key);
    return it == attributes.end() ? nullptr : &it->second;
  }
  const Xml_element* child(const std::string& n) const {
    for (const auto& c : children) if (c.name == n) return &c;
    return nullptr;
  }
};

class Vtk_xml_file {
public:
  /// Parses the file held in `bytes` (which must outlive this object). \throw Format_error.
  Vtk_xml_file(const std::string& bytes, std::string file);
  const Xml_element& root() const { return m_root; }          ///< <VTKFile>
  const Xml_element& dataset() const { return *m_dataset; }   ///< <PolyData> / <UnstructuredGrid>
  const std::vector<const Xml_element*>& pieces() const { return m_pieces; }
  const std::string& file() const { return m_file; }
  /// The array's values as doubles; `components` is checked if non-zero; `tuples` is checked.
  std::vector<double> read_doubles(const Xml_element& array, std::size_t tuples, std::size_t components) const;
  /// The array's values as int64 (integer arrays only).
  std::vector<std::int64_t> read_ints(const Xml_element& array, std::size_t tuples, std::size_t components) const;
  /// The strings of a type="String" array.
  std::vector<std::string> read_strings(const Xml_element& array) const;
  /// Reads the integer attribute `key` of `element` (non-negative). \throw Format_error if missing.
  std::size_t count_attribute(const Xml_element& element, const char* key, bool required = true) const;

private:
  struct Raw { std::string bytes; std::string type; };
  /// The decoded bytes of an array (header removed, decompressed), in native byte order.
  Raw raw_values(const Xml_element& array) const;
  std::string decode_binary_block(std::string_view data, const std::string& what) const;

  std::string m_file;
  Xml_element m_root;
  const Xml_element* m_dataset = nullptr;
  std::vector<const Xml_element*> m_pieces;
  Endian m_order = Endian::little;
  std::size_t m_header_size = 4;
  bool m_compressed = false;
  std::string_view m_appended;      ///< data after the '_' of <AppendedData>
  bool m_appended_base64 = false;
  std::vector<std::size_t> m_appended_offsets; ///< sorted offsets of every appended array
};

/// Writes VTK XML data arrays in one of the encodings (or ASCII) and assembles the file.
class Vtk_xml_writer {
public:
  Vtk_xml_writer(bool binary, Vtk_encoding encoding, bool compress, bool header_uint64, std::size_t block_size);
  /// Appends `<DataArray .../>` for the values (native order; written little-endian).
  void data_array(std::string& xml, const std::string& indent, const char* type, const std::string& name,
                  std::size_t components, const void* values, std::size_t count, std::size_t value_size,
                  const std::string& extra_attributes = "");
  void string_array(std::string& xml, const std::string& indent, const std::string& name, const std::vector<std::string>& values);
  /// The <VTKFile> opening line.
  std::string file_header(const char* type) const;
  /// Closes the dataset: the </...> lines, the appended section and </VTKFile>.
  std::string finish(const std::string& xml_body, const char* type) const;

private:
  std::string encode_block(std::string_view bytes) const; // header + (compressed) data
  bool m_binary;
  Vtk_encoding m_encoding;
  bool m_compress;
  bool m_header64;
  std::size_t m_block;
  std::string m_appended;
};

/// Reads the soup of a .vtp (Polys and Strips; Verts and Lines are skipped).
Triangle_soup read_vtp(const std::string& bytes, const std::string& file, const Surface_read_options& options);
/// Writes a .vtp. `extra_point_data` are Int32 point arrays (GlobalNodeID for boundary files).
/// `extra_cell_data` are Int32 cell arrays (ModelFaceID beside CellEntityIds).
std::string write_vtp(const Triangle_soup& soup, const Surface_write_options& options,
                      const std::map<std::string, std::vector<std::int32_t>>& extra_point_data = {},
                      const std::map<std::string, std::vector<std::int32_t>>& extra_cell_data = {});

Triangle_soup read_stl(const std::string& bytes, const std::string& file);
std::string write_stl(const Triangle_soup& soup, const Surface_write_options& options, const std::string& file);
Triangle_soup read_ply(const std::string& bytes, const std::string& file, const Surface_read_options& options);
std::string write_ply(const Triangle_soup& soup, const Surface_write_options& options, const std::string& file);
Triangle_soup read_off(const std::string& bytes, const std::string& file);
std::string write_off(const Triangle_soup& soup, const std::string& file);
Triangle_soup read_obj(const std::string& bytes, const std::string& file);
std::string write_obj(const Triangle_soup& soup, const std::string& file);

} // namespace cgal_vasc::io::internal
