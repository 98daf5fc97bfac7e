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
#include <ctime>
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


// ------------------------------------------------------------------------------------ vasc bench io
struct Bench_options {
  std::string sizes = "256x256x128,512x512x256";
  std::string type = "int16";
  int repeats = 3;
  std::string folder;
};

/// CPU seconds of this process (robust to other jobs sharing the machine, unlike wall time;
/// the work is single-threaded and reads from the page cache).
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

template <class F>
double best_seconds(int repeats, F&& f) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const double start = cpu_seconds();
    f();
    best = std::min(best, cpu_seconds() - start);
  }
  return std::max(best, 1e-9);
}

/// A synthetic angiography-like volume: dark noisy background, bright tubes (compresses like CT).
template <class T>
image::Image<T> bench_image(std::size_t nx, std::size_t ny, std::size_t nz) {
  image::Image_geometry g;
  g.dims = {nx, ny, nz};
  g.spacing = {0.7, 0.7, 1.0};
  image::Image<T> im(g);
  std::uint32_t state = 12345;
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        state = state * 1664525u + 1013904223u;
        const double dx = double(i) - 0.5 * double(nx) - 20 * std::sin(double(k) * 0.05);
        const double dy = double(j) - 0.5 * double(ny);
        const double r2 = dx * dx + dy * dy;
        const double v = 40.0 + double(state >> 28) + (r2 < 100.0 ? 300.0 : 0.0);
        im(i, j, k) = static_cast<T>(v);
      }
  return im;
}

template <class T>
void run_bench_typed(const Bench_options& o, const std::vector<std::array<std::size_t, 3>>& sizes, const fs::path& dir) {
  std::cout << "vasc bench io: read speed of each format vs references measured in the same run\n"
            << "(CPU time of this process, best of " << o.repeats << "; MB = 1e6 bytes of voxel data; the ratio column compares with the\n"
            << "reference named in it: 'copy' = memcpy of the voxels, 'file' = reading the raw file's bytes,\n"
            << "'inflate' = zlib-inflating the same compressed bytes into memory)\n\n";
  for (const auto& d : sizes) {
    const image::Image<T> im = bench_image<T>(d[0], d[1], d[2]);
    const double mb = double(im.size() * sizeof(T)) / 1e6;
    std::vector<T> copy(im.size());
    const double t_copy = best_seconds(o.repeats, [&] { std::memcpy(copy.data(), im.data(), im.size() * sizeof(T)); });
    io::Image_write_options plain;
    plain.compress = false;
    io::write_image(dir / "bench_raw.mha", im, plain);
    const double t_file = best_seconds(o.repeats, [&] { (void)cgal_vasc::read_file_bytes(dir / "bench_raw.mha"); });
    const std::string raw(reinterpret_cast<const char*>(im.data()), im.size() * sizeof(T));
    const std::string z = io::zlib_compress(raw);
    const std::string gz = io::gzip_compress(raw);
    const double t_inflate = best_seconds(o.repeats, [&] { (void)io::zlib_decompress(z, raw.size(), "bench"); });
    const double t_gunzip = best_seconds(o.repeats, [&] { (void)io::gzip_decompress(gz, "bench"); });
    std::printf("%zux%zux%zu %s (%.1f MB): copy %.0f MB/s, file read %.0f MB/s, zlib inflate %.0f MB/s, gunzip %.0f MB/s\n",
                d[0], d[1], d[2], o.type.c_str(), mb, mb / t_copy, mb / t_file, mb / t_inflate, mb / t_gunzip);
    struct Variant {
      const char* name;
      const char* file;
      bool compress;
      io::Vti_encoding encoding;
      bool ascii;
      int reference; // 0 copy... 1 file, 2 inflate, 3 gunzip
    };
    const Variant variants[] = {{".nii", "b.nii", false, io::Vti_encoding::appended_raw, false, 1},
                                {".nii.gz", "b.nii.gz", false, io::Vti_encoding::appended_raw, false, 3},
                                {".mha raw", "b_raw.mha", false, io::Vti_encoding::appended_raw, false, 1},
                                {".mha zlib", "b.mha", true, io::Vti_encoding::appended_raw, false, 2},
                                {".mhd + .raw", "b.mhd", false, io::Vti_encoding::appended_raw, false, 1},
                                {".inr", "b.inr", false, io::Vti_encoding::appended_raw, false, 1},
                                {".inr.gz", "b.inr.gz", false, io::Vti_encoding::appended_raw, false, 3},
                                {".vtk binary", "b.vtk", false, io::Vti_encoding::appended_raw, false, 1},
                                {".vti appended raw", "b_raw.vti", false, io::Vti_encoding::appended_raw, false, 1},
                                {".vti appended zlib", "b_z.vti", true, io::Vti_encoding::appended_raw, false, 2},
                                {".vti base64 zlib", "b_b64.vti", true, io::Vti_encoding::inline_base64, false, 2}};
    const double refs[] = {t_copy, t_file, t_inflate, t_gunzip};
    const char* ref_names[] = {"copy", "file", "inflate", "gunzip"};
    std::printf("  %-20s %10s %10s %10s  %s\n", "format", "write MB/s", "read MB/s", "file MB", "read / reference");
    for (const auto& v : variants) {
      io::Image_write_options w;
      w.compress = v.compress;
      w.vti_encoding = v.encoding;
      w.vtk_ascii = v.ascii;
      const fs::path file = dir / v.file;
      const double t_write = best_seconds(1, [&] { io::write_image(file, im, w); });
      const double t_read = best_seconds(o.repeats, [&] { (void)io::read_image(file); });
      const double size = double(fs::file_size(file)) / 1e6;
      std::printf("  %-20s %10.0f %10.0f %10.1f  %.2f of %s\n", v.name, mb / t_write, mb / t_read, size,
                  refs[v.reference] / t_read, ref_names[v.reference]);
    }
    std::printf("\n");
  }
}

