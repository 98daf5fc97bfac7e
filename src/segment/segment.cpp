// A chosen sequence of the section-2 operators.
#include <cgal_vasc/segment/segment.h>

#include <algorithm>
#include <sstream>

namespace cgal_vasc::segment {

using image::Image_f;
using image::Label_image;

const char* operation_name(Operation op) {
  switch (op) {
  case Operation::normalise: return "normalise";
  case Operation::crop: return "crop";
  case Operation::contrast: return "contrast";
  case Operation::grow: return "grow";
  case Operation::binarize: return "binarize";
  case Operation::filter: return "filter";
  case Operation::paint: return "paint";
  }
  return "?";
}

std::vector<Operation> parse_operations(const std::string& text) {
  std::vector<Operation> ops;
  std::string s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  std::string w;
  while (in >> w) {
    if (w == "normalise" || w == "normalize")
      ops.push_back(Operation::normalise);
    else if (w == "crop")
      ops.push_back(Operation::crop);
    else if (w == "contrast" || w == "sharpen")
      ops.push_back(Operation::contrast);
    else if (w == "grow" || w == "region_grow")
      ops.push_back(Operation::grow);
    else if (w == "binarize" || w == "binarise" || w == "threshold")
      ops.push_back(Operation::binarize);
    else if (w == "filter" || w == "statistical")
      ops.push_back(Operation::filter);
    else if (w == "paint")
      ops.push_back(Operation::paint);
    else
      throw Invalid_input("operations: unknown operator '" + w +
                          "' (known: normalise, crop, contrast, grow, binarize, filter, paint)");
  }
  if (ops.empty())
    throw Invalid_input("operations: the list is empty");
  return ops;
}

std::size_t keep_components_containing(Label_image& labels, const std::vector<image::Index3>& voxels) {
  const auto d = labels.dims();
  const std::size_t nx = d[0], ny = d[1], nz = d[2], sx = 1, sy = nx, sz = nx * ny;
  // 2 = kept; BFS over nonzero voxels from the start voxels
  std::vector<std::size_t> stack;
  auto push = [&](std::size_t v) {
    if (labels[v] == 1) {
      labels[v] = 2;
      stack.push_back(v);
    }
  };
  for (auto& x : labels.values()) // nonzero -> 1; kept -> 2 below
    x = x ? 1 : 0;
  for (const auto& s : voxels) {
    if (s.i < 0 || s.j < 0 || s.k < 0 || std::size_t(s.i) >= nx || std::size_t(s.j) >= ny || std::size_t(s.k) >= nz)
      throw Invalid_input("keep_components_containing: voxel (" + std::to_string(s.i) + ", " + std::to_string(s.j) +
                          ", " + std::to_string(s.k) + ") is outside the image");
    const std::size_t v = std::size_t(s.i) + nx * (std::size_t(s.j) + ny * std::size_t(s.k));
    if (labels[v]) {
      push(v);
      continue;
    }
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const long i = s.i + di, j = s.j + dj, k = s.k + dk;
          if (i >= 0 && j >= 0 && k >= 0 && std::size_t(i) < nx && std::size_t(j) < ny && std::size_t(k) < nz)
            push(std::size_t(i) + nx * (std::size_t(j) + ny * std::size_t(k)));
        }
  }
  while (!stack.empty()) {
    const std::size_t v = stack.back();
    stack.pop_back();
    const std::size_t i = v % nx, j = (v / nx) % ny, k = v / sz;
    if (i > 0) push(v - sx);
    if (i + 1 < nx) push(v + sx);
    if (j > 0) push(v - sy);
    if (j + 1 < ny) push(v + sy);
    if (k > 0) push(v - sz);
    if (k + 1 < nz) push(v + sz);
  }
  std::size_t removed = 0;
  for (auto& x : labels.values()) {
    removed += x == 1;
    x = x == 2 ? 1 : 0;
  }
  return removed;
}

