// Gmsh MSH: 4.1 (ASCII and binary) and 2.2 (ASCII), reader and writer.
//
// Writer: one surface entity per boundary label (physical tag = label, named after it), one volume
// entity per region (physical tag = region, named region_R; region 0 gets a free tag). Nodes are
// one block on volume entity 1. Element tags are the original order: faces 1..F, tetrahedra F+1..,
// so that a reader sorting by tag gets the same order back.
#include "volume_internal.h"

#include <algorithm>
#include <limits>
#include <set>
#include <unordered_map>

namespace cgal_vasc::io::internal {

using volume::Volume_mesh;

namespace {

int nodes_of_type(std::int64_t type) {
  switch (type) {
  case 1: return 2;   // line
  case 2: return 3;   // triangle
  case 3: return 4;   // quadrangle
  case 4: return 4;   // tetrahedron
  case 5: return 8;   // hexahedron
  case 6: return 6;   // prism
  case 7: return 5;   // pyramid
  case 8: return 3;   // line3
  case 9: return 6;   // triangle6
  case 10: return 9;  // quadrangle9
  case 11: return 10; // tetrahedron10
  case 15: return 1;  // point
  default: return -1;
  }
}

bool region_from_name(const std::string& name, int& r) {
  if (name.rfind("region_", 0) != 0) return false;
  const auto s = std::string_view(name).substr(7);
  const auto res = std::from_chars(s.data(), s.data() + s.size(), r);
  return res.ec == std::errc() && res.ptr == s.data() + s.size();
}

class Msh_in {
public:
  Msh_in(const std::string& bytes, const std::string& file) : m_bytes(bytes), in(bytes, file) {}
  bool binary = false;
  Endian order = native_endian;