void run_bench(const Bench_options& o) {
  std::vector<std::array<std::size_t, 3>> sizes;
  std::string list = o.sizes;
  std::replace(list.begin(), list.end(), ',', ' ');
  std::istringstream in(list);
  for (std::string item; in >> item;) {
    std::array<std::size_t, 3> d{};
    char x1 = 0, x2 = 0;
    std::istringstream one(item);
    if (!(one >> d[0] >> x1 >> d[1] >> x2 >> d[2]) || x1 != 'x' || x2 != 'x' || d[0] * d[1] * d[2] == 0 ||
        d[0] * d[1] * d[2] > (std::size_t(1) << 30))
      throw Invalid_input("--sizes: '" + item + "' is not NXxNYxNZ (at most 2^30 voxels)");
    sizes.push_back(d);
  }
  fs::path dir = o.folder.empty() ? fs::temp_directory_path() / ("vasc_bench_io_" + std::to_string(::getpid())) : fs::path(o.folder);
  fs::create_directories(dir);
  struct Cleanup {
    fs::path p;
    bool owned;
    ~Cleanup() {
      if (owned) {
        std::error_code ec;
        fs::remove_all(p, ec);
      }
    }
  } cleanup{dir, o.folder.empty()};
  if (o.type == "int16")
    run_bench_typed<std::int16_t>(o, sizes, dir);
  else if (o.type == "float")
    run_bench_typed<float>(o, sizes, dir);
  else if (o.type == "uint8")
    run_bench_typed<std::uint8_t>(o, sizes, dir);
  else
    throw Invalid_input("--type: '" + o.type + "' is not int16, float or uint8");
}

void setup_bench(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("--sizes", o->sizes, "Comma-separated image sizes NXxNYxNZ (voxels)");
  app.add_option("--type", o->type, "Voxel type: int16, float or uint8");
  app.add_option("--repeats", o->repeats, "Timed repetitions (the best is reported)")->check(CLI::Range(1, 100));
  app.add_option("--folder", o->folder, "Folder for the temporary files (default: a fresh one under /tmp, removed)");
  app.callback([o] { run_bench(*o); });
}

} // namespace

VASC_COMMAND("info", 10, "Print an image's grid, placement, voxel type and value statistics", setup_info);
VASC_COMMAND("mip", 11, "Maximum-intensity projections of an image (and labels) as one PNG", setup_mip);
VASC_COMMAND("convert", 12, "Convert an image between NIfTI, MetaImage, INRIMAGE, VTK and VTI", setup_convert);
VASC_COMMAND("bench io", 10, "Read/write speed of every image format beside memcpy, file read and zlib", setup_bench);
