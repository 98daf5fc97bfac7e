// vasc info / mip / convert / bench io: the io stage's subcommands (thin: parse, call, report).
#include "command.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/image_summary.h>
#include <cgal_vasc/io/mip.h>
#include <cgal_vasc/io/png.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <unistd.h>

namespace {

using namespace cgal_vasc;
namespace fs = std::filesystem;

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::pair<double, double> parse_pair(const std::string& text, const std::string& what) {
  std::string s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  double a = 0, b = 0;
  std::string rest;
  if (!(in >> a >> b) || (in >> rest))
    throw Invalid_input(what + ": expected two numbers 'min,max', got '" + text + "'");
  return {a, b};
}

// ------------------------------------------------------------------------------------ vasc info
struct Info_options {
  std::string file;
  bool json = false;
  int bins = 16;
};

void run_info(const Info_options& o) {
  io::Image_read_options ro;
  ro.allow_non_finite = true; // counted and reported, not refused
  const std::string format = io::image_format_name(o.file);
  const image::Any_image im = io::read_image(o.file, ro);
  const io::Image_summary s = io::summarize_image(im, o.bins);
  const auto& g = s.geometry;
  const auto first = g.index_of(s.first_non_finite);
  if (o.json) {
    nlohmann::ordered_json j;
    j["file"] = o.file;
    j["format"] = format;
    j["dimensions"] = {g.dims[0], g.dims[1], g.dims[2]};
    j["voxels"] = s.voxels;
    j["spacing_mm"] = {g.spacing[0], g.spacing[1], g.spacing[2]};
    j["origin_mm"] = {g.origin[0], g.origin[1], g.origin[2]};
    j["direction"] = g.direction;
    j["world"] = "LPS";
    j["voxel_type"] = image::voxel_type_name(s.voxel_type);
    j["rescale"] = {{"slope", s.slope}, {"intercept", s.intercept}};
    j["non_finite"] = s.non_finite;
    if (s.non_finite)
      j["first_non_finite"] = {first.i, first.j, first.k};
    if (std::isfinite(s.min)) {
      j["min"] = s.min;
      j["max"] = s.max;
      j["mean"] = s.mean;
      j["stddev"] = s.stddev;
      nlohmann::ordered_json p;
      for (const auto& [q, v] : s.percentiles)
        p[num(100 * q)] = v;
      j["percentiles"] = p;
      j["histogram"] = {{"min", s.min}, {"max", s.max}, {"counts", s.histogram}};
      if (!s.distinct.empty()) {
        nlohmann::ordered_json d = nlohmann::ordered_json::array();
        for (const auto& [v, c] : s.distinct)
          d.push_back({{"value", v}, {"count", c}});
        j["distinct_values"] = d;
      }
    }
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::ostringstream out;
  out << "file         " << o.file << "\n";
  out << "format       " << format << "\n";
  out << "dimensions   " << g.dims[0] << " x " << g.dims[1] << " x " << g.dims[2] << " (" << s.voxels << " voxels)\n";
  out << "spacing      " << num(g.spacing[0]) << " x " << num(g.spacing[1]) << " x " << num(g.spacing[2]) << " mm\n";
  out << "extent       " << num(g.spacing[0] * double(g.dims[0])) << " x " << num(g.spacing[1] * double(g.dims[1]))
      << " x " << num(g.spacing[2] * double(g.dims[2])) << " mm\n";
  out << "origin       (" << num(g.origin[0]) << ", " << num(g.origin[1]) << ", " << num(g.origin[2])
      << ") mm, world LPS\n";
  out << "direction    [" << num(g.direction[0]) << " " << num(g.direction[1]) << " " << num(g.direction[2]) << "; "
      << num(g.direction[3]) << " " << num(g.direction[4]) << " " << num(g.direction[5]) << "; " << num(g.direction[6])
      << " " << num(g.direction[7]) << " " << num(g.direction[8]) << "] (columns: i, j, k)\n";
  out << "voxel type   " << image::voxel_type_name(s.voxel_type) << "\n";
  out << "rescale      "
      << (im.has_rescale() ? "real = " + num(s.slope) + " * stored + " + num(s.intercept) : std::string("none")) << "\n";
  out << "non-finite   " << s.non_finite;
  if (s.non_finite)
    out << " NaN/Inf voxels, the first at (" << first.i << ", " << first.j << ", " << first.k << ")";
  out << "\n";
  if (std::isfinite(s.min)) {
    out << "range        " << num(s.min) << " .. " << num(s.max) << "\n";
    out << "mean         " << num(s.mean) << " (standard deviation " << num(s.stddev) << ")\n";
    out << "percentiles ";
    for (const auto& [q, v] : s.percentiles)
      out << " " << num(100 * q) << "%: " << num(v);
    out << "\n";
    out << "histogram    " << s.histogram.size() << " bins of " << num((s.max - s.min) / double(s.histogram.size()))
        << " from " << num(s.min) << ":";
    for (auto c : s.histogram)
      out << " " << c;
    out << "\n";
    if (!s.distinct.empty()) {
      out << "values      ";
      for (const auto& [v, c] : s.distinct)
        out << " " << num(v) << " (" << c << ")";
      out << "\n";
    }
  }
  std::cout << out.str();
}

void setup_info(CLI::App& app) {
  auto o = std::make_shared<Info_options>();
  app.add_option("FILE", o->file, "Image file (.nii, .nii.gz, .mha, .mhd, .inr, .inr.gz, .vtk, .vti)")->required();
  app.add_flag("--json", o->json, "Print the summary as JSON");
  app.add_option("--bins", o->bins, "Number of histogram bins over [min, max]")->check(CLI::Range(1, 4096));
  app.callback([o] { run_info(*o); });
}

// ------------------------------------------------------------------------------------ vasc mip
struct Mip_options {
  std::string input, output, labels, window;
  int size = 512;
  double pixel_mm = 0;
  bool fill = false;
  bool level_set = false;
  double opacity = 0.45;
};

void run_mip(const Mip_options& o) {
  if (cgal_vasc::full_extension(o.output) != ".png")
    throw Invalid_input("output '" + o.output + "' must be a .png file");
  io::Mip_parameters p;
  p.size_px = o.size;
  p.pixel_mm = o.pixel_mm;
  p.label_style = o.fill ? io::Label_style::fill : io::Label_style::outline;
  p.fill_opacity = o.opacity;
  if (!o.window.empty())
    std::tie(p.window_min, p.window_max) = parse_pair(o.window, "--window");
  const image::Any_image im = io::read_image(o.input, io::Image_read_options{true});
  image::Label_image labels;
  if (!o.labels.empty()) {
    const image::Any_image l = io::read_image(o.labels);
    if (o.level_set) { // VMTK convention: value < 0 is inside
      const image::Image<float> phi = image::to_float(l);
      labels = image::Label_image(phi.geometry(), 0);
      for (std::size_t v = 0; v < phi.size(); ++v)
        labels[v] = phi[v] < 0.0f ? 1 : 0;
    } else {
      labels = image::to_labels(l, "'" + o.labels + "'");
    }
    if (labels.dims() != im.geometry().dims)
      throw Invalid_input("labels '" + o.labels + "' have dimensions " + std::to_string(labels.dims()[0]) + "x" +
                          std::to_string(labels.dims()[1]) + "x" + std::to_string(labels.dims()[2]) + ", the image " +
                          std::to_string(im.geometry().dims[0]) + "x" + std::to_string(im.geometry().dims[1]) + "x" +
                          std::to_string(im.geometry().dims[2]));
  }
  const io::Picture picture = io::mip_picture(im, o.labels.empty() ? nullptr : &labels, p);
  io::write_png(o.output, picture);
  vasc::logger().info("wrote " + o.output + " (" + std::to_string(picture.width) + "x" +
                      std::to_string(picture.height) + " pixels)");
}

void setup_mip(CLI::App& app) {
  auto o = std::make_shared<Mip_options>();
  app.add_option("IMAGE", o->input, "Image file")->required();
  app.add_option("OUT", o->output, "Output picture (.png)")->required();
  app.add_option("--labels", o->labels, "Label image on the same grid, drawn in colour over the projections");
  app.add_option("--window", o->window,
                 "Intensity window MIN,MAX in image units (rescale applied); default: 1st..99.5th percentile of "
                 "the projections");
  app.add_option("--size", o->size, "Longest side of the largest projection, pixels")->check(CLI::Range(8, 16384));
  app.add_option("--pixel-mm", o->pixel_mm, "Pixel size in mm (overrides --size); 0: from --size")
      ->check(CLI::Range(0.0, 1e6));
  app.add_flag("--level-set", o->level_set, "The --labels file is a level set: label 1 where its value is < 0 (VMTK)");
  app.add_flag("--fill", o->fill, "Draw labels as a translucent fill instead of outlines");
  app.add_option("--opacity", o->opacity, "Opacity of the label fill (0..1)")->check(CLI::Range(0.0, 1.0));
  app.callback([o] { run_mip(*o); });
}

// ------------------------------------------------------------------------------------ vasc convert
struct Convert_options {
  std::string input, output;
  bool no_compress = false, ascii = false, allow_non_finite = false;
  std::string vti_encoding = "appended-raw";
  int level = 6;
};

void run_convert(const Convert_options& o) {
  if (!io::is_image_file_name(o.output))
    throw Invalid_input("output '" + o.output + "': unknown image format '" + cgal_vasc::full_extension(o.output) +
                        "' (known: .nii, .nii.gz, .mha, .mhd, .inr, .inr.gz, .vtk, .vti)");
  io::Image_write_options w;
  w.compress = !o.no_compress;
  w.compression_level = o.level;
  w.vtk_ascii = o.ascii;
  if (o.vti_encoding == "ascii")
    w.vti_encoding = io::Vti_encoding::ascii;
  else if (o.vti_encoding == "base64")
    w.vti_encoding = io::Vti_encoding::inline_base64;
  else if (o.vti_encoding == "appended-raw")
    w.vti_encoding = io::Vti_encoding::appended_raw;
  else if (o.vti_encoding == "appended-base64")
    w.vti_encoding = io::Vti_encoding::appended_base64;
  else
    throw Invalid_input("--vti-encoding: '" + o.vti_encoding + "' is not ascii, base64, appended-raw or appended-base64");
  io::Image_read_options r;
  r.allow_non_finite = o.allow_non_finite;
  const image::Any_image im = io::read_image(o.input, r);
  io::write_image(o.output, im, w);
  vasc::logger().info("wrote " + o.output + " (" + io::image_format_name(o.output) + ", " +
                      image::voxel_type_name(im.has_rescale() && io::image_format_name(o.output) != "NIfTI-1"
                                                 ? image::Voxel_type::f32
                                                 : im.voxel_type()) +
                      ")");
}

void setup_convert(CLI::App& app) {
  auto o = std::make_shared<Convert_options>();
  app.add_option("IN", o->input, "Input image")->required();
  app.add_option("OUT", o->output, "Output image; the format follows the extension")->required();
  app.add_flag("--no-compress", o->no_compress, "Do not zlib-compress .mha/.mhd/.vti data");
  app.add_option("--level", o->level, "zlib compression level (1 fastest .. 9 smallest)")->check(CLI::Range(1, 9));
  app.add_flag("--ascii", o->ascii, "Write .vtk as ASCII instead of big-endian binary");
  app.add_option("--vti-encoding", o->vti_encoding, "Data encoding of .vti: ascii, base64, appended-raw, appended-base64");
  app.add_flag("--allow-non-finite", o->allow_non_finite, "Accept NaN/Inf voxels in the input (refused by default)");
  app.callback([o] { run_convert(*o); });
}

} // namespace

VASC_COMMAND("info", 10, "Print an image's grid, placement, voxel type and value statistics", setup_info);
VASC_COMMAND("mip", 11, "Maximum-intensity projections of an image (and labels) as one PNG", setup_mip);
VASC_COMMAND("convert", 12, "Convert an image between NIfTI, MetaImage, INRIMAGE, VTK and VTI", setup_convert);
