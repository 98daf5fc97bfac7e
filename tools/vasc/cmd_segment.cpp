// vasc segment IMAGE LABELS: the section-2 operators in a chosen order; vasc bench image.
#include "command.h"

#include <cgal_vasc/core/cpu_time.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/segment/segment.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

namespace {

using namespace cgal_vasc;
using namespace cgal_vasc::segment;

using vasc::parse_numbers; // the driver's: comma-separated, exact count, finite

// "x,y,z" or "x,y,z,imin=0.5,opening=2"
Seed parse_seed(const std::string& text, Seed::Units units, const std::string& what) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : text + ",") {
    if (c == ',') {
      parts.push_back(cur);
      cur.clear();
    } else
      cur += c;
  }
  if (parts.size() < 3)
    throw Invalid_input(what + ": expected 'x,y,z[,imin=V][,opening=N]', got '" + text + "'");
  Seed s;
  s.units = units;
  try {
    for (int c = 0; c < 3; ++c) {
      std::size_t used = 0;
      s.position[std::size_t(c)] = std::stod(parts[std::size_t(c)], &used);
      if (used != parts[std::size_t(c)].size())
        throw std::invalid_argument("x");
    }
    for (std::size_t p = 3; p < parts.size(); ++p) {
      const auto eq = parts[p].find('=');
      const std::string key = parts[p].substr(0, eq), value = eq == std::string::npos ? "" : parts[p].substr(eq + 1);
      std::size_t used = 0;
      if (key == "imin") {
        s.i_min = std::stod(value, &used);
      } else if (key == "opening") {
        s.opening = std::stoi(value, &used);
      } else
        throw std::invalid_argument("key");
      if (used != value.size())
        throw std::invalid_argument("x");
    }
  } catch (const std::exception&) {
    throw Invalid_input(what + ": expected 'x,y,z[,imin=V][,opening=N]', got '" + text + "'");
  }
  return s;
}

struct Segment_options {
  std::string input, output, ops = "normalise,contrast,grow,binarize,filter", normalise = "data";
  std::string window, percentiles, crop, crop_world, paint, blurred, binarize, auto_scales;
  std::vector<std::string> seeds, seeds_world;
  Segment_parameters p;
  double i_min = std::numeric_limits<double>::quiet_NaN();
  bool shrink = true;
};

