#include <cgal_vasc/pipeline/config_io.h>
#include <cgal_vasc/pipeline/pipeline.h>

#include <cgal_vasc/core/atomic_file.h>

namespace cgal_vasc::pipeline {

const char* stage_name(Stage s) {
  switch (s) {
  case Stage::segment: return "segment";
  case Stage::tessellate: return "tessellate";
  case Stage::smooth: return "smooth";
  case Stage::improve: return "improve";
  case Stage::cap: return "cap";
  case Stage::remesh: return "remesh";
  case Stage::volume: return "volume";
  case Stage::report: return "report";
  }
  return "?";
}

Stage parse_stage(const std::string& name) {
  std::string all;
  for (int i = 0; i < stage_count; ++i) {
    if (name == stage_name(Stage(i)))
      return Stage(i);
    all += (i ? ", " : "") + std::string(stage_name(Stage(i)));
  }
  throw Invalid_input("unknown stage '" + name + "' (stages: " + all + ")");
}

namespace {
using Seed_point = Pipeline_config::Segment::Seed_point;

// Seeds: [x, y, z] (world mm) or {"mm": [x, y, z]} / {"voxel": [i, j, k]} with optional "i_min", "opening".
void seeds(Config_reader& r, const char* key, std::vector<Seed_point>& out) {
  const nlohmann::json* j = r.raw(key);
  if (!j)
    return;
  const std::string name = r.name(key);
  if (!j->is_array())
    throw Invalid_input(name + ": expected a list of seeds ([x, y, z] or {\"mm\"|\"voxel\": [..], ...}), got " + j->dump());
  out.clear();
  for (std::size_t i = 0; i < j->size(); ++i) {
    const auto& e = (*j)[i];
    const std::string ename = name + "[" + std::to_string(i) + "]";
    Seed_point sp;
    if (e.is_object()) {
      Config_reader er(e, ename);
      std::optional<std::array<double, 3>> mm, voxel;
      std::optional<double> i_min;
      int opening = -1;
      er("mm", mm);
      er("voxel", voxel);
      er("i_min", i_min, 0.0, 1.0);
      er("opening", opening, -1, 50);
      er.finish();
      if (mm.has_value() == voxel.has_value())
        throw Invalid_input(ename + ": give exactly one of \"mm\" (world position) and \"voxel\" (index of the input file)");
      sp.position = mm ? *mm : *voxel;
      sp.voxel = voxel.has_value();
      sp.i_min = i_min;
      if (opening >= 0)
        sp.opening = opening;
    } else {
      std::vector<std::array<double, 3>> one;
      nlohmann::json wrapped = nlohmann::json::object();
      wrapped["p"] = nlohmann::json::array({e});
      Config_reader er(wrapped, "");
      try {
        er("p", one);
      } catch (const Invalid_input&) {
        throw Invalid_input(ename + ": expected [x, y, z] or {\"mm\"|\"voxel\": [..], \"i_min\", \"opening\"}, got " + e.dump());
      }
      sp.position = one.at(0);
    }
    out.push_back(sp);
  }
}
void seeds(Config_writer& w, const char* key, std::vector<Seed_point>& in) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& sp : in) {
    if (!sp.voxel && !sp.i_min && !sp.opening) {
      a.push_back(sp.position);
      continue;
    }
    nlohmann::json o = nlohmann::json::object();
    o[sp.voxel ? "voxel" : "mm"] = sp.position;
    if (sp.i_min)
      o["i_min"] = *sp.i_min;
    if (sp.opening)
      o["opening"] = *sp.opening;
    a.push_back(o);
  }
  w.raw(key, a);
}