Segment_result run_segmentation(const image::Any_image& input, const Segment_parameters& p, Logger& logger) {
  std::vector<Operation> ops = p.operations;
  auto has = [&](Operation o) { return std::find(ops.begin(), ops.end(), o) != ops.end(); };
  if (p.crop && !has(Operation::crop))
    ops.insert(ops.begin(), Operation::crop);
  if (!p.paint.empty() && !has(Operation::paint)) {
    auto at = std::find(ops.begin(), ops.end(), Operation::grow);
    ops.insert(at, Operation::paint);
  }
  Segment_result res;
  // state: a gray image until binarize, then a label image
  Image_f gray;
  bool normalised = false;
  Label_image labels;
  Label_image region; // the last grown region (eq. 3 after a grow only keeps it)
  bool binary = false;
  bool have_gray = false;
  auto need_gray = [&](Operation op) {
    if (binary)
      throw Invalid_input(std::string("segment: '") + operation_name(op) + "' needs a gray image, but the image is binary by then");
  };
  auto say = [&](const std::string& line) {
    res.log.push_back(line);
    logger.verbose(line);
  };
  for (Operation op : ops) {
    switch (op) {
    case Operation::normalise:
      need_gray(op);
      gray = have_gray ? normalize(gray, p.normalize) : normalize(input, p.normalize);
      have_gray = normalised = true;
      say("normalise: intensities to [0, 1]");
      break;
    case Operation::crop: {
      if (!p.crop)
        throw Invalid_input("segment: 'crop' needs a box (--crop or --crop-world)");
      if (binary)
        labels = crop(labels, *p.crop);
      else {
        if (!have_gray) {
          gray = image::to_float(input);
          have_gray = true;
        }
        gray = crop(gray, *p.crop);
      }
      const auto& d = binary ? labels.dims() : gray.dims();
      say("crop: " + std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]) + " voxels");
      break;
    }
    case Operation::contrast:
      need_gray(op);
      if (!have_gray) {
        gray = image::to_float(input);
        have_gray = true;
      }
      contrast(gray, p.contrast);
      say("contrast: eq. 2 applied " + std::to_string(p.contrast.iterations) + " time(s)");
      break;
    case Operation::paint:
      if (binary)
        res.painted += paint(labels, p.paint);
      else {
        if (!have_gray) {
          gray = image::to_float(input);
          have_gray = true;
        }
        res.painted += paint(gray, p.paint);
      }
      say("paint: " + std::to_string(p.paint.size()) + " shape(s)");
      break;
    case Operation::grow: {
      need_gray(op);
      if (!have_gray) {
        gray = image::to_float(input);
        have_gray = true;
      }
      Region_grow_parameters gp = p.grow;
      if (p.automatic) {
        const Auto_seed_result a = auto_seed(gray, p.auto_seed);
        res.automatic = a;
        gp.seeds = {Seed{{double(a.seed.i), double(a.seed.j), double(a.seed.k)}, Seed::Units::voxels, {}, {}}};
        gp.i_min = a.i_min;
        gp.i_max = a.i_max;
        std::ostringstream o;
        o << "automatic seed: voxel (" << a.seed.i << ", " << a.seed.j << ", " << a.seed.k << "), vesselness "
          << a.vesselness << " at scale " << a.scale << " mm, range [" << a.i_min << ", " << a.i_max << "]";
        say(o.str());
      } else if (gp.seeds.empty())
        throw Invalid_input("segment: region growing needs a seed (--seed / --seed-world) or --auto");
      Region_grow_result g = region_grow(gray, gp);
      gray = masked(gray, g.region);
      std::ostringstream o;
      o << "grow: " << g.voxels << " voxels from " << g.seeds.size() << " seed(s), range [" << g.min_i_min << ", "
        << g.i_max << "]";
      say(o.str());
      region = std::move(g.region);
      g.region = Label_image();
      res.grow = std::move(g);
      break;
    }
    case Operation::binarize: {
      need_gray(op);
      if (!have_gray) {
        gray = image::to_float(input);
        have_gray = true;
      }
      Binarize_parameters bp;
      if (p.binarize)
        bp = *p.binarize;
      else if (res.grow)
        bp = {res.grow->min_i_min, res.grow->i_max};
      labels = binarize(gray, bp);
      if (!p.binarize && res.grow && region.dims() == labels.dims()) // I2 = 0 outside must stay out
        for (std::size_t v = 0; v < labels.size(); ++v)
          labels[v] = std::uint8_t(labels[v] & region[v]);
      binary = true;
      say("binarize: [" + std::to_string(bp.i_min) + ", " + std::to_string(bp.i_max) + "]");
      break;
    }
    case Operation::filter: {
      if (!binary)
        throw Invalid_input("segment: the statistical filter needs a binary image: put 'binarize' before 'filter'");
      res.filter = statistical_filter(labels, p.filter);
      say("filter: +" + std::to_string(res.filter.filled) + " -" + std::to_string(res.filter.removed) + " +" +
          std::to_string(res.filter.bridged) + " voxels (steps 1, 2, 3)");
      break;
    }
    }
  }
  (void)normalised;
  if (!binary) {
    if (!have_gray)
      gray = image::to_float(input);
    Binarize_parameters bp;
    if (res.grow)
      bp = {res.grow->min_i_min, res.grow->i_max};
    labels = binarize(gray, bp);
    if (res.grow && region.dims() == labels.dims())
      for (std::size_t v = 0; v < labels.size(); ++v)
        labels[v] = std::uint8_t(labels[v] & region[v]);
    say("binarize (implicit, the output is a label image): [" + std::to_string(bp.i_min) + ", " +
        std::to_string(bp.i_max) + "]");
  }
  for (std::size_t v = 0; v < labels.size(); ++v)
    labels[v] = labels[v] ? 1 : 0;
  if (p.keep_seed_components && res.grow && region.dims() == labels.dims()) {
    std::vector<image::Index3> voxels;
    for (const auto& s : res.grow->seeds)
      voxels.push_back(s.voxel);
    res.dropped = keep_components_containing(labels, voxels);
    say("keep the seeds' components: -" + std::to_string(res.dropped) + " voxels");
  }
  res.labels = std::move(labels);
  return res;
}

} // namespace cgal_vasc::segment
