// Analytic phantoms: exact membership, exact or bounded signed distance, analytic volumes.
#include <cgal_vasc/phantom/phantom.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace cgal_vasc::phantom {

namespace {

constexpr double pi = 3.14159265358979323846;

Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

void require(bool ok, const std::string& message) {
  if (!ok)
    throw Invalid_input("phantom: " + message);
}
bool finite_positive(double x) { return std::isfinite(x) && x > 0; }

Box box_union(const Box& a, const Box& b) {
  Box r;
  for (int c = 0; c < 3; ++c) {
    r.min[c] = std::min(a.min[c], b.min[c]);
    r.max[c] = std::max(a.max[c], b.max[c]);
  }
  return r;
}

std::vector<Vec3> sample_segment(const Vec3& a, const Vec3& b) {
  const double L = norm(sub(b, a));
  const int n = std::max(1, int(std::ceil(L / 0.25)));
  std::vector<Vec3> pts;
  pts.reserve(std::size_t(n) + 1);
  for (int s = 0; s <= n; ++s)
    pts.push_back(add(a, mul(sub(b, a), double(s) / n)));
  return pts;
}

// Parameter interval [t0, t1] of the line o + t e inside the finite cylinder (a, unit axis d,
// length L, radius r); returns false if empty.
bool line_cylinder(const Vec3& o, const Vec3& e, const Vec3& a, const Vec3& d, double L, double r, double& t0,
                   double& t1) {
  const Vec3 w = sub(o, a);
  const double wd = dot(w, d), ed = dot(e, d);
  const Vec3 wp = sub(w, mul(d, wd)), ep = sub(e, mul(d, ed));
  const double A = dot(ep, ep), B = dot(wp, ep), C = dot(wp, wp) - r * r;
  double lo = -1e300, hi = 1e300;
  if (A < 1e-300) {
    if (C > 0)
      return false;
  } else {
    const double disc = B * B - A * C;
    if (disc < 0)
      return false;
    const double s = std::sqrt(disc);
    lo = (-B - s) / A;
    hi = (-B + s) / A;
  }
  if (std::abs(ed) < 1e-300) {
    if (wd < 0 || wd > L)
      return false;
  } else {
    double s0 = (0 - wd) / ed, s1 = (L - wd) / ed;
    if (s0 > s1)
      std::swap(s0, s1);
    lo = std::max(lo, s0);
    hi = std::min(hi, s1);
  }
  if (lo > hi)
    return false;
  t0 = lo;
  t1 = hi;
  return true;
}

bool line_ball(const Vec3& o, const Vec3& e, const Vec3& c, double r, double& t0, double& t1) {
  const Vec3 w = sub(o, c);
  const double A = dot(e, e), B = dot(w, e), C = dot(w, w) - r * r;
  const double disc = B * B - A * C;
  if (disc < 0)
    return false;
  const double s = std::sqrt(disc);
  t0 = (-B - s) / A;
  t1 = (-B + s) / A;
  return true;
}

// Volume of {cylinder of radius r starting at the centre of a ball of radius R, along any axis}
// inside that ball (the cylinder is longer than R): int_0^r 2 pi rho sqrt(R^2 - rho^2) d rho.
double cylinder_in_ball(double r, double R) {
  return 2.0 * pi / 3.0 * (R * R * R - std::pow(R * R - r * r, 1.5));
}

} // namespace

std::vector<Vessel_end> Phantom::ends() const {
  std::vector<Vessel_end> out;
  for (const auto& b : branches()) {
    out.push_back(b.start);
    out.push_back(b.end);
  }
  return out;
}

// --- Sphere ----------------------------------------------------------------------------------------
Sphere::Sphere(const Vec3& centre, double radius) : m_centre(centre), m_radius(radius) {
  require(finite_positive(radius), "sphere radius must be positive");
}
bool Sphere::inside(const Vec3& p) const { return dot(sub(p, m_centre), sub(p, m_centre)) <= m_radius * m_radius; }
double Sphere::signed_distance(const Vec3& p) const { return norm(sub(p, m_centre)) - m_radius; }
double Sphere::volume() const { return 4.0 / 3.0 * pi * m_radius * m_radius * m_radius; }
double Sphere::surface_area() const { return 4.0 * pi * m_radius * m_radius; }
Box Sphere::bounds() const {
  return {sub(m_centre, {m_radius, m_radius, m_radius}), add(m_centre, {m_radius, m_radius, m_radius})};
}
double Sphere::cross_section_area(std::size_t, double) const {
  throw Invalid_input("phantom: a sphere has no branches");
}

