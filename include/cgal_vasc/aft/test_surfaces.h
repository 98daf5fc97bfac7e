/// \file test_surfaces.h
/// \brief Closed, labelled, outward-oriented test surfaces with known enclosed volume, for the
/// advancing-front mesher's tests, robustness runs and benchmarks.
#pragma once

#include <cgal_vasc/core/mesh_types.h>

#include <cstdint>
#include <string>

namespace cgal_vasc::aft {

/// \brief Icosahedron subdivided `subdivisions` times, projected on the sphere (label wall = 1).
Surface_mesh make_icosphere(double radius_mm, int subdivisions, const Point_3& centre = Point_3(0, 0, 0));

/// \brief Cylinder along z from 0 to `length_mm`, `n_around` points per ring, ring spacing close to
/// the edge length, planar caps triangulated by concentric rings; wall = 1, cap at z = 0 -> 2,
/// cap at z = length -> 3.
Surface_mesh make_capped_cylinder(double radius_mm, double length_mm, int n_around,
                                  const Point_3& base = Point_3(0, 0, 0));

/// \brief Frustum of a regular n-gon pyramid along z from 0 (circumradius r0) to `length_mm`
/// (circumradius r1), exactly: the wall's rings (ring spacing from r0 as make_capped_cylinder's)
/// share their angles, so the wall's triangles lie in the frustum's n planar faces, and the caps are
/// the two n-gons triangulated by concentric rings. Cross-sections are similar n-gons of area
/// (n / 2) r(z)^2 sin(2 pi / n) with r linear in z: the volume below any z is analytic (session 13's
/// volume-median test). Labels as make_capped_cylinder's.
Surface_mesh make_capped_cone_frustum(double r0_mm, double r1_mm, double length_mm, int n_around,
                                      const Point_3& base = Point_3(0, 0, 0));

/// \brief Several disjoint closed surfaces in one mesh (face labels kept).
void append_surface(Surface_mesh& into, const Surface_mesh& from);

/// \brief Kinds of random closed surfaces for the robustness run.
enum class Random_surface_kind { perturbed_sphere, blob, thin_tube, parallel_tubes, count };
const char* to_string(Random_surface_kind kind);

/// \brief A random closed surface of the given kind (a few hundred faces), reproducible from `seed`.
/// Perturbed spheres and blobs are star-shaped radial graphs (never self-intersecting); thin tubes
/// have radius/length down to 1/12; parallel tubes are two capped tubes with a gap down to 0.15
/// of their radius.
Surface_mesh make_random_surface(Random_surface_kind kind, std::uint32_t seed, int size_level = 0);

} // namespace cgal_vasc::aft
