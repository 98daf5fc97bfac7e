// The smoothing kernel on flat arrays (section 3.2) and the default instantiation.
#include <cgal_vasc/smooth/smooth_surface.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace cgal_vasc::smooth {

void check_parameters(const Smoothing_parameters& p) {
  auto bad = [](const std::string& what) { throw Invalid_input("smoothing parameters: " + what); };
  if (!std::isfinite(p.lambda) || p.lambda <= 0 || p.lambda >= 1)
    bad("lambda must be in (0, 1), got " + std::to_string(p.lambda));
  if (p.scheme == Smoothing_scheme::taubin && (!std::isfinite(p.mu) || p.mu >= -p.lambda || p.mu <= -1))
    bad("mu must satisfy -1 < mu < -lambda (eq. 8), got " + std::to_string(p.mu));
  if (p.iterations < 0 || p.iterations > 100000)
    bad("iterations must be in [0, 100000], got " + std::to_string(p.iterations));
  if (!std::isfinite(p.sphere_scale_lambda) || p.sphere_scale_lambda < 0 || p.sphere_scale_lambda > 10)
    bad("sphere_scale_lambda must be in [0, 10], got " + std::to_string(p.sphere_scale_lambda));
  if (!std::isfinite(p.sphere_scale_mu) || p.sphere_scale_mu < 0 || p.sphere_scale_mu > 10)
    bad("sphere_scale_mu must be in [0, 10], got " + std::to_string(p.sphere_scale_mu));
  if (p.sphere_exclude_rings < 1 || p.sphere_exclude_rings > 8)
    bad("sphere_exclude_rings must be in [1, 8], got " + std::to_string(p.sphere_exclude_rings));
  if (!std::isfinite(p.sphere_skin_rel) || p.sphere_skin_rel <= 0 || p.sphere_skin_rel > 10)
    bad("sphere_skin_rel must be in (0, 10], got " + std::to_string(p.sphere_skin_rel));
}

namespace {

struct Sphere_lists {
  // Candidates of vertex i: items[first[i] .. last[i]) (lists are written in cell order, not i order).
  std::vector<std::uint32_t> first, last;
  std::vector<std::uint32_t> items;
  std::vector<double> reference_xyz; // positions at the last build
  double skin = 0;
};

// Points sorted by grid cell, with their vertex id: the candidate scan reads them contiguously.
struct Sorted_point {
  double x, y, z;
  std::uint32_t id;
};

// Buffers kept across rebuilds (no allocation after the first build) and the static exclusion
// lists (the `rings`-ring of each vertex, computed once: the connectivity does not change).
struct Sphere_workspace {
  std::vector<std::uint32_t> exclude_offsets, exclude;
  std::vector<double> radius;
  std::vector<std::uint32_t> cell_of, cell_start, fill, stamp;
  std::vector<Sorted_point> sorted;
};

// The `rings`-ring of every vertex that feels the sphere term (BFS over the 1-ring CSR), once.
void build_exclusion_lists(const Smoothing_arrays& a, int rings, Sphere_workspace& w) {
  const std::size_t n = a.size();
  w.exclude_offsets.assign(n + 1, 0);
  w.exclude.clear();
  std::vector<std::uint32_t> stamp(n, 0), bfs;
  std::uint32_t generation = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (a.mode[i] == 0 || a.mode[i] == 2) {
      ++generation;
      bfs.clear();
      bfs.push_back(static_cast<std::uint32_t>(i));
      stamp[i] = generation;
      std::size_t begin = 0;
      for (int r = 0; r < rings; ++r) {
        const std::size_t end = bfs.size();
        for (std::size_t b = begin; b < end; ++b) {
          const auto v = bfs[b];
          for (auto k = a.ring_offsets[v]; k < a.ring_offsets[v + 1]; ++k) {
            const auto j = a.ring[k];
            if (stamp[j] != generation) {
              stamp[j] = generation;
              bfs.push_back(j);
            }
          }
        }
        begin = end;
      }
      w.exclude.insert(w.exclude.end(), bfs.begin(), bfs.end()); // i itself included
    }
    w.exclude_offsets[i + 1] = static_cast<std::uint32_t>(w.exclude.size());
  }
}