// --- Straight tube -----------------------------------------------------------------------------------
Straight_tube::Straight_tube(const Vec3& a, const Vec3& b, double radius, const Stenosis& stenosis, std::string name)
    : m_a(a), m_b(b), m_radius(radius), m_stenosis(stenosis), m_name(std::move(name)) {
  m_length = norm(sub(b, a));
  require(finite_positive(m_length), "tube axis has zero length");
  require(finite_positive(radius), "tube radius must be positive");
  m_axis = mul(sub(b, a), 1.0 / m_length);
  require(std::isfinite(stenosis.severity) && stenosis.severity >= 0 && stenosis.severity < 1,
          "stenosis severity must be in [0, 1)");
  if (stenosis.severity > 0) {
    require(finite_positive(stenosis.half_length), "stenosis half length must be positive");
    require(stenosis.centre - stenosis.half_length >= 0 && stenosis.centre + stenosis.half_length <= m_length,
            "stenosis [" + std::to_string(stenosis.centre - stenosis.half_length) + ", " +
                std::to_string(stenosis.centre + stenosis.half_length) + "] mm does not fit in the tube of length " +
                std::to_string(m_length) + " mm");
    // r'(s) = r sev/2 * pi/h * sin(.) : maximum r sev pi / (2 h)
    m_max_slope = radius * stenosis.severity * pi / (2.0 * stenosis.half_length);
  }
}

double Straight_tube::radius_at(double s) const {
  if (m_stenosis.severity <= 0)
    return m_radius;
  const double u = (s - m_stenosis.centre) / m_stenosis.half_length;
  if (std::abs(u) >= 1)
    return m_radius;
  return m_radius * (1.0 - m_stenosis.severity * 0.5 * (1.0 + std::cos(pi * u)));
}

bool Straight_tube::inside(const Vec3& p) const {
  const Vec3 w = sub(p, m_a);
  const double s = dot(w, m_axis);
  if (s < 0 || s > m_length)
    return false;
  const double rho2 = dot(w, w) - s * s;
  const double r = radius_at(s);
  return rho2 <= r * r;
}

double Straight_tube::signed_distance(const Vec3& p) const {
  const Vec3 w = sub(p, m_a);
  const double s = dot(w, m_axis);
  const double rho = std::sqrt(std::max(0.0, dot(w, w) - s * s));
  // exact capped cylinder distance (r constant); with a stenosis, the radial term is divided by the
  // Lipschitz constant sqrt(1 + m^2) of rho - r(s): a lower bound.
  double dr = rho - radius_at(s);
  if (m_max_slope > 0)
    dr /= std::sqrt(1.0 + m_max_slope * m_max_slope);
  const double ds = std::max(-s, s - m_length); // > 0 outside the slab
  if (dr > 0 && ds > 0)
    return std::sqrt(dr * dr + ds * ds);
  return std::max(dr, ds);
}

double Straight_tube::volume() const {
  double v = pi * m_radius * m_radius * m_length;
  if (m_stenosis.severity > 0) {
    // int over the narrowing of pi r(s)^2 = 2 pi r^2 h [(1 - a/2)^2 + a^2/8], minus the plain cylinder there
    const double a = m_stenosis.severity, h = m_stenosis.half_length;
    v += 2.0 * pi * m_radius * m_radius * h * ((1 - a / 2) * (1 - a / 2) + a * a / 8.0) -
         pi * m_radius * m_radius * 2.0 * h;
  }
  return v;
}

Box Straight_tube::bounds() const {
  Box b;
  for (int c = 0; c < 3; ++c) {
    // extent of the end disks along axis c: r sqrt(1 - d_c^2)
    const double e = m_radius * std::sqrt(std::max(0.0, 1.0 - m_axis[c] * m_axis[c]));
    b.min[c] = std::min(m_a[c], m_b[c]) - e;
    b.max[c] = std::max(m_a[c], m_b[c]) + e;
  }
  return b;
}

