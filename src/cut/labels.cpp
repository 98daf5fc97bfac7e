// Boundary labels: geometry per label, the stable numbering rule, the JSON sidecar.
#include <cgal_vasc/cut/labels.h>

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/surface/topology.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace cgal_vasc::cut {

using F = Surface_mesh::Face_index;

std::vector<Label_info> label_infos(const Labelled_surface<Surface_mesh>& surface) {
  const Surface_mesh& m = surface.mesh;
  auto [labels, has_labels] = m.property_map<F, int>(face_label_property);
  std::map<int, Label_info> acc;
  std::map<int, std::array<double, 3>> normal_sum;
  for (F f : m.faces()) {
    const int id = has_labels ? labels[f] : wall_label;
    auto h = m.halfedge(f);
    const Point_3& a = m.point(m.source(h));
    const Point_3& b = m.point(m.target(h));
    const Point_3& c = m.point(m.target(m.next(h)));
    const Vector_3 n = CGAL::cross_product(b - a, c - a) * 0.5;
    const double area = std::sqrt(n.squared_length());
    auto& li = acc[id];
    li.id = id;
    ++li.faces;
    li.area += area;
    for (int k = 0; k < 3; ++k)
      li.centroid[k] += area * (a[k] + b[k] + c[k]) / 3.0;
    auto& ns = normal_sum[id];
    for (int k = 0; k < 3; ++k)
      ns[k] += n[k];
  }
  std::vector<Label_info> out;
  for (auto& [id, li] : acc) {
    if (li.area > 0)
      for (double& x : li.centroid)
        x /= li.area;
    const auto& ns = normal_sum[id];
    const double len = std::sqrt(ns[0] * ns[0] + ns[1] * ns[1] + ns[2] * ns[2]);
    // A closed wall's area vectors cancel: report a zero normal rather than noise.
    if (len > 1e-9 * li.area)
      for (int k = 0; k < 3; ++k)
        li.normal[k] = ns[k] / len;
    li.equivalent_diameter = 2.0 * std::sqrt(li.area / M_PI);
    auto it = surface.names.find(id);
    if (it != surface.names.end())
      li.name = it->second;
    out.push_back(li);
  }
  return out;
}

void order_cap_labels(Labelled_surface<Surface_mesh>& surface, const Label_order_params& params) {
  auto labels = face_labels(surface.mesh);
  for (F f : surface.mesh.faces())
    if (labels[f] == 0)
      labels[f] = wall_label;
  std::vector<Label_info> caps;
  for (const auto& li : label_infos(surface))
    if (li.id != wall_label)
      caps.push_back(li);
  if (params.inlet && std::none_of(caps.begin(), caps.end(), [&](const Label_info& l) { return l.id == *params.inlet; }))
    throw Invalid_input("cap labels: inlet " + std::to_string(*params.inlet) + " is not a cap label of the surface");
  const double tie = params.area_tie_rel;
  std::sort(caps.begin(), caps.end(), [tie](const Label_info& a, const Label_info& b) {
    const double scale = std::max(a.area, b.area);
    if (std::abs(a.area - b.area) > tie * scale)
      return a.area > b.area;
    // centroid x, then y, then z; coordinates closer than tie * diameter count as equal
    const double eps = tie * std::max(a.equivalent_diameter, b.equivalent_diameter);
    for (int k = 0; k < 3; ++k)
      if (std::abs(a.centroid[k] - b.centroid[k]) > eps)
        return a.centroid[k] < b.centroid[k];
    return false;
  });
  if (params.inlet) {
    auto it = std::find_if(caps.begin(), caps.end(), [&](const Label_info& l) { return l.id == *params.inlet; });
    std::rotate(caps.begin(), it, it + 1);
  }
  std::map<int, int> renumber;
  Label_table names;
  names[wall_label] = "wall";
  for (std::size_t i = 0; i < caps.size(); ++i) {
    const int id = int(i) + 2;
    renumber[caps[i].id] = id;
    names[id] = i == 0 ? "inlet" : "outlet_" + std::to_string(i);
  }
  for (F f : surface.mesh.faces()) {
    auto it = renumber.find(labels[f]);
    if (it != renumber.end())
      labels[f] = it->second;
  }
  surface.names = names;
}

void rename_label(Labelled_surface<Surface_mesh>& surface, int id, const std::string& name) {
  if (name.empty())
    throw Invalid_input("rename label: empty name for label " + std::to_string(id));
  bool present = false;
  auto [labels, has_labels] = surface.mesh.property_map<F, int>(face_label_property);
  for (F f : surface.mesh.faces())
    if ((has_labels ? labels[f] : wall_label) == id) {
      present = true;
      break;
    }
  if (!present)
    throw Invalid_input("rename label: no face carries label " + std::to_string(id));
  for (const auto& [other, n] : surface.names)
    if (other != id && n == name)
      throw Invalid_input("rename label: name '" + name + "' is already label " + std::to_string(other));
  surface.names[id] = name;
}

std::filesystem::path label_sidecar_path(const std::filesystem::path& surface_path) {
  return std::filesystem::path(surface_path.string() + ".labels.json");
}

std::string label_sidecar_json(const std::vector<Label_info>& labels, const std::string& surface_file) {
  nlohmann::ordered_json j;
  j["format"] = "cgal_vasc.labels";
  j["version"] = 1;
  j["surface"] = surface_file;
  j["length_unit"] = "mm";
  j["numbering"] = "wall = 1; inlet = 2 (largest cap unless chosen); outlets 3, 4, ... by decreasing area, "
                   "ties by centroid x, y, z";
  auto arr = nlohmann::ordered_json::array();
  for (const auto& l : labels) {
    nlohmann::ordered_json e;
    e["id"] = l.id;
    e["name"] = l.name;
    e["kind"] = l.id == wall_label ? "wall" : "cap";
    e["faces"] = l.faces;
    e["area"] = l.area;
    e["centroid"] = l.centroid;
    e["normal"] = l.normal;
    e["equivalent_diameter"] = l.equivalent_diameter;
    arr.push_back(e);
  }
  j["labels"] = arr;
  return j.dump(2) + "\n";
}

void write_label_sidecar(const std::filesystem::path& sidecar, const Labelled_surface<Surface_mesh>& surface,
                         const std::string& surface_file) {
  Atomic_output_file out(sidecar);
  out.stream() << label_sidecar_json(label_infos(surface), surface_file);
  out.commit();
}

std::vector<Label_info> read_label_sidecar(const std::filesystem::path& sidecar) {
  const std::string text = read_file_bytes(sidecar);
  const std::string where = "label sidecar " + sidecar.string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Format_error(where + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", "") != "cgal_vasc.labels")
    throw Format_error(where + ": missing \"format\": \"cgal_vasc.labels\"");
  if (!j.contains("labels") || !j["labels"].is_array())
    throw Format_error(where + ": missing array \"labels\"");
  std::vector<Label_info> out;
  std::set<int> ids;
  std::size_t index = 0;
  for (const auto& e : j["labels"]) {
    const std::string at = where + ": labels[" + std::to_string(index++) + "]";
    try {
      Label_info l;
      l.id = e.at("id").get<int>();
      l.name = e.at("name").get<std::string>();
      l.faces = e.at("faces").get<std::size_t>();
      l.area = e.at("area").get<double>();
      l.centroid = e.at("centroid").get<std::array<double, 3>>();
      l.normal = e.at("normal").get<std::array<double, 3>>();
      l.equivalent_diameter = e.at("equivalent_diameter").get<double>();
      if (!ids.insert(l.id).second)
        throw Format_error(at + ": duplicate id " + std::to_string(l.id));
      if (!(l.area >= 0) || !std::isfinite(l.area))
        throw Format_error(at + ": area must be a finite non-negative number");
      out.push_back(l);
    } catch (const nlohmann::json::exception& ex) {
      throw Format_error(at + ": missing or mistyped field (" + ex.what() + ")");
    }
  }
  return out;
}

Labelled_surface<Surface_mesh> read_labelled_surface(const std::filesystem::path& path,
                                                     const Surface_load_options& options,
                                                     Surface_load_report* report) {
  io::Triangle_soup soup = io::read_triangle_soup(path);
  Surface_load_report r;
  if (options.orient_outward) {
    surface::Indexed_triangles t;
    t.points = std::move(soup.points);
    t.triangles = std::move(soup.triangles);
    r.reversed_components = surface::orient_outward(t).reversed;
    soup.points = std::move(t.points);
    soup.triangles = std::move(t.triangles);
  }
  auto s = io::surface_from_soup(soup, path.string());
  const auto side = label_sidecar_path(path);
  if (std::filesystem::exists(side)) {
    r.sidecar = true;
    for (const auto& l : read_label_sidecar(side))
      if (!l.name.empty())
        s.names[l.id] = l.name;
  }
  if (report)
    *report = r;
  return s;
}

void write_labelled_surface(const std::filesystem::path& path, const Labelled_surface<Surface_mesh>& surface,
                            bool sidecar, const io::Surface_write_options& options) {
  io::write_surface(path, surface, options);
  if (!sidecar) {
    auto [labels, has_labels] = surface.mesh.property_map<F, int>(face_label_property);
    if (has_labels)
      for (F f : surface.mesh.faces())
        if (labels[f] != wall_label) {
          sidecar = true;
          break;
        }
  }
  const auto side = label_sidecar_path(path);
  if (sidecar)
    write_label_sidecar(side, surface, path.filename().string());
  else {
    std::error_code ec;
    std::filesystem::remove(side, ec);
  }
}

} // namespace cgal_vasc::cut
