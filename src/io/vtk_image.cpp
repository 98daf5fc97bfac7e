// VTK images: legacy STRUCTURED_POINTS (.vtk) and XML ImageData (.vti).
//
// Geometry (doc/io.md): VTK legacy has no direction: world = ORIGIN + diag(SPACING) index.
// VTK XML (VTK >= 9) has an optional Direction attribute (row-major 3x3):
// world = Origin + Direction diag(Spacing) (index + extent start). Both are taken as LPS as they
// are (VTK itself has no anatomical convention: whoever wrote the file chose one).
#include <cgal_vasc/io/internal/image_formats.h>

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/internal/data_source.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <cstring>
#include <map>
#include <optional>

namespace cgal_vasc::io::internal {

namespace {

// ============================================================== VTK legacy ======================

struct Legacy_type {
  const char* name;
  std::size_t size; // bytes per value in BINARY files
  std::optional<Voxel_type> type;
};
const Legacy_type legacy_types[] = {
    {"unsigned_char", 1, Voxel_type::u8}, {"char", 1, Voxel_type::i8},          {"signed_char", 1, Voxel_type::i8},
    {"unsigned_short", 2, Voxel_type::u16}, {"short", 2, Voxel_type::i16},      {"unsigned_int", 4, Voxel_type::u32},
    {"int", 4, Voxel_type::i32},          {"float", 4, Voxel_type::f32},        {"double", 8, Voxel_type::f64},
    {"unsigned_long", 8, std::nullopt},   {"long", 8, std::nullopt},            {"vtktypeint64", 8, std::nullopt},
    {"vtktypeuint64", 8, std::nullopt},   {"vtkidtype", 8, std::nullopt}};

const char* legacy_name(Voxel_type t) {
  switch (t) {
  case Voxel_type::u8: return "unsigned_char";
  case Voxel_type::i8: return "char";
  case Voxel_type::u16: return "unsigned_short";
  case Voxel_type::i16: return "short";
  case Voxel_type::u32: return "unsigned_int";
  case Voxel_type::i32: return "int";
  case Voxel_type::f32: return "float";
  case Voxel_type::f64: return "double";
  }
  return "";
}

/// Thrown when parsing only the head of a file ran past its end: parse the whole file instead.
struct Need_more {};

class Legacy_cursor {
public:
  Legacy_cursor(std::string_view text, std::string what, bool partial)
      : m_text(text), m_what(std::move(what)), m_partial(partial) {}
  bool partial() const { return m_partial; }

