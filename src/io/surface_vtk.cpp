// VTK XML files: the data-array layer shared by .vtp and .vtu (every encoding: ascii, inline
// base64, appended raw and base64, vtkZLibDataCompressor with UInt32/UInt64 headers), and the
// PolyData (.vtp) surface reader and writer.
#include "surface_internal.h"

#include <cgal_vasc/io/compression.h>

#include <algorithm>
#include <limits>

namespace cgal_vasc::io::internal {

namespace {

std::string decode_entities(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      out += s[i];
      continue;
    }
    const auto semi = s.find(';', i);
    const std::string_view e = semi == std::string_view::npos ? std::string_view() : s.substr(i + 1, semi - i - 1);
    if (e == "lt") out += '<';
    else if (e == "gt") out += '>';
    else if (e == "amp") out += '&';
    else if (e == "quot") out += '"';
    else if (e == "apos") out += '\'';
    else {
      out += '&';
      continue;
    }
    i = semi;
  }
  return out;
}

std::string encode_entities(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

/// Minimal XML parser for VTK files: elements, attributes, text; stops at <AppendedData>.
class Xml_parser {
public:
  Xml_parser(const std::string& bytes, const std::string& file) : m_s(bytes), m_file(file) {}

  [[noreturn]] void fail(const std::string& problem) const {
    format_fail(m_file, problem + " (at byte " + std::to_string(m_pos) + ")");
  }
  void skip_misc() {
    for (;;) {
      while (m_pos < m_s.size() && Text_cursor::is_space(m_s[m_pos])) ++m_pos;
      if (m_s.compare(m_pos, 4, "<!--") == 0) {
        const auto e = m_s.find("-->", m_pos);
        if (e == std::string::npos) fail("unterminated XML comment");
        m_pos = e + 3;
      } else if (m_s.compare(m_pos, 2, "<?") == 0) {
        const auto e = m_s.find("?>", m_pos);
        if (e == std::string::npos) fail("unterminated XML declaration");
        m_pos = e + 2;
      } else {
        return;
      }
    }
  }
  /// Parses one element starting at '<'. Returns false when the element is <AppendedData> (its
  /// attributes are read and `appended_start` is set past the '_').
  void element(Xml_element& el, std::size_t depth) {
    if (depth > 64) fail("XML nested too deeply");
    if (m_pos >= m_s.size() || m_s[m_pos] != '<') fail("expected an XML element");
    ++m_pos;
    const std::size_t name_begin = m_pos;
    while (m_pos < m_s.size() && !Text_cursor::is_space(m_s[m_pos]) && m_s[m_pos] != '>' && m_s[m_pos] != '/') ++m_pos;
    el.name = m_s.substr(name_begin, m_pos - name_begin);
    if (el.name.empty()) fail("empty XML element name");
    // attributes
    for (;;) {
      while (m_pos < m_s.size() && Text_cursor::is_space(m_s[m_pos])) ++m_pos;
      if (m_pos >= m_s.size()) fail("truncated: the file ends inside the tag <" + el.name + ">");
      if (m_s[m_pos] == '/') {
        if (m_s.compare(m_pos, 2, "/>") != 0) fail("bad tag <" + el.name + ">");
        m_pos += 2;
        return;
      }
      if (m_s[m_pos] == '>') {
        ++m_pos;
        break;
      }
      const std::size_t kb = m_pos;
      while (m_pos < m_s.size() && m_s[m_pos] != '=' && !Text_cursor::is_space(m_s[m_pos]) && m_s[m_pos] != '>') ++m_pos;
      const std::string key = m_s.substr(kb, m_pos - kb);
      while (m_pos < m_s.size() && Text_cursor::is_space(m_s[m_pos])) ++m_pos;
      if (m_pos >= m_s.size() || m_s[m_pos] != '=') fail("attribute '" + key + "' of <" + el.name + "> has no value");
      ++m_pos;
      while (m_pos < m_s.size() && Text_cursor::is_space(m_s[m_pos])) ++m_pos;
      if (m_pos >= m_s.size() || (m_s[m_pos] != '"' && m_s[m_pos] != '\'')) fail("attribute '" + key + "' is not quoted");
      const char q = m_s[m_pos++];
      const auto e = m_s.find(q, m_pos);
      if (e == std::string::npos) fail("truncated: unterminated attribute '" + key + "'");
      el.attributes[key] = decode_entities(std::string_view(m_s).substr(m_pos, e - m_pos));
      m_pos = e + 1;
    }
    if (el.name == "AppendedData") {
      const auto u = m_s.find('_', m_pos);
      if (u == std::string::npos) fail("<AppendedData> without the '_' that starts the data");
      appended_start = u + 1;
      appended = true;
      return;
    }
    // content: text and children until </name>
    const std::size_t text_begin = m_pos;
    std::size_t text_end = std::string::npos;
    for (;;) {
      const auto lt = m_s.find('<', m_pos);
      if (lt == std::string::npos) fail("truncated: <" + el.name + "> is not closed");
      if (text_end == std::string::npos) text_end = lt;
      m_pos = lt;
      if (m_s.compare(m_pos, 2, "</") == 0) {
        const auto gt = m_s.find('>', m_pos);
        if (gt == std::string::npos) fail("truncated closing tag");
        std::string_view close = std::string_view(m_s).substr(m_pos + 2, gt - m_pos - 2);
        while (!close.empty() && Text_cursor::is_space(close.back())) close.remove_suffix(1);
        if (close != el.name) fail("</" + std::string(close) + "> closes <" + el.name + ">");
        m_pos = gt + 1;
        break;
      }
      if (m_s.compare(m_pos, 4, "<!--") == 0) {
        skip_misc();
        continue;
      }
      el.children.emplace_back();
      element(el.children.back(), depth + 1);
      if (appended) return;
    }
    el.text = std::string_view(m_s).substr(text_begin, text_end - text_begin);
  }
  std::size_t position() const { return m_pos; }
  bool appended = false;
  std::size_t appended_start = 0;

private:
  const std::string& m_s;
  const std::string& m_file;
  std::size_t m_pos = 0;
};

std::size_t vtk_type_size(const std::string& t) {
  if (t == "Int8" || t == "UInt8" || t == "Char" || t == "UChar" || t == "String") return 1;
  if (t == "Int16" || t == "UInt16") return 2;
  if (t == "Int32" || t == "UInt32" || t == "Float32") return 4;
  if (t == "Int64" || t == "UInt64" || t == "Float64" || t == "IdType") return 8;
  return 0;
}
bool vtk_integer(const std::string& t) { return t != "Float32" && t != "Float64"; }

template <class Out>
void convert(const std::string& bytes, const std::string& t, std::vector<Out>& out) {
  const std::size_t s = vtk_type_size(t);
  const std::size_t n = bytes.size() / s;
  out.resize(n);
  const char* p = bytes.data();
  auto run = [&](auto tag) {
    using T = decltype(tag);
    for (std::size_t i = 0; i < n; ++i) {
      T v;
      std::memcpy(&v, p + i * sizeof(T), sizeof(T));
      out[i] = static_cast<Out>(v);
    }
  };
  if (t == "Int8" || t == "Char") run(std::int8_t());
  else if (t == "UInt8" || t == "UChar") run(std::uint8_t());
  else if (t == "Int16") run(std::int16_t());
  else if (t == "UInt16") run(std::uint16_t());
  else if (t == "Int32") run(std::int32_t());
  else if (t == "UInt32") run(std::uint32_t());
  else if (t == "Int64" || t == "IdType") run(std::int64_t());
  else if (t == "UInt64") run(std::uint64_t());
  else if (t == "Float32") run(float());
  else if (t == "Float64") run(double());
}

} // namespace