// One description of every key serves reading, writing and validation (config_io.h).
template <class V>
void describe(V& v, Pipeline_config& c) {
  v("input", c.input);
  v("output", c.output);
  v.section("segment", [&](auto& s) {
    auto& p = c.segment;
    s("input_is_labels", p.input_is_labels);
    s("label", p.label, 0, 255);
    s("operations", p.operations);
    s.choice("normalise", p.normalise, {"data_range", "window", "percentiles", "type_range"});
    s("window", p.window);
    s("low_percentile", p.low_percentile, 0.0, 100.0);
    s("high_percentile", p.high_percentile, 0.0, 100.0);
    s("contrast_iterations", p.contrast_iterations, 0, 100);
    s("automatic", p.automatic);
    seeds(s, "seeds", p.seeds);
    s("alpha", p.alpha, 0.0, 1.0);
    s("i_min", p.i_min, 0.0, 1.0);
    s("i_max", p.i_max, 0.0, 1.0);
    s("opening", p.opening, 0, 50);
    s("binarize", p.binarize);
    s("paint_file", p.paint_file);
    s("crop_low", p.crop_low);
    s("crop_high", p.crop_high);
    s("filter_iterations", p.filter_iterations, 0, 100);
  });
  v.section("tessellate", [&](auto& s) { s("four_triangles", c.tessellate.four_triangles); });
  v.section("smooth", [&](auto& s) {
    auto& p = c.smooth;
    s("enabled", p.enabled);
    s("iterations", p.iterations, 0, 100000);
    s("lambda", p.lambda, 0.0, 1.0);
    s("mu", p.mu, -1.0, 0.0);
    s("sphere_scale", p.sphere_scale, 0.0, 1.0);
    s("untangle", p.untangle);
  });
  v.section("improve", [&](auto& s) {
    auto& p = c.improve;
    s("enabled", p.enabled);
    s("edge_ratio_tolerance", p.edge_ratio_tolerance, 1.0, 1e6);
    s("max_normal_turn_degrees", p.max_normal_turn_degrees, 0.0, 180.0);
    s("centroid_passes", p.centroid_passes, 0, 100);
  });
  v.section("cap", [&](auto& s) {
    auto& p = c.cap;
    s("end_diameters", p.end_diameters, 0.0, 100.0);
    s("min_end_diameter_edges", p.min_end_diameter_edges, 0.0, 1000.0);
    s("cuts", p.cuts);
    s("inlet", p.inlet, 0, 1000000);
  });
  v.section("remesh", [&](auto& s) {
    auto& p = c.remesh;
    s("enabled", p.enabled);
    s("size", p.size, 0.0, 1e6);
    s.choice("placement", p.placement, {"quadratic", "linear"});
    s("ridge_angle", p.ridge_angle, 0.0, 180.0);
    s("curvature", p.curvature, 0.0, 10.0);
    s("across_diameter", p.across_diameter, 0.0, 1000.0);
    s("gradation", p.gradation, 0.01, 10.0);
    s("min_size_rel", p.min_size_rel, 0.001, 1.0);
  });
  v.section("volume", [&](auto& s) {
    auto& p = c.volume;
    s.choice("mesher", p.mesher, {"tetgen", "mesh3", "aft"});
    s("size", p.size, 0.0, 1e6);
    s("keep_surface", p.keep_surface);
    s.choice("conformity", p.conformity, {"auto", "identical", "conforming", "approximate"});
    s("approximation_tolerance", p.approximation_tolerance, 0.0, 1e6);
    s("max_radius_edge_ratio", p.max_radius_edge_ratio, 1.0, 100.0);
    s("min_dihedral_angle", p.min_dihedral_angle, 0.0, 70.0);
    s("time_limit", p.time_limit, 1.0, 1e6);
  });
  v.section("report", [&](auto& s) { s("picture_px", c.report.picture_px, 64, 4096); });
}

std::string resolve(const std::string& path, const std::filesystem::path& base) {
  if (path.empty())
    return path;
  std::filesystem::path p(path);
  return p.is_absolute() ? p.string() : (base / p).lexically_normal().string();
}
} // namespace

Pipeline_config config_from_json(const nlohmann::json& j, const std::filesystem::path& base) {
  Pipeline_config c;
  Config_reader reader(j, "");
  describe(reader, c);
  reader.finish();
  if (c.segment.low_percentile >= c.segment.high_percentile)
    throw Invalid_input("segment.low_percentile must be below segment.high_percentile");
  if (c.segment.crop_low.has_value() != c.segment.crop_high.has_value())
    throw Invalid_input("segment.crop_low and segment.crop_high go together");
  if (!c.segment.automatic && c.segment.seeds.empty() && !c.segment.input_is_labels &&
      c.segment.operations.find("grow") != std::string::npos)
    throw Invalid_input("segment.seeds: region growing needs at least one seed when segment.automatic is false");
  c.input = resolve(c.input, base);
  c.segment.paint_file = resolve(c.segment.paint_file, base);
  return c;
}

Pipeline_config read_pipeline_config(const std::filesystem::path& path) {
  const std::string text = read_file_bytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) { // parse_error, and out_of_range for a number overflow
    throw Format_error("config '" + path.string() + "': " + e.what());
  }
  try {
    return config_from_json(j, path.parent_path());
  } catch (const Invalid_input& e) {
    throw Invalid_input("config '" + path.string() + "': " + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw Format_error("config '" + path.string() + "': " + e.what());
  }
}

nlohmann::json config_to_json(const Pipeline_config& config) {
  Pipeline_config c = config;
  nlohmann::json j = nlohmann::json::object();
  Config_writer writer(j);
  describe(writer, c);
  return j;
}

} // namespace cgal_vasc::pipeline
