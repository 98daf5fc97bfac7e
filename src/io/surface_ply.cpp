// PLY (Stanford polygon format): ASCII, binary little and big endian. Labels: int face property
// "label"; names: `comment cgal_vasc label ID NAME`; extra scalar vertex properties <-> point fields.
#include "surface_internal.h"

namespace cgal_vasc::io::internal {

namespace {

enum class Ply_type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

bool parse_type(std::string_view s, Ply_type& t) {
  if (s == "char" || s == "int8") t = Ply_type::int8;
  else if (s == "uchar" || s == "uint8") t = Ply_type::uint8;
  else if (s == "short" || s == "int16") t = Ply_type::int16;
  else if (s == "ushort" || s == "uint16") t = Ply_type::uint16;
  else if (s == "int" || s == "int32") t = Ply_type::int32;
  else if (s == "uint" || s == "uint32") t = Ply_type::uint32;
  else if (s == "float" || s == "float32") t = Ply_type::float32;
  else if (s == "double" || s == "float64") t = Ply_type::float64;
  else return false;
  return true;
}
std::size_t type_size(Ply_type t) {
  switch (t) {
  case Ply_type::int8: case Ply_type::uint8: return 1;
  case Ply_type::int16: case Ply_type::uint16: return 2;
  case Ply_type::int32: case Ply_type::uint32: case Ply_type::float32: return 4;
  case Ply_type::float64: return 8;
  }
  return 0;
}
bool is_integer(Ply_type t) { return t != Ply_type::float32 && t != Ply_type::float64; }

struct Ply_property {
  std::string name;
  bool list = false;
  Ply_type count_type = Ply_type::uint8;
  Ply_type type = Ply_type::float32;
};
struct Ply_element {
  std::string name;
  std::size_t count = 0;
  std::vector<Ply_property> properties;
};

template <class T>
T load(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) v = byte_swapped(v);
  return v;
}
double load_value(const char* p, Ply_type t, bool swap) {
  switch (t) {
  case Ply_type::int8: return double(load<std::int8_t>(p, swap));
  case Ply_type::uint8: return double(load<std::uint8_t>(p, swap));
  case Ply_type::int16: return double(load<std::int16_t>(p, swap));
  case Ply_type::uint16: return double(load<std::uint16_t>(p, swap));
  case Ply_type::int32: return double(load<std::int32_t>(p, swap));
  case Ply_type::uint32: return double(load<std::uint32_t>(p, swap));
  case Ply_type::float32: return double(load<float>(p, swap));
  case Ply_type::float64: return load<double>(p, swap);
  }
  return 0;
}

/// Sequential reads over the body, ASCII or binary.
class Ply_body {
public:
  Ply_body(const std::string& bytes, std::size_t start, int format, const std::string& file)
      : m_bytes(bytes), m_pos(start), m_format(format), m_file(file),
        m_text(std::string_view(bytes).substr(start), file) {
    m_swap = (format == 1 && native_endian != Endian::little) || (format == 2 && native_endian != Endian::big);
  }
  bool ascii() const { return m_format == 0; }
  std::size_t remaining() const { return m_bytes.size() - m_pos; }
  double value(Ply_type t, const char* what) {
    if (ascii()) {
      const std::string_view tok = m_text.token();
      if (tok.empty()) m_text.fail(std::string("truncated: expected ") + what + ", found the end of the file");
      if (is_integer(t)) return double(m_text.parse_int(tok, what));
      double v;
      const char* b = tok.data();
      if (*b == '+') ++b;
      const auto r = std::from_chars(b, tok.data() + tok.size(), v);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) {
        if (iequals(tok, "nan") || iequals(tok, "inf") || iequals(tok, "-inf") || iequals(tok, "-nan"))
          return std::numeric_limits<double>::quiet_NaN();
        m_text.fail(std::string("expected ") + what + ", found '" + std::string(tok.substr(0, 40)) + "'");
      }
      return v;
    }
    const std::size_t s = type_size(t);
    if (m_pos + s > m_bytes.size())
      format_fail(m_file, std::string("binary PLY truncated while reading ") + what + " at byte " + std::to_string(m_pos) +
                              " (file size " + std::to_string(m_bytes.size()) + ")");
    const double v = load_value(m_bytes.data() + m_pos, t, m_swap);
    m_pos += s;
    return v;
  }
  const std::string& file() const { return m_file; }
  bool trailing_data() {
    if (ascii()) return !m_text.at_end();
    return m_pos != m_bytes.size();
  }

private:
  const std::string& m_bytes;
  std::size_t m_pos;
  int m_format;
  std::string m_file;
  Text_cursor m_text;
  bool m_swap = false;
};

} // namespace