// Builds, for every moving vertex i, the list of vertices j not within `rings` rings of i with
// |x_j - x_i| < r_i + skin, r_i = longest 1-ring edge at i. Uniform grid (counting sort of the
// points by cell into a contiguous array), vertices visited in cell order so that the cells they
// scan are still in cache; one contiguous run of points per grid row of the query box.
void build_sphere_lists(const Smoothing_arrays& a, double skin, Sphere_lists& out, Sphere_workspace& w) {
  const std::size_t n = a.size();
  const double* x = a.xyz.data();
  w.radius.resize(n);
  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  double hi[3] = {-lo[0], -lo[0], -lo[0]};
  double sum_r = 0;
  std::size_t n_r = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double m = 0;
    for (auto k = a.ring_offsets[i]; k < a.ring_offsets[i + 1]; ++k) {
      const std::size_t j = a.ring[k];
      const double dx = x[3 * j] - x[3 * i], dy = x[3 * j + 1] - x[3 * i + 1], dz = x[3 * j + 2] - x[3 * i + 2];
      m = std::max(m, dx * dx + dy * dy + dz * dz);
    }
    w.radius[i] = std::sqrt(m) + skin;
    if (a.mode[i] == 0 || a.mode[i] == 2) {
      sum_r += w.radius[i];
      ++n_r;
    }
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], x[3 * i + d]);
      hi[d] = std::max(hi[d], x[3 * i + d]);
    }
  }
  out.first.assign(n, 0);
  out.last.assign(n, 0);
  out.items.clear();
  out.reference_xyz = a.xyz;
  out.skin = skin;
  if (n == 0 || n_r == 0)
    return;
  // Cell size: the mean search radius, enlarged so that the grid has at most ~16 cells per vertex.
  double extent[3];
  for (int d = 0; d < 3; ++d)
    extent[d] = std::max(hi[d] - lo[d], 1e-300);
  double h = sum_r / double(n_r);
  const double volume_per_cell = extent[0] * extent[1] * extent[2] / (16.0 * double(n));
  h = std::max({h, std::cbrt(volume_per_cell), 1e-300});
  const double inv_h = 1.0 / h;
  std::size_t dims[3];
  for (int d = 0; d < 3; ++d)
    dims[d] = std::min<std::size_t>(std::size_t(extent[d] * inv_h) + 1, 1u << 20);
  const std::size_t cells = dims[0] * dims[1] * dims[2];
  auto cell_coord = [&](double v, int d) {
    const double c = (v - lo[d]) * inv_h;
    return std::min<std::size_t>(c <= 0 ? 0 : std::size_t(c), dims[d] - 1);
  };
  w.cell_of.resize(n);
  w.cell_start.assign(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t c = (cell_coord(x[3 * i + 2], 2) * dims[1] + cell_coord(x[3 * i + 1], 1)) * dims[0] +
                          cell_coord(x[3 * i], 0);
    w.cell_of[i] = static_cast<std::uint32_t>(c);
    ++w.cell_start[c + 1];
  }
  for (std::size_t c = 0; c < cells; ++c)
    w.cell_start[c + 1] += w.cell_start[c];
  w.sorted.resize(n);
  w.fill.assign(w.cell_start.begin(), w.cell_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    w.sorted[w.fill[w.cell_of[i]]++] = {x[3 * i], x[3 * i + 1], x[3 * i + 2], static_cast<std::uint32_t>(i)};
  if (w.stamp.size() != n)
    w.stamp.assign(n, 0);
  std::uint32_t generation = 0;
  const Sorted_point* sp = w.sorted.data();
  std::uint32_t* stamp = w.stamp.data();
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t i = sp[s].id;
    if (a.mode[i] != 0 && a.mode[i] != 2)
      continue; // fixed and rim vertices do not feel the sphere term
    if (++generation == 0) {
      std::fill(w.stamp.begin(), w.stamp.end(), 0);
      generation = 1;
    }
    for (auto k = w.exclude_offsets[i]; k < w.exclude_offsets[i + 1]; ++k)
      stamp[w.exclude[k]] = generation;
    out.first[i] = static_cast<std::uint32_t>(out.items.size());
    const double R = w.radius[i], R2 = R * R;
    const double xi = sp[s].x, yi = sp[s].y, zi = sp[s].z;
    const std::size_t c0 = cell_coord(xi - R, 0), c1 = cell_coord(xi + R, 0);
    const std::size_t d0 = cell_coord(yi - R, 1), d1 = cell_coord(yi + R, 1);
    const std::size_t e0 = cell_coord(zi - R, 2), e1 = cell_coord(zi + R, 2);
    for (std::size_t e = e0; e <= e1; ++e)
      for (std::size_t d = d0; d <= d1; ++d) {
        const std::size_t row = (e * dims[1] + d) * dims[0];
        const std::uint32_t kb = w.cell_start[row + c0], ke = w.cell_start[row + c1 + 1];
        for (std::uint32_t k = kb; k < ke; ++k) {
          const double dx = sp[k].x - xi, dy = sp[k].y - yi, dz = sp[k].z - zi;
          if (dx * dx + dy * dy + dz * dz < R2 && stamp[sp[k].id] != generation)
            out.items.push_back(sp[k].id);
        }
      }
    out.last[i] = static_cast<std::uint32_t>(out.items.size());
  }
}

