/// \file phantom.h
/// \brief Analytic vessel geometries in physical units (mm) with known answers, for tests of
/// every stage: sphere, straight tube, curved tube (torus arc), carotid-like Y-bifurcation with an
/// optional stenosis, and two parallel tubes closer than one voxel.
///
/// Every phantom answers `inside(p)` exactly and `signed_distance(p)` (negative inside) either
/// exactly or as a documented bound (see Distance_accuracy), has an analytic `volume()`, and
/// describes its tubes (`branches()`: centre line, end points, outward end axis directions, radii,
/// cross-section areas), so that a mesh made from a rasterised phantom can be checked against
/// the geometry it came from. All coordinates are world coordinates in mm (LPS, image/image.h).
#pragma once

#include <cgal_vasc/image/image.h>

#include <memory>
#include <string>
#include <vector>

namespace cgal_vasc::phantom {

using image::Vec3;

/// \brief Axis-aligned box in world coordinates (mm).
struct Box {
  Vec3 min{0, 0, 0};
  Vec3 max{0, 0, 0};
};

/// \brief How far `signed_distance` can be trusted.
enum class Distance_accuracy {
  exact,       ///< |signed_distance(p)| is the Euclidean distance to the boundary
  lower_bound, ///< the sign is exact; |signed_distance(p)| <= the true distance (never more)
};

/// \brief One open end of a vessel (a cap of a tube where a CFD inlet/outlet goes).
struct Vessel_end {
  std::string name;  ///< "inlet", "outlet_internal", ... (branch name + "_start"/"_end" when generic)
  Vec3 point;        ///< centre of the end disk (mm)
  Vec3 direction;    ///< unit axis direction pointing out of the vessel
  double radius = 0; ///< radius of the end disk (mm)
};

/// \brief One tube of a phantom, parameterised by arc length s in [0, length] along its centre line.
struct Branch {
  std::string name;
  std::vector<Vec3> centre_line; ///< samples of the centre line from start to end, at most 0.25 mm apart
  double length = 0;             ///< centre-line length (mm)
  Vessel_end start, end;         ///< the two end disks (start.direction points backwards)
};

/// \brief An analytic vessel geometry. Implementations: Sphere, Straight_tube, Curved_tube,
/// Y_bifurcation, Parallel_tubes (make_phantom builds them by name).
class Phantom {
public:
  virtual ~Phantom() = default;
  virtual std::string name() const = 0;
  /// \brief Exact point membership (the boundary counts as inside).
  virtual bool inside(const Vec3& p) const = 0;
  /// \brief Signed distance to the boundary (mm), negative inside; see distance_accuracy().
  virtual double signed_distance(const Vec3& p) const = 0;
  virtual Distance_accuracy distance_accuracy() const = 0;
  /// \brief Volume (mm^3); analytic (Y_bifurcation: see its documentation for the junction).
  virtual double volume() const = 0;
  /// \brief A box (mm) that contains the whole phantom.
  virtual Box bounds() const = 0;
  /// \brief The tubes (empty for the sphere).
  virtual std::vector<Branch> branches() const = 0;
  /// \brief Area (mm^2) of the cross-section of branch `b` perpendicular to its centre line at arc
  /// length s (mm), ignoring the other branches (pi r(s)^2).
  virtual double cross_section_area(std::size_t b, double s) const = 0;
  /// \brief The open ends of all tubes, in the order of branches().
  std::vector<Vessel_end> ends() const;
};

/// \brief Ball of centre c and radius r: exact distance, volume 4/3 pi r^3.
class Sphere final : public Phantom {
public:
  /// \throw Invalid_input unless r > 0 and finite.
  Sphere(const Vec3& centre, double radius);
  std::string name() const override { return "sphere"; }
  bool inside(const Vec3& p) const override;
  double signed_distance(const Vec3& p) const override;
  Distance_accuracy distance_accuracy() const override { return Distance_accuracy::exact; }
  double volume() const override;
  Box bounds() const override;
  std::vector<Branch> branches() const override { return {}; }
  double cross_section_area(std::size_t b, double s) const override;
  /// \brief Area of the surface, 4 pi r^2.
  double surface_area() const;
  const Vec3& centre() const { return m_centre; }
  double radius() const { return m_radius; }

private:
  Vec3 m_centre;
  double m_radius;
};

/// \brief A cosine-shaped narrowing of a straight tube (see Straight_tube).
struct Tube_stenosis {
  double severity = 0.0;    ///< fractional diameter reduction in [0, 1) (0.7 = 70 %, NASCET)
  double centre = 0.0;      ///< arc length (mm) of the narrowest section from `a`
  double half_length = 0.0; ///< mm; the narrowing spans [centre - half_length, centre + half_length]
};

/// \brief Cylinder from a to b with flat ends, radius r, optionally with a cosine-shaped stenosis:
/// r(s) = r (1 - severity (1 + cos(pi (s - s_c) / h)) / 2) for |s - s_c| < h, where severity is the
/// fractional diameter reduction at s_c (NASCET definition), s_c the stenosis centre and h its half
/// length. Without a stenosis the distance is exact; with one, r'(s) <= m gives the bound
/// |rho - r(s)| / sqrt(1 + m^2) (a lower bound, see Distance_accuracy::lower_bound).
class Straight_tube final : public Phantom {
public:
  using Stenosis = Tube_stenosis;
  /// \throw Invalid_input for a zero-length axis, r <= 0, severity outside [0, 1), or a stenosis
  /// that does not fit inside the tube.
  Straight_tube(const Vec3& a, const Vec3& b, double radius, const Stenosis& stenosis = {}, std::string name = "tube");
  std::string name() const override { return m_name; }
  bool inside(const Vec3& p) const override;
  double signed_distance(const Vec3& p) const override;
  Distance_accuracy distance_accuracy() const override {
    return m_stenosis.severity > 0 ? Distance_accuracy::lower_bound : Distance_accuracy::exact;
  }
  double volume() const override;
  Box bounds() const override;
  std::vector<Branch> branches() const override;
  double cross_section_area(std::size_t b, double s) const override;
  /// \brief Radius (mm) at arc length s from a.
  double radius_at(double s) const;
  double radius() const { return m_radius; }
  double length() const { return m_length; }
  const Vec3& a() const { return m_a; }
  const Vec3& b() const { return m_b; }
  const Vec3& axis() const { return m_axis; }

private:
  Vec3 m_a, m_b, m_axis;
  double m_radius, m_length;
  Stenosis m_stenosis;
  double m_max_slope = 0; ///< max |r'(s)|
  std::string m_name;
};

/// \brief Torus arc: a tube of radius r whose centre line is a circular arc of radius R (> r) about
/// `centre`, in the plane spanned by the unit vectors u (towards the arc's start) and v (the
/// direction of travel at the start), over `angle_degrees` in (0, 360); flat ends. Exact distance
/// (minimum of the exact distances to the torus surface piece and to the two end disks). Volume
/// pi r^2 R angle (Pappus).
class Curved_tube final : public Phantom {
public:
  /// \throw Invalid_input unless 0 < r < R, 0 < angle < 360 and u, v are orthogonal and non-zero.
  Curved_tube(const Vec3& centre, const Vec3& u, const Vec3& v, double major_radius, double minor_radius,
              double angle_degrees);
  std::string name() const override { return "curved_tube"; }
  bool inside(const Vec3& p) const override;
  double signed_distance(const Vec3& p) const override;
  Distance_accuracy distance_accuracy() const override { return Distance_accuracy::exact; }
  double volume() const override;
  Box bounds() const override;
  std::vector<Branch> branches() const override;
  double cross_section_area(std::size_t b, double s) const override;
  double major_radius() const { return m_R; }
  double minor_radius() const { return m_r; }
  double angle_radians() const { return m_angle; }
  /// \brief Point of the centre line at arc length s.
  Vec3 centre_line_point(double s) const;

private:
  double distance_to_end_disk(const Vec3& p, int which) const;
  Vec3 m_c, m_u, m_v, m_w;
  double m_R, m_r, m_angle;
};

/// \brief Geometry of Y_bifurcation (defaults: typical adult carotid, see there).
struct Y_bifurcation_parameters {
  Vec3 bifurcation{0, 0, 0};       ///< B, mm
  double common_radius = 3.0;      ///< mm (CCA diameter about 6 mm)
  double common_length = 30.0;     ///< mm, from the inlet to B
  double internal_radius = 2.5;    ///< mm (ICA)
  double internal_length = 40.0;   ///< mm, from B
  double internal_angle = 25.0;    ///< degrees from the CCA axis, towards +x
  double external_radius = 2.0;    ///< mm (ECA)
  double external_length = 35.0;   ///< mm, from B
  double external_angle = 30.0;    ///< degrees from the CCA axis, towards -x
  double stenosis_severity = 0.0;  ///< fractional diameter reduction of the ICA, [0, 1)
  double stenosis_position = 14.0; ///< mm from B along the ICA (the carotid bulb); must start outside the junction ball
  double stenosis_half_length = 4.0; ///< mm
};

/// \brief Carotid-like bifurcation: the common carotid (CCA) along +z up to the bifurcation point
/// B, then the internal (ICA) and external (ECA) carotids as straight tubes leaving B in the x-z
/// plane at angles to the CCA axis, plus a ball of the CCA radius at B that fills the junction.
/// The ICA may carry a stenosis. The shape is the union of these parts.
///
/// Defaults (typical adult values: Ding et al. 2001 / Thomas et al. 2005 report CCA diameter about
/// 6-7 mm, ICA 5 mm, ECA 4 mm, bifurcation angle 40-60 degrees, ICA on the lateral side):
/// CCA radius 3.0 mm, length 30 mm; ICA radius 2.5 mm, 40 mm at +25 degrees; ECA radius 2.0 mm,
/// 35 mm at -30 degrees.
///
/// inside() is exact. signed_distance() is the minimum of the parts' distances: exact outside, a
/// lower bound of the depth inside (and near the stenosis). volume() is exact analytic for the
/// parts outside a junction ball of radius `junction_radius()` about B (they provably do not
/// overlap there: two tubes leaving B at an angle g with radii r1, r2 can only share points within
/// (r1 + r2) / sin(g) + max(r1, r2) of B) plus, inside that ball, a 2D midpoint rule over lines
/// parallel to y whose intersections with each part are computed exactly (0.02 mm line spacing,
/// computed once at construction; relative error below 1e-4, see the test).
class Y_bifurcation final : public Phantom {
public:
  using Parameters = Y_bifurcation_parameters;
  /// \throw Invalid_input for non-positive radii/lengths, angles outside (0, 90), a stenosis that
  /// does not fit in the ICA, or branches too short to leave the junction ball.
  explicit Y_bifurcation(const Parameters& parameters = {});
  std::string name() const override { return "y_bifurcation"; }
  bool inside(const Vec3& p) const override;
  double signed_distance(const Vec3& p) const override;
  Distance_accuracy distance_accuracy() const override { return Distance_accuracy::lower_bound; }
  double volume() const override { return m_volume; }
  Box bounds() const override;
  /// \brief common (start = inlet, end = B), internal and external (start = B): three branches.
  std::vector<Branch> branches() const override;
  double cross_section_area(std::size_t b, double s) const override;
  const Parameters& parameters() const { return m_p; }
  double junction_radius() const { return m_junction_radius; }
  const Straight_tube& common() const { return m_common; }
  const Straight_tube& internal() const { return m_internal; }
  const Straight_tube& external() const { return m_external; }

private:
  Parameters m_p;
  Straight_tube m_common, m_internal, m_external;
  Sphere m_ball;
  double m_junction_radius = 0;
  double m_volume = 0;
};

/// \brief Two parallel straight tubes of radius r and length L along `axis`, whose walls are
/// `gap` mm apart (gap < one voxel is the hard case for segmentation and tessellation). The
/// centre lines are at centre +- (r + gap/2) e, e perpendicular to the axis (x, or y if the axis is
/// along x). Exact distance outside; inside, each tube's exact depth (the other tube is outside
/// it, so the union's depth is exact too).
class Parallel_tubes final : public Phantom {
public:
  /// \throw Invalid_input unless r > 0, L > 0, gap >= 0.
  Parallel_tubes(const Vec3& centre, const Vec3& axis, double radius, double length, double gap);
  std::string name() const override { return "parallel_tubes"; }
  bool inside(const Vec3& p) const override;
  double signed_distance(const Vec3& p) const override;
  Distance_accuracy distance_accuracy() const override { return Distance_accuracy::exact; }
  double volume() const override;
  Box bounds() const override;
  std::vector<Branch> branches() const override;
  double cross_section_area(std::size_t b, double s) const override;
  double gap() const { return m_gap; }
  const Straight_tube& first() const { return m_first; }
  const Straight_tube& second() const { return m_second; }

private:
  double m_gap;
  Straight_tube m_first, m_second;
};

/// \brief The phantom kinds `vasc phantom` knows.
std::vector<std::string> phantom_kinds();

/// \brief Common size parameters for make_phantom (each kind uses those that apply).
struct Phantom_parameters {
  double radius = 3.0;         ///< mm: sphere radius, tube radius, CCA radius of the bifurcation
  double length = 40.0;        ///< mm: straight and parallel tube length
  double major_radius = 15.0;  ///< mm: curved tube centre-line radius
  double angle = 120.0;        ///< degrees: curved tube arc
  double gap = 0.5;            ///< mm: wall-to-wall gap of the parallel tubes
  double stenosis = 0.0;       ///< fractional diameter reduction (bifurcation ICA, straight tube middle)
};

/// \brief Builds a phantom by kind name ("sphere", "tube", "curved_tube", "y_bifurcation" (alias
/// "carotid"), "parallel_tubes"), centred at the world origin.
/// \throw Invalid_input for an unknown kind (the message lists the known ones) or bad sizes.
std::unique_ptr<Phantom> make_phantom(const std::string& kind, const Phantom_parameters& parameters = {});

} // namespace cgal_vasc::phantom