  std::string_view line() {
    const std::size_t eol = m_text.find('\n', m_pos);
    const std::size_t end = eol == std::string_view::npos ? m_text.size() : eol;
    const std::string_view l = m_text.substr(m_pos, end - m_pos);
    m_pos = std::min(m_text.size(), end + 1);
    return trim(l);
  }
  /// Next blank-separated token, empty at the end of the data.
  std::string_view token() {
    skip_blanks();
    if (m_partial && m_pos + 64 >= m_text.size())
      throw Need_more{};
    const std::size_t b = m_pos;
    while (m_pos < m_text.size() && !is_blank(m_text[m_pos]))
      ++m_pos;
    return m_text.substr(b, m_pos - b);
  }
  std::string_view peek_token() {
    const std::size_t save = m_pos;
    const std::string_view t = token();
    m_pos = save;
    return t;
  }
  std::string_view required_token(const char* after) {
    const std::string_view t = token();
    if (t.empty())
      throw Format_error(m_what + ": truncated: the file ends after " + after);
    return t;
  }
  std::int64_t integer(const char* field) { return parse_int(required_token(field), m_what, field); }
  double number(const char* field) { return parse_double(required_token(field), m_what, field); }
  /// Moves to the start of the next line (binary data starts there).
  void next_line() {
    const std::size_t eol = m_text.find('\n', m_pos);
    m_pos = eol == std::string_view::npos ? m_text.size() : eol + 1;
  }
  /// The next `n` bytes of binary data, bounds-checked.
  std::string_view binary(std::uint64_t n, const std::string& array) {
    if (m_partial && n > m_text.size() - m_pos)
      throw Need_more{};
    if (n > m_text.size() - m_pos)
      throw Format_error(m_what + ": truncated: array '" + array + "' needs " + std::to_string(n) +
                         " bytes of binary data, " + std::to_string(m_text.size() - m_pos) + " remain");
    const std::string_view v = m_text.substr(m_pos, static_cast<std::size_t>(n));
    m_pos += static_cast<std::size_t>(n);
    return v;
  }
  /// Skips `n` ASCII values.
  void skip_ascii(std::uint64_t n, const std::string& array) {
    for (std::uint64_t i = 0; i < n; ++i)
      if (token().empty())
        throw Format_error(m_what + ": truncated: array '" + array + "' ends after " + std::to_string(i) + " of " +
                           std::to_string(n) + " values");
  }
  std::size_t& position() { return m_pos; }
  std::string_view text() const { return m_text; }
  const std::string& what() const { return m_what; }

private:
  static bool is_blank(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v'; }
  void skip_blanks() {
    while (m_pos < m_text.size() && is_blank(m_text[m_pos]))
      ++m_pos;
  }
  std::string_view m_text;
  std::size_t m_pos = 0;
  std::string m_what;
  bool m_partial = false;
};

const Legacy_type& legacy_type(std::string_view name, const std::string& what) {
  const std::string l = lower(name);
  for (const auto& t : legacy_types)
    if (l == t.name)
      return t;
  throw Format_error(what + ": unsupported VTK data type '" + std::string(name) + "'");
}

/// Skips `n` values of `type` (binary or ASCII).
void skip_values(Legacy_cursor& c, bool binary, std::uint64_t n, std::string_view type, const std::string& array) {
  const std::string l = lower(type);
  if (l == "string" || l == "utf8_string")
    throw Format_error(c.what() + ": string array '" + array + "' cannot be skipped (unsupported)");
  if (binary) {
    if (l == "bit") {
      c.next_line();
      c.binary((n + 7) / 8, array);
      return;
    }
    const auto& t = legacy_type(type, c.what());
    if (t.size != 0 && n > std::numeric_limits<std::uint64_t>::max() / t.size)
      throw Format_error(c.what() + ": array '" + array + "' is absurdly large");
    c.next_line();
    c.binary(n * t.size, array);
  } else {
    c.skip_ascii(n, array);
  }
}

std::uint64_t checked_product(std::int64_t a, std::int64_t b, const std::string& what, const std::string& array) {
  if (a < 0 || b < 0)
    throw Format_error(what + ": negative size in array '" + array + "'");
  if (a != 0 && std::uint64_t(b) > (std::uint64_t(1) << 40) / std::uint64_t(a))
    throw Format_error(what + ": array '" + array + "' is absurdly large");
  return std::uint64_t(a) * std::uint64_t(b);
}

} // namespace

namespace {

/// Parses `text` (the whole file, or only its head when `partial`: then Need_more is thrown if
/// the parse runs past it). The chosen binary array is read from `source` straight into the image.
Any_image parse_vtk_legacy(std::string_view text, bool partial, Data_source& source, const std::string& what) {
  Legacy_cursor c(text, what, partial);
  const std::string_view first = c.line();
  if (first.rfind("# vtk DataFile Version", 0) != 0)
    throw Format_error(what + ": not a VTK legacy file (wrong magic: the first line is not '# vtk DataFile Version')");
  c.line(); // title
  const std::string mode = lower(c.line());
  if (mode != "ascii" && mode != "binary")
    throw Format_error(what + ": third line must be ASCII or BINARY, not '" + mode.substr(0, 40) + "'");
  const bool binary = mode == "binary";
  if (lower(c.required_token("the header")) != "dataset")
    throw Format_error(what + ": expected DATASET after the header");
  const std::string dataset = lower(c.required_token("DATASET"));
  if (dataset != "structured_points")
    throw Format_error(what + ": DATASET " + dataset + " is not an image (only STRUCTURED_POINTS)");

  std::array<std::int64_t, 3> dims{-1, -1, -1};
  Vec3 spacing{1, 1, 1}, origin{0, 0, 0};
  std::string section;
  std::uint64_t section_count = 0;
  for (;;) {
    const std::string key = lower(c.token());
    if (key.empty())
      break;
    if (key == "dimensions") {
      for (auto& d : dims)
        d = c.integer("DIMENSIONS");
    } else if (key == "spacing" || key == "aspect_ratio") {
      for (auto& s : spacing)
        s = c.number("SPACING");
    } else if (key == "origin") {
      for (auto& o : origin)
        o = c.number("ORIGIN");
    } else if (key == "field") { // dataset field data: skip its arrays
      c.required_token("FIELD");
      const std::int64_t arrays = c.integer("FIELD");
      for (std::int64_t a = 0; a < arrays; ++a) {
        const std::string name(c.required_token("FIELD"));
        if (lower(name) == "null_array")
          continue;
        const std::int64_t comps = c.integer("FIELD array"), tuples = c.integer("FIELD array");
        const std::string_view type = c.required_token("FIELD array");
        skip_values(c, binary, checked_product(comps, tuples, what, name), type, name);
      }
    } else if (key == "point_data" || key == "cell_data") {
      section = key;
      section_count = static_cast<std::uint64_t>(c.integer(key == "point_data" ? "POINT_DATA" : "CELL_DATA"));
      break;
    } else if (key == "metadata") {
      break;
    } else {
      throw Format_error(what + ": unexpected keyword '" + key.substr(0, 40) + "' in the STRUCTURED_POINTS header");
    }
  }
  if (dims[0] < 0)
    throw Format_error(what + ": no DIMENSIONS in the STRUCTURED_POINTS header");
  const Image_geometry g = checked_geometry(dims, spacing, origin, {1, 0, 0, 0, 1, 0, 0, 0, 1}, what);
  const std::uint64_t points = g.voxel_count();
  if (section.empty())
    throw Format_error(what + ": no POINT_DATA (the file holds no voxel values)");

  // Attribute sections: the first one-component point array becomes the image.
  for (;;) {
    if (section == "point_data" && section_count != points)
      throw Format_error(what + ": inconsistent header: POINT_DATA " + std::to_string(section_count) +
                         " for DIMENSIONS " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                         std::to_string(dims[2]) + " (" + std::to_string(points) + " points)");
    const std::string key = lower(c.token());
    if (key.empty())
      break;
    const std::uint64_t n = section_count;
    const bool in_points = section == "point_data";
    if (key == "point_data" || key == "cell_data") {
      section = key;
      section_count = static_cast<std::uint64_t>(c.integer("POINT_DATA"));
      continue;
    }
    if (key == "metadata") { // VTK >= 8 legacy: skip to the blank line that ends the block
      c.next_line();
      while (c.position() < c.text().size() && !c.line().empty()) {
      }
      continue;
    }
    std::string name;
    std::string type;
    std::int64_t comps = 1;
    bool candidate = false;
    if (key == "scalars") {
      name = std::string(c.required_token("SCALARS"));
      type = std::string(c.required_token("SCALARS"));
      // Optional component count: the rest of the SCALARS line.
      {
        const std::size_t eol = std::min(c.text().find('\n', c.position()), c.text().size());
        const auto rest = split_blanks(c.text().substr(c.position(), eol - c.position()));
        if (rest.size() > 1)
          throw Format_error(what + ": malformed SCALARS line for array '" + name + "'");
        if (rest.size() == 1)
          comps = parse_int(rest[0], what, "SCALARS component count");
        c.position() = eol;
      }
      if (lower(c.peek_token()) == "lookup_table") {
        c.token();
        c.required_token("LOOKUP_TABLE");
      }
      candidate = in_points && comps == 1;
      if (!candidate) {
        skip_values(c, binary, checked_product(comps, std::int64_t(n), what, name), type, name);
        continue;
      }
    } else if (key == "vectors" || key == "normals" || key == "tensors" || key == "tensors6") {
      name = std::string(c.required_token(key.c_str()));
      type = std::string(c.required_token(key.c_str()));
      const std::int64_t per = key == "tensors" ? 9 : (key == "tensors6" ? 6 : 3);
      skip_values(c, binary, checked_product(per, std::int64_t(n), what, name), type, name);
      continue;
    } else if (key == "color_scalars") {
      name = std::string(c.required_token("COLOR_SCALARS"));
      const std::int64_t per = c.integer("COLOR_SCALARS");
      skip_values(c, binary, checked_product(per, std::int64_t(n), what, name), binary ? "unsigned_char" : "float", name);
      continue;
    } else if (key == "texture_coordinates") {
      name = std::string(c.required_token("TEXTURE_COORDINATES"));
      const std::int64_t per = c.integer("TEXTURE_COORDINATES");
      type = std::string(c.required_token("TEXTURE_COORDINATES"));
      skip_values(c, binary, checked_product(per, std::int64_t(n), what, name), type, name);
      continue;
    } else if (key == "lookup_table") {
      name = std::string(c.required_token("LOOKUP_TABLE"));
      const std::int64_t size = c.integer("LOOKUP_TABLE");
      skip_values(c, binary, checked_product(4, size, what, name), binary ? "unsigned_char" : "float", name);
      continue;
    } else if (key == "field") {
      c.required_token("FIELD");
      const std::int64_t arrays = c.integer("FIELD");
      bool found = false;
      for (std::int64_t a = 0; a < arrays && !found; ++a) {
        name = std::string(c.required_token("FIELD"));
        if (lower(name) == "null_array")
          continue;
        comps = c.integer("FIELD array");
        const std::int64_t tuples = c.integer("FIELD array");
        type = std::string(c.required_token("FIELD array"));
        if (in_points && comps == 1 && std::uint64_t(tuples) == points) {
          found = true;
          break;
        }
        skip_values(c, binary, checked_product(comps, tuples, what, name), type, name);
      }
      if (!found)
        continue;
    } else {
      throw Format_error(what + ": unexpected keyword '" + key.substr(0, 40) + "' in the attribute data");
    }
    // Read this array as the image.
    const auto& t = legacy_type(type, what);
    if (!t.type)
      throw Format_error(what + ": unsupported voxel type '" + type + "' of array '" + name + "'");
    Any_image im;
    if (binary) {
      c.next_line();
      const std::uint64_t offset = c.position(), need = points * t.size;
      if (offset > source.size() || source.size() - offset < need)
        throw Format_error(what + ": truncated: array '" + name + "' needs " + std::to_string(need) +
                           " bytes of binary data, " + std::to_string(source.size() - std::min(source.size(), offset)) +
                           " remain");
      im = allocate_image(*t.type, g);
      source.read(offset, static_cast<std::size_t>(need), voxel_data(im), what);
      to_native_in_place(voxel_data(im), points, t.size, Endian::big);
    } else {
      if (c.partial())
        throw Need_more{};
      im = allocate_image(*t.type, g);
      parse_ascii_values(c.text(), c.position(), points, *t.type, voxel_data(im), what + " array '" + name + "'");
    }
    return im;
  }
  if (c.partial())
    throw Need_more{};
  throw Format_error(what + ": no one-component POINT_DATA array (SCALARS or FIELD) to read as the image");
}

} // namespace

Any_image read_vtk_legacy(const std::filesystem::path& path) {
  const std::string what = "'" + path.string() + "'";
  Data_source source(path, 1 << 20);
  if (source.gzip())
    throw Format_error(what + ": not a VTK legacy file (wrong magic: gzip data)");
  if (!source.head_is_all()) {
    try {
      return parse_vtk_legacy(source.head(), true, source, what);
    } catch (const Need_more&) {
    }
  }
  const std::string bytes = source.all(what);
  return parse_vtk_legacy(bytes, false, source, what);
}

void write_vtk_legacy(const std::filesystem::path& path, const Any_image& input, const Image_write_options& options) {
  const Any_image image = without_rescale(input);
  const Image_geometry& g = image.geometry();
  if (!is_identity(g.direction))
    throw Invalid_input("'" + path.string() +
                        "': VTK legacy STRUCTURED_POINTS cannot store a direction matrix (this image is not "
                        "axis-aligned with identity direction); write .vti, .mha or .nii instead");
  const Voxel_type type = image.voxel_type();
  std::string h = "# vtk DataFile Version 3.0\ncgal_vasc image\n";
  h += options.vtk_ascii ? "ASCII\n" : "BINARY\n";
  h += "DATASET STRUCTURED_POINTS\nDIMENSIONS " + std::to_string(g.dims[0]) + " " + std::to_string(g.dims[1]) + " " +
       std::to_string(g.dims[2]) + "\n";
  h += "SPACING " + format_number(g.spacing[0]) + " " + format_number(g.spacing[1]) + " " + format_number(g.spacing[2]) + "\n";
  h += "ORIGIN " + format_number(g.origin[0]) + " " + format_number(g.origin[1]) + " " + format_number(g.origin[2]) + "\n";
  h += "POINT_DATA " + std::to_string(g.voxel_count()) + "\n";
  h += std::string("SCALARS scalars ") + legacy_name(type) + " 1\nLOOKUP_TABLE default\n";
  Atomic_output_file out(path);
  out.stream().write(h.data(), static_cast<std::streamsize>(h.size()));
  if (options.vtk_ascii) {
    const std::size_t n = g.voxel_count();
    const std::size_t chunk = 1 << 16;
    std::string text;
    for (std::size_t b = 0; b < n; b += chunk) {
      text.clear();
      const std::size_t e = std::min(n, b + chunk);
      append_ascii_values(text, static_cast<const char*>(voxel_data(image)) + b * voxel_size(type), e - b, type, 9);
      out.stream().write(text.data(), static_cast<std::streamsize>(text.size()));
    }
  } else {
    write_bytes(out.stream(), voxel_data(image), g.voxel_count(), voxel_size(type), Endian::big);
    out.stream().put('\n');
  }
  out.commit();
}

// ============================================================== VTK XML ImageData ===============

namespace {

struct Xml_tag {
  std::string name;
  std::map<std::string, std::string> attributes;
  bool closing = false;
  bool self_closing = false;
  std::size_t begin = 0; ///< position of '<'
  std::size_t end = 0;   ///< position after '>'
  const std::string* get(const std::string& key) const {
    const auto it = attributes.find(key);
    return it == attributes.end() ? nullptr : &it->second;
  }
};

std::string xml_unescape(std::string_view s) {
  std::string r;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      r.push_back(s[i]);
      continue;
    }
    const std::size_t semi = s.find(';', i);
    if (semi == std::string_view::npos) {
      r.push_back(s[i]);
      continue;
    }
    const std::string_view e = s.substr(i + 1, semi - i - 1);
    if (e == "lt") r.push_back('<');
    else if (e == "gt") r.push_back('>');
    else if (e == "amp") r.push_back('&');
    else if (e == "quot") r.push_back('"');
    else if (e == "apos") r.push_back('\'');
    else { r.append(s.substr(i, semi - i + 1)); }
    i = semi;
  }
  return r;
}

/// Next element tag at or after `pos` (skips text, <?...?>, <!-- ... -->, <!...>).
bool next_tag(std::string_view xml, std::size_t& pos, Xml_tag& tag, const std::string& what) {
  for (;;) {
    const std::size_t lt = xml.find('<', pos);
    if (lt == std::string_view::npos)
      return false;
    if (xml.compare(lt, 4, "<!--") == 0) {
      const std::size_t e = xml.find("-->", lt + 4);
      if (e == std::string_view::npos)
        throw Format_error(what + ": truncated XML (unterminated comment)");
      pos = e + 3;
      continue;
    }
    if (xml.compare(lt, 2, "<?") == 0 || xml.compare(lt, 2, "<!") == 0) {
      const std::size_t e = xml.find('>', lt);
      if (e == std::string_view::npos)
        throw Format_error(what + ": truncated XML");
      pos = e + 1;
      continue;
    }
    tag = Xml_tag{};
    tag.begin = lt;
    std::size_t i = lt + 1;
    if (i < xml.size() && xml[i] == '/') {
      tag.closing = true;
      ++i;
    }
    const auto is_name = [](char ch) {
      return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == ':' || ch == '-' || ch == '.';
    };
    const std::size_t nb = i;
    while (i < xml.size() && is_name(xml[i]))
      ++i;
    tag.name = std::string(xml.substr(nb, i - nb));
    if (tag.name.empty())
      throw Format_error(what + ": malformed XML tag at byte " + std::to_string(lt));
    for (;;) {
      while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i])))
        ++i;
      if (i >= xml.size())
        throw Format_error(what + ": truncated XML (tag <" + tag.name + "> does not end)");
      if (xml[i] == '>') {
        ++i;
        break;
      }
      if (xml[i] == '/' && i + 1 < xml.size() && xml[i + 1] == '>') {
        tag.self_closing = true;
        i += 2;
        break;
      }
      const std::size_t ab = i;
      while (i < xml.size() && is_name(xml[i]))
        ++i;
      const std::string key(xml.substr(ab, i - ab));
      while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i])))
        ++i;
      if (key.empty() || i >= xml.size() || xml[i] != '=')
        throw Format_error(what + ": malformed XML attribute in <" + tag.name + ">");
      ++i;
      while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i])))
        ++i;
      if (i >= xml.size() || (xml[i] != '"' && xml[i] != '\''))
        throw Format_error(what + ": malformed XML attribute '" + key + "' in <" + tag.name + ">");
      const char quote = xml[i++];
      const std::size_t ve = xml.find(quote, i);
      if (ve == std::string_view::npos)
        throw Format_error(what + ": truncated XML (attribute '" + key + "' does not end)");
      tag.attributes[key] = xml_unescape(xml.substr(i, ve - i));
      i = ve + 1;
    }
    tag.end = i;
    pos = i;
    return true;
  }
}