  template <class T>
  T bin() {
    const std::size_t pos = static_cast<std::size_t>(in.position() - m_bytes.data());
    const T v = read_value<T>(m_bytes, pos, order, "'" + in.file() + "': binary MSH data");
    in.set_position(in.position() + sizeof(T));
    return v;
  }
  std::int64_t integer(const char* what) { return binary ? bin<std::int32_t>() : in.read_int(what); }
  std::uint64_t size(const char* what) {
    if (binary) return bin<std::uint64_t>();
    const auto v = in.read_int(what);
    if (v < 0) in.fail(std::string(what) + " is negative");
    return static_cast<std::uint64_t>(v);
  }
  double real(const char* what) {
    if (!binary) return in.read_double(what);
    const double v = bin<double>();
    if (!std::isfinite(v)) in.fail(std::string(what) + " is NaN or infinite");
    return v;
  }
  /// A count that must fit in what remains of the file (`min_bytes` per item at least).
  std::size_t count(const char* what, std::size_t min_bytes = 1) {
    const std::uint64_t v = size(what);
    const std::size_t left = static_cast<std::size_t>(in.end() - in.position());
    const std::size_t per = binary ? std::max<std::size_t>(min_bytes, 1) : std::max<std::size_t>(min_bytes / 4, 1); // ASCII: "1 " per number
    if (v > left / per) in.fail(std::string(what) + " " + std::to_string(v) + " is more than the rest of the file can hold (truncated?)");
    return static_cast<std::size_t>(v);
  }
  /// After a section keyword: the rest of its line (binary data starts right after it).
  void end_of_header_line() { in.rest_of_line(); }
  void expect_end(const std::string& section) {
    const std::string_view t = in.token();
    if (t != "$End" + section) {
      if (t.empty()) in.fail("truncated: no $End" + section);
      in.fail("expected $End" + section + ", found '" + std::string(t.substr(0, 40)) + "' (counts that disagree with the data?)");
    }
  }
  std::string quoted() {
    in.skip_blanks();
    const char* p = in.position();
    if (p >= in.end() || *p != '"') in.fail("expected a quoted physical name");
    const char* q = static_cast<const char*>(std::memchr(p + 1, '"', static_cast<std::size_t>(in.end() - p - 1)));
    if (!q) in.fail("unterminated physical name");
    in.set_position(q + 1);
    return std::string(p + 1, q);
  }
  const std::string& m_bytes;
  Text_cursor in;
};

struct Element {
  std::uint64_t tag;
  std::array<std::uint32_t, 4> v;
  int mark;
};

} // namespace

Volume_mesh read_msh(const std::string& bytes, const std::string& file) {
  Msh_in r(bytes, file);
  Text_cursor& in = r.in;
  if (in.token() != "$MeshFormat") format_fail(file, "not a Gmsh file: it does not start with $MeshFormat");
  const std::string_view version = in.token();
  const auto file_type = in.read_int("the file type");
  const auto data_size = in.read_int("the data size");
  const bool v41 = version == "4.1";
  const bool v22 = version == "2.2" || version == "2.1" || version == "2";
  if (!v41 && !v22) in.fail("MSH version " + std::string(version) + " is not supported (4.1 and 2.2 are)");
  if (data_size != 8) in.fail("data size " + std::to_string(data_size) + " is not supported (8)");
  r.binary = file_type == 1;
  if (r.binary && !v41) in.fail("binary MSH 2.2 is not supported (ASCII 2.2 and binary 4.1 are)");
  if (r.binary) {
    in.rest_of_line();
    const std::int32_t one = r.bin<std::int32_t>();
    if (one != 1) {
      r.order = native_endian == Endian::little ? Endian::big : Endian::little;
      if (byte_swapped(one) != 1) in.fail("bad endianness marker in $MeshFormat");
    }
  }
  r.expect_end("MeshFormat");

  std::map<std::pair<int, int>, std::string> physical_names;
  std::map<std::pair<int, int>, int> entity_physical; // (dim, entity) -> first physical tag
  std::vector<std::array<double, 3>> points;
  std::unordered_map<std::uint64_t, std::uint32_t> node_index;
  std::vector<std::uint32_t> node_index_dense;
  bool dense = false;
  std::vector<Element> triangles, tetrahedra;
  bool have_nodes = false;
  auto node = [&](std::uint64_t tag, std::size_t element) -> std::uint32_t {
    if (dense) {
      if (tag < node_index_dense.size() && node_index_dense[tag] != std::numeric_limits<std::uint32_t>::max()) return node_index_dense[tag];
    } else if (const auto it = node_index.find(tag); it != node_index.end()) {
      return it->second;
    }
    in.fail("element " + std::to_string(element) + " uses node " + std::to_string(tag) + ", which is not defined (out of range)");
  };
  for (;;) {
    const std::string_view section = in.token();
    if (section.empty()) break;
    if (section.size() < 2 || section[0] != '$') in.fail("expected a $Section, found '" + std::string(section.substr(0, 40)) + "'");
    const std::string name(section.substr(1));
    if (name == "PhysicalNames") {
      const std::size_t n = static_cast<std::size_t>(in.read_count("the number of physical names", bytes.size()));
      for (std::size_t i = 0; i < n; ++i) {
        const int dim = static_cast<int>(in.read_int("a physical dimension"));
        const int tag = static_cast<int>(in.read_int("a physical tag"));
        physical_names[{dim, tag}] = r.quoted();
      }
      r.expect_end(name);
    } else if (name == "Entities" && v41) {
      r.end_of_header_line();
      std::size_t counts[4];
      for (auto& c : counts) c = r.count("an entity count", 4);
      for (int dim = 0; dim < 4; ++dim)
        for (std::size_t e = 0; e < counts[dim]; ++e) {
          const int tag = static_cast<int>(r.integer("an entity tag"));
          for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) r.real("an entity coordinate");
          const std::size_t np = r.count("the number of physical tags", 4);
          for (std::size_t p = 0; p < np; ++p) {
            const int ptag = static_cast<int>(r.integer("a physical tag"));
            if (p == 0) entity_physical[{dim, tag}] = ptag;
          }
          if (dim > 0) {
            const std::size_t nb = r.count("the number of bounding entities", 4);
            for (std::size_t b = 0; b < nb; ++b) r.integer("a bounding entity tag");
          }
        }
      r.expect_end(name);
    } else if (name == "Nodes") {
      r.end_of_header_line();
      if (v41) {
        const std::size_t blocks = r.count("the number of node blocks", 4);
        const std::size_t total = r.count("the number of nodes", 4);
        const std::uint64_t min_tag = r.size("the minimum node tag");
        const std::uint64_t max_tag = r.size("the maximum node tag");
        (void)min_tag;
        dense = max_tag <= 4 * std::uint64_t(total) + 1000000;
        if (dense) node_index_dense.assign(static_cast<std::size_t>(max_tag) + 1, std::numeric_limits<std::uint32_t>::max());
        points.reserve(total);
        for (std::size_t b = 0; b < blocks; ++b) {
          const auto dim = r.integer("an entity dimension");
          r.integer("an entity tag");
          const auto parametric = r.integer("the parametric flag");
          const std::size_t n = r.count("the number of nodes in a block", 8);
          std::vector<std::uint64_t> tags(n);
          for (auto& t : tags) t = r.size("a node tag");
          for (std::size_t i = 0; i < n; ++i) {
            std::array<double, 3> p{};
            for (int k = 0; k < 3; ++k) p[k] = r.real("a coordinate");
            for (std::int64_t k = 0; parametric && k < dim; ++k) r.real("a parametric coordinate");
            const auto index = static_cast<std::uint32_t>(points.size());
            if (dense) {
              if (tags[i] > max_tag) in.fail("node tag " + std::to_string(tags[i]) + " is above the maximum tag " + std::to_string(max_tag));
              node_index_dense[static_cast<std::size_t>(tags[i])] = index;
            } else {
              node_index[tags[i]] = index;
            }
            points.push_back(p);
          }
        }
        if (points.size() != total) in.fail("$Nodes announces " + std::to_string(total) + " nodes, the blocks hold " + std::to_string(points.size()));
      } else {
        const std::size_t n = static_cast<std::size_t>(in.read_count("the number of nodes", bytes.size()));
        points.reserve(n);
        for (std::size_t i = 0; i < n; ++i) {
          const auto tag = in.read_int("a node tag");
          if (tag < 0) in.fail("negative node tag");
          node_index[static_cast<std::uint64_t>(tag)] = static_cast<std::uint32_t>(points.size());
          std::array<double, 3> p{};
          for (int k = 0; k < 3; ++k) p[k] = in.read_double("a coordinate");
          points.push_back(p);
        }
      }
      have_nodes = true;
      r.expect_end(name);
    } else if (name == "Elements") {
      if (!have_nodes) in.fail("$Elements before $Nodes");
      r.end_of_header_line();
      auto add = [&](std::int64_t type, std::uint64_t tag, const std::uint64_t* nodes, int mark, std::size_t e) {
        Element el{tag, {0, 0, 0, 0}, mark};
        const int nn = type == 2 ? 3 : 4;
        for (int k = 0; k < nn; ++k) el.v[k] = node(nodes[k], e);
        (type == 2 ? triangles : tetrahedra).push_back(el);
      };
      if (v41) {
        const std::size_t blocks = r.count("the number of element blocks", 4);
        r.count("the number of elements", 4);
        r.size("the minimum element tag");
        r.size("the maximum element tag");
        std::size_t e = 0;
        for (std::size_t b = 0; b < blocks; ++b) {
          const int dim = static_cast<int>(r.integer("an entity dimension"));
          const int tag = static_cast<int>(r.integer("an entity tag"));
          const auto type = r.integer("an element type");
          const int nn = nodes_of_type(type);
          if (nn < 0) in.fail("unknown element type " + std::to_string(type));
          const std::size_t n = r.count("the number of elements in a block", 8 * std::size_t(nn + 1));
          if (type != 2 && type != 4 && type != 15 && type != 1)
            in.fail("element type " + std::to_string(type) + " is not supported (a Volume_mesh holds 4-node tetrahedra and 3-node triangles)");
          const auto it = entity_physical.find({dim, tag});
          int mark = 0;
          if (it != entity_physical.end() && it->second != 0) {
            mark = it->second;
            int region;
            if (type == 4 && physical_names.count({3, mark}) && region_from_name(physical_names[{3, mark}], region)) mark = region;
          } else {
            mark = type == 2 ? tag : 0; // no physical group: the surface entity is the label
          }
          std::uint64_t nodes[10];
          for (std::size_t i = 0; i < n; ++i, ++e) {
            const std::uint64_t etag = r.size("an element tag");
            for (int k = 0; k < nn; ++k) nodes[k] = r.size("a node tag");
            if (type == 2 || type == 4) add(type, etag, nodes, mark, e);
          }
        }
      } else {
        const std::size_t n = static_cast<std::size_t>(in.read_count("the number of elements", bytes.size()));
        std::uint64_t nodes[10];
        for (std::size_t e = 0; e < n; ++e) {
          const auto etag = in.read_int("an element tag");
          const auto type = in.read_int("an element type");
          const int nn = nodes_of_type(type);
          if (nn < 0) in.fail("unknown element type " + std::to_string(type));
          if (type != 2 && type != 4 && type != 15 && type != 1)
            in.fail("element type " + std::to_string(type) + " is not supported (a Volume_mesh holds 4-node tetrahedra and 3-node triangles)");
          const auto ntags = in.read_count("the number of element tags", 100);
          std::int64_t physical = 0, elementary = 0;
          for (std::size_t k = 0; k < ntags; ++k) {
            const auto t = in.read_int("an element tag value");
            if (k == 0) physical = t;
            if (k == 1) elementary = t;
          }
          for (int k = 0; k < nn; ++k) {
            const auto v = in.read_int("a node tag");
            if (v < 0) in.fail("negative node tag");
            nodes[k] = static_cast<std::uint64_t>(v);
          }
          int mark = static_cast<int>(physical);
          if (type == 2 && mark == 0) mark = static_cast<int>(elementary);
          int region;
          if (type == 4 && physical_names.count({3, mark}) && region_from_name(physical_names[{3, mark}], region)) mark = region;
          if (type == 2 || type == 4) add(type, static_cast<std::uint64_t>(etag), nodes, mark, e);
        }
      }
      r.expect_end(name);
    } else {
      // a section Volume_mesh has no use for ($NodeData, $Periodic, ...): skip to its end
      const std::string end = "$End" + name;
      const char* p = in.position();
      const std::string_view rest(p, static_cast<std::size_t>(in.end() - p));
      const auto at = rest.find(end);
      if (at == std::string_view::npos) in.fail("truncated: section $" + name + " has no " + end);
      in.set_position(p + at + end.size());
    }
  }
  if (!have_nodes) format_fail(file, "no $Nodes section");
  auto by_tag = [](const Element& a, const Element& b) { return a.tag < b.tag; };
  std::stable_sort(triangles.begin(), triangles.end(), by_tag);
  std::stable_sort(tetrahedra.begin(), tetrahedra.end(), by_tag);
  Volume_mesh m;
  m.points = std::move(points);
  for (const auto& t : triangles) {
    m.boundary_faces.push_back({t.v[0], t.v[1], t.v[2]});
    m.boundary_labels.push_back(t.mark);
  }
  for (const auto& t : tetrahedra) {
    m.tetrahedra.push_back(t.v);
    m.regions.push_back(t.mark);
  }
  for (const auto& [key, n] : physical_names) {
    if (key.first != 2) continue;
    int k;
    if (n.rfind("label_", 0) == 0 && std::from_chars(n.data() + 6, n.data() + n.size(), k).ptr == n.data() + n.size()) continue;
    m.label_names[key.second] = n;
  }
  return m;
}