std::vector<Branch> Straight_tube::branches() const {
  Branch br;
  br.name = m_name;
  br.centre_line = sample_segment(m_a, m_b);
  br.length = m_length;
  br.start = {m_name + "_start", m_a, mul(m_axis, -1.0), radius_at(0)};
  br.end = {m_name + "_end", m_b, m_axis, radius_at(m_length)};
  return {br};
}

double Straight_tube::cross_section_area(std::size_t b, double s) const {
  if (b != 0)
    throw Invalid_input("phantom: a straight tube has one branch, not " + std::to_string(b + 1));
  const double r = radius_at(s);
  return pi * r * r;
}

// --- Curved tube --------------------------------------------------------------------------------------
Curved_tube::Curved_tube(const Vec3& centre, const Vec3& u, const Vec3& v, double major_radius, double minor_radius,
                         double angle_degrees)
    : m_c(centre), m_R(major_radius), m_r(minor_radius) {
  require(finite_positive(minor_radius) && std::isfinite(major_radius) && major_radius > minor_radius,
          "curved tube needs 0 < minor radius < major radius");
  require(std::isfinite(angle_degrees) && angle_degrees > 0 && angle_degrees < 360,
          "curved tube angle must be in (0, 360) degrees");
  const double nu = norm(u), nv = norm(v);
  require(nu > 0 && nv > 0 && std::abs(dot(u, v)) < 1e-9 * nu * nv, "curved tube plane vectors must be orthogonal");
  m_u = mul(u, 1.0 / nu);
  m_v = mul(v, 1.0 / nv);
  m_w = cross(m_u, m_v);
  m_angle = angle_degrees * pi / 180.0;
}

Vec3 Curved_tube::centre_line_point(double s) const {
  const double phi = s / m_R;
  return add(m_c, add(mul(m_u, m_R * std::cos(phi)), mul(m_v, m_R * std::sin(phi))));
}

bool Curved_tube::inside(const Vec3& p) const {
  const Vec3 q = sub(p, m_c);
  const double x = dot(q, m_u), y = dot(q, m_v), z = dot(q, m_w);
  const double rho = std::hypot(x, y);
  const double dr = rho - m_R;
  if (dr * dr + z * z > m_r * m_r)
    return false;
  double phi = std::atan2(y, x);
  if (phi < 0)
    phi += 2 * pi;
  return phi <= m_angle;
}

// distance to the end disk at azimuth 0 (which = 0) or m_angle (which = 1)
double Curved_tube::distance_to_end_disk(const Vec3& p, int which) const {
  const double phi = which == 0 ? 0.0 : m_angle;
  const Vec3 radial = add(mul(m_u, std::cos(phi)), mul(m_v, std::sin(phi)));
  const Vec3 tangent = add(mul(m_u, -std::sin(phi)), mul(m_v, std::cos(phi)));
  const Vec3 centre = add(m_c, mul(radial, m_R));
  const Vec3 q = sub(p, centre);
  const double h = dot(q, tangent);                 // distance to the disk's plane
  const Vec3 in_plane = sub(q, mul(tangent, h));
  const double ip = norm(in_plane);
  if (ip <= m_r)
    return std::abs(h);
  return std::hypot(h, ip - m_r);
}

double Curved_tube::signed_distance(const Vec3& p) const {
  const Vec3 q = sub(p, m_c);
  const double x = dot(q, m_u), y = dot(q, m_v), z = dot(q, m_w);
  const double rho = std::hypot(x, y);
  double phi = std::atan2(y, x);
  if (phi < 0)
    phi += 2 * pi;
  const double caps = std::min(distance_to_end_disk(p, 0), distance_to_end_disk(p, 1));
  const bool in_arc = phi <= m_angle;
  if (!in_arc)
    return caps; // outside; the nearest boundary point is on an end disk (its rim included)
  // same azimuth: the nearest point of the full torus surface lies in the arc
  const double dt = std::hypot(rho - m_R, z) - m_r;
  if (dt > 0)
    return dt; // outside the torus: the solid arc is inside the solid torus and shares that point
  return -std::min(-dt, caps);
}

double Curved_tube::volume() const { return pi * m_r * m_r * m_R * m_angle; }

