// Shared helpers of the mesh readers and writers (see surface_internal.h).
#include "surface_internal.h"

#include <cgal_vasc/core/atomic_file.h>

#include <algorithm>
#include <limits>

namespace cgal_vasc::io::internal {

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  Atomic_output_file out(path);
  out.stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.commit();
}

bool parse_label_comment(std::string_view text, int& id, std::string& name) {
  const std::string_view key = label_comment_key;
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t' || text.front() == '#')) text.remove_prefix(1);
  if (text.substr(0, key.size()) != key) return false;
  text.remove_prefix(key.size());
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  const char* b = text.data();
  const char* e = text.data() + text.size();
  const auto r = std::from_chars(b, e, id);
  if (r.ec != std::errc()) return false;
  text.remove_prefix(static_cast<std::size_t>(r.ptr - b));
  if (!text.empty() && text.front() != ' ' && text.front() != '\t') return false;
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) text.remove_suffix(1);
  name = std::string(text);
  return true;
}

void check_label_name(const std::string& file, const std::string& name) {
  if (name.find_first_of("\n\r") != std::string::npos)
    invalid(file, "label name '" + name + "' contains a line break");
}

static bool parse_int_exact(std::string_view s, int& v) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

Group_label_resolver::Group_label_resolver(const Label_table& explicit_ids) {
  for (const auto& [id, name] : explicit_ids) {
    m_explicit[name] = id;
    int k;
    if (!(name.rfind("label_", 0) == 0 && parse_int_exact(std::string_view(name).substr(6), k))) m_names[id] = name;
  }
}


int Group_label_resolver::resolve(const std::string& group_name) {
  if (const auto it = m_seen.find(group_name); it != m_seen.end()) return it->second;
  int id = 0;
  std::string name = group_name;
  int k0;
  if (const auto it = m_explicit.find(group_name); it != m_explicit.end()) {
    id = it->second;
    if (group_name.rfind("label_", 0) == 0 && parse_int_exact(std::string_view(group_name).substr(6), k0)) name.clear();
  } else if (int k; group_name.rfind("label_", 0) == 0 && parse_int_exact(std::string_view(group_name).substr(6), k)) {
    id = k;
    name.clear();
  } else if (const auto hash = group_name.rfind('#');
             hash != std::string::npos && hash > 0 && parse_int_exact(std::string_view(group_name).substr(hash + 1), k)) {
    id = k;
    name = group_name.substr(0, hash);
  } else {
    id = m_last + 1;
    while (m_used.count(id)) ++id;
  }
  if (!name.empty()) m_names[id] = name;
  m_used[id] = true;
  m_last = id;
  m_seen[group_name] = id;
  return id;
}

std::string group_name(int id, const Label_table& names, bool needs_suffix) {
  const auto it = names.find(id);
  if (it == names.end() || it->second.empty()) return "label_" + std::to_string(id);
  return needs_suffix ? it->second + "#" + std::to_string(id) : it->second;
}

void add_polygon(Triangle_soup& soup, const std::uint32_t* v, std::size_t n, int label) {
  for (std::size_t i = 1; i + 1 < n; ++i) {
    soup.triangles.push_back({v[0], v[i], v[i + 1]});
    soup.labels.push_back(label);
  }
}

void check_soup(Triangle_soup& soup, const std::string& file) {
  if (soup.labels.empty()) soup.labels.assign(soup.triangles.size(), wall_label);
  if (soup.labels.size() != soup.triangles.size())
    format_fail(file, std::to_string(soup.labels.size()) + " labels for " + std::to_string(soup.triangles.size()) + " triangles");
  for (std::size_t i = 0; i < soup.points.size(); ++i) {
    const auto& p = soup.points[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      format_fail(file, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
  }
  const std::size_t n = soup.points.size();
  for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
    const auto& t = soup.triangles[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] >= n)
        format_fail(file, "triangle " + std::to_string(f) + " uses vertex " + std::to_string(t[k]) +
                              ", out of range (the file has " + std::to_string(n) + " vertices)");
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      format_fail(file, "triangle " + std::to_string(f) + " repeats a vertex (" + std::to_string(t[0]) + " " +
                            std::to_string(t[1]) + " " + std::to_string(t[2]) + ")");
  }
  for (const auto& [name, values] : soup.point_fields)
    if (values.size() != n)
      format_fail(file, "point field '" + name + "' has " + std::to_string(values.size()) + " values for " + std::to_string(n) + " points");
}

void check_soup_for_writing(const Triangle_soup& soup, const std::string& file) {
  if (!soup.labels.empty() && soup.labels.size() != soup.triangles.size())
    invalid(file, std::to_string(soup.labels.size()) + " labels for " + std::to_string(soup.triangles.size()) + " triangles");
  const std::size_t n = soup.points.size();
  for (std::size_t f = 0; f < soup.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (soup.triangles[f][k] >= n)
        invalid(file, "triangle " + std::to_string(f) + " uses vertex " + std::to_string(soup.triangles[f][k]) +
                          ", out of range (" + std::to_string(n) + " points)");
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(soup.points[i][k]))
        invalid(file, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
  for (const auto& [name, values] : soup.point_fields) {
    if (values.size() != n)
      invalid(file, "point field '" + name + "' has " + std::to_string(values.size()) + " values for " + std::to_string(n) + " points");
    if (name.empty() || name.find_first_of(" \t\n\r\"<>&") != std::string::npos)
      invalid(file, "point field name '" + name + "' is empty or has blanks or XML special characters");
  }
  for (const auto& [id, name] : soup.names) check_label_name(file, name);
}

namespace {
inline std::uint64_t bits(double x) {
  if (x == 0) x = 0; // -0 -> +0
  std::uint64_t u;
  std::memcpy(&u, &x, 8);
  return u;
}
inline std::uint64_t mix(std::uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}
template <class C>
void weld_impl(const std::vector<std::array<C, 3>>& corners, Triangle_soup& soup) {
  const std::size_t n = corners.size();
  std::size_t size = 16;
  while (size < 2 * n) size <<= 1;
  const std::uint32_t empty = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> table(size, empty);
  soup.points.clear();
  soup.points.reserve(n / 5 + 16);
  soup.triangles.resize(n / 3);
  const std::size_t mask = size - 1;
  for (std::size_t c = 0; c < n; ++c) {
    const std::array<double, 3> p{double(corners[c][0]), double(corners[c][1]), double(corners[c][2])};
    const std::uint64_t bx = bits(p[0]), by = bits(p[1]), bz = bits(p[2]);
    std::size_t h = mix(bx ^ mix(by ^ mix(bz))) & mask;
    std::uint32_t index;
    for (;;) {
      const std::uint32_t e = table[h];
      if (e == empty) {
        index = static_cast<std::uint32_t>(soup.points.size());
        table[h] = index;
        soup.points.push_back(p);
        break;
      }
      const auto& q = soup.points[e];
      if (bits(q[0]) == bx && bits(q[1]) == by && bits(q[2]) == bz) {
        index = e;
        break;
      }
      h = (h + 1) & mask;
    }
    soup.triangles[c / 3][c % 3] = index;
  }
}
} // namespace

void weld_corners(const std::vector<std::array<float, 3>>& corners, Triangle_soup& soup) { weld_impl(corners, soup); }
void weld_corners(const std::vector<std::array<double, 3>>& corners, Triangle_soup& soup) { weld_impl(corners, soup); }

} // namespace cgal_vasc::io::internal