// ------------------------------------------------------------------------------------------------

Vtk_xml_file::Vtk_xml_file(const std::string& bytes, std::string file) : m_file(std::move(file)) {
  Xml_parser parser(bytes, m_file);
  parser.skip_misc();
  parser.element(m_root, 0);
  if (m_root.name != "VTKFile") format_fail(m_file, "not a VTK XML file: the root element is <" + m_root.name + ">, expected <VTKFile>");
  if (const auto* bo = m_root.attribute("byte_order")) {
    if (*bo == "BigEndian") m_order = Endian::big;
    else if (*bo == "LittleEndian") m_order = Endian::little;
    else format_fail(m_file, "unknown byte_order '" + *bo + "'");
  }
  if (const auto* ht = m_root.attribute("header_type")) {
    if (*ht == "UInt64") m_header_size = 8;
    else if (*ht == "UInt32") m_header_size = 4;
    else format_fail(m_file, "unsupported header_type '" + *ht + "' (UInt32 or UInt64)");
  }
  if (const auto* c = m_root.attribute("compressor")) {
    if (*c == "vtkZLibDataCompressor") m_compressed = true;
    else if (!c->empty()) format_fail(m_file, "unsupported compressor '" + *c + "' (only vtkZLibDataCompressor)");
  }
  const std::string* type = m_root.attribute("type");
  if (!type) format_fail(m_file, "<VTKFile> has no type attribute");
  m_dataset = m_root.child(*type);
  if (!m_dataset) format_fail(m_file, "no <" + *type + "> element");
  for (const auto& c : m_dataset->children)
    if (c.name == "Piece") m_pieces.push_back(&c);
  if (m_pieces.empty()) format_fail(m_file, "<" + *type + "> has no <Piece>");
  if (parser.appended) {
    const auto* enc = m_root.child("AppendedData") ? m_root.child("AppendedData")->attribute("encoding") : nullptr;
    std::size_t end = bytes.size();
    m_appended_base64 = enc && *enc == "base64";
    if (enc && *enc != "base64" && *enc != "raw") format_fail(m_file, "unknown AppendedData encoding '" + *enc + "'");
    if (m_appended_base64) {
      const auto close = bytes.rfind("</AppendedData>");
      if (close != std::string::npos && close >= parser.appended_start) end = close;
    }
    m_appended = std::string_view(bytes).substr(parser.appended_start, end - parser.appended_start);
    // collect every offset for the extents of base64 arrays
    std::vector<const Xml_element*> stack{&m_root};
    while (!stack.empty()) {
      const Xml_element* e = stack.back();
      stack.pop_back();
      if (e->name == "DataArray") {
        const auto* f = e->attribute("format");
        const auto* o = e->attribute("offset");
        if (f && *f == "appended" && o) {
          std::size_t v = 0;
          const auto r = std::from_chars(o->data(), o->data() + o->size(), v);
          if (r.ec == std::errc()) m_appended_offsets.push_back(v);
        }
      }
      for (const auto& c : e->children) stack.push_back(&c);
    }
    std::sort(m_appended_offsets.begin(), m_appended_offsets.end());
  }
}

