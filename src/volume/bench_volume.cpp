// `vasc bench volume`: meshers side by side (see include/cgal_vasc/volume/bench_volume.h).
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/volume/bench_volume.h>
#include <cgal_vasc/volume/check_volume_mesh.h>
#include <cgal_vasc/volume/isolated_run.h>
#include <cgal_vasc/volume/test_surfaces.h>
#include <cgal_vasc/volume/volume_quality.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <ostream>
#include <sstream>

namespace cgal_vasc::volume {

namespace {
std::vector<Volume_bench_mesher>& registry() {
  static std::vector<Volume_bench_mesher> meshers;
  return meshers;
}

std::string fixed(double x, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << x;
  return s.str();
}

/// Resident set (VmRSS) or its peak (VmHWM) of this process from /proc/self/status, bytes; 0 when
/// not available.
std::uint64_t proc_status_bytes(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(key);
  while (std::getline(in, line))
    if (line.compare(0, n, key) == 0 && line.size() > n && line[n] == ':')
      return std::uint64_t(std::strtoull(line.c_str() + n + 1, nullptr, 10)) * 1024u;
  return 0;
}

/// Resets VmHWM to the current resident set (Linux >= 4.0); false when not possible.
bool reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out)
    return false;
  out << "5";
  out.flush();
  return bool(out);
}

/// Runs the mesher in a child; the child returns a JSON summary (tetrahedra and memory only when
/// `measure` is false, everything when true).
nlohmann::json run_child(const Volume_bench_case& c, const Volume_bench_mesher& m, double size, bool measure,
                         double time_limit, Isolated_result& result) {
  result = run_isolated(
      [&]() {
        nlohmann::json j;
        const bool reset = reset_peak_rss();
        const std::uint64_t rss0 = reset ? proc_status_bytes("VmRSS") : 0;
        const Stopwatch clock;
        const Volume_mesh mesh = m.mesh(c, size);
        const double seconds = clock.seconds();
        const std::uint64_t hwm = reset ? proc_status_bytes("VmHWM") : 0;
        j["seconds"] = seconds;
        j["tetrahedra"] = mesh.tetrahedra.size();
        j["rss_at_start"] = rss0;
        j["peak_rss"] = hwm;
        if (measure) {
          j["points"] = mesh.points.size();
          j["boundary_faces"] = mesh.boundary_faces.size();
          Volume_quality_parameters qp;
          qp.requested_size = size;
          const auto q = volume_quality(mesh, qp);
          j["min_dihedral"] = q.min_dihedral;
          j["max_dihedral"] = q.max_dihedral;
          j["mean_radius_ratio"] = q.mean_radius_ratio;
          j["slivers"] = q.slivers;
          j["slivers_at_wall"] = q.slivers_with_wall_vertex;
          Check_volume_parameters cp;
          if (m.conforming) {
            cp.conformity = Conformity_requirement::conforming;
          } else {
            cp.conformity = Conformity_requirement::approximate;
            cp.approximation_tolerance = 0.5 * size;
          }
          const auto r = check_volume_mesh(mesh, c.surface.mesh, cp);
          j["check_passed"] = r.passed();
          j["conformity"] = to_string(r.conformity);
          j["volume_difference_rel"] = r.volume_difference_rel;
          std::string failed;
          for (const auto& item : r.checks)
            if (!item.passed)
              failed += (failed.empty() ? "" : ",") + item.name;
          j["failed_checks"] = failed;
        }
        return j.dump();
      },
      time_limit);
  if (result.status != Isolated_result::Status::finished || result.exit_code != 0)
    return nlohmann::json();
  return nlohmann::json::parse(result.payload);
}

std::string count_text(double n) {
  std::string s = std::to_string(std::uint64_t(std::llround(n)));
  for (int i = int(s.size()) - 3; i > 0; i -= 3)
    s.insert(std::size_t(i), ",");
  return s;
}
} // namespace