// ------------------------------------------------------------------------------------------------

namespace {

struct Box {
  std::array<double, 6> b{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                          -std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()};
  void add(const std::array<double, 3>& p) {
    for (int k = 0; k < 3; ++k) {
      b[k] = std::min(b[k], p[k]);
      b[3 + k] = std::max(b[3 + k], p[k]);
    }
  }
  bool empty() const { return b[0] > b[3]; }
};

class Msh_out {
public:
  Msh_out(bool binary) : m_binary(binary) {}
  void i32(std::int64_t v) {
    if (m_binary) append_binary<std::int32_t>(out, static_cast<std::int32_t>(v), native_endian);
    else sep(), append_int(out, v);
  }
  void size(std::uint64_t v) {
    if (m_binary) append_binary<std::uint64_t>(out, v, native_endian);
    else sep(), append_int(out, v);
  }
  void real(double v) {
    if (m_binary) append_binary<double>(out, v, native_endian);
    else sep(), append_double(out, v);
  }
  void line() {
    if (!m_binary) out += '\n';
    m_first = true;
  }
  void text(const std::string& s) {
    out += s;
    m_first = true;
  }
  std::string out;

private:
  void sep() {
    if (!m_first) out += ' ';
    m_first = false;
  }
  bool m_binary;
  bool m_first = true;
};

} // namespace