std::size_t Vtk_xml_file::count_attribute(const Xml_element& element, const char* key, bool required) const {
  const auto* a = element.attribute(key);
  if (!a) {
    if (required) format_fail(m_file, "<" + element.name + "> has no " + key + " attribute");
    return 0;
  }
  std::int64_t v = 0;
  const auto r = std::from_chars(a->data(), a->data() + a->size(), v);
  if (r.ec != std::errc() || v < 0) format_fail(m_file, "<" + element.name + "> " + key + "=\"" + *a + "\" is not a count");
  if (static_cast<std::uint64_t>(v) > (std::uint64_t(1) << 40)) format_fail(m_file, std::string(key) + " " + *a + " is absurd");
  return static_cast<std::size_t>(v);
}

std::string Vtk_xml_file::decode_binary_block(std::string_view data, const std::string& what) const {
  auto header = [&](std::size_t i) -> std::uint64_t {
    if (m_header_size == 8) return read_value<std::uint64_t>(data, 8 * i, m_order, what);
    return read_value<std::uint32_t>(data, 4 * i, m_order, what);
  };
  if (!m_compressed) {
    const std::uint64_t n = header(0);
    if (n > data.size() - m_header_size)
      format_fail(m_file, what + ": truncated: the header announces " + std::to_string(n) + " bytes, " +
                              std::to_string(data.size() - m_header_size) + " follow");
    return std::string(data.substr(m_header_size, static_cast<std::size_t>(n)));
  }
  const std::uint64_t blocks = header(0);
  const std::uint64_t block_size = header(1);
  const std::uint64_t last = header(2);
  if (blocks > data.size() / m_header_size)
    format_fail(m_file, what + ": compression header announces " + std::to_string(blocks) + " blocks, more than the data can hold");
  if (blocks > 0 && (block_size == 0 || last > block_size))
    format_fail(m_file, what + ": bad compression header (block size " + std::to_string(block_size) + ", last block " + std::to_string(last) + ")");
  // The uncompressed size, refused before it can wrap around 2^64 (UInt64 header words: a wrapped
  // total sized the buffer small while each block inflated its full block size into it).
  const std::uint64_t max_total = std::uint64_t(data.size()) * 1100 + 1100;
  if (blocks > 1 && blocks - 1 > max_total / block_size)
    format_fail(m_file, what + ": compression header announces " + std::to_string(blocks) + " blocks of " + std::to_string(block_size) +
                            " bytes from " + std::to_string(data.size()) + " compressed bytes (more than zlib can expand)");
  const std::uint64_t total = blocks == 0 ? 0 : (blocks - 1) * block_size + (last ? last : block_size);
  std::size_t pos = m_header_size * static_cast<std::size_t>(3 + blocks);
  if (pos > data.size()) format_fail(m_file, what + ": truncated compression header");
  if (total / 1100 > data.size())
    format_fail(m_file, what + ": compression header announces " + std::to_string(total) + " bytes from " + std::to_string(data.size()) +
                            " compressed bytes (more than zlib can expand)");
  std::string out(static_cast<std::size_t>(total), '\0');
  std::size_t written = 0;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t cs = header(3 + static_cast<std::size_t>(b));
    if (cs > data.size() - pos)
      format_fail(m_file, what + ": truncated: block " + std::to_string(b) + " needs " + std::to_string(cs) + " compressed bytes, " +
                              std::to_string(data.size() - pos) + " remain");
    const std::size_t us = static_cast<std::size_t>(b + 1 == blocks && last ? last : block_size);
    zlib_decompress_into(data.substr(pos, static_cast<std::size_t>(cs)), out.data() + written, us, what + " block " + std::to_string(b));
    pos += static_cast<std::size_t>(cs);
    written += us;
  }
  return out;
}

