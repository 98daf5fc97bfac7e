// STL, ASCII and binary. A soup format: corners are welded by exact coordinate equality.
//
// ASCII: one `solid NAME` per label (faces grouped by label, in increasing label order); NAME is
// the label name, `label_K` for an unnamed label K, and `NAME#K` when the reader's rule (ids 1, 2,
// ... in order of appearance) would not give K back. Binary: the label in the 16-bit attribute
// field; the 80-byte header starts with "cgal_vasc labels" and lists `id=name;` pairs that fit.
#include "surface_internal.h"

#include <algorithm>
#include <numeric>

namespace cgal_vasc::io::internal {

namespace {

constexpr const char* binary_marker = "cgal_vasc labels";

bool looks_like_reserved(const std::string& name) {
  if (name.rfind("label_", 0) == 0) return true;
  const auto hash = name.rfind('#');
  if (hash != std::string::npos && hash + 1 < name.size() &&
      std::all_of(name.begin() + static_cast<std::ptrdiff_t>(hash) + 1, name.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)) || c == '-'; }))
    return true;
  return false;
}

Triangle_soup read_binary_stl(const std::string& bytes, const std::string& file) {
  if (bytes.size() < 84) format_fail(file, "binary STL truncated: " + std::to_string(bytes.size()) + " bytes, less than the 84-byte header");
  const std::uint32_t n = read_le<std::uint32_t>(bytes, 80, file);
  const std::uint64_t expected = 84 + 50 * std::uint64_t(n);
  if (expected != bytes.size())
    format_fail(file, "binary STL with wrong size: the header announces " + std::to_string(n) + " triangles (84 + 50 x " +
                          std::to_string(n) + " = " + std::to_string(expected) + " bytes) but the file has " +
                          std::to_string(bytes.size()) + " bytes" + (expected > bytes.size() ? " (truncated)" : ""));
  const std::string header(bytes.data(), 80);
  const bool ours = header.rfind(binary_marker, 0) == 0;
  Triangle_soup soup;
  if (ours) {
    // "cgal_vasc labels 1=wall;2=inlet;"
    std::string_view rest = std::string_view(header).substr(std::strlen(binary_marker));
    const auto nul = rest.find('\0');
    if (nul != std::string_view::npos) rest = rest.substr(0, nul);
    while (!rest.empty()) {
      const auto semi = rest.find(';');
      if (semi == std::string_view::npos) break;
      std::string_view item = rest.substr(0, semi);
      rest.remove_prefix(semi + 1);
      while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
      const auto eq = item.find('=');
      int id;
      if (eq == std::string_view::npos) continue;
      const auto r = std::from_chars(item.data(), item.data() + eq, id);
      if (r.ec == std::errc() && r.ptr == item.data() + eq) soup.names[id] = std::string(item.substr(eq + 1));
    }
  }
  std::vector<std::array<float, 3>> corners(3 * std::size_t(n));
  std::vector<std::uint16_t> attributes(n);
  const char* p = bytes.data() + 84;
  bool any_nonzero = false, any_colour = false;
  for (std::uint32_t t = 0; t < n; ++t, p += 50) {
    float v[9];
    std::memcpy(v, p + 12, 36);
    if (native_endian != Endian::little) byte_swap_in_place(v, 9, 4);
    for (int k = 0; k < 9; ++k)
      if (!std::isfinite(v[k]))
        format_fail(file, "triangle " + std::to_string(t) + " has a NaN or infinite coordinate");
    corners[3 * std::size_t(t)] = {v[0], v[1], v[2]};
    corners[3 * std::size_t(t) + 1] = {v[3], v[4], v[5]};
    corners[3 * std::size_t(t) + 2] = {v[6], v[7], v[8]};
    std::uint16_t a;
    std::memcpy(&a, p + 48, 2);
    if (native_endian != Endian::little) a = byte_swap(a);
    attributes[t] = a;
    any_nonzero |= a != 0;
    any_colour |= (a & 0x8000u) != 0;
  }
  weld_corners(corners, soup);
  soup.labels.resize(n);
  // Labels: ours always; a foreign file's attributes only if they are small integers (not the
  // colour words of VisCAM/SolidView, which set bit 15) and not all zero.
  const bool use = ours || (any_nonzero && !any_colour);
  for (std::uint32_t t = 0; t < n; ++t) soup.labels[t] = use ? int(attributes[t]) : wall_label;
  check_soup(soup, file);
  return soup;
}

