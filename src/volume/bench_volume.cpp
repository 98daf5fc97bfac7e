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
#include <iomanip>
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

/// Runs the mesher in a child; the child returns a JSON summary (tetrahedra only when `measure`
/// is false, everything when true).
nlohmann::json run_child(const Volume_bench_case& c, const Volume_bench_mesher& m, double size, bool measure,
                         double time_limit, Isolated_result& result) {
  result = run_isolated(
      [&]() {
        const Stopwatch clock;
        const Volume_mesh mesh = m.mesh(c, size);
        const double seconds = clock.seconds();
        nlohmann::json j;
        j["seconds"] = seconds;
        j["tetrahedra"] = mesh.tetrahedra.size();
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
} // namespace

int register_volume_bench_mesher(const Volume_bench_mesher& mesher) {
  registry().push_back(mesher);
  return int(registry().size());
}

const std::vector<Volume_bench_mesher>& volume_bench_meshers() { return registry(); }

std::vector<Volume_bench_case> standard_volume_bench_cases() {
  std::vector<Volume_bench_case> cases;
  {
    Volume_bench_case c;
    c.name = "capped cylinder r2 L20";
    c.surface = make_capped_cylinder(2.0, 20.0, 48);
    c.labels = voxelize_surface(c.surface.mesh, 2.0 / 12.0);
    c.nominal_size = 1.0;
    cases.push_back(std::move(c));
  }
  {
    Volume_bench_case c;
    // 56 segments: at 48 the Epick corefinement of the union leaves self-intersecting slivers for
    // every bulb orientation tried, at 64 it fails an assertion; 40 and 56 are clean (measured).
    c.name = "capped Y r2/1.6 L12 30deg";
    c.surface = make_capped_y_bifurcation(2.0, 1.6, 12.0, 30.0, 56);
    c.labels = voxelize_surface(c.surface.mesh, 2.0 / 12.0);
    c.nominal_size = 1.0;
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<Volume_bench_row> run_volume_bench(const std::vector<Volume_bench_case>& cases,
                                               const std::vector<Volume_bench_mesher>& meshers,
                                               const Volume_bench_options& options, Logger& logger) {
  if (options.target_tetrahedra < 100)
    throw Invalid_input("bench volume: target_tetrahedra must be >= 100");
  std::vector<Volume_bench_row> rows;
  for (const auto& c : cases) {
    for (const auto& m : meshers) {
      if (!options.only.empty() && std::find(options.only.begin(), options.only.end(), m.name) == options.only.end())
        continue;
      Volume_bench_row row;
      row.case_name = c.name;
      row.mesher = m.name;
      // Calibration: tetrahedra ~ size^-3; two steps (nominal, then a quarter of the target).
      double size = c.nominal_size;
      bool failed = false;
      for (double fraction : {0.25, 1.0}) {
        Isolated_result res;
        const auto j = run_child(c, m, size, false, options.time_limit, res);
        if (j.is_null()) {
          row.error = "calibration at " + fixed(size, 4) + " mm: " + res.message;
          failed = true;
          break;
        }
        const double n = j["tetrahedra"].get<double>();
        if (!(n > 0)) {
          row.error = "calibration produced no tetrahedra";
          failed = true;
          break;
        }
        size *= std::cbrt(n / (fraction * double(options.target_tetrahedra)));
        logger.verbose("bench volume: " + c.name + " / " + m.name + ": " + std::to_string(std::size_t(n)) +
                       " tetrahedra, next size " + fixed(size, 4) + " mm");
      }
      if (!failed) {
        Isolated_result res;
        logger.info("bench volume: " + c.name + " / " + m.name + " at " + fixed(size, 4) + " mm");
        const auto j = run_child(c, m, size, true, options.time_limit, res);
        row.size = size;
        row.peak_rss_bytes = res.peak_rss_bytes;
        if (j.is_null()) {
          row.error = res.message;
        } else {
          row.ok = true;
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
      }
      rows.push_back(row);
    }
  }
  return rows;
}

void print_volume_bench(std::ostream& out, const std::vector<Volume_bench_row>& rows) {
  out << "case | mesher | size mm | tets | time s | peak MiB | tets/s | min dih | max dih | mean rr | slivers "
         "(wall) | check | conformity | vol diff | time / tetgen | tets/s / tetgen | slivers / tetgen\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    // Reference: the case's "tetgen" row, else its first row.
    const Volume_bench_row* ref = nullptr;
    for (const auto& s : rows)
      if (s.case_name == r.case_name && s.ok && (s.mesher == "tetgen" || !ref))
        ref = &s;
    out << r.case_name << " | " << r.mesher << " | ";
    if (!r.ok) {
      out << "FAILED: " << r.error << "\n";
      continue;
    }
    out << fixed(r.size, 4) << " | " << r.tetrahedra << " | " << fixed(r.seconds, 2) << " | "
        << fixed(double(r.peak_rss_bytes) / 1048576.0, 0) << " | " << fixed(r.tets_per_second, 0) << " | "
        << fixed(r.min_dihedral, 2) << " | " << fixed(r.max_dihedral, 1) << " | " << fixed(r.mean_radius_ratio, 3)
        << " | " << r.slivers << " (" << r.slivers_at_wall << ") | "
        << (r.check_passed ? "pass" : "FAIL " + r.failed_checks) << " | " << r.conformity << " | "
        << std::scientific << std::setprecision(1) << r.volume_difference_rel << std::defaultfloat << " | ";
    if (ref && ref->seconds > 0 && ref->tets_per_second > 0)
      out << fixed(r.seconds / ref->seconds, 2) << " | " << fixed(r.tets_per_second / ref->tets_per_second, 2) << " | "
          << (ref->slivers > 0 ? fixed(double(r.slivers) / double(ref->slivers), 2) : std::string(r.slivers ? "inf" : "-"));
    out << "\n";
  }
}

} // namespace cgal_vasc::volume