Box Curved_tube::bounds() const {
  // the bounding box of the full torus (a safe superset)
  Box b;
  for (int c = 0; c < 3; ++c) {
    const double in_plane = std::sqrt(m_u[c] * m_u[c] + m_v[c] * m_v[c]);
    const double e = (m_R + m_r) * in_plane + m_r * std::abs(m_w[c]);
    b.min[c] = m_c[c] - e;
    b.max[c] = m_c[c] + e;
  }
  return b;
}

std::vector<Branch> Curved_tube::branches() const {
  Branch br;
  br.name = "curved_tube";
  br.length = m_R * m_angle;
  const int n = std::max(2, int(std::ceil(br.length / 0.25)));
  for (int i = 0; i <= n; ++i)
    br.centre_line.push_back(centre_line_point(br.length * double(i) / n));
  br.start = {"curved_tube_start", centre_line_point(0), mul(m_v, -1.0), m_r};
  const Vec3 end_tangent = add(mul(m_u, -std::sin(m_angle)), mul(m_v, std::cos(m_angle)));
  br.end = {"curved_tube_end", centre_line_point(br.length), end_tangent, m_r};
  return {br};
}

double Curved_tube::cross_section_area(std::size_t b, double) const {
  if (b != 0)
    throw Invalid_input("phantom: a curved tube has one branch");
  return pi * m_r * m_r;
}

// --- Y bifurcation --------------------------------------------------------------------------------------
namespace {
Vec3 branch_direction(double degrees, double sign) {
  const double a = degrees * pi / 180.0;
  return {sign * std::sin(a), 0.0, std::cos(a)};
}
Straight_tube::Stenosis ica_stenosis(const Y_bifurcation::Parameters& p) {
  Straight_tube::Stenosis s;
  s.severity = p.stenosis_severity;
  s.centre = p.stenosis_position;
  s.half_length = p.stenosis_half_length;
  return s;
}
void check_y(const Y_bifurcation::Parameters& p) {
  require(finite_positive(p.common_radius) && finite_positive(p.internal_radius) &&
              finite_positive(p.external_radius),
          "bifurcation radii must be positive");
  require(p.internal_radius <= p.common_radius && p.external_radius <= p.common_radius,
          "bifurcation branch radii must not exceed the common radius (the junction ball has the common radius)");
  require(finite_positive(p.common_length) && finite_positive(p.internal_length) &&
              finite_positive(p.external_length),
          "bifurcation lengths must be positive");
  require(p.internal_angle > 0 && p.internal_angle < 90 && p.external_angle > 0 && p.external_angle < 90,
          "bifurcation angles must be in (0, 90) degrees");
}
} // namespace