Triangle_soup read_ascii_stl(const std::string& bytes, const std::string& file) {
  Text_cursor in(bytes, file);
  Group_label_resolver resolver;
  std::vector<std::array<double, 3>> corners;
  std::vector<int> labels;
  std::vector<std::array<double, 3>> loop;
  int label = wall_label;
  bool in_solid = false;
  std::size_t facets = 0;
  for (;;) {
    const std::string_view t = in.token();
    if (t.empty()) break;
    if (t == "solid") {
      if (in_solid) in.fail("'solid' inside another solid (missing 'endsolid')");
      const std::string name(in.rest_of_line());
      label = name.empty() ? wall_label : resolver.resolve(name);
      in_solid = true;
    } else if (t == "endsolid") {
      if (!in_solid) in.fail("'endsolid' without 'solid'");
      in.rest_of_line();
      in_solid = false;
    } else if (t == "facet") {
      if (!in_solid) in.fail("'facet' outside a solid");
      in.expect("normal");
      for (int k = 0; k < 3; ++k) in.read_double("a normal component");
      in.expect("outer");
      in.expect("loop");
      loop.clear();
      for (;;) {
        const std::string_view w = in.token();
        if (w == "endloop") break;
        if (w != "vertex") {
          if (w.empty()) in.fail("truncated inside facet " + std::to_string(facets));
          in.fail("facet " + std::to_string(facets) + ": expected 'vertex' or 'endloop', found '" + std::string(w.substr(0, 40)) + "'");
        }
        std::array<double, 3> p{};
        for (int k = 0; k < 3; ++k) p[k] = in.read_double("a coordinate");
        loop.push_back(p);
      }
      if (loop.size() < 3) in.fail("facet " + std::to_string(facets) + " has " + std::to_string(loop.size()) + " vertices (a facet needs at least 3)");
      in.expect("endfacet");
      for (std::size_t i = 1; i + 1 < loop.size(); ++i) {
        corners.push_back(loop[0]);
        corners.push_back(loop[i]);
        corners.push_back(loop[i + 1]);
        labels.push_back(label);
      }
      ++facets;
    } else {
      in.fail("expected 'solid', 'facet' or 'endsolid', found '" + std::string(t.substr(0, 40)) + "'");
    }
  }
  if (in_solid) format_fail(file, "truncated: the last solid has no 'endsolid'");
  Triangle_soup soup;
  weld_corners(corners, soup);
  soup.labels = std::move(labels);
  soup.names = resolver.names();
  check_soup(soup, file);
  return soup;
}

void append_normal(std::string& out, const Triangle_soup& soup, const std::array<std::uint32_t, 3>& t, bool binary) {
  const auto& a = soup.points[t[0]];
  const auto& b = soup.points[t[1]];
  const auto& c = soup.points[t[2]];
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& x : n) x = l > 0 ? x / l : 0.0;
  if (binary) {
    for (double x : n) append_binary<float>(out, static_cast<float>(x));
  } else {
    for (double x : n) {
      out += ' ';
      append_float(out, static_cast<float>(x));
    }
  }
}

} // namespace

Triangle_soup read_stl(const std::string& bytes, const std::string& file) {
  if (bytes.size() >= 84) {
    const std::uint32_t n = read_le<std::uint32_t>(bytes, 80, file);
    if (84 + 50 * std::uint64_t(n) == bytes.size()) return read_binary_stl(bytes, file);
  }
  std::size_t i = 0;
  while (i < bytes.size() && Text_cursor::is_space(bytes[i])) ++i;
  if (bytes.compare(i, 5, "solid") == 0 && (i + 5 == bytes.size() || Text_cursor::is_space(bytes[i + 5])))
    return read_ascii_stl(bytes, file);
  return read_binary_stl(bytes, file);
}

std::string write_stl(const Triangle_soup& soup, const Surface_write_options& options, const std::string& file) {
  const std::size_t nt = soup.triangles.size();
  auto label_of = [&](std::size_t f) { return soup.labels.empty() ? wall_label : soup.labels[f]; };
  std::string out;
  if (options.binary) {
    if (nt > 0xffffffffu) invalid(file, "binary STL holds at most 2^32-1 triangles");
    for (std::size_t f = 0; f < nt; ++f)
      if (label_of(f) < 0 || label_of(f) > 0xffff)
        invalid(file, "label " + std::to_string(label_of(f)) + " of triangle " + std::to_string(f) +
                          " does not fit the 16-bit attribute of binary STL (0..65535)");
    std::string header = binary_marker;
    bool first = true;
    for (const auto& [id, name] : soup.names) {
      if (name.find_first_of(";=") != std::string::npos) continue;
      std::string item = (first ? " " : "") + std::to_string(id) + "=" + name + ";";
      if (header.size() + item.size() > 80) break;
      header += item;
      first = false;
    }
    header.resize(80, ' ');
    out.reserve(84 + 50 * nt);
    out += header;
    append_binary<std::uint32_t>(out, static_cast<std::uint32_t>(nt));
    for (std::size_t f = 0; f < nt; ++f) {
      const auto& t = soup.triangles[f];
      append_normal(out, soup, t, true);
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) append_binary<float>(out, static_cast<float>(soup.points[t[k]][c]));
      append_binary<std::uint16_t>(out, static_cast<std::uint16_t>(label_of(f)));
    }
    return out;
  }
  // ASCII: faces grouped by label, labels in increasing order.
  std::vector<std::size_t> order(nt);
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return label_of(a) < label_of(b); });
  std::map<std::string, int> name_count;
  for (const auto& [id, name] : soup.names) ++name_count[name];
  out.reserve(nt * 250 + 256);
  int previous = 0;
  std::size_t i = 0;
  while (i < nt) {
    const int label = label_of(order[i]);
    const auto it = soup.names.find(label);
    const bool named = it != soup.names.end() && !it->second.empty();
    const bool needs_suffix = named && (label != previous + 1 || looks_like_reserved(it->second) || name_count[it->second] > 1);
    const std::string name = group_name(label, soup.names, needs_suffix);
    out += "solid " + name + "\n";
    for (; i < nt && label_of(order[i]) == label; ++i) {
      const auto& t = soup.triangles[order[i]];
      out += "  facet normal";
      append_normal(out, soup, t, false);
      out += "\n    outer loop\n";
      for (int k = 0; k < 3; ++k) {
        out += "      vertex ";
        append_double(out, soup.points[t[k]][0]);
        out += ' ';
        append_double(out, soup.points[t[k]][1]);
        out += ' ';
        append_double(out, soup.points[t[k]][2]);
        out += '\n';
      }
      out += "    endloop\n  endfacet\n";
    }
    out += "endsolid " + name + "\n";
    previous = label;
  }
  if (nt == 0) out += "solid\nendsolid\n";
  return out;
}

} // namespace cgal_vasc::io::internal