struct Vti_type {
  const char* name;
  std::size_t size;
  std::optional<Voxel_type> type;
};
const Vti_type vti_types[] = {{"Int8", 1, Voxel_type::i8},    {"UInt8", 1, Voxel_type::u8},
                              {"Int16", 2, Voxel_type::i16},  {"UInt16", 2, Voxel_type::u16},
                              {"Int32", 4, Voxel_type::i32},  {"UInt32", 4, Voxel_type::u32},
                              {"Float32", 4, Voxel_type::f32}, {"Float64", 8, Voxel_type::f64},
                              {"Int64", 8, std::nullopt},     {"UInt64", 8, std::nullopt},
                              {"Char", 1, Voxel_type::i8},    {"UChar", 1, Voxel_type::u8}};

const char* vti_name(Voxel_type t) {
  switch (t) {
  case Voxel_type::u8: return "UInt8";
  case Voxel_type::i8: return "Int8";
  case Voxel_type::u16: return "UInt16";
  case Voxel_type::i16: return "Int16";
  case Voxel_type::u32: return "UInt32";
  case Voxel_type::i32: return "Int32";
  case Voxel_type::f32: return "Float32";
  case Voxel_type::f64: return "Float64";
  }
  return "";
}

struct Vti_array {
  Xml_tag tag;
  std::size_t content_begin = 0, content_end = 0; // inline text
  std::string name;
  std::int64_t components = 1;
};