Triangle_soup read_ply(const std::string& bytes, const std::string& file, const Surface_read_options& options) {
  if (bytes.compare(0, 3, "ply") != 0 || bytes.size() < 4 || (bytes[3] != '\n' && bytes[3] != '\r'))
    format_fail(file, "not a PLY file: it does not start with the line 'ply'");
  Text_cursor header(bytes, file);
  header.rest_of_line();
  int format = -1;
  std::vector<Ply_element> elements;
  Label_table names;
  std::size_t body = 0;
  for (;;) {
    if (header.at_end()) format_fail(file, "truncated header: no 'end_header' line");
    const std::string_view line = header.rest_of_line();
    if (line.empty()) continue;
    Text_cursor words(line, file);
    const std::string_view key = words.token();
    if (key == "format") {
      const std::string_view f = words.token();
      if (f == "ascii") format = 0;
      else if (f == "binary_little_endian") format = 1;
      else if (f == "binary_big_endian") format = 2;
      else header.fail("unknown PLY format '" + std::string(f) + "'");
    } else if (key == "comment") {
      int id;
      std::string name;
      if (parse_label_comment(line.substr(7), id, name)) names[id] = name;
    } else if (key == "obj_info") {
    } else if (key == "element") {
      Ply_element e;
      e.name = std::string(words.token());
      const std::string_view c = words.token();
      std::int64_t n = words.parse_int(c, "an element count");
      if (n < 0 || static_cast<std::uint64_t>(n) > bytes.size())
        header.fail("element '" + e.name + "' count " + std::to_string(n) + " is negative or larger than the file can hold");
      e.count = static_cast<std::size_t>(n);
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) header.fail("'property' before any 'element'");
      Ply_property p;
      std::string_view t = words.token();
      if (t == "list") {
        p.list = true;
        if (!parse_type(words.token(), p.count_type) || !is_integer(p.count_type)) header.fail("bad list count type");
        t = words.token();
      }
      if (!parse_type(t, p.type)) header.fail("unknown property type '" + std::string(t) + "'");
      p.name = std::string(words.token());
      if (p.name.empty()) header.fail("property without a name");
      elements.back().properties.push_back(p);
    } else if (key == "end_header") {
      body = static_cast<std::size_t>(header.position() - bytes.data());
      break;
    } else {
      header.fail("unknown header line '" + std::string(line.substr(0, 40)) + "'");
    }
  }
  if (format < 0) format_fail(file, "the header has no 'format' line");
  const std::string label_name = options.label_array.empty() ? "label" : options.label_array;
  Triangle_soup soup;
  soup.names = names;
  Ply_body in(bytes, body, format, file);
  bool have_vertices = false, have_faces = false;
  std::vector<std::uint32_t> poly;
  for (const auto& e : elements) {
    const bool is_vertex = e.name == "vertex" && !have_vertices;
    const bool is_face = e.name == "face" && !have_faces;
    int ix = -1, iy = -1, iz = -1, ilist = -1, ilabel = -1, ilabel_fallback = -1;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      if (is_vertex && !p.list) {
        if (p.name == "x") ix = int(k);
        else if (p.name == "y") iy = int(k);
        else if (p.name == "z") iz = int(k);
      }
      if (is_face && p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) ilist = int(k);
      if (is_face && !p.list && is_integer(p.type)) {
        if (p.name == label_name) ilabel = int(k);
        else if (options.label_array.empty() && (p.name == "CellEntityIds" || p.name == "ModelFaceID") && ilabel_fallback < 0) ilabel_fallback = int(k);
      }
    }
    if (ilabel < 0) ilabel = ilabel_fallback;
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0)) format_fail(file, "the vertex element has no x, y and z properties");
    if (is_face && ilist < 0) format_fail(file, "the face element has no 'vertex_indices' list property");
    // Lower bound on the bytes an element needs: refuse absurd counts before allocating.
    if (format != 0) {
      std::size_t min_record = 0;
      for (const auto& p : e.properties) min_record += p.list ? type_size(p.count_type) : type_size(p.type);
      if (min_record > 0 && e.count > in.remaining() / min_record)
        format_fail(file, "binary PLY truncated: element '" + e.name + "' announces " + std::to_string(e.count) +
                              " records of at least " + std::to_string(min_record) + " bytes, " + std::to_string(in.remaining()) + " bytes remain");
    }
    std::vector<std::vector<double>*> fields(e.properties.size(), nullptr);
    if (is_vertex) {
      soup.points.resize(e.count);
      for (std::size_t k = 0; k < e.properties.size(); ++k)
        if (!e.properties[k].list && int(k) != ix && int(k) != iy && int(k) != iz) {
          auto& f = soup.point_fields[e.properties[k].name];
          f.resize(e.count);
          fields[k] = &f;
        }
    }
    if (is_face) {
      soup.triangles.reserve(e.count);
      soup.labels.reserve(e.count);
    }
    for (std::size_t r = 0; r < e.count; ++r) {
      int label = wall_label;
      poly.clear();
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const auto& p = e.properties[k];
        if (p.list) {
          const double nd = in.value(p.count_type, "a list count");
          if (nd < 0) format_fail(file, "element '" + e.name + "' record " + std::to_string(r) + ": negative list count");
          const std::size_t n = static_cast<std::size_t>(nd);
          if (int(k) == ilist) {
            if (n < 3) format_fail(file, "face " + std::to_string(r) + " has " + std::to_string(n) + " vertices (a face needs at least 3)");
            for (std::size_t i = 0; i < n; ++i) {
              const double v = in.value(p.type, "a vertex index");
              if (!(v >= 0) || v >= double(soup.points.size()) || v != std::floor(v))
                format_fail(file, "face " + std::to_string(r) + " uses vertex " + std::to_string(static_cast<long long>(v)) +
                                      ", out of range (the file has " + std::to_string(soup.points.size()) + " vertices)");
              poly.push_back(static_cast<std::uint32_t>(v));
            }
          } else {
            for (std::size_t i = 0; i < n; ++i) in.value(p.type, "a list item");
          }
        } else {
          const double v = in.value(p.type, "a property value");
          if (is_vertex) {
            if (int(k) == ix) soup.points[r][0] = v;
            else if (int(k) == iy) soup.points[r][1] = v;
            else if (int(k) == iz) soup.points[r][2] = v;
            else (*fields[k])[r] = v;
          } else if (is_face && int(k) == ilabel) {
            // a label must be an int: a float or huge value would be undefined behaviour to convert
            if (!(v >= double(std::numeric_limits<int>::min()) && v <= double(std::numeric_limits<int>::max())) ||
                v != std::floor(v))
              format_fail(file, "face " + std::to_string(r) + ": label " + std::to_string(v) + " is not an int");
            label = static_cast<int>(v);
          }
        }
      }
      if (is_face) add_polygon(soup, poly.data(), poly.size(), label);
    }
    have_vertices |= is_vertex;
    have_faces |= is_face;
  }
  if (in.trailing_data()) format_fail(file, "data after the last element: the element counts disagree with the data");
  check_soup(soup, file);
  return soup;
}