// One Jacobi step: out = x + c dx(x) (+ |c| s R(x)), with constraints. Returns the max squared
// displacement from the sphere lists' reference positions (0 when there are no lists).
struct Step_result {
  double max_drift2 = 0;
  std::size_t interactions = 0;
  std::size_t vertices_with_interactions = 0;
};

template <bool inverse_distance, int sphere_mode>
Step_result step(const Smoothing_arrays& a, const double* x, double* out, double c, double s,
                 const Sphere_lists* lists) {
  const std::size_t n = a.size();
  Step_result result;
  const double abs_c = std::abs(c);
  for (std::size_t i = 0; i < n; ++i) {
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    const auto mode = a.mode[i];
    if (mode == 1) {
      out[3 * i] = xi;
      out[3 * i + 1] = yi;
      out[3 * i + 2] = zi;
      continue;
    }
    double ax = 0, ay = 0, az = 0, sw = 0, max_l2 = 0;
    for (auto k = a.stencil_offsets[i]; k < a.stencil_offsets[i + 1]; ++k) {
      const std::size_t j = a.stencil[k];
      const double dx = x[3 * j] - xi, dy = x[3 * j + 1] - yi, dz = x[3 * j + 2] - zi;
      double w = 1.0;
      if constexpr (inverse_distance || sphere_mode != 0) {
        const double l2 = dx * dx + dy * dy + dz * dz;
        max_l2 = std::max(max_l2, l2);
        if constexpr (inverse_distance) {
          if (l2 == 0)
            continue; // a coincident neighbour pulls nowhere
          w = 1.0 / std::sqrt(l2);
        }
      }
      ax += w * dx;
      ay += w * dy;
      az += w * dz;
      sw += w;
    }
    double mx = 0, my = 0, mz = 0;
    if (sw > 0) {
      mx = c * ax / sw;
      my = c * ay / sw;
      mz = c * az / sw;
    }
    if constexpr (sphere_mode != 0) {
      if (lists && s > 0 && lists->first[i] != lists->last[i]) {
        const double r = std::sqrt(max_l2);
        double rx = 0, ry = 0, rz = 0, rw = 0;
        std::size_t active = 0;
        for (auto k = lists->first[i]; k < lists->last[i]; ++k) {
          const std::size_t j = lists->items[k];
          const double dx = xi - x[3 * j], dy = yi - x[3 * j + 1], dz = zi - x[3 * j + 2];
          const double d2 = dx * dx + dy * dy + dz * dz;
          if (d2 >= max_l2 || d2 == 0)
            continue;
          const double d = std::sqrt(d2);
          const double w = 1.0 / d;
          ++active;
          rw += w;
          if constexpr (sphere_mode == 1) { // repulsion: (r - d) along (x_i - x_j)/d
            const double f = w * (r - d) / d;
            rx += f * dx;
            ry += f * dy;
            rz += f * dz;
          } else { // attraction: the extra points averaged into dx (literal reading)
            rx -= w * dx;
            ry -= w * dy;
            rz -= w * dz;
          }
        }
        if (active > 0) {
          result.interactions += active;
          ++result.vertices_with_interactions;
          const double f = (sphere_mode == 1 ? abs_c : c) * s / rw;
          mx += f * rx;
          my += f * ry;
          mz += f * rz;
        }
      }
    }
    if (mode == 2) { // within the cap plane
      const double nx = a.axis[3 * i], ny = a.axis[3 * i + 1], nz = a.axis[3 * i + 2];
      const double t = mx * nx + my * ny + mz * nz;
      mx -= t * nx;
      my -= t * ny;
      mz -= t * nz;
    } else if (mode == 3) { // rim: smoothed along the rim polyline, kept in the cap plane
      const double nx = a.axis[3 * i], ny = a.axis[3 * i + 1], nz = a.axis[3 * i + 2];
      if (nx != 0 || ny != 0 || nz != 0) {
        const double t = mx * nx + my * ny + mz * nz;
        mx -= t * nx;
        my -= t * ny;
        mz -= t * nz;
      } else { // no cap plane: along the rim tangent
        const std::size_t p = a.stencil[a.stencil_offsets[i]], q = a.stencil[a.stencil_offsets[i] + 1];
        const double tx = x[3 * q] - x[3 * p], ty = x[3 * q + 1] - x[3 * p + 1], tz = x[3 * q + 2] - x[3 * p + 2];
        const double tt = tx * tx + ty * ty + tz * tz;
        const double proj = tt > 0 ? (mx * tx + my * ty + mz * tz) / tt : 0.0;
        mx = proj * tx;
        my = proj * ty;
        mz = proj * tz;
      }
    }
    out[3 * i] = xi + mx;
    out[3 * i + 1] = yi + my;
    out[3 * i + 2] = zi + mz;
    if (lists) {
      const double* r = lists->reference_xyz.data() + 3 * i;
      const double dx = out[3 * i] - r[0], dy = out[3 * i + 1] - r[1], dz = out[3 * i + 2] - r[2];
      result.max_drift2 = std::max(result.max_drift2, dx * dx + dy * dy + dz * dz);
    }
  }
  return result;
}