Y_bifurcation::Y_bifurcation(const Parameters& p)
    : m_p((check_y(p), p)),
      m_common(sub(p.bifurcation, {0, 0, p.common_length}), p.bifurcation, p.common_radius, {}, "common"),
      m_internal(p.bifurcation, add(p.bifurcation, mul(branch_direction(p.internal_angle, +1), p.internal_length)),
                 p.internal_radius, ica_stenosis(p), "internal"),
      m_external(p.bifurcation, add(p.bifurcation, mul(branch_direction(p.external_angle, -1), p.external_length)),
                 p.external_radius, {}, "external"),
      m_ball(p.bifurcation, p.common_radius) {
  // Junction ball: two tubes leaving B with axes at angle g share points only within
  // (r1 + r2) / s(g) + max(r1, r2) of B, s(g) = sin g for g <= 90 degrees, else 1.
  const Straight_tube* tubes[3] = {&m_common, &m_internal, &m_external};
  const Vec3 dirs[3] = {{0, 0, -1}, m_internal.axis(), m_external.axis()};
  double Rj = p.common_radius;
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      const double c = std::clamp(dot(dirs[a], dirs[b]), -1.0, 1.0);
      const double s = c >= 0 ? std::sqrt(1 - c * c) : 1.0;
      const double ra = tubes[a]->radius(), rb = tubes[b]->radius();
      Rj = std::max(Rj, (ra + rb) / s + std::max(ra, rb));
    }
  m_junction_radius = Rj * 1.001 + 1e-9;
  for (int a = 0; a < 3; ++a)
    require(tubes[a]->length() > m_junction_radius + 1e-9,
            "bifurcation branch '" + tubes[a]->name() + "' (" + std::to_string(tubes[a]->length()) +
                " mm) must be longer than the junction radius " + std::to_string(m_junction_radius) + " mm");
  if (p.stenosis_severity > 0)
    require(p.stenosis_position - p.stenosis_half_length >= m_junction_radius,
            "the ICA stenosis must start beyond the junction ball (" + std::to_string(m_junction_radius) +
                " mm from the bifurcation)");

  // analytic parts outside the junction ball
  double v = 0;
  for (int a = 0; a < 3; ++a)
    v += tubes[a]->volume() - cylinder_in_ball(tubes[a]->radius(), m_junction_radius);
  // inside the junction ball: lines parallel to y through a 2D midpoint grid in (x, z)
  const double h = 0.02;
  const int n = int(std::ceil(2 * m_junction_radius / h));
  const double step = 2 * m_junction_radius / n;
  const Vec3 e{0, 1, 0};
  const Vec3& B = p.bifurcation;
  double inner = 0;
  std::vector<std::pair<double, double>> iv;
  for (int ix = 0; ix < n; ++ix) {
    const double x = -m_junction_radius + (ix + 0.5) * step;
    for (int iz = 0; iz < n; ++iz) {
      const double z = -m_junction_radius + (iz + 0.5) * step;
      const Vec3 o{B[0] + x, B[1], B[2] + z};
      double j0, j1;
      if (!line_ball(o, e, B, m_junction_radius, j0, j1))
        continue;
      iv.clear();
      double t0, t1;
      for (int a = 0; a < 3; ++a)
        if (line_cylinder(o, e, tubes[a]->a(), tubes[a]->axis(), tubes[a]->length(), tubes[a]->radius(), t0, t1))
          iv.emplace_back(std::max(t0, j0), std::min(t1, j1));
      if (line_ball(o, e, B, p.common_radius, t0, t1))
        iv.emplace_back(std::max(t0, j0), std::min(t1, j1));
      std::sort(iv.begin(), iv.end());
      double len = 0, cur0 = 0, cur1 = -1e300;
      for (const auto& [s0, s1] : iv) {
        if (s1 <= s0)
          continue;
        if (s0 > cur1) {
          if (cur1 > cur0)
            len += cur1 - cur0;
          cur0 = s0;
          cur1 = s1;
        } else {
          cur1 = std::max(cur1, s1);
        }
      }
      if (cur1 > cur0)
        len += cur1 - cur0;
      inner += len;
    }
  }
  m_volume = v + inner * step * step;
}

bool Y_bifurcation::inside(const Vec3& p) const {
  return m_ball.inside(p) || m_common.inside(p) || m_internal.inside(p) || m_external.inside(p);
}

double Y_bifurcation::signed_distance(const Vec3& p) const {
  return std::min(std::min(m_ball.signed_distance(p), m_common.signed_distance(p)),
                  std::min(m_internal.signed_distance(p), m_external.signed_distance(p)));
}

Box Y_bifurcation::bounds() const {
  return box_union(box_union(m_ball.bounds(), m_common.bounds()), box_union(m_internal.bounds(), m_external.bounds()));
}

std::vector<Branch> Y_bifurcation::branches() const {
  std::vector<Branch> out{m_common.branches()[0], m_internal.branches()[0], m_external.branches()[0]};
  out[0].start.name = "inlet";
  out[0].end.name = "bifurcation";
  out[1].start.name = "bifurcation";
  out[1].end.name = "outlet_internal";
  out[2].start.name = "bifurcation";
  out[2].end.name = "outlet_external";
  return out;
}

double Y_bifurcation::cross_section_area(std::size_t b, double s) const {
  switch (b) {
  case 0: return m_common.cross_section_area(0, s);
  case 1: return m_internal.cross_section_area(0, s);
  case 2: return m_external.cross_section_area(0, s);
  default: throw Invalid_input("phantom: a bifurcation has 3 branches, not " + std::to_string(b + 1));
  }
}