double next_bench_size(const std::vector<Volume_bench_point>& points, double target, double max_shrink) {
  if (points.empty())
    throw Invalid_input("next_bench_size: no calibration point");
  if (!(target > 0.0))
    throw Invalid_input("next_bench_size: target must be > 0");
  if (!(max_shrink > 0.0 && max_shrink < 1.0))
    throw Invalid_input("next_bench_size: max_shrink must be in (0, 1)");
  for (const auto& p : points)
    if (!(p.size > 0.0) || !(p.tetrahedra > 0.0) || !std::isfinite(p.size) || !std::isfinite(p.tetrahedra))
      throw Invalid_input("next_bench_size: a calibration point with size or count <= 0");
  // Bracketed (counts below and above the target measured): the secant in log-log between the
  // highest count below and the lowest count at or above the target, kept inside the inner 80 %
  // of the bracket (in log size) so that a curved law cannot stall the iteration at one end.
  const Volume_bench_point* lo = nullptr;
  const Volume_bench_point* hi = nullptr;
  for (const auto& p : points) {
    if (p.tetrahedra < target && (!lo || p.tetrahedra > lo->tetrahedra))
      lo = &p;
    if (p.tetrahedra >= target && (!hi || p.tetrahedra < hi->tetrahedra))
      hi = &p;
  }
  if (lo && hi) {
    const double r = std::log(lo->size / hi->size);
    if (!(r > 1e-9)) // not monotone (a smaller size gave fewer tetrahedra): bisect in log size
      return std::sqrt(lo->size * hi->size);
    const double alpha = std::log(hi->tetrahedra / lo->tetrahedra) / r;
    if (!(alpha > 0.0) || !std::isfinite(alpha))
      return std::sqrt(lo->size * hi->size);
    const double s = lo->size * std::pow(lo->tetrahedra / target, 1.0 / alpha);
    const double t = std::clamp(std::log(s / hi->size) / r, 0.1, 0.9);
    return hi->size * std::exp(t * r);
  }
  // One side only: extrapolate from the point furthest towards the target (below it: the smallest
  // size; above it: the largest), with the local slope to its neighbour in size.
  const bool below = lo != nullptr;
  const Volume_bench_point* e = &points.front();
  for (const auto& p : points)
    if (below ? p.size < e->size : p.size > e->size)
      e = &p;
  const Volume_bench_point* nb = nullptr;
  for (const auto& p : points) {
    const double ls = std::abs(std::log(p.size / e->size));
    if (ls > 1e-3 && (!nb || ls < std::abs(std::log(nb->size / e->size))))
      nb = &p;
  }
  auto step = [&](double factor) { return e->size * std::clamp(factor, max_shrink, 8.0); };
  double alpha = 3.0;
  if (nb) {
    const double local = -std::log(nb->tetrahedra / e->tetrahedra) / std::log(nb->size / e->size);
    if (below) {
      // A count floor (TetGen: the boundary triangulation and -q fix a minimum): n = F + C size^-3
      // through the two points, F > 0, when the count rose by more than 10 % (not noise).
      const double c = (e->tetrahedra - nb->tetrahedra) / (std::pow(e->size, -3.0) - std::pow(nb->size, -3.0));
      const double f = e->tetrahedra - c * std::pow(e->size, -3.0);
      if (c > 0.0 && f > 0.0 && e->tetrahedra > 1.1 * nb->tetrahedra && std::isfinite(c))
        return step(std::cbrt(c / (target - f)) / e->size);
      // Otherwise no flatter than size^-3: a flat or noisy slope would step far past the target.
      alpha = std::isfinite(local) ? std::clamp(local, 3.0, 4.0) : 3.0;
    } else {
      // Above the target a flat slope is a floor: step up fast (x8 at most) to find out.
      alpha = std::isfinite(local) ? std::clamp(local, 1.0, 4.0) : 3.0;
    }
  }
  return step(std::pow(e->tetrahedra / target, 1.0 / alpha));
}

int register_volume_bench_mesher(const Volume_bench_mesher& mesher) {
  registry().push_back(mesher);
  return int(registry().size());
}

const std::vector<Volume_bench_mesher>& volume_bench_meshers() { return registry(); }

double bench_voxel_size(double volume, std::size_t largest_target, double coarsest) {
  if (!(volume > 0.0) || largest_target == 0 || !(coarsest > 0.0))
    throw Invalid_input("bench_voxel_size: volume, target and coarsest voxel must be > 0");
  return std::min(coarsest, std::cbrt(volume / double(largest_target)));
}