Vtk_xml_file::Raw Vtk_xml_file::raw_values(const Xml_element& array) const {
  Raw raw;
  const std::string name = array.attribute("Name") ? *array.attribute("Name") : std::string("(unnamed)");
  const std::string what = "'" + m_file + "': data array '" + name + "'";
  raw.type = array.attribute("type") ? *array.attribute("type") : "";
  const std::size_t s = vtk_type_size(raw.type);
  if (s == 0) format_fail(m_file, "data array '" + name + "' has unsupported type '" + raw.type + "'");
  const std::string format = array.attribute("format") ? *array.attribute("format") : "ascii";
  if (format == "binary") {
    raw.bytes = decode_binary_block(base64_decode(array.text, what), what);
  } else if (format == "appended") {
    if (m_appended.data() == nullptr) format_fail(m_file, "data array '" + name + "' is appended but the file has no <AppendedData>");
    const std::size_t offset = count_attribute(array, "offset");
    if (offset > m_appended.size()) format_fail(m_file, "data array '" + name + "': offset " + std::to_string(offset) + " is beyond the appended data (truncated?)");
    if (m_appended_base64) {
      auto it = std::upper_bound(m_appended_offsets.begin(), m_appended_offsets.end(), offset);
      const std::size_t end = it == m_appended_offsets.end() ? m_appended.size() : std::min(*it, m_appended.size());
      std::string_view text = m_appended.substr(offset, end - offset);
      while (!text.empty() && Text_cursor::is_space(text.back())) text.remove_suffix(1);
      raw.bytes = decode_binary_block(base64_decode(text, what), what);
    } else {
      raw.bytes = decode_binary_block(m_appended.substr(offset), what);
    }
  } else {
    format_fail(m_file, "data array '" + name + "': unknown format '" + format + "'");
  }
  if (raw.bytes.size() % s != 0)
    format_fail(m_file, "data array '" + name + "': " + std::to_string(raw.bytes.size()) + " bytes is not a whole number of " + raw.type + " values");
  to_native_in_place(raw.bytes.data(), raw.bytes.size() / s, s, m_order);
  return raw;
}

namespace {
std::size_t components_of(const Xml_element& array, const std::string& file) {
  const auto* c = array.attribute("NumberOfComponents");
  if (!c) return 1;
  std::size_t v = 0;
  const auto r = std::from_chars(c->data(), c->data() + c->size(), v);
  if (r.ec != std::errc() || v == 0 || v > 1000) format_fail(file, "bad NumberOfComponents '" + *c + "'");
  return v;
}
} // namespace

std::vector<double> Vtk_xml_file::read_doubles(const Xml_element& array, std::size_t tuples, std::size_t components) const {
  const std::string name = array.attribute("Name") ? *array.attribute("Name") : std::string("(unnamed)");
  const std::size_t nc = components_of(array, m_file);
  if (components && nc != components)
    format_fail(m_file, "data array '" + name + "' has " + std::to_string(nc) + " components, expected " + std::to_string(components));
  std::vector<double> out;
  const std::string format = array.attribute("format") ? *array.attribute("format") : "ascii";
  if (format == "ascii") {
    Text_cursor in(array.text, m_file);
    out.reserve(tuples * nc);
    while (!in.at_end()) {
      const std::string_view t = in.token();
      double v;
      const char* b = t.data();
      if (*b == '+') ++b;
      const auto r = std::from_chars(b, t.data() + t.size(), v);
      if (r.ec != std::errc() || r.ptr != t.data() + t.size()) {
        if (iequals(t, "nan") || iequals(t, "inf") || iequals(t, "-inf") || iequals(t, "-nan"))
          v = std::numeric_limits<double>::quiet_NaN();
        else
          format_fail(m_file, "data array '" + name + "': bad number '" + std::string(t.substr(0, 40)) + "'");
      }
      out.push_back(v);
    }
  } else {
    const Raw raw = raw_values(array);
    if (raw.type == "String") format_fail(m_file, "data array '" + name + "' holds strings, expected numbers");
    convert(raw.bytes, raw.type, out);
  }
  if (out.size() != tuples * nc)
    format_fail(m_file, "data array '" + name + "' has " + std::to_string(out.size()) + " values, expected " + std::to_string(tuples) + " x " +
                            std::to_string(nc) + " (truncated or counts that disagree with the data)");
  return out;
}