struct Vti_piece {
  std::array<std::int64_t, 6> extent{};
  std::string scalars; // PointData Scalars attribute
  std::vector<Vti_array> point_arrays;
};

std::vector<double> attribute_numbers(const Xml_tag& tag, const char* key, std::size_t count, const std::string& what) {
  const std::string* v = tag.get(key);
  if (!v)
    throw Format_error(what + ": <" + tag.name + "> has no " + key + " attribute");
  const auto parts = split_blanks(*v);
  if (parts.size() != count)
    throw Format_error(what + ": <" + tag.name + "> " + key + " has " + std::to_string(parts.size()) +
                       " values, expected " + std::to_string(count));
  std::vector<double> r;
  for (const auto& p : parts)
    r.push_back(parse_double(p, what, key));
  return r;
}

std::array<std::int64_t, 6> attribute_extent(const Xml_tag& tag, const char* key, const std::string& what) {
  const std::string* v = tag.get(key);
  if (!v)
    throw Format_error(what + ": <" + tag.name + "> has no " + key + " attribute");
  const auto parts = split_blanks(*v);
  if (parts.size() != 6)
    throw Format_error(what + ": <" + tag.name + "> " + key + " has " + std::to_string(parts.size()) +
                       " values, expected 6");
  std::array<std::int64_t, 6> e{};
  for (int i = 0; i < 6; ++i)
    e[std::size_t(i)] = parse_int(parts[std::size_t(i)], what, key);
  for (int a = 0; a < 3; ++a)
    if (e[std::size_t(2 * a + 1)] < e[std::size_t(2 * a)])
      throw Format_error(what + ": <" + tag.name + "> " + key + " is empty along axis " + std::to_string(a));
  return e;
}