std::vector<Volume_bench_case> standard_volume_bench_cases(std::size_t largest_target) {
  std::vector<Volume_bench_case> cases;
  {
    Volume_bench_case c;
    // Subdivision 3 (edge about 0.75 mm): TetGen's count floor on it stays below 100 K.
    c.name = "sphere r5 1280 tri";
    c.surface = make_sphere_surface(5.0, 3);
    c.labels = voxelize_surface(c.surface.mesh, bench_voxel_size(enclosed_volume(c.surface.mesh), largest_target, 5.0 / 12.0));
    c.nominal_size = 2.0;
    cases.push_back(std::move(c));
  }
  {
    Volume_bench_case c;
    c.name = "capped cylinder r2 L20";
    c.surface = make_capped_cylinder(2.0, 20.0, 48);
    c.labels = voxelize_surface(c.surface.mesh, bench_voxel_size(enclosed_volume(c.surface.mesh), largest_target, 2.0 / 12.0));
    c.nominal_size = 1.0;
    cases.push_back(std::move(c));
  }
  {
    Volume_bench_case c;
    // 56 segments: at 48 the Epick corefinement of the union leaves self-intersecting slivers for
    // every bulb orientation tried, at 64 it fails an assertion; 40 and 56 are clean (measured).
    c.name = "capped Y r2/1.6 L12 30deg";
    c.surface = make_capped_y_bifurcation(2.0, 1.6, 12.0, 30.0, 56);
    c.labels = voxelize_surface(c.surface.mesh, bench_voxel_size(enclosed_volume(c.surface.mesh), largest_target, 2.0 / 12.0));
    c.nominal_size = 1.0;
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<Volume_bench_row> run_volume_bench(const std::vector<Volume_bench_case>& cases,
                                               const std::vector<Volume_bench_mesher>& meshers,
                                               const Volume_bench_options& options, Logger& logger) {
  if (options.targets.empty())
    throw Invalid_input("bench volume: no target number of tetrahedra");
  for (std::size_t t : options.targets)
    if (t < 100)
      throw Invalid_input("bench volume: every target must be >= 100 tetrahedra");
  if (!(options.tolerance_low > 0.0 && options.tolerance_low <= 1.0 && options.tolerance_high >= 1.0))
    throw Invalid_input("bench volume: tolerance must be low in (0, 1], high >= 1");
  if (options.max_measured_runs < 1)
    throw Invalid_input("bench volume: max_measured_runs must be >= 1");
  if (!(options.pilot_fraction > 0.0 && options.pilot_fraction <= 1.0))
    throw Invalid_input("bench volume: pilot_fraction must be in (0, 1]");
  std::vector<Volume_bench_row> rows;
  // Calibration points per (case, mesher), kept across targets.
  std::map<std::pair<std::string, std::string>, std::vector<Volume_bench_point>> history;
  for (std::size_t target : options.targets) {
    const double T = double(target);
    if (options.before_target)
      options.before_target(target);
    for (const auto& c : cases) {
      for (const auto& m : meshers) {
        if (!options.only.empty() && std::find(options.only.begin(), options.only.end(), m.name) == options.only.end())
          continue;
        if (options.run_if && !options.run_if(target, c, m))
          continue;
        Volume_bench_row row;
        row.case_name = c.name;
        row.mesher = m.name;
        row.target = target;
        auto& points = history[{c.name, m.name}];
        auto trail = [&](double size, double n, bool measured) {
          row.calibration += (row.calibration.empty() ? "" : "; ") + fixed(size, 4) + " mm: " + count_text(n) +
                             (measured ? " [m]" : "");
        };
        std::string error;
        auto pilot = [&](double size) {
          Isolated_result res;
          const auto j = run_child(c, m, size, false, options.time_limit, res);
          if (j.is_null() || !(j["tetrahedra"].get<double>() > 0)) {
            error = "pilot at " + fixed(size, 4) + " mm: " + (j.is_null() ? res.message : "no tetrahedra");
            return false;
          }
          const double n = j["tetrahedra"].get<double>();
          points.push_back({size, n});
          trail(size, n, false);
          logger.verbose("bench volume: " + c.name + " / " + m.name + ": pilot " + fixed(size, 4) + " mm -> " +
                         count_text(n) + " tetrahedra");
          return true;
        };
        bool ok = true;
        if (points.empty())
          ok = pilot(c.nominal_size);
        // A second pilot unless a point is already within a factor 1/2 of the pilot's aim.
        double best = 0.0;
        for (const auto& p : points)
          best = std::max(best, p.tetrahedra);
        if (ok && best < 0.5 * options.pilot_fraction * T)
          ok = pilot(next_bench_size(points, options.pilot_fraction * T));
        if (!ok) {
          row.error = error;
          rows.push_back(row);
          continue;
        }
        bool have = false;
        for (int run = 0; run < options.max_measured_runs; ++run) {
          const double size = next_bench_size(points, T);
          logger.info("bench volume: " + c.name + " / " + m.name + ": target " + count_text(T) + ", run " +
                      std::to_string(run + 1) + " at " + fixed(size, 4) + " mm");
          Isolated_result res;
          const auto j = run_child(c, m, size, true, options.time_limit, res);
          if (j.is_null()) {
            trail(size, 0, true);
            row.calibration += " (" + res.message + ")";
            if (!have) {
              row.size = size;
              row.error = res.message;
            }
            break;
          }
          const double n = j["tetrahedra"].get<double>();
          points.push_back({size, n});
          trail(size, n, true);
          const bool within = n >= options.tolerance_low * T && n <= options.tolerance_high * T;
          // Keep the measured run nearest to the target (in log count).
          if (!have || std::abs(std::log(n / T)) < std::abs(std::log(double(row.tetrahedra) / T))) {
            have = true;
            row.ok = true;
            row.error.clear();
            row.within_tolerance = within;
            row.size = size;
            row.peak_rss_bytes = j["peak_rss"].get<std::uint64_t>() > 0 ? j["peak_rss"].get<std::uint64_t>()
                                                                         : res.peak_rss_bytes;
            row.rss_at_start_bytes = j["rss_at_start"];
            row.seconds = j["seconds"];
            row.tetrahedra = j["tetrahedra"];
            row.points = j["points"];
            row.boundary_faces = j["boundary_faces"];
            row.tets_per_second = row.seconds > 0 ? double(row.tetrahedra) / row.seconds : 0.0;
            row.min_dihedral = j["min_dihedral"];
            row.max_dihedral = j["max_dihedral"];
            row.mean_radius_ratio = j["mean_radius_ratio"];
            row.slivers = j["slivers"];
            row.slivers_at_wall = j["slivers_at_wall"];
            row.check_passed = j["check_passed"];
            row.conformity = j["conformity"];
            row.failed_checks = j["failed_checks"];
            row.volume_difference_rel = j["volume_difference_rel"];
          }
          if (within)
            break;
          // A count floor above the target: two runs above it, sizes a factor >= 2 apart, counts
          // within 5 %: a smaller count is out of reach at any size; stop spending runs.
          if (n > options.tolerance_high * T) {
            for (const auto& p : points)
              if (p.tetrahedra > options.tolerance_high * T && std::abs(std::log(p.size / size)) >= std::log(2.0) &&
                  std::abs(std::log(p.tetrahedra / n)) < 0.05) {
                row.count_floor = true;
                row.calibration += " (count floor: " + count_text(p.tetrahedra) + " at " + fixed(p.size, 4) +
                                   " mm, " + count_text(n) + " at " + fixed(size, 4) + " mm)";
                break;
              }
            if (row.count_floor)
              break;
          }
        }
        rows.push_back(row);
      }
    }
  }
  return rows;
}

void print_volume_bench(std::ostream& out, const std::vector<Volume_bench_row>& rows) {
  out << "target | case | mesher | size mm | tets | tets/target | time s | peak MiB (at start) | tets/s | min dih | "
         "max dih | mean rr | slivers (wall) | check | conformity | vol diff | time / tetgen | tets/s / tetgen | "
         "slivers / tetgen\n";
  for (const auto& r : rows) {
    // Reference: the case's "tetgen" row at the same target, else its first row.
    const Volume_bench_row* ref = nullptr;
    for (const auto& s : rows)
      if (s.target == r.target && s.case_name == r.case_name && s.ok && (s.mesher == "tetgen" || !ref))
        ref = &s;
    out << r.target << " | " << r.case_name << " | " << r.mesher << " | ";
    if (!r.ok) {
      out << fixed(r.size, 4) << " | FAILED: " << r.error << "\n";
      continue;
    }
    out << fixed(r.size, 4) << " | " << r.tetrahedra << " | " << fixed(double(r.tetrahedra) / double(r.target), 2)
        << (r.within_tolerance ? "" : r.count_floor ? " (off target, count floor)" : " (off target)") << " | " << fixed(r.seconds, 2) << " | "
        << fixed(double(r.peak_rss_bytes) / 1048576.0, 0) << " (" << fixed(double(r.rss_at_start_bytes) / 1048576.0, 0)
        << ") | " << fixed(r.tets_per_second, 0) << " | " << fixed(r.min_dihedral, 2) << " | "
        << fixed(r.max_dihedral, 1) << " | " << fixed(r.mean_radius_ratio, 3) << " | " << r.slivers << " ("
        << r.slivers_at_wall << ") | " << (r.check_passed ? "pass" : "FAIL " + r.failed_checks) << " | "
        << r.conformity << " | " << std::scientific << std::setprecision(1) << r.volume_difference_rel
        << std::defaultfloat << " | ";
    if (ref && ref->seconds > 0 && ref->tets_per_second > 0)
      out << fixed(r.seconds / ref->seconds, 2) << " | " << fixed(r.tets_per_second / ref->tets_per_second, 2) << " | "
          << (ref->slivers > 0 ? fixed(double(r.slivers) / double(ref->slivers), 2) : std::string(r.slivers ? "inf" : "-"));
    out << "\n";
  }
  out << "calibration (size mm: tetrahedra; [m] = measured run, the row is the measured run nearest the target):\n";
  for (const auto& r : rows)
    out << "  " << r.target << " | " << r.case_name << " | " << r.mesher << " | " << r.calibration << "\n";
}

} // namespace cgal_vasc::volume