std::vector<std::int64_t> Vtk_xml_file::read_ints(const Xml_element& array, std::size_t tuples, std::size_t components) const {
  const std::string name = array.attribute("Name") ? *array.attribute("Name") : std::string("(unnamed)");
  const std::string type = array.attribute("type") ? *array.attribute("type") : "";
  if (!vtk_integer(type) || type == "String") format_fail(m_file, "data array '" + name + "' has type " + type + ", expected an integer type");
  const std::size_t nc = components_of(array, m_file);
  if (components && nc != components)
    format_fail(m_file, "data array '" + name + "' has " + std::to_string(nc) + " components, expected " + std::to_string(components));
  std::vector<std::int64_t> out;
  const std::string format = array.attribute("format") ? *array.attribute("format") : "ascii";
  if (format == "ascii") {
    Text_cursor in(array.text, m_file);
    if (tuples != std::size_t(-1)) out.reserve(tuples * nc);
    while (!in.at_end()) out.push_back(in.parse_int(in.token(), "an integer"));
  } else {
    const Raw raw = raw_values(array);
    convert(raw.bytes, raw.type, out);
  }
  if (tuples != std::size_t(-1) && out.size() != tuples * nc)
    format_fail(m_file, "data array '" + name + "' has " + std::to_string(out.size()) + " values, expected " + std::to_string(tuples) + " x " +
                            std::to_string(nc) + " (truncated or counts that disagree with the data)");
  return out;
}

std::vector<std::string> Vtk_xml_file::read_strings(const Xml_element& array) const {
  std::string bytes;
  const std::string format = array.attribute("format") ? *array.attribute("format") : "ascii";
  if (format == "ascii") {
    Text_cursor in(array.text, m_file);
    while (!in.at_end()) {
      const std::int64_t c = in.parse_int(in.token(), "a character code");
      if (c < 0 || c > 255) format_fail(m_file, "string array: character code " + std::to_string(c) + " out of range");
      bytes += static_cast<char>(c);
    }
  } else {
    bytes = raw_values(array).bytes;
  }
  std::vector<std::string> out;
  std::string current;
  for (char c : bytes) {
    if (c == '\0') {
      out.push_back(current);
      current.clear();
    } else {
      current += c;
    }
  }
  if (!current.empty()) out.push_back(current);
  return out;
}

// ------------------------------------------------------------------------------------------------

Vtk_xml_writer::Vtk_xml_writer(bool binary, Vtk_encoding encoding, bool compress, bool header_uint64, std::size_t block_size)
    : m_binary(binary), m_encoding(encoding), m_compress(binary && compress), m_header64(header_uint64),
      m_block(block_size == 0 ? 32768 : block_size) {}

std::string Vtk_xml_writer::file_header(const char* type) const {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"";
  s += type;
  s += "\" version=\"1.0\" byte_order=\"";
  s += native_endian == Endian::little ? "LittleEndian" : "BigEndian";
  s += "\" header_type=\"";
  s += m_header64 ? "UInt64" : "UInt32";
  s += "\"";
  if (m_compress) s += " compressor=\"vtkZLibDataCompressor\"";
  s += ">\n";
  return s;
}

std::string Vtk_xml_writer::encode_block(std::string_view bytes) const {
  std::string header, data;
  auto put = [&](std::uint64_t v) {
    if (m_header64) append_value<std::uint64_t>(header, v, native_endian);
    else append_value<std::uint32_t>(header, static_cast<std::uint32_t>(v), native_endian);
  };
  if (!m_compress) {
    put(bytes.size());
    header.append(bytes.data(), bytes.size());
    return m_encoding == Vtk_encoding::appended_raw ? header : base64_encode(header);
  }
  const std::size_t blocks = (bytes.size() + m_block - 1) / m_block;
  put(blocks);
  put(m_block);
  put(bytes.size() % m_block);
  std::vector<std::string> compressed(blocks);
  for (std::size_t b = 0; b < blocks; ++b) {
    compressed[b] = zlib_compress(bytes.substr(b * m_block, std::min(m_block, bytes.size() - b * m_block)), 6);
    put(compressed[b].size());
  }
  for (const auto& c : compressed) data += c;
  if (m_encoding == Vtk_encoding::appended_raw) return header + data;
  return base64_encode(header) + base64_encode(data);
}