void run(Segment_options& o) {
  Segment_parameters& p = o.p;
  p.operations = parse_operations(o.ops);
  if (o.normalise == "data")
    p.normalize.mode = Normalize_mode::data_range;
  else if (o.normalise == "type")
    p.normalize.mode = Normalize_mode::type_range;
  else if (o.normalise == "window") {
    p.normalize.mode = Normalize_mode::window;
    if (o.window.empty())
      throw Invalid_input("--normalise window needs --window LOW,HIGH");
  } else if (o.normalise == "percentiles")
    p.normalize.mode = Normalize_mode::percentiles;
  else
    throw Invalid_input("--normalise must be data, type, window or percentiles, not '" + o.normalise + "'");
  if (!o.window.empty()) {
    const auto w = parse_numbers(o.window, 2, "--window");
    p.normalize.low = w[0];
    p.normalize.high = w[1];
  }
  if (!o.percentiles.empty()) {
    const auto w = parse_numbers(o.percentiles, 2, "--percentiles");
    p.normalize.low_percentile = w[0];
    p.normalize.high_percentile = w[1];
  }
  if (!o.crop.empty() && !o.crop_world.empty())
    throw Invalid_input("give --crop or --crop-world, not both");
  if (!o.crop.empty() || !o.crop_world.empty()) {
    const bool world = !o.crop_world.empty();
    const auto b = parse_numbers(world ? o.crop_world : o.crop, 6, world ? "--crop-world" : "--crop");
    Crop_parameters c;
    c.box.units = world ? Crop_box::Units::mm : Crop_box::Units::voxels;
    c.box.low = {b[0], b[1], b[2]};
    c.box.high = {b[3], b[4], b[5]};
    c.shrink = o.shrink;
    p.crop = c;
  }
  for (const auto& s : o.seeds)
    p.grow.seeds.push_back(parse_seed(s, Seed::Units::voxels, "--seed"));
  for (const auto& s : o.seeds_world)
    p.grow.seeds.push_back(parse_seed(s, Seed::Units::mm, "--seed-world"));
  if (!std::isnan(o.i_min))
    p.grow.i_min = o.i_min;
  if (!o.binarize.empty()) {
    const auto b = parse_numbers(o.binarize, 2, "--binarize");
    p.binarize = Binarize_parameters{b[0], b[1]};
  }
  if (!o.auto_scales.empty()) {
    std::string s = o.auto_scales;
    std::replace(s.begin(), s.end(), ',', ' ');
    std::istringstream in(s);
    p.auto_seed.scales.clear();
    double x;
    while (in >> x)
      p.auto_seed.scales.push_back(x);
  }
  if (!o.paint.empty())
    p.paint = read_paint_file(o.paint);
  const image::Any_image input = io::read_image(o.input);
  // A constant image has no vessel: normalise maps it to 0 and growing would take every voxel.
  const auto [lo, hi] = std::visit(
      [](const auto& im) {
        const auto mm = std::minmax_element(im.data(), im.data() + im.size());
        return std::pair<double, double>(double(*mm.first), double(*mm.second));
      },
      input.stored);
  if (!(hi > lo))
    throw Invalid_input(o.input + ": the image is constant (every voxel is " + std::to_string(lo) +
                        "): there is no vessel to segment");
  const Segment_result r = run_segmentation(input, p, vasc::logger());
  for (const auto& line : r.log)
    vasc::logger().info(line);
  std::size_t n = 0;
  for (std::size_t v = 0; v < r.labels.size(); ++v)
    n += r.labels[v] != 0;
  // Neither an empty label image nor one that is all vessel is a segmentation: refuse to write it.
  if (n == 0)
    throw Algorithm_failure(o.input + ": the segmentation is empty (no voxel is vessel)");
  if (n == r.labels.size())
    throw Algorithm_failure(o.input + ": the segmentation covers every voxel of the image (the range includes "
                            "the background: raise --i-min, or use --opening)");
  io::write_image(o.output, r.labels);
  if (!o.blurred.empty())
    io::write_image(o.blurred, blur(r.labels));
  std::ostringstream msg;
  msg << n << " voxels (" << double(n) * r.labels.geometry().voxel_volume() << " mm^3) -> " << o.output;
  vasc::logger().info(msg.str());
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Segment_options>();
  app.add_option("IMAGE", o->input, "gray input image")->required();
  app.add_option("LABELS", o->output, "output label image (uint8, 1 = vessel)")->required();
  app.add_option("--ops", o->ops,
                 "operators in order: normalise, crop, contrast, grow, binarize, filter, paint (crop is put first "
                 "when --crop is given, paint before grow when --paint is given)");
  app.add_option("--seed", o->seeds,
                 "seed voxel i,j,k (index of the image at the grow step, i.e. after a crop), optionally "
                 "',imin=V,opening=N'; repeatable");
  app.add_option("--seed-world", o->seeds_world, "seed x,y,z in world mm (LPS), same suffixes; repeatable");
  app.add_option("--alpha", o->p.grow.alpha, "I_min = alpha I(seed) (section 2)");
  app.add_option("--i-min", o->i_min, "I_min for every seed instead of the alpha rule (normalised units)");
  app.add_option("--i-max", o->p.grow.i_max, "I_max (normalised units; section 2: 1.0)");
  app.add_option("--opening", o->p.grow.opening,
                 "leak stopping: opening by reconstruction radius (voxels; 0 = the paper's plain growing)");
  app.add_flag("--auto", o->p.automatic, "automatic seed and range (vesselness, local Otsu), see doc/image.md");
  app.add_option("--auto-scales", o->auto_scales, "vesselness scales for --auto, comma-separated (mm)");
  app.add_option("--normalise", o->normalise, "data (min/max), type (voxel type range), window, percentiles");
  app.add_option("--window", o->window, "LOW,HIGH for --normalise window (image units, e.g. HU)");
  app.add_option("--percentiles", o->percentiles, "LOW,HIGH for --normalise percentiles (percent)");
  app.add_option("--contrast-iterations", o->p.contrast.iterations, "times eq. 2 is applied");
  app.add_option("--crop", o->crop, "voxel box i0,j0,k0,i1,j1,k1 (inclusive, file index order)");
  app.add_option("--crop-world", o->crop_world, "world box x0,y0,z0,x1,y1,z1 (mm)");
  app.add_flag("!--no-shrink", o->shrink, "crop as eq. 1 literally: keep the grid, zero outside");
  app.add_option("--binarize", o->binarize, "eq. 3 interval LOW,HIGH (default: the region growing's range)");
  app.add_option("--filter-iterations", o->p.filter.iterations, "repetitions of the statistical filter's 3 steps");
  app.add_option("--paint", o->paint, "paint file (boxes, spheres, cylinders; see doc/image.md)");
  app.add_flag("!--keep-all-components", o->p.keep_seed_components,
               "keep every component of the result (default: only the 6-connected components holding a grow seed)");
  app.add_option("--blurred", o->blurred, "also write eq. 4 (normalised blur) of the labels as float32 here");
  app.callback([o]() { run(*o); });
}