/// Reads a header word (UInt32 or UInt64) of a binary data block.
std::uint64_t header_word(std::string_view bytes, std::size_t index, std::size_t word, Endian order,
                          const std::string& what) {
  if (word == 4)
    return read_value<std::uint32_t>(bytes, index * 4, order, what);
  return read_value<std::uint64_t>(bytes, index * 8, order, what);
}

/// Decodes a binary data block (header + data, already out of base64) into `out` (`need` bytes).
void read_binary_block(std::string_view bytes, bool compressed, std::size_t word, Endian order, void* out,
                       std::uint64_t need, const std::string& what) {
  if (!compressed) {
    const std::uint64_t n = header_word(bytes, 0, word, order, what + " (block header)");
    if (n != need)
      throw Format_error(what + ": inconsistent header: the data block holds " + std::to_string(n) +
                         " bytes, the extent needs " + std::to_string(need));
    if (bytes.size() - word < need)
      throw Format_error(what + ": truncated: " + std::to_string(bytes.size() - word) + " of " +
                         std::to_string(need) + " bytes of voxel data");
    std::memcpy(out, bytes.data() + word, static_cast<std::size_t>(need));
    return;
  }
  const std::string hw = what + " (compression header)";
  const std::uint64_t blocks = header_word(bytes, 0, word, order, hw);
  const std::uint64_t block_size = header_word(bytes, 1, word, order, hw);
  const std::uint64_t last_size = header_word(bytes, 2, word, order, hw);
  if (blocks > bytes.size() / word)
    throw Format_error(what + ": truncated: the compression header announces " + std::to_string(blocks) + " blocks");
  const std::uint64_t last = last_size == 0 ? block_size : last_size;
  // Checked before the product, which may wrap around 2^64 with UInt64 header words.
  if (blocks > 0 && (block_size == 0 || last > block_size || blocks - 1 > need / block_size))
    throw Format_error(what + ": inconsistent header: " + std::to_string(blocks) + " compressed blocks of " +
                       std::to_string(block_size) + " bytes (last " + std::to_string(last) + ") for an extent of " +
                       std::to_string(need) + " bytes");
  const std::uint64_t total = blocks == 0 ? 0 : (blocks - 1) * block_size + last;
  if (total != need || (blocks > 0 && (block_size == 0 || last > block_size)))
    throw Format_error(what + ": inconsistent header: the compressed blocks hold " + std::to_string(total) +
                       " bytes, the extent needs " + std::to_string(need));
  std::size_t position = static_cast<std::size_t>((3 + blocks) * word);
  char* dst = static_cast<char*>(out);
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t csize = header_word(bytes, static_cast<std::size_t>(3 + b), word, order, hw);
    if (csize > bytes.size() - std::min(bytes.size(), position))
      throw Format_error(what + ": truncated: compressed block " + std::to_string(b) + " of " +
                         std::to_string(blocks) + " extends beyond the data");
    const std::uint64_t usize = b + 1 == blocks ? last : block_size;
    zlib_decompress_into(bytes.substr(position, static_cast<std::size_t>(csize)), dst,
                         static_cast<std::size_t>(usize), what + " (block " + std::to_string(b) + ")");
    dst += usize;
    position += static_cast<std::size_t>(csize);
  }
}

/// Same, for raw appended data read from the file at `offset` (only the voxels' bytes are read,
/// straight into `out` when uncompressed).
void read_binary_block(Data_source& source, std::uint64_t offset, bool compressed, std::size_t word, Endian order,
                       void* out, std::uint64_t need, const std::string& what) {
  const std::uint64_t size = source.size();
  auto fetch = [&](std::uint64_t at, std::uint64_t n, void* dst, const char* part) {
    if (at > size || size - at < n)
      throw Format_error(what + ": truncated: the " + part + " needs " + std::to_string(n) + " bytes at offset " +
                         std::to_string(at) + ", the file has " + std::to_string(size));
    source.read(at, static_cast<std::size_t>(n), dst, what);
  };
  if (!compressed) {
    std::string header(word, '\0');
    fetch(offset, word, header.data(), "block header");
    const std::uint64_t n = header_word(header, 0, word, order, what + " (block header)");
    if (n != need)
      throw Format_error(what + ": inconsistent header: the data block holds " + std::to_string(n) +
                         " bytes, the extent needs " + std::to_string(need));
    fetch(offset + word, need, out, "voxel data");
    return;
  }
  std::string block(3 * word, '\0');
  fetch(offset, 3 * word, block.data(), "compression header");
  const std::uint64_t blocks = header_word(block, 0, word, order, what + " (compression header)");
  if (blocks > size / word)
    throw Format_error(what + ": truncated: the compression header announces " + std::to_string(blocks) + " blocks");
  block.resize(static_cast<std::size_t>((3 + blocks) * word));
  fetch(offset + 3 * word, blocks * word, block.data() + 3 * word, "compression header");
  std::uint64_t total = 0;
  for (std::uint64_t b = 0; b < blocks && total <= size; ++b) // stops before the sum can wrap
    total += std::min(header_word(block, static_cast<std::size_t>(3 + b), word, order, what), size + 1);
  if (total > size)
    throw Format_error(what + ": truncated: the compressed blocks (" + std::to_string(total) +
                       " bytes) extend beyond the file");
  const std::size_t header_size = block.size();
  block.resize(header_size + static_cast<std::size_t>(total));
  fetch(offset + header_size, total, block.data() + header_size, "compressed data");
  read_binary_block(block, true, word, order, out, need, what);
}

} // namespace