std::string write_ply(const Triangle_soup& soup, const Surface_write_options& options, const std::string& file) {
  (void)file;
  const bool binary = options.binary;
  const Endian order = options.ply_big_endian ? Endian::big : Endian::little;
  std::string out = "ply\nformat ";
  out += !binary ? "ascii" : (options.ply_big_endian ? "binary_big_endian" : "binary_little_endian");
  out += " 1.0\ncomment written by cgal_vasc\n";
  for (const auto& [id, name] : soup.names) {
    out += "comment ";
    out += label_comment_key;
    out += ' ' + std::to_string(id) + ' ' + name + '\n';
  }
  out += "element vertex " + std::to_string(soup.points.size()) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  for (const auto& [name, values] : soup.point_fields) out += "property double " + name + "\n";
  out += "element face " + std::to_string(soup.triangles.size()) + "\n";
  out += "property list uchar int vertex_indices\nproperty int label\nend_header\n";
  std::vector<const std::vector<double>*> fields;
  for (const auto& [name, values] : soup.point_fields) fields.push_back(&values);
  out.reserve(out.size() + soup.points.size() * (24 + 8 * fields.size()) * (binary ? 1 : 3) + soup.triangles.size() * 17 * (binary ? 1 : 3));
  for (std::size_t i = 0; i < soup.points.size(); ++i) {
    const auto& p = soup.points[i];
    if (binary) {
      for (int k = 0; k < 3; ++k) append_binary<double>(out, p[k], order);
      for (const auto* f : fields) append_binary<double>(out, (*f)[i], order);
    } else {
      append_xyz(out, p);
      for (const auto* f : fields) {
        out += ' ';
        append_double(out, (*f)[i]);
      }
      out += '\n';
    }
  }
  for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
    const auto& t = soup.triangles[f];
    const int label = soup.labels.empty() ? wall_label : soup.labels[f];
    if (binary) {
      out += char(3);
      for (int k = 0; k < 3; ++k) append_binary<std::int32_t>(out, static_cast<std::int32_t>(t[k]), order);
      append_binary<std::int32_t>(out, label, order);
    } else {
      append_labelled_triangle_line(out, t, label);
    }
  }
  return out;
}

} // namespace cgal_vasc::io::internal