// --- vasc bench image -------------------------------------------------------------------------------------
struct Bench_options {
  std::string sizes = "256x256x128,512x512x256";
  int repeats = 3;
};

double last_wall_seconds = 0; // best wall-clock time of the last best_seconds call

// Best of `repeats` runs in thread CPU time (the machine is shared: time spent descheduled is not
// the operator's), the best wall-clock time kept beside it.
template <class F>
double best_seconds(int repeats, F&& f) {
  double best = 1e300, best_wall = 1e300;
  for (int r = 0; r < repeats; ++r) {
    Stopwatch w;
    const double c0 = thread_cpu_seconds();
    f();
    best = std::min(best, thread_cpu_seconds() - c0);
    best_wall = std::min(best_wall, w.seconds());
  }
  last_wall_seconds = best_wall;
  return best;
}

volatile double bench_sink = 0;

void bench(const Bench_options& o) {
  std::vector<std::array<std::size_t, 3>> sizes;
  {
    std::string s = o.sizes;
    std::replace(s.begin(), s.end(), ',', ' ');
    std::istringstream in(s);
    std::string w;
    while (in >> w) {
      std::array<std::size_t, 3> d{};
      char x1 = 0, x2 = 0;
      std::istringstream ws(w);
      if (!(ws >> d[0] >> x1 >> d[1] >> x2 >> d[2]) || x1 != 'x' || x2 != 'x')
        throw Invalid_input("--sizes: expected NXxNYxNZ[,...], got '" + w + "'");
      sizes.push_back(d);
    }
  }
  std::cout << "vasc bench image: each operator on one core (no threads, like the scan), best of " << o.repeats
            << " runs in thread CPU time (wall-clock beside it); ratio = operator voxels/s over a one-pass scan of the "
               "same image (same type) in this run\n";
  {
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) == 3)
      std::cout << "load average " << std::fixed << std::setprecision(2) << load[0] << " " << load[1] << " " << load[2]
                << " on " << std::thread::hardware_concurrency() << " hardware threads\n";
  }
  for (const auto& d : sizes) {
    image::Image_geometry g;
    g.dims = d;
    // a vessel-like test image: smooth bright tubes along k on a darker background, plus noise
    image::Image_f im(g);
    std::uint64_t state = 12345;
    for (std::size_t k = 0; k < d[2]; ++k)
      for (std::size_t j = 0; j < d[1]; ++j)
        for (std::size_t i = 0; i < d[0]; ++i) {
          const double u = std::sin(0.11 * double(i)) * std::sin(0.13 * double(j) + 0.02 * double(k));
          state = state * 6364136223846793005ULL + 1442695040888963407ULL;
          const double noise = (double(state >> 40) / double(1 << 24) - 0.5) * 0.1;
          // tubes along k, joined every 64 slices by a slab: one large connected bright region
          const bool bright = u > 0.3 || (k % 64) < 3;
          im(i, j, k) = float(0.3 + 0.5 * (bright ? 1.0 : 0.0) + noise);
        }
    const image::Label_image labels = binarize(im, Binarize_parameters{0.55, 1.0});
    const double n = double(im.size());
    // the float scan reads the 32-bit words as integers so that the sum vectorises (a float sum is
    // a serial dependency chain under the strict FP semantics CGAL needs)
    const double scan_f = best_seconds(o.repeats, [&] {
      std::uint64_t s = 0;
      const auto* p = reinterpret_cast<const std::uint32_t*>(im.data());
      for (std::size_t v = 0; v < im.size(); ++v)
        s += p[v];
      bench_sink = double(s);
    });
    const double scan_f_wall = last_wall_seconds;
    const double scan_u8 = best_seconds(o.repeats, [&] {
      std::uint64_t s = 0;
      const std::uint8_t* p = labels.data();
      for (std::size_t v = 0; v < labels.size(); ++v)
        s += p[v];
      bench_sink = double(s);
    });
    const double scan_u8_wall = last_wall_seconds;
    // cost of a fresh image: allocate and first touch
    const double t_alloc = [&] {
      Stopwatch w;
      std::vector<float>* fresh = new std::vector<float>(im.size());
      (*fresh)[7] = 1.0f;
      const double sec = w.seconds();
      delete fresh;
      return sec;
    }();
    std::cout << "\nimage " << d[0] << "x" << d[1] << "x" << d[2] << " (" << n / 1e6 << " M voxels)\n";
    std::cout << std::left << std::setw(34) << "operator" << std::right << std::setw(14) << "voxels/s" << std::setw(14)
              << "scan voxels/s" << std::setw(9) << "ratio" << std::setw(9) << "target" << std::setw(12) << "wall ratio"
              << "\n";
    auto row = [&](const std::string& name, double seconds, bool u8, double target) {
      const double rate = n / seconds, scan = n / (u8 ? scan_u8 : scan_f);
      const double wall_ratio = (u8 ? scan_u8_wall : scan_f_wall) / last_wall_seconds;
      std::cout << std::left << std::setw(34) << name << std::right << std::scientific << std::setprecision(2)
                << std::setw(14) << rate << std::setw(14) << scan << std::fixed << std::setprecision(3)
                << std::setw(9) << rate / scan << std::setw(9) << target << std::setw(12) << wall_ratio
                << (rate / scan < target ? "  below" : "") << "\n";
    };
    last_wall_seconds = scan_f_wall;
    row("scan float32 (reference)", scan_f, false, 1.0);
    std::cout << "(allocating and zeroing a fresh float image: " << std::fixed << std::setprecision(3) << t_alloc
              << " s, " << std::scientific << std::setprecision(2) << n / t_alloc << " voxels/s)\n";
    last_wall_seconds = scan_u8_wall;
    row("scan uint8 (reference)", scan_u8, true, 1.0);
    // outputs and scratch space are reused between runs (see the allocation line above)
    image::Image_f out_f;
    image::Label_image out_l;
    row("normalise (data min/max)", best_seconds(o.repeats, [&] { normalize(im, out_f, Normalize_parameters{}); }), false, 0.5);
    {
      image::Image_f c = im;
      row("contrast (eq. 2, 1 iteration)", best_seconds(o.repeats, [&] { contrast(c); }), false, 0.5);
    }
    row("binarize (eq. 3)", best_seconds(o.repeats, [&] { binarize(im, out_l, Binarize_parameters{0.55, 1.0}); }), false,
        0.5);
    {
      Crop_parameters cp;
      cp.box.low = {double(d[0] / 4), double(d[1] / 4), double(d[2] / 4)};
      cp.box.high = {double(3 * d[0] / 4), double(3 * d[1] / 4), double(3 * d[2] / 4)};
      row("crop (eq. 1, middle half per axis)", best_seconds(o.repeats, [&] { bench_sink = crop(im, cp)[1]; }), false, 0.5);
    }
    {
      Blur_workspace ws;
      row("blur (eq. 4, normalised)", best_seconds(o.repeats, [&] { blur(im, out_f, Blur_parameters{}, ws); }), false, 0.1);
    }
    {
      image::Label_image l = labels;
      std::vector<std::uint8_t> ws;
      row("statistical filter (3 steps)", best_seconds(o.repeats, [&] {
            std::copy(labels.data(), labels.data() + labels.size(), l.data());
            statistical_filter(l, Statistical_filter_parameters{}, &ws);
          }),
          true, 0.1);
    }
    // region growing: seed at a bright voxel, range [0.55, 1]
    std::size_t seed = g.linear(d[0] / 2, d[1] / 2, 1);
    while (seed < im.size() && labels[seed] == 0)
      ++seed;
    const auto s = g.index_of(seed);
    Region_grow_parameters rp;
    rp.seeds = {Seed{{double(s.i), double(s.j), double(s.k)}, Seed::Units::voxels, {}, {}}};
    rp.i_min = 0.55;
    std::size_t grown = 0;
    Region_grow_result rr;
    const double t_grow = best_seconds(o.repeats, [&] {
      region_grow(im, rp, rr);
      grown = rr.voxels;
    });
    row("region growing (" + std::to_string(int(100.0 * double(grown) / n + 0.5)) + " % of voxels)", t_grow, false,
        0.02);
    rp.opening = 1;
    row("region growing, opening 1", best_seconds(o.repeats, [&] { region_grow(im, rp, rr); }), false, 0.02);
    {
      image::Label_image l = labels;
      Paint_shape sp;
      sp.kind = Paint_shape::Kind::sphere;
      sp.units = Paint_shape::Units::voxels;
      sp.a = {double(d[0] / 2), double(d[1] / 2), double(d[2] / 2)};
      sp.radius = double(std::min(d[0], std::min(d[1], d[2]))) / 2;
      row("paint (sphere, inscribed)", best_seconds(o.repeats, [&] { paint(l, {sp}); }), true, 0.0);
    }
  }
}

void bench_setup(CLI::App& app) {
  auto o = std::make_shared<Bench_options>();
  app.add_option("--sizes", o->sizes, "image sizes NXxNYxNZ, comma-separated (voxels)");
  app.add_option("--repeats", o->repeats, "runs per operator (the best is reported)");
  app.callback([o]() { bench(*o); });
}

} // namespace

VASC_COMMAND("segment", 20, "Segment vessels: normalise, crop, contrast, region growing, binarize, filter, paint (section 2)",
             setup);
VASC_COMMAND("bench image", 20, "Time the image operators (voxels/s beside a plain memory scan)", bench_setup);
