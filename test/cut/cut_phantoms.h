// Procedural test surfaces of the cut stage with known axes and radii, and mesh checks compiled
// once (exact-predicate self-intersection test).
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <array>
#include <functional>
#include <vector>

namespace cgal_vasc::test {

/// One straight vessel segment of a phantom: axis from `a` to `b`, radius `r` (mm).
struct Vessel_segment {
  Point_3 a, b;
  double r;
  Vector_3 axis() const { return (b - a) / std::sqrt((b - a).squared_length()); }
};

/// Open parametric cylinder along z from z0 to z1, radius r, outward triangles.
Surface_mesh open_tube(double r, double z0, double z1, int n_theta, int n_z);

/// Closed outward surface of the union of capsules (segments with hemispherical ends), meshed by
/// CGAL's Surface_mesher with about `edge` mm edges. A capsule: one segment; a Y: three.
Surface_mesh capsule_union(const std::vector<Vessel_segment>& segments, double edge);

/// Closed outward surface of {f < 0} inside the ball (centre, radius), meshed by CGAL's
/// Surface_mesher with about `edge` mm edges.
Surface_mesh mesh_implicit(const std::function<double(const Point_3&)>& f, const Point_3& centre, double radius,
                           double edge);

/// A symmetric Y: trunk along -z from the origin, two branches at +-angle_deg from +z.
std::vector<Vessel_segment> y_segments(double trunk_length, double branch_length, double r_trunk, double r_branch,
                                       double angle_deg);

/// The same surface with vertices sorted by coordinates and faces by vertex triples: an order that
/// does not depend on memory addresses (the phantoms above are returned in it).
Surface_mesh canonical_order(const Surface_mesh& m);

/// Exact-predicate checks.
double enclosed_volume(const Surface_mesh& mesh);

} // namespace cgal_vasc::test

namespace cgal_vasc::test {
/// Reads an .stl/.off/.ply/.obj surface with CGAL's reader (soup repaired and oriented; a closed
/// surface is turned outward).
Surface_mesh read_cgal_surface(const std::string& path);
} // namespace cgal_vasc::test
