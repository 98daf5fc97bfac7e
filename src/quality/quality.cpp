// Quality and fidelity measures: non-template parts and the Surface_mesh instantiation.
#include <cgal_vasc/quality/internal/quality_impl.h>

#include <nlohmann/json.hpp>

#include <iomanip>
#include <sstream>

namespace cgal_vasc::quality {

void Histogram::add(double value) {
  if (counts.empty() || !std::isfinite(value))
    return;
  const double k = std::floor((value - lo) / bin_width);
  const std::size_t i = k < 0 ? 0 : std::min(counts.size() - 1, std::size_t(k));
  ++counts[i];
}

std::size_t Histogram::total() const {
  std::size_t n = 0;
  for (auto c : counts)
    n += c;
  return n;
}

Summary summarize(std::vector<double>& v) {
  Summary s;
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  s.count = v.size();
  if (v.empty())
    return s;
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v)
    sum += x;
  auto pct = [&](double p) { return v[std::min(v.size() - 1, std::size_t(p * double(v.size())))]; };
  s.min = v.front();
  s.max = v.back();
  s.mean = sum / double(v.size());
  s.p05 = pct(0.05);
  s.p50 = pct(0.5);
  s.p95 = pct(0.95);
  return s;
}

namespace {
void print_summary(std::ostream& o, const char* name, const Summary& s) {
  o << "  " << std::left << std::setw(22) << name << std::right << std::fixed << std::setprecision(3)
    << " min " << s.min << "  p05 " << s.p05 << "  median " << s.p50 << "  mean " << s.mean << "  p95 " << s.p95
    << "  max " << s.max << "\n";
}
void print_histogram(std::ostream& o, const char* name, const Histogram& h) {
  o << "  " << name << " histogram (degrees: faces)\n";
  const std::size_t total = std::max<std::size_t>(1, h.total());
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    const double a = h.lo + double(i) * h.bin_width;
    o << "    [" << std::setw(5) << std::setprecision(0) << a << ", " << std::setw(5) << a + h.bin_width << ") "
      << std::setw(9) << h.counts[i] << "  " << std::setprecision(2) << std::setw(6)
      << 100.0 * double(h.counts[i]) / double(total) << " %\n";
  }
}
nlohmann::json summary_json(const Summary& s) {
  return {{"min", s.min}, {"p05", s.p05}, {"median", s.p50}, {"mean", s.mean}, {"p95", s.p95}, {"max", s.max},
          {"count", s.count}};
}
nlohmann::json histogram_json(const Histogram& h) {
  return {{"lo", h.lo}, {"bin_width", h.bin_width}, {"counts", h.counts}};
}
nlohmann::json distance_json(const Distance_summary& d, double voxel) {
  return {{"max_mm", d.max},          {"mean_mm", d.mean},          {"p95_mm", d.p95},
          {"rms_mm", d.rms},          {"max_voxels", d.max / voxel}, {"mean_voxels", d.mean / voxel},
          {"p95_voxels", d.p95 / voxel}, {"samples", d.samples}};
}
} // namespace

std::string to_string(const Surface_quality& q) {
  std::ostringstream o;
  o << "surface: " << q.vertices << " vertices, " << q.faces << " faces, " << q.edges << " edges, "
    << q.connected_components << " components, " << (q.closed ? "closed" : "open") << " (" << q.border_edges
    << " border edges), " << q.degenerate << " degenerate faces, " << q.non_manifold_vertices
    << " non-manifold vertices";
  if (q.self_intersections_checked)
    o << ", " << (q.self_intersecting ? "SELF-INTERSECTING" : "no self-intersections");
  o << "\n";
  o << std::setprecision(6) << "  area " << q.area << ", volume " << q.volume << ", edge length min " << q.min_edge
    << " mean " << q.mean_edge << " max " << q.max_edge << "\n";
  print_summary(o, "max angle (deg)", q.max_angle);
  print_summary(o, "max angle - 60 (deg)", q.max_angle_deviation);
  print_summary(o, "min angle (deg)", q.min_angle);
  print_summary(o, "aspect ratio", q.aspect_ratio);
  print_histogram(o, "max angle", q.max_angle_histogram);
  print_histogram(o, "min angle", q.min_angle_histogram);
  return o.str();
}

std::string to_json(const Surface_quality& q) {
  nlohmann::json j = {{"vertices", q.vertices},
                      {"faces", q.faces},
                      {"edges", q.edges},
                      {"border_edges", q.border_edges},
                      {"degenerate_faces", q.degenerate},
                      {"connected_components", q.connected_components},
                      {"non_manifold_vertices", q.non_manifold_vertices},
                      {"closed", q.closed},
                      {"area", q.area},
                      {"volume", q.volume},
                      {"edge_length", {{"min", q.min_edge}, {"mean", q.mean_edge}, {"max", q.max_edge}}},
                      {"max_angle_degrees", summary_json(q.max_angle)},
                      {"max_angle_deviation_degrees", summary_json(q.max_angle_deviation)},
                      {"min_angle_degrees", summary_json(q.min_angle)},
                      {"aspect_ratio", summary_json(q.aspect_ratio)},
                      {"max_angle_histogram", histogram_json(q.max_angle_histogram)},
                      {"min_angle_histogram", histogram_json(q.min_angle_histogram)}};
  if (q.self_intersections_checked)
    j["self_intersecting"] = q.self_intersecting;
  return j.dump(2);
}

std::string to_string(const Fidelity& f) {
  std::ostringstream o;
  const double v = f.voxel_size;
  auto line = [&](const char* name, const Distance_summary& d) {
    o << "  " << name << ": max " << d.max << " mm (" << d.max / v << " voxels), mean " << d.mean << " mm ("
      << d.mean / v << "), p95 " << d.p95 << " mm (" << d.p95 / v << "), " << d.samples << " samples\n";
  };
  o << std::setprecision(4) << "fidelity (voxel " << v << " mm): symmetric Hausdorff " << f.hausdorff << " mm ("
    << f.hausdorff / v << " voxels), volume " << f.volume_a << " vs " << f.volume_b << " ("
    << std::showpos << f.volume_change_percent << std::noshowpos << " %)\n";
  line("surface -> reference", f.a_to_b);
  line("reference -> surface", f.b_to_a);
  return o.str();
}

std::string to_json(const Fidelity& f) {
  nlohmann::json j = {{"voxel_size_mm", f.voxel_size},
                      {"hausdorff_mm", f.hausdorff},
                      {"hausdorff_voxels", f.hausdorff / f.voxel_size},
                      {"surface_to_reference", distance_json(f.a_to_b, f.voxel_size)},
                      {"reference_to_surface", distance_json(f.b_to_a, f.voxel_size)},
                      {"volume", f.volume_a},
                      {"reference_volume", f.volume_b},
                      {"volume_change_percent", f.volume_change_percent}};
  return j.dump(2);
}

template Surface_quality measure_quality<Surface_mesh>(const Surface_mesh&, const Quality_parameters&);
template Fidelity measure_fidelity<Surface_mesh>(const Surface_mesh&, const Surface_mesh&, const Fidelity_parameters&);
template std::vector<double> distances_to_mesh<Surface_mesh>(const std::vector<Point_3>&, const Surface_mesh&);

} // namespace cgal_vasc::quality