// --- Parallel tubes -------------------------------------------------------------------------------------
namespace {
Vec3 perpendicular_unit(const Vec3& axis) {
  const Vec3 x{1, 0, 0}, y{0, 1, 0};
  const Vec3 ref = std::abs(axis[0]) > 0.9 ? y : x;
  Vec3 e = sub(ref, mul(axis, dot(ref, axis)));
  return mul(e, 1.0 / norm(e));
}
Vec3 unit_or_throw(const Vec3& a) {
  const double n = norm(a);
  require(finite_positive(n), "axis must be a non-zero vector");
  return mul(a, 1.0 / n);
}
Straight_tube parallel_tube(const Vec3& c, const Vec3& axis, double r, double L, double gap, double sign,
                            const char* name) {
  require(finite_positive(r) && finite_positive(L) && std::isfinite(gap) && gap >= 0,
          "parallel tubes need radius > 0, length > 0, gap >= 0");
  const Vec3 d = unit_or_throw(axis);
  const Vec3 offset = mul(perpendicular_unit(d), sign * (r + gap / 2));
  const Vec3 m = add(c, offset);
  return Straight_tube(sub(m, mul(d, L / 2)), add(m, mul(d, L / 2)), r, {}, name);
}
} // namespace

Parallel_tubes::Parallel_tubes(const Vec3& centre, const Vec3& axis, double radius, double length, double gap)
    : m_gap(gap), m_first(parallel_tube(centre, axis, radius, length, gap, -1, "first")),
      m_second(parallel_tube(centre, axis, radius, length, gap, +1, "second")) {}

bool Parallel_tubes::inside(const Vec3& p) const { return m_first.inside(p) || m_second.inside(p); }
double Parallel_tubes::signed_distance(const Vec3& p) const {
  return std::min(m_first.signed_distance(p), m_second.signed_distance(p));
}
double Parallel_tubes::volume() const { return m_first.volume() + m_second.volume(); }
Box Parallel_tubes::bounds() const { return box_union(m_first.bounds(), m_second.bounds()); }
std::vector<Branch> Parallel_tubes::branches() const {
  return {m_first.branches()[0], m_second.branches()[0]};
}
double Parallel_tubes::cross_section_area(std::size_t b, double s) const {
  if (b > 1)
    throw Invalid_input("phantom: parallel tubes have 2 branches");
  return (b == 0 ? m_first : m_second).cross_section_area(0, s);
}

// --- factory ----------------------------------------------------------------------------------------------
std::vector<std::string> phantom_kinds() {
  return {"sphere", "tube", "curved_tube", "y_bifurcation", "parallel_tubes"};
}

std::unique_ptr<Phantom> make_phantom(const std::string& kind, const Phantom_parameters& q) {
  const Vec3 o{0, 0, 0};
  if (kind == "sphere")
    return std::make_unique<Sphere>(o, q.radius);
  if (kind == "tube") {
    Straight_tube::Stenosis s;
    if (q.stenosis > 0) {
      s.severity = q.stenosis;
      s.centre = q.length / 2;
      s.half_length = q.length / 4;
    }
    return std::make_unique<Straight_tube>(Vec3{0, 0, -q.length / 2}, Vec3{0, 0, q.length / 2}, q.radius, s);
  }
  if (kind == "curved_tube") {
    // arc in the x-z plane, centred so that the arc's chord middle is near the origin
    return std::make_unique<Curved_tube>(Vec3{-q.major_radius, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 0, 1}, q.major_radius,
                                         q.radius, q.angle);
  }
  if (kind == "y_bifurcation" || kind == "carotid") {
    Y_bifurcation::Parameters p;
    const double scale = q.radius / p.common_radius;
    p.common_radius *= scale;
    p.internal_radius *= scale;
    p.external_radius *= scale;
    p.common_length *= scale;
    p.internal_length *= scale;
    p.external_length *= scale;
    p.stenosis_position *= scale;
    p.stenosis_half_length *= scale;
    p.stenosis_severity = q.stenosis;
    return std::make_unique<Y_bifurcation>(p);
  }
  if (kind == "parallel_tubes")
    return std::make_unique<Parallel_tubes>(o, Vec3{0, 0, 1}, q.radius, q.length, q.gap);
  std::ostringstream known;
  for (const auto& k : phantom_kinds())
    known << (known.tellp() > 0 ? ", " : "") << k;
  throw Invalid_input("phantom: unknown kind '" + kind + "' (known: " + known.str() + ")");
}

} // namespace cgal_vasc::phantom
