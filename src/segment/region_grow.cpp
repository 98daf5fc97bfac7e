// Seeded 6-connected region growing (section 2), as a scan-line flood fill.
#include <cgal_vasc/segment/region_grow.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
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

namespace {
// 6-neighbour erosion of a 0/1 mask, in place (outside the image counts as 0).
void erode6(std::vector<std::uint8_t>& m, std::vector<std::uint8_t>& tmp, const image::Image_geometry& g) {
  const std::size_t nx = g.nx(), ny = g.ny(), nz = g.nz(), plane = nx * ny;
  tmp.assign(m.size(), 0);
  for (std::size_t k = 1; k + 1 < nz; ++k)
    for (std::size_t j = 1; j + 1 < ny; ++j) {
      // One row pointer per neighbour row (s[i - nx] would add a wrapped size_t to the pointer:
      // undefined behaviour, UBSan pointer-overflow).
      const std::uint8_t* s = m.data() + k * plane + j * nx;
      const std::uint8_t *s_south = s - nx, *s_north = s + nx, *s_below = s - plane, *s_above = s + plane;
      std::uint8_t* d = tmp.data() + k * plane + j * nx;
      for (std::size_t i = 1; i + 1 < nx; ++i)
        d[i] = std::uint8_t(s[i] & s[i - 1] & s[i + 1] & s_south[i] & s_north[i] & s_below[i] & s_above[i]);
    }
  m.swap(tmp);
}

// Opening by reconstruction from one seed: returns voxels added to `region`.
std::size_t grow_with_opening(const Image_f& im, std::size_t seed, float lo, float hi, int r, Label_image& region,
                              const std::string& where) {
  const auto& g = im.geometry();
  const std::size_t n = im.size();
  std::vector<std::uint8_t> mask(n), eroded, tmp;
  const float* I = im.data();
  for (std::size_t v = 0; v < n; ++v)
    mask[v] = std::uint8_t((I[v] >= lo) & (I[v] <= hi) & (region[v] == 0));
  eroded = mask;
  for (int t = 0; t < r; ++t)
    erode6(eroded, tmp, g);
  // the seed may sit near the wall: start from the eroded voxels within r (L1) of it
  std::vector<std::size_t> starts;
  const Index3 s = g.index_of(seed);
  for (std::int64_t dk = -r; dk <= r; ++dk)
    for (std::int64_t dj = -r; dj <= r; ++dj)
      for (std::int64_t di = -r; di <= r; ++di) {
        const Index3 q{s.i + di, s.j + dj, s.k + dk};
        if (std::abs(di) + std::abs(dj) + std::abs(dk) <= r && g.contains(q) && eroded[g.linear(q)])
          starts.push_back(g.linear(q));
      }
  if (starts.empty())
    throw Invalid_input(where + ": no voxel within " + std::to_string(r) +
                        " voxels of it survives the opening (the structure is thinner than the opening)");
  // grow in the eroded mask: an image that is 1 in the eroded mask, 0 elsewhere
  Image_f core(g, 0.0f);
  for (std::size_t v = 0; v < n; ++v)
    core[v] = eroded[v] ? 1.0f : 0.0f;
  Label_image grown(g, 0);
  flood_fill_range(core, starts, 0.5f, 1.5f, grown);
  // geodesic dilation by r steps inside the mask
  const std::size_t nx = g.nx(), ny = g.ny(), nz = g.nz(), plane = nx * ny;
  std::vector<std::size_t> front, next;
  for (std::size_t v = 0; v < n; ++v)
    if (grown[v])
      front.push_back(v);
  for (int t = 0; t < r; ++t) {
    next.clear();
    for (std::size_t v : front) {
      const std::size_t i = v % nx, j = (v / nx) % ny, k = v / plane;
      const std::size_t nb[6] = {i > 0 ? v - 1 : v, i + 1 < nx ? v + 1 : v, j > 0 ? v - nx : v,
                                 j + 1 < ny ? v + nx : v, k > 0 ? v - plane : v, k + 1 < nz ? v + plane : v};
      for (std::size_t q : nb)
        if (!grown[q] && mask[q]) {
          grown[q] = 1;
          next.push_back(q);
        }
    }
    front.swap(next);
  }
  std::size_t added = 0;
  for (std::size_t v = 0; v < n; ++v)
    if (grown[v] && !region[v]) {
      region[v] = 1;
      ++added;
    }
  return added;
}
} // namespace