void Vtk_xml_writer::data_array(std::string& xml, const std::string& indent, const char* type, const std::string& name,
                                std::size_t components, const void* values, std::size_t count, std::size_t value_size,
                                const std::string& extra_attributes) {
  if (m_header64 == false && count * value_size > 0xffffffffu)
    throw Invalid_input("data array '" + name + "' is larger than 4 GiB: write with a UInt64 header (vtk_header_uint64)");
  xml += indent + "<DataArray type=\"" + type + "\" Name=\"" + encode_entities(name) + "\"";
  if (components != 1) xml += " NumberOfComponents=\"" + std::to_string(components) + "\"";
  xml += extra_attributes;
  if (!m_binary) {
    xml += " format=\"ascii\">\n" + indent + "  ";
    const char* p = static_cast<const char*>(values);
    const std::string t = type;
    for (std::size_t i = 0; i < count; ++i) {
      if (i) xml += (i % 12 == 0) ? "\n" + indent + "  " : " ";
      if (t == "Float64") { double v; std::memcpy(&v, p + 8 * i, 8); append_double(xml, v); }
      else if (t == "Float32") { float v; std::memcpy(&v, p + 4 * i, 4); append_float(xml, v); }
      else if (t == "Int32") { std::int32_t v; std::memcpy(&v, p + 4 * i, 4); append_int(xml, v); }
      else if (t == "Int64") { std::int64_t v; std::memcpy(&v, p + 8 * i, 8); append_int(xml, v); }
      else if (t == "UInt8") { std::uint8_t v = static_cast<std::uint8_t>(p[i]); append_int(xml, int(v)); }
      else throw Invalid_input(std::string("ascii VTK writer: unsupported type ") + type);
    }
    xml += "\n" + indent + "</DataArray>\n";
    return;
  }
  const std::string block = encode_block(std::string_view(static_cast<const char*>(values), count * value_size));
  if (m_encoding == Vtk_encoding::inline_base64) {
    xml += " format=\"binary\">\n" + indent + "  " + block + "\n" + indent + "</DataArray>\n";
  } else {
    xml += " format=\"appended\" offset=\"" + std::to_string(m_appended.size()) + "\"/>\n";
    m_appended += block;
  }
}

void Vtk_xml_writer::string_array(std::string& xml, const std::string& indent, const std::string& name, const std::vector<std::string>& values) {
  xml += indent + "<DataArray type=\"String\" Name=\"" + encode_entities(name) + "\" NumberOfTuples=\"" + std::to_string(values.size()) +
         "\" format=\"ascii\">\n" + indent + " ";
  for (const auto& s : values) {
    for (unsigned char c : s) xml += " " + std::to_string(int(c));
    xml += " 0";
  }
  xml += "\n" + indent + "</DataArray>\n";
}

std::string Vtk_xml_writer::finish(const std::string& xml_body, const char* type) const {
  std::string out = file_header(type) + xml_body;
  if (m_binary && m_encoding != Vtk_encoding::inline_base64) {
    out += std::string("  <AppendedData encoding=\"") + (m_encoding == Vtk_encoding::appended_raw ? "raw" : "base64") + "\">\n   _";
    out += m_appended;
    out += "\n  </AppendedData>\n";
  }
  out += "</VTKFile>\n";
  return out;
}

// ------------------------------------------------------------------------------------------------
// PolyData