Step_result dispatch_step(const Smoothing_arrays& a, const double* x, double* out, double c, double s,
                          const Smoothing_parameters& p, const Sphere_lists* lists) {
  const bool inv = p.weights == Edge_weights::inverse_distance;
  switch (p.sphere) {
  case Sphere_term::off:
    return inv ? step<true, 0>(a, x, out, c, 0, nullptr) : step<false, 0>(a, x, out, c, 0, nullptr);
  case Sphere_term::repulsion:
    return inv ? step<true, 1>(a, x, out, c, s, lists) : step<false, 1>(a, x, out, c, s, lists);
  case Sphere_term::attraction:
    return inv ? step<true, 2>(a, x, out, c, s, lists) : step<false, 2>(a, x, out, c, s, lists);
  }
  return {};
}

} // namespace

void smooth_arrays(Smoothing_arrays& a, const Smoothing_parameters& p, Smoothing_statistics& st, Logger& logger) {
  check_parameters(p);
  const std::size_t n = a.size();
  if (a.ring_offsets.size() != n + 1 || a.stencil_offsets.size() != n + 1 || a.mode.size() != n ||
      a.axis.size() != 3 * n)
    throw Invalid_input("smooth_arrays: inconsistent array sizes");
  Stopwatch clock;
  const std::vector<double> initial = a.xyz;
  std::vector<double> buffer(a.xyz.size());
  const bool sphere = p.sphere != Sphere_term::off &&
                      (p.sphere_scale_lambda > 0 || (p.scheme == Smoothing_scheme::taubin && p.sphere_scale_mu > 0));
  Sphere_lists lists;
  Sphere_workspace workspace;
  double skin = 0;
  if (sphere) {
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (auto k = a.ring_offsets[i]; k < a.ring_offsets[i + 1]; ++k) {
        const std::size_t j = a.ring[k];
        const double dx = a.xyz[3 * j] - a.xyz[3 * i], dy = a.xyz[3 * j + 1] - a.xyz[3 * i + 1],
                     dz = a.xyz[3 * j + 2] - a.xyz[3 * i + 2];
        sum += std::sqrt(dx * dx + dy * dy + dz * dz);
        ++count;
      }
    skin = p.sphere_skin_rel * (count ? sum / double(count) : 1.0);
  }
  auto rebuild = [&]() {
    Stopwatch sw;
    build_sphere_lists(a, skin, lists, workspace);
    ++st.sphere_rebuilds;
    st.sphere_candidates = lists.items.size();
    st.sphere_seconds += sw.seconds();
  };
  if (sphere && skin > 0) {
    Stopwatch sw;
    build_exclusion_lists(a, p.sphere_exclude_rings, workspace);
    st.sphere_seconds += sw.seconds();
    rebuild();
  }
  const Sphere_lists* lp = (sphere && skin > 0) ? &lists : nullptr;
  const int steps_per_iteration = p.scheme == Smoothing_scheme::taubin ? 2 : 1;
  for (int it = 0; it < p.iterations; ++it) {
    for (int s = 0; s < steps_per_iteration; ++s) {
      const double c = s == 0 ? p.lambda : p.mu;
      const double scale = s == 0 ? p.sphere_scale_lambda : p.sphere_scale_mu;
      const auto r = dispatch_step(a, a.xyz.data(), buffer.data(), c, scale, p, lp);
      a.xyz.swap(buffer);
      ++st.steps;
      st.sphere_interactions += r.interactions;
      st.sphere_vertices_last = r.vertices_with_interactions;
      // Verlet criterion: lists stay exact while every vertex moved less than skin/4 since the
      // build (a pair's distance and the radius r_i each change by at most twice that).
      if (lp && 4.0 * std::sqrt(r.max_drift2) > skin)
        rebuild();
    }
    ++st.iterations;
    logger.progress("smoothing", std::uint64_t(it + 1), std::uint64_t(p.iterations));
  }
  logger.progress_end();
  double sum = 0, mx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = a.xyz[3 * i] - initial[3 * i], dy = a.xyz[3 * i + 1] - initial[3 * i + 1],
                 dz = a.xyz[3 * i + 2] - initial[3 * i + 2];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    sum += d;
    mx = std::max(mx, d);
  }
  st.max_displacement = mx;
  st.mean_displacement = n ? sum / double(n) : 0.0;
  st.seconds = clock.seconds();
}

