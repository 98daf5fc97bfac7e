// Seeded 6-connected region growing (section 2), as a scan-line flood fill.
#include <cgal_vasc/segment/region_grow.h>

#include <cmath>
#include <sstream>

namespace cgal_vasc::segment {

using image::Image_f;
using image::Index3;
using image::Label_image;

namespace {
std::string describe(const Seed& s) {
  std::ostringstream o;
  o << "(" << s.position[0] << ", " << s.position[1] << ", " << s.position[2] << ") "
    << (s.units == Seed::Units::mm ? "mm" : "voxels");
  return o.str();
}
} // namespace

Index3 seed_voxel(const image::Image_geometry& g, const Seed& s, std::size_t number) {
  for (double x : s.position)
    if (!std::isfinite(x))
      throw Invalid_input("region growing: seed " + std::to_string(number + 1) + " is not finite");
  Index3 p;
  if (s.units == Seed::Units::mm)
    p = g.nearest_index(s.position);
  else
    p = {std::int64_t(std::llround(s.position[0])), std::int64_t(std::llround(s.position[1])),
         std::int64_t(std::llround(s.position[2]))};
  if (!g.contains(p))
    throw Invalid_input("region growing: seed " + std::to_string(number + 1) + " at " + describe(s) + " is voxel (" +
                        std::to_string(p.i) + ", " + std::to_string(p.j) + ", " + std::to_string(p.k) +
                        "), outside the image of " + std::to_string(g.nx()) + "x" + std::to_string(g.ny()) + "x" +
                        std::to_string(g.nz()) + " voxels");
  return p;
}

std::size_t flood_fill_range(const Image_f& im, const std::vector<std::size_t>& starts, float lo, float hi,
                             Label_image& visited) {
  const auto& g = im.geometry();
  const std::size_t nx = g.nx(), ny = g.ny(), nz = g.nz(), plane = nx * ny;
  const float* I = im.data();
  std::uint8_t* vis = visited.data();
  auto ok = [&](std::size_t v) { return vis[v] == 0 && I[v] >= lo && I[v] <= hi; };
  std::vector<std::size_t> stack(starts.begin(), starts.end());
  std::size_t added = 0;
  while (!stack.empty()) {
    const std::size_t v = stack.back();
    stack.pop_back();
    if (!ok(v))
      continue;
    const std::size_t row = v - v % nx; // linear index of (0, j, k)
    const std::size_t rk = row / plane, rj = (row % plane) / nx;
    std::size_t l = v - row, r = l;
    while (l > 0 && ok(row + l - 1))
      --l;
    while (r + 1 < nx && ok(row + r + 1))
      ++r;
    for (std::size_t i = l; i <= r; ++i)
      vis[row + i] = 1;
    added += r - l + 1;
    // the four neighbouring rows: push the first voxel of every run of candidates
    const std::size_t nbr[4] = {rj > 0 ? row - nx : std::size_t(-1), rj + 1 < ny ? row + nx : std::size_t(-1),
                                rk > 0 ? row - plane : std::size_t(-1), rk + 1 < nz ? row + plane : std::size_t(-1)};
    for (std::size_t q : nbr) {
      if (q == std::size_t(-1))
        continue;
      bool in_run = false;
      for (std::size_t i = l; i <= r; ++i) {
        const bool c = ok(q + i);
        if (c && !in_run)
          stack.push_back(q + i);
        in_run = c;
      }
    }
  }
  return added;
}

Region_grow_result region_grow(const Image_f& im, const Region_grow_parameters& p) {
  if (im.empty())
    throw Invalid_input("region growing: the image is empty");
  if (p.seeds.empty())
    throw Invalid_input("region growing: no seed given");
  if (!std::isfinite(p.alpha) || p.alpha < 0)
    throw Invalid_input("region growing: alpha must be a finite number >= 0");
  if (std::isnan(p.i_max) || (p.i_min && std::isnan(*p.i_min)))
    throw Invalid_input("region growing: the intensity range is NaN");
  const auto& g = im.geometry();
  Region_grow_result res;
  res.region = Label_image(g, 0);
  res.i_max = p.i_max;
  res.min_i_min = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < p.seeds.size(); ++s) {
    Seed_report rep;
    rep.voxel = seed_voxel(g, p.seeds[s], s);
    const std::size_t v = g.linear(rep.voxel);
    rep.value = im[v];
    rep.i_min = p.i_min ? *p.i_min : p.alpha * rep.value;
    rep.i_max = p.i_max;
    const std::string where = "region growing: seed " + std::to_string(s + 1) + " at voxel (" +
                              std::to_string(rep.voxel.i) + ", " + std::to_string(rep.voxel.j) + ", " +
                              std::to_string(rep.voxel.k) + ") has intensity " + std::to_string(rep.value);
    if (!std::isfinite(rep.value))
      throw Invalid_input(where + ", not a finite number");
    if (!p.i_min && !(rep.value > 0))
      throw Invalid_input(where + ": with I_min = alpha I(seed) the range would start at " +
                          std::to_string(rep.i_min) + " and take the whole image (is the seed in the background?)");
    if (!(rep.value >= rep.i_min && rep.value <= rep.i_max))
      throw Invalid_input(where + ", outside its range [" + std::to_string(rep.i_min) + ", " +
                          std::to_string(rep.i_max) + "]");
    rep.voxels = flood_fill_range(im, {v}, float(rep.i_min), float(rep.i_max), res.region);
    res.voxels += rep.voxels;
    res.min_i_min = std::min(res.min_i_min, rep.i_min);
    res.seeds.push_back(rep);
  }
  return res;
}

Image_f masked(const Image_f& im, const Label_image& region) {
  if (im.dims() != region.dims())
    throw Invalid_input("masked: image and region have different dimensions");
  Image_f out(im.geometry());
  for (std::size_t v = 0; v < im.size(); ++v)
    out[v] = region[v] ? im[v] : 0.0f;
  return out;
}

} // namespace cgal_vasc::segment