Triangle_soup read_vtp(const std::string& bytes, const std::string& file, const Surface_read_options& options) {
  const Vtk_xml_file vtk(bytes, file);
  if (const auto* t = vtk.root().attribute("type"); !t || *t != "PolyData")
    format_fail(file, "a .vtp file must hold PolyData, this one holds '" + (t ? *t : std::string()) + "'");
  Triangle_soup soup;
  // names from field data
  if (const auto* fd = vtk.dataset().child("FieldData")) {
    const Xml_element *ids = nullptr, *names = nullptr;
    for (const auto& a : fd->children) {
      if (a.name != "DataArray") continue;
      const auto* n = a.attribute("Name");
      if (n && *n == "LabelIds") ids = &a;
      if (n && *n == "LabelNames") names = &a;
    }
    if (ids && names) {
      const auto id_values = vtk.read_ints(*ids, std::size_t(-1), 1);
      const auto name_values = vtk.read_strings(*names);
      if (id_values.size() != name_values.size())
        format_fail(file, "field data LabelIds has " + std::to_string(id_values.size()) + " values, LabelNames " + std::to_string(name_values.size()));
      for (std::size_t i = 0; i < id_values.size(); ++i) soup.names[static_cast<int>(id_values[i])] = name_values[i];
    }
  }
  bool explicit_array_found = options.label_array.empty();
  for (const Xml_element* piece : vtk.pieces()) {
    const std::size_t np = vtk.count_attribute(*piece, "NumberOfPoints");
    const std::size_t nverts = vtk.count_attribute(*piece, "NumberOfVerts", false);
    const std::size_t nlines = vtk.count_attribute(*piece, "NumberOfLines", false);
    const std::size_t npolys = vtk.count_attribute(*piece, "NumberOfPolys", false);
    const std::size_t nstrips = vtk.count_attribute(*piece, "NumberOfStrips", false);
    const std::size_t ncells = nverts + nlines + npolys + nstrips;
    const std::uint32_t base = static_cast<std::uint32_t>(soup.points.size());
    if (soup.points.size() + np > 0xffffffffu) format_fail(file, "more than 2^32 points");
    // points
    const Xml_element* pts = piece->child("Points");
    if (np > 0) {
      if (!pts || !pts->child("DataArray")) format_fail(file, "<Piece> has " + std::to_string(np) + " points but no <Points> array");
      const auto xyz = vtk.read_doubles(*pts->child("DataArray"), np, 3);
      for (std::size_t i = 0; i < np; ++i) {
        const std::array<double, 3> p{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
          format_fail(file, "point " + std::to_string(base + i) + " has a NaN or infinite coordinate");
        soup.points.push_back(p);
      }
    }
    // point data: one-component arrays become point fields
    if (const auto* pd = piece->child("PointData")) {
      for (const auto& a : pd->children) {
        if (a.name != "DataArray" || !a.attribute("Name")) continue;
        const auto* type = a.attribute("type");
        if (!type || *type == "String" || components_of(a, file) != 1) continue;
        auto values = vtk.read_doubles(a, np, 1);
        auto& f = soup.point_fields[*a.attribute("Name")];
        f.resize(base, 0.0);
        f.insert(f.end(), values.begin(), values.end());
      }
    }
    for (auto& [name, f] : soup.point_fields) f.resize(soup.points.size(), 0.0);
    // labels
    std::vector<std::int64_t> cell_labels;
    if (const auto* cd = piece->child("CellData")) {
      const Xml_element* chosen = nullptr;
      const std::vector<std::string> wanted = options.label_array.empty() ? std::vector<std::string>{"CellEntityIds", "ModelFaceID"}
                                                                          : std::vector<std::string>{options.label_array};
      for (const auto& w : wanted) {
        for (const auto& a : cd->children)
          if (a.name == "DataArray" && a.attribute("Name") && *a.attribute("Name") == w) chosen = &a;
        if (chosen) break;
      }
      if (chosen) {
        cell_labels = vtk.read_ints(*chosen, ncells, 1);
        explicit_array_found = true;
      }
    }
    auto cells = [&](const char* section, std::size_t count, std::vector<std::int64_t>& conn, std::vector<std::int64_t>& offs) {
      conn.clear();
      offs.clear();
      if (count == 0) return;
      const Xml_element* s = piece->child(section);
      if (!s) format_fail(file, "<Piece> announces " + std::to_string(count) + " " + section + " but has no <" + section + ">");
      const Xml_element *c = nullptr, *o = nullptr;
      for (const auto& a : s->children) {
        const auto* n = a.attribute("Name");
        if (a.name == "DataArray" && n && *n == "connectivity") c = &a;
        if (a.name == "DataArray" && n && *n == "offsets") o = &a;
      }
      if (!c || !o) format_fail(file, "<" + std::string(section) + "> needs 'connectivity' and 'offsets' arrays");
      offs = vtk.read_ints(*o, count, 1);
      conn = vtk.read_ints(*c, std::size_t(-1), 1);
      std::int64_t prev = 0;
      for (std::size_t i = 0; i < count; ++i) {
        if (offs[i] < prev) format_fail(file, std::string(section) + " offsets decrease at cell " + std::to_string(i));
        prev = offs[i];
      }
      if (static_cast<std::size_t>(prev) != conn.size())
        format_fail(file, std::string(section) + ": the last offset is " + std::to_string(prev) + " but the connectivity has " +
                              std::to_string(conn.size()) + " entries");
      for (std::size_t i = 0; i < conn.size(); ++i)
        if (conn[i] < 0 || static_cast<std::size_t>(conn[i]) >= np)
          format_fail(file, std::string(section) + " use vertex " + std::to_string(conn[i]) + ", out of range (the piece has " +
                                std::to_string(np) + " points)");
    };
    std::vector<std::int64_t> conn, offs;
    std::vector<std::uint32_t> poly;
    cells("Polys", npolys, conn, offs);
    for (std::size_t i = 0; i < npolys; ++i) {
      const std::size_t b = i ? static_cast<std::size_t>(offs[i - 1]) : 0;
      const std::size_t e = static_cast<std::size_t>(offs[i]);
      if (e - b < 3) format_fail(file, "polygon " + std::to_string(i) + " has " + std::to_string(e - b) + " vertices (a face needs at least 3)");
      poly.clear();
      for (std::size_t k = b; k < e; ++k) poly.push_back(base + static_cast<std::uint32_t>(conn[k]));
      const int label = cell_labels.empty() ? wall_label : static_cast<int>(cell_labels[nverts + nlines + i]);
      add_polygon(soup, poly.data(), poly.size(), label);
    }
    cells("Strips", nstrips, conn, offs);
    for (std::size_t i = 0; i < nstrips; ++i) {
      const std::size_t b = i ? static_cast<std::size_t>(offs[i - 1]) : 0;
      const std::size_t e = static_cast<std::size_t>(offs[i]);
      if (e - b < 3) format_fail(file, "triangle strip " + std::to_string(i) + " has " + std::to_string(e - b) + " vertices (a strip needs at least 3)");
      const int label = cell_labels.empty() ? wall_label : static_cast<int>(cell_labels[nverts + nlines + npolys + i]);
      for (std::size_t k = b; k + 2 < e; ++k) {
        std::array<std::uint32_t, 3> t{base + std::uint32_t(conn[k]), base + std::uint32_t(conn[k + 1]), base + std::uint32_t(conn[k + 2])};
        if ((k - b) % 2 == 1) std::swap(t[0], t[1]);
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue; // degenerate strip joints
        soup.triangles.push_back(t);
        soup.labels.push_back(label);
      }
    }
  }
  if (!explicit_array_found) format_fail(file, "no cell data array named '" + options.label_array + "' (asked for as the label array)");
  check_soup(soup, file);
  return soup;
}

std::string write_vtp(const Triangle_soup& soup, const Surface_write_options& options,
                      const std::map<std::string, std::vector<std::int32_t>>& extra_point_data,
                      const std::map<std::string, std::vector<std::int32_t>>& extra_cell_data) {
  Vtk_xml_writer w(options.binary, options.vtk_encoding, options.compress, options.vtk_header_uint64, options.vtk_block_size);
  const std::size_t np = soup.points.size(), nt = soup.triangles.size();
  std::string x = "  <PolyData>\n";
  if (!soup.names.empty()) {
    x += "    <FieldData>\n";
    std::vector<std::int32_t> ids;
    std::vector<std::string> names;
    for (const auto& [id, name] : soup.names) {
      ids.push_back(id);
      names.push_back(name);
    }
    w.data_array(x, "      ", "Int32", "LabelIds", 1, ids.data(), ids.size(), 4, " NumberOfTuples=\"" + std::to_string(ids.size()) + "\"");
    w.string_array(x, "      ", "LabelNames", names);
    x += "    </FieldData>\n";
  }
  x += "    <Piece NumberOfPoints=\"" + std::to_string(np) + "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
       std::to_string(nt) + "\">\n";
  x += "      <PointData>\n";
  for (const auto& [name, values] : soup.point_fields) w.data_array(x, "        ", "Float64", name, 1, values.data(), values.size(), 8);
  for (const auto& [name, values] : extra_point_data) w.data_array(x, "        ", "Int32", name, 1, values.data(), values.size(), 4);
  x += "      </PointData>\n";
  const std::string label_array = options.label_array.empty() ? std::string("CellEntityIds") : options.label_array;
  x += "      <CellData Scalars=\"" + encode_entities(label_array) + "\">\n";
  std::vector<std::int32_t> labels(nt, wall_label);
  for (std::size_t f = 0; f < nt && !soup.labels.empty(); ++f) labels[f] = soup.labels[f];
  w.data_array(x, "        ", "Int32", label_array, 1, labels.data(), nt, 4);
  for (const auto& [name, values] : extra_cell_data) w.data_array(x, "        ", "Int32", name, 1, values.data(), values.size(), 4);
  x += "      </CellData>\n      <Points>\n";
  std::vector<double> xyz(3 * np);
  for (std::size_t i = 0; i < np; ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = soup.points[i][k];
  w.data_array(x, "        ", "Float64", "Points", 3, xyz.data(), xyz.size(), 8);
  x += "      </Points>\n      <Polys>\n";
  std::vector<std::int64_t> conn(3 * nt), offs(nt);
  for (std::size_t f = 0; f < nt; ++f) {
    for (int k = 0; k < 3; ++k) conn[3 * f + k] = soup.triangles[f][k];
    offs[f] = static_cast<std::int64_t>(3 * (f + 1));
  }
  w.data_array(x, "        ", "Int64", "connectivity", 1, conn.data(), conn.size(), 8);
  w.data_array(x, "        ", "Int64", "offsets", 1, offs.data(), offs.size(), 8);
  x += "      </Polys>\n    </Piece>\n  </PolyData>\n";
  return w.finish(x, "PolyData");
}

} // namespace cgal_vasc::io::internal