Any_image read_vti(const std::filesystem::path& path) {
  const std::string what = "'" + path.string() + "'";
  Data_source source(path, 1 << 20);
  if (source.gzip())
    throw Format_error(what + ": not a VTK XML file (wrong magic: gzip data)");
  std::string whole_text;
  std::string_view bytes = source.head();
  // Raw appended data past the first read is fetched from the file on demand; anything else
  // (inline or base64 data) needs the whole text.
  bool raw_partial = false;
  if (!source.head_is_all()) {
    const std::size_t a = bytes.find("<AppendedData");
    const std::size_t close = a == std::string_view::npos ? a : bytes.find('>', a);
    raw_partial = close != std::string_view::npos &&
                  bytes.substr(a, close - a).find("encoding=\"raw\"") != std::string_view::npos &&
                  bytes.find('_', close) != std::string_view::npos;
    if (!raw_partial) {
      whole_text = source.all(what);
      bytes = whole_text;
    }
  }
  const std::size_t appended_tag = bytes.find("<AppendedData");
  const std::string_view xml = std::string_view(bytes).substr(0, appended_tag);

  std::size_t pos = 0;
  Xml_tag tag;
  if (!next_tag(xml, pos, tag, what) || tag.name != "VTKFile")
    throw Format_error(what + ": not a VTK XML file (wrong magic: no <VTKFile> element)");
  if (!tag.get("type") || *tag.get("type") != "ImageData")
    throw Format_error(what + ": VTK XML file of type '" + (tag.get("type") ? *tag.get("type") : std::string()) +
                       "', not ImageData");
  const Endian order = tag.get("byte_order") && *tag.get("byte_order") == "BigEndian" ? Endian::big : Endian::little;
  std::size_t word = 4;
  if (const auto* ht = tag.get("header_type")) {
    if (*ht == "UInt64")
      word = 8;
    else if (*ht != "UInt32")
      throw Format_error(what + ": unsupported header_type '" + *ht + "'");
  }
  bool compressed = false;
  if (const auto* comp = tag.get("compressor"); comp && !comp->empty()) {
    if (*comp != "vtkZLibDataCompressor")
      throw Format_error(what + ": unsupported compressor '" + *comp + "' (only vtkZLibDataCompressor)");
    compressed = true;
  }

  std::optional<Xml_tag> image_tag;
  std::vector<Vti_piece> pieces;
  std::vector<std::uint64_t> all_offsets; // offsets of every appended array, to bound base64 regions
  bool in_point_data = false;
  while (next_tag(xml, pos, tag, what)) {
    if (tag.name == "ImageData" && !tag.closing) {
      image_tag = tag;
    } else if (tag.name == "Piece" && !tag.closing) {
      if (!image_tag)
        throw Format_error(what + ": <Piece> outside <ImageData>");
      Vti_piece p;
      p.extent = attribute_extent(tag, "Extent", what);
      pieces.push_back(p);
    } else if (tag.name == "PointData") {
      in_point_data = !tag.closing && !tag.self_closing;
      if (!tag.closing && !pieces.empty() && tag.get("Scalars"))
        pieces.back().scalars = *tag.get("Scalars");
    } else if (tag.name == "DataArray" && !tag.closing) {
      Vti_array a;
      a.tag = tag;
      if (const auto* off = tag.get("offset"); off && tag.get("format") && *tag.get("format") == "appended")
        all_offsets.push_back(static_cast<std::uint64_t>(parse_int(*off, what, "DataArray offset")));
      if (!tag.self_closing) {
        const std::size_t close = xml.find("</DataArray>", tag.end);
        if (close == std::string_view::npos)
          throw Format_error(what + ": truncated XML (<DataArray> does not end)");
        a.content_begin = tag.end;
        a.content_end = close;
        pos = close;
      }
      if (const auto* nm = tag.get("Name"))
        a.name = *nm;
      if (const auto* nc = tag.get("NumberOfComponents"))
        a.components = parse_int(*nc, what, "NumberOfComponents");
      if (in_point_data && !pieces.empty())
        pieces.back().point_arrays.push_back(a);
    }
  }
  if (!image_tag)
    throw Format_error(what + ": no <ImageData> element");
  if (pieces.empty())
    throw Format_error(what + ": <ImageData> has no <Piece>");

  const auto whole = attribute_extent(*image_tag, "WholeExtent", what);
  Vec3 origin{0, 0, 0}, spacing{1, 1, 1};
  Mat3 direction{1, 0, 0, 0, 1, 0, 0, 0, 1};
  if (image_tag->get("Origin")) {
    const auto v = attribute_numbers(*image_tag, "Origin", 3, what);
    origin = {v[0], v[1], v[2]};
  }
  if (image_tag->get("Spacing")) {
    const auto v = attribute_numbers(*image_tag, "Spacing", 3, what);
    spacing = {v[0], v[1], v[2]};
  }
  if (image_tag->get("Direction")) {
    const auto v = attribute_numbers(*image_tag, "Direction", 9, what);
    std::copy(v.begin(), v.end(), direction.begin());
  }
  std::array<std::int64_t, 3> dims{};
  for (int a = 0; a < 3; ++a)
    dims[std::size_t(a)] = whole[std::size_t(2 * a + 1)] - whole[std::size_t(2 * a)] + 1;
  Image_geometry g = checked_geometry(dims, spacing, origin, direction, what);
  g.origin = g.index_to_world(Vec3{double(whole[0]), double(whole[2]), double(whole[4])});

  // The array to read: the piece's Scalars if it has one component, else its first one-component array.
  const Vti_array* first = nullptr;
  for (const auto& a : pieces[0].point_arrays)
    if (a.components == 1 && !pieces[0].scalars.empty() && a.name == pieces[0].scalars)
      first = &a;
  if (!first)
    for (const auto& a : pieces[0].point_arrays)
      if (a.components == 1) {
        first = &a;
        break;
      }
  if (!first)
    throw Format_error(what + ": no one-component PointData array to read as the image");
  const std::string array_name = first->name;
  const std::string* type_text = first->tag.get("type");
  if (!type_text)
    throw Format_error(what + ": DataArray '" + array_name + "' has no type");
  const Vti_type* vt = nullptr;
  for (const auto& t : vti_types)
    if (*type_text == t.name)
      vt = &t;
  if (!vt || !vt->type)
    throw Format_error(what + ": unsupported voxel type '" + *type_text + "' of DataArray '" + array_name + "'");
  const Voxel_type type = *vt->type;

  // Appended data section.
  std::string_view appended;
  std::uint64_t appended_start = 0, appended_size = 0;
  bool appended_base64 = false;
  if (appended_tag != std::string::npos) {
    std::size_t apos = appended_tag;
    Xml_tag at;
    next_tag(bytes, apos, at, what);
    appended_base64 = !at.get("encoding") || *at.get("encoding") == "base64";
    if (at.get("encoding") && *at.get("encoding") != "raw" && *at.get("encoding") != "base64")
      throw Format_error(what + ": unsupported AppendedData encoding '" + *at.get("encoding") + "'");
    const std::size_t underscore = bytes.find('_', at.end);
    if (underscore == std::string::npos)
      throw Format_error(what + ": truncated: no '_' starts the appended data");
    appended = bytes.substr(underscore + 1);
    appended_start = underscore + 1;
    appended_size = raw_partial ? source.size() - appended_start : appended.size();
    if (appended_base64) {
      const std::size_t close = appended.find("</AppendedData>");
      if (close != std::string_view::npos)
        appended = appended.substr(0, close);
    }
  }
  std::sort(all_offsets.begin(), all_offsets.end());

  Any_image im = allocate_image(type, g);
  const std::size_t vsize = voxel_size(type);
  const bool single = pieces.size() == 1 && pieces[0].extent == whole;
  std::vector<bool> covered;
  if (!single)
    covered.assign(g.voxel_count(), false);
  std::string piece_buffer;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const Vti_piece& piece = pieces[p];
    const Vti_array* array = nullptr;
    for (const auto& a : piece.point_arrays)
      if (a.name == array_name && a.components == 1)
        array = &a;
    if (!array)
      throw Format_error(what + ": piece " + std::to_string(p) + " has no DataArray '" + array_name + "'");
    for (int a = 0; a < 3; ++a)
      if (piece.extent[std::size_t(2 * a)] < whole[std::size_t(2 * a)] ||
          piece.extent[std::size_t(2 * a + 1)] > whole[std::size_t(2 * a + 1)])
        throw Format_error(what + ": piece " + std::to_string(p) + " extent is outside the WholeExtent");
    std::array<std::size_t, 3> pd{};
    for (int a = 0; a < 3; ++a)
      pd[std::size_t(a)] = std::size_t(piece.extent[std::size_t(2 * a + 1)] - piece.extent[std::size_t(2 * a)] + 1);
    const std::size_t count = pd[0] * pd[1] * pd[2];
    const std::uint64_t need = std::uint64_t(count) * vsize;
    void* dst = voxel_data(im);
    if (!single) {
      piece_buffer.assign(static_cast<std::size_t>(need), '\0');
      dst = piece_buffer.data();
    }
    const std::string aw = what + " DataArray '" + array_name + "'";
    const std::string format = array->tag.get("format") ? *array->tag.get("format") : "ascii";
    const std::string_view content =
        bytes.substr(array->content_begin, array->content_end - array->content_begin);
    if (format == "ascii") {
      std::size_t cp = 0;
      parse_ascii_values(content, cp, count, type, dst, aw);
    } else if (format == "binary") {
      const std::string decoded = base64_decode(content, aw);
      read_binary_block(decoded, compressed, word, order, dst, need, aw);
      to_native_in_place(dst, count, vsize, order);
    } else if (format == "appended") {
      if (appended_tag == std::string::npos)
        throw Format_error(aw + ": format 'appended' but the file has no <AppendedData>");
      const auto* off = array->tag.get("offset");
      if (!off)
        throw Format_error(aw + ": appended DataArray without offset");
      const std::int64_t o = parse_int(*off, what, "DataArray offset");
      // Base64 appended data ends at </AppendedData> (appended.size()), raw data at the file's end.
      const std::uint64_t limit = appended_base64 ? appended.size() : appended_size;
      if (o < 0 || std::uint64_t(o) >= limit)
        throw Format_error(aw + ": inconsistent header: offset " + std::to_string(o) +
                           " is beyond the appended data (" + std::to_string(limit) + " bytes)");
      if (appended_base64) {
        const auto next = std::upper_bound(all_offsets.begin(), all_offsets.end(), std::uint64_t(o));
        const std::size_t end = next == all_offsets.end() ? appended.size()
                                                          : static_cast<std::size_t>(std::min<std::uint64_t>(*next, appended.size()));
        const std::string decoded = base64_decode(appended.substr(static_cast<std::size_t>(o), end - std::size_t(o)), aw);
        read_binary_block(decoded, compressed, word, order, dst, need, aw);
      } else if (raw_partial) {
        read_binary_block(source, appended_start + std::uint64_t(o), compressed, word, order, dst, need, aw);
      } else {
        read_binary_block(appended.substr(static_cast<std::size_t>(o)), compressed, word, order, dst, need, aw);
      }
      to_native_in_place(dst, count, vsize, order);
    } else {
      throw Format_error(aw + ": unknown format '" + format + "'");
    }
    if (!single) {
      char* image_bytes = static_cast<char*>(voxel_data(im));
      const std::size_t x0 = std::size_t(piece.extent[0] - whole[0]), y0 = std::size_t(piece.extent[2] - whole[2]),
                        z0 = std::size_t(piece.extent[4] - whole[4]);
      for (std::size_t k = 0; k < pd[2]; ++k)
        for (std::size_t j = 0; j < pd[1]; ++j) {
          const std::size_t target = g.linear(x0, y0 + j, z0 + k);
          std::memcpy(image_bytes + target * vsize, piece_buffer.data() + (pd[0] * (j + pd[1] * k)) * vsize, pd[0] * vsize);
          std::fill(covered.begin() + std::ptrdiff_t(target), covered.begin() + std::ptrdiff_t(target + pd[0]), true);
        }
    }
  }
  if (!single) {
    const auto hole = std::find(covered.begin(), covered.end(), false);
    if (hole != covered.end()) {
      const auto q = g.index_of(std::size_t(hole - covered.begin()));
      throw Format_error(what + ": the pieces do not cover the WholeExtent (voxel (" + std::to_string(q.i) + ", " +
                         std::to_string(q.j) + ", " + std::to_string(q.k) + ") is in none)");
    }
  }
  return im;
}