void reference_taubin_uniform(std::vector<double>& xyz, const std::vector<std::uint32_t>& offsets,
                              const std::vector<std::uint32_t>& neighbours, double lambda, double mu,
                              int iterations) {
  const std::size_t n = xyz.size() / 3;
  std::vector<double> out(xyz.size());
  for (int it = 0; it < iterations; ++it)
    for (int s = 0; s < 2; ++s) {
      const double c = s == 0 ? lambda : mu;
      const double* x = xyz.data();
      for (std::size_t i = 0; i < n; ++i) {
        double ax = 0, ay = 0, az = 0;
        const auto b = offsets[i], e = offsets[i + 1];
        for (auto k = b; k < e; ++k) {
          const std::size_t j = neighbours[k];
          ax += x[3 * j];
          ay += x[3 * j + 1];
          az += x[3 * j + 2];
        }
        const double inv = e > b ? 1.0 / double(e - b) : 0.0;
        out[3 * i] = x[3 * i] + (e > b ? c * (ax * inv - x[3 * i]) : 0.0);
        out[3 * i + 1] = x[3 * i + 1] + (e > b ? c * (ay * inv - x[3 * i + 1]) : 0.0);
        out[3 * i + 2] = x[3 * i + 2] + (e > b ? c * (az * inv - x[3 * i + 2]) : 0.0);
      }
      xyz.swap(out);
    }
}

std::string to_string(const Smoothing_statistics& s) {
  std::ostringstream o;
  o << "smoothing: " << s.vertices << " vertices (free " << s.free << ", cap plane " << s.cap_interior
    << ", rim sliding " << s.rim_sliding << ", rim fixed " << s.rim_fixed << ", junction " << s.junction
    << ", border " << s.border << "), " << s.iterations << " iterations, " << s.steps << " steps; sphere term: "
    << s.sphere_rebuilds << " list builds, " << s.sphere_candidates << " candidate pairs, " << s.sphere_interactions
    << " active pair-steps, " << s.sphere_vertices_last << " vertices active in the last step; displacement max "
    << s.max_displacement << " mean " << s.mean_displacement << "; " << s.seconds << " s (sphere lists "
    << s.sphere_seconds << " s)";
  if (s.guarded)
    o << "; validity guard: " << s.guard.new_pairs << " new self-intersecting pairs, " << s.guard.new_degenerate
      << " new degenerate faces, " << s.guard.moved_vertices << " vertices moved back in " << s.guard.rounds
      << " rounds" << (s.guard.reverted_all ? " (whole input given back)" : "") << " (input's own: "
      << s.guard.input_pairs << " pairs, " << s.guard.input_degenerate << " degenerate), " << s.guard.seconds << " s";
  return o.str();
}

template Smoothing_statistics smooth_surface<Surface_mesh>(Surface_mesh&, const Smoothing_parameters&, Logger&);

} // namespace cgal_vasc::smooth