Region_grow_result region_grow(const Image_f& im, const Region_grow_parameters& p) {
  Region_grow_result res;
  region_grow(im, p, res);
  return res;
}

void region_grow(const Image_f& im, const Region_grow_parameters& p, Region_grow_result& res) {
  if (im.empty())
    throw Invalid_input("region growing: the image is empty");
  if (p.seeds.empty())
    throw Invalid_input("region growing: no seed given");
  if (p.opening < 0 || p.opening > 32)
    throw Invalid_input("region growing: the opening must be in 0..32 voxels, got " + std::to_string(p.opening));
  if (!std::isfinite(p.alpha) || p.alpha < 0)
    throw Invalid_input("region growing: alpha must be a finite number >= 0");
  if (std::isnan(p.i_max) || (p.i_min && std::isnan(*p.i_min)))
    throw Invalid_input("region growing: the intensity range is NaN");
  const auto& g = im.geometry();
  if (res.region.dims() != g.dims)
    res.region = Label_image(g, 0);
  else {
    res.region.set_placement(g.spacing, g.origin, g.direction);
    std::fill(res.region.values().begin(), res.region.values().end(), std::uint8_t(0));
  }
  res.seeds.clear();
  res.voxels = 0;
  res.i_max = p.i_max;
  res.min_i_min = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < p.seeds.size(); ++s) {
    Seed_report rep;
    rep.voxel = seed_voxel(g, p.seeds[s], s);
    const std::size_t v = g.linear(rep.voxel);
    rep.value = im[v];
    const Seed& seed = p.seeds[s];
    const bool explicit_min = seed.i_min || p.i_min;
    rep.i_min = seed.i_min ? *seed.i_min : (p.i_min ? *p.i_min : p.alpha * rep.value);
    const int opening = seed.opening ? *seed.opening : p.opening;
    if (opening < 0 || opening > 32)
      throw Invalid_input("region growing: the opening must be in 0..32 voxels, got " + std::to_string(opening));
    rep.i_max = p.i_max;
    const std::string where = "region growing: seed " + std::to_string(s + 1) + " at voxel (" +
                              std::to_string(rep.voxel.i) + ", " + std::to_string(rep.voxel.j) + ", " +
                              std::to_string(rep.voxel.k) + ") has intensity " + std::to_string(rep.value);
    if (!std::isfinite(rep.value))
      throw Invalid_input(where + ", not a finite number");
    if (!explicit_min && !(rep.value > 0))
      throw Invalid_input(where + ": with I_min = alpha I(seed) the range would start at " +
                          std::to_string(rep.i_min) + " and take the whole image (is the seed in the background?)");
    if (!(rep.value >= rep.i_min && rep.value <= rep.i_max))
      throw Invalid_input(where + ", outside its range [" + std::to_string(rep.i_min) + ", " +
                          std::to_string(rep.i_max) + "]");
    if (res.region[v])
      rep.voxels = 0; // inside an earlier seed's region
    else if (opening > 0)
      rep.voxels = grow_with_opening(im, v, float(rep.i_min), float(rep.i_max), opening, res.region, where);
    else
      rep.voxels = flood_fill_range(im, {v}, float(rep.i_min), float(rep.i_max), res.region);
    res.voxels += rep.voxels;
    res.min_i_min = std::min(res.min_i_min, rep.i_min);
    res.seeds.push_back(rep);
  }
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