std::string write_msh(const Volume_mesh& m, const Volume_write_options& options, const std::string& file) {
  if (options.msh_version != 41 && options.msh_version != 22)
    invalid(file, "MSH version " + std::to_string(options.msh_version) + " is not supported (41 or 22)");
  const bool v41 = options.msh_version == 41;
  const bool binary = v41 && options.binary;
  for (std::size_t f = 0; f < m.boundary_labels.size(); ++f)
    if (m.boundary_labels[f] <= 0)
      invalid(file, "boundary triangle " + std::to_string(f) + " has label " + std::to_string(m.boundary_labels[f]) +
                        ": Gmsh physical tags must be positive");
  for (std::size_t t = 0; t < m.regions.size(); ++t)
    if (m.regions[t] < 0) invalid(file, "tetrahedron " + std::to_string(t) + " has negative region " + std::to_string(m.regions[t]));
  for (const auto& [id, name] : m.label_names)
    if (name.find('"') != std::string::npos) invalid(file, "label name '" + name + "' contains a double quote");
  const std::size_t nf = m.boundary_faces.size(), nt = m.tetrahedra.size(), np = m.points.size();
  auto region_of = [&](std::size_t t) { return m.regions.empty() ? 0 : m.regions[t]; };
  std::set<int> labels(m.boundary_labels.begin(), m.boundary_labels.end());
  std::set<int> regions;
  for (std::size_t t = 0; t < nt; ++t) regions.insert(region_of(t));
  if (regions.empty()) regions.insert(0);
  const int max_region = *regions.rbegin();
  auto region_tag = [&](int r) { return r > 0 ? r : max_region + 1; };
  std::map<int, int> surface_entity, volume_entity;
  for (int l : labels) surface_entity[l] = static_cast<int>(surface_entity.size()) + 1;
  for (int r : regions) volume_entity[r] = static_cast<int>(volume_entity.size()) + 1;
  auto label_name = [&](int l) {
    const auto it = m.label_names.find(l);
    return it != m.label_names.end() && !it->second.empty() ? it->second : "label_" + std::to_string(l);
  };

  Msh_out o(binary);
  o.text(std::string("$MeshFormat\n") + (v41 ? "4.1" : "2.2") + (binary ? " 1 8\n" : " 0 8\n"));
  if (binary) {
    o.i32(1);
    o.text("\n");
  }
  o.text("$EndMeshFormat\n$PhysicalNames\n" + std::to_string(labels.size() + regions.size()) + "\n");
  for (int l : labels) o.text("2 " + std::to_string(l) + " \"" + label_name(l) + "\"\n");
  for (int r : regions) o.text("3 " + std::to_string(region_tag(r)) + " \"region_" + std::to_string(r) + "\"\n");
  o.text("$EndPhysicalNames\n");
  if (v41) {
    Box all;
    for (const auto& p : m.points) all.add(p);
    std::map<int, Box> sbox, vbox;
    for (std::size_t f = 0; f < nf; ++f)
      for (auto v : m.boundary_faces[f]) sbox[m.boundary_labels[f]].add(m.points[v]);
    for (std::size_t t = 0; t < nt; ++t)
      for (auto v : m.tetrahedra[t]) vbox[region_of(t)].add(m.points[v]);
    auto box = [&](const Box& b) {
      const Box& use = b.empty() ? all : b;
      for (int k = 0; k < 6; ++k) o.real(use.empty() ? 0.0 : use.b[k]);
    };
    o.text("$Entities\n");
    o.size(0), o.size(0), o.size(labels.size()), o.size(regions.size()), o.line();
    for (int l : labels) {
      o.i32(surface_entity[l]);
      box(sbox[l]);
      o.size(1), o.i32(l), o.size(0), o.line();
    }
    for (int r : regions) {
      o.i32(volume_entity[r]);
      box(vbox[r]);
      o.size(1), o.i32(region_tag(r)), o.size(0), o.line();
    }
    o.text(binary ? "\n$EndEntities\n$Nodes\n" : "$EndEntities\n$Nodes\n");
    o.size(np ? 1 : 0), o.size(np), o.size(np ? 1 : 0), o.size(np), o.line();
    if (np) {
      o.i32(3), o.i32(1), o.i32(0), o.size(np), o.line();
      for (std::size_t i = 0; i < np; ++i) o.size(i + 1), o.line();
      for (const auto& p : m.points) o.real(p[0]), o.real(p[1]), o.real(p[2]), o.line();
    }
    o.text(binary ? "\n$EndNodes\n$Elements\n" : "$EndNodes\n$Elements\n");
    std::map<int, std::vector<std::size_t>> faces_of, tets_of;
    for (std::size_t f = 0; f < nf; ++f) faces_of[m.boundary_labels[f]].push_back(f);
    for (std::size_t t = 0; t < nt; ++t) tets_of[region_of(t)].push_back(t);
    o.size(faces_of.size() + tets_of.size()), o.size(nf + nt), o.size(nf + nt ? 1 : 0), o.size(nf + nt), o.line();
    for (const auto& [l, list] : faces_of) {
      o.i32(2), o.i32(surface_entity[l]), o.i32(2), o.size(list.size()), o.line();
      for (std::size_t f : list) {
        o.size(f + 1);
        for (auto v : m.boundary_faces[f]) o.size(v + 1);
        o.line();
      }
    }
    for (const auto& [r, list] : tets_of) {
      o.i32(3), o.i32(volume_entity[r]), o.i32(4), o.size(list.size()), o.line();
      for (std::size_t t : list) {
        o.size(nf + t + 1);
        for (auto v : m.tetrahedra[t]) o.size(v + 1);
        o.line();
      }
    }
    o.text(binary ? "\n$EndElements\n" : "$EndElements\n");
  } else {
    o.text("$Nodes\n" + std::to_string(np) + "\n");
    for (std::size_t i = 0; i < np; ++i) o.size(i + 1), o.real(m.points[i][0]), o.real(m.points[i][1]), o.real(m.points[i][2]), o.line();
    o.text("$EndNodes\n$Elements\n" + std::to_string(nf + nt) + "\n");
    for (std::size_t f = 0; f < nf; ++f) {
      const int l = m.boundary_labels[f];
      o.size(f + 1), o.i32(2), o.i32(2), o.i32(l), o.i32(surface_entity[l]);
      for (auto v : m.boundary_faces[f]) o.size(v + 1);
      o.line();
    }
    for (std::size_t t = 0; t < nt; ++t) {
      const int r = region_of(t);
      o.size(nf + t + 1), o.i32(4), o.i32(2), o.i32(region_tag(r)), o.i32(volume_entity[r]);
      for (auto v : m.tetrahedra[t]) o.size(v + 1);
      o.line();
    }
    o.text("$EndElements\n");
  }
  return std::move(o.out);
}

} // namespace cgal_vasc::io::internal