void write_vti(const std::filesystem::path& path, const Any_image& input, const Image_write_options& options) {
  const Any_image image = without_rescale(input);
  const Image_geometry& g = image.geometry();
  const Voxel_type type = image.voxel_type();
  const std::size_t word = options.vti_header_uint64 ? 8 : 4;
  const std::size_t size = static_cast<std::size_t>(data_bytes(g, type));
  const std::string_view raw(static_cast<const char*>(voxel_data(image)), size);
  const bool ascii = options.vti_encoding == Vti_encoding::ascii;
  const bool compress = options.compress && !ascii;
  if (word == 4 && size > 0xffffffffull && !compress)
    throw Invalid_input("'" + path.string() + "': the image is too large for 32-bit VTK block headers");

  auto put_word = [&](std::string& s, std::uint64_t v) {
    if (word == 4)
      append_value(s, static_cast<std::uint32_t>(v), native_endian);
    else
      append_value(s, v, native_endian);
  };
  // Header and data of the one array, in binary (before any base64).
  std::string header, compressed_data;
  if (!ascii) {
    if (compress) {
      const std::size_t bs = std::max<std::size_t>(1, options.vti_block_size);
      const std::size_t blocks = (size + bs - 1) / bs;
      std::vector<std::string> parts;
      for (std::size_t b = 0; b < blocks; ++b) {
        parts.push_back(zlib_compress(raw.substr(b * bs, std::min(bs, size - b * bs)), options.compression_level));
        compressed_data += parts.back();
      }
      put_word(header, blocks);
      put_word(header, bs);
      put_word(header, blocks == 0 ? 0 : size - (blocks - 1) * bs);
      for (const auto& p : parts)
        put_word(header, p.size());
    } else {
      put_word(header, size);
    }
  }
  const std::string_view payload = compress ? std::string_view(compressed_data) : raw;

  auto triple = [](const Vec3& v) {
    return format_number(v[0]) + " " + format_number(v[1]) + " " + format_number(v[2]);
  };
  std::string extent = "0 " + std::to_string(g.dims[0] - 1) + " 0 " + std::to_string(g.dims[1] - 1) + " 0 " +
                       std::to_string(g.dims[2] - 1);
  std::string direction;
  for (int i = 0; i < 9; ++i)
    direction += (i ? " " : "") + format_number(g.direction[std::size_t(i)]);
  std::string x = "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"";
  x += native_endian == Endian::big ? "BigEndian" : "LittleEndian";
  x += std::string("\" header_type=\"") + (word == 8 ? "UInt64" : "UInt32") + "\"";
  if (compress)
    x += " compressor=\"vtkZLibDataCompressor\"";
  x += ">\n  <ImageData WholeExtent=\"" + extent + "\" Origin=\"" + triple(g.origin) + "\" Spacing=\"" +
       triple(g.spacing) + "\" Direction=\"" + direction + "\">\n";
  x += "    <Piece Extent=\"" + extent + "\">\n      <PointData Scalars=\"scalars\">\n";
  x += std::string("        <DataArray type=\"") + vti_name(type) + "\" Name=\"scalars\" format=\"";
  Atomic_output_file out(path);
  auto& os = out.stream();
  switch (options.vti_encoding) {
  case Vti_encoding::ascii: {
    x += "ascii\">\n";
    os.write(x.data(), std::streamsize(x.size()));
    const std::size_t n = g.voxel_count(), chunk = 1 << 16;
    std::string text;
    for (std::size_t b = 0; b < n; b += chunk) {
      text.clear();
      append_ascii_values(text, raw.data() + b * voxel_size(type), std::min(chunk, n - b), type, 9);
      os.write(text.data(), std::streamsize(text.size()));
    }
    x = "        </DataArray>\n";
    break;
  }
  case Vti_encoding::inline_base64: {
    x += "binary\">\n";
    x += base64_encode(header);
    x += base64_encode(payload);
    x += "\n        </DataArray>\n";
    break;
  }
  case Vti_encoding::appended_raw:
  case Vti_encoding::appended_base64: x += "appended\" offset=\"0\"/>\n"; break;
  }
  x += "      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n  </ImageData>\n";
  if (options.vti_encoding == Vti_encoding::appended_raw) {
    x += "  <AppendedData encoding=\"raw\">\n   _";
    os.write(x.data(), std::streamsize(x.size()));
    os.write(header.data(), std::streamsize(header.size()));
    os.write(payload.data(), std::streamsize(payload.size()));
    x = "\n  </AppendedData>\n";
  } else if (options.vti_encoding == Vti_encoding::appended_base64) {
    x += "  <AppendedData encoding=\"base64\">\n   _";
    x += base64_encode(header);
    x += base64_encode(payload);
    x += "\n  </AppendedData>\n";
  }
  x += "</VTKFile>\n";
  os.write(x.data(), std::streamsize(x.size()));
  out.commit();
}

} // namespace cgal_vasc::io::internal
