/// \file test_surfaces.h
/// \brief Closed, labelled, outward-oriented test surfaces with known volumes for the volume
/// meshers (procedural, no file): an icosphere, a capped cylinder, a capped Y-bifurcation; and a
/// voxelisation of a closed surface into a Label_image (for the image form of Mesh_3).
#pragma once

#include <cgal_vasc/core/mesh_types.h>
#include <cgal_vasc/image/image.h>

namespace cgal_vasc::volume {

/// \brief Icosahedron (CGAL::make_icosahedron) refined by `subdivisions` Loop steps, every vertex
/// projected to the sphere; all faces labelled wall (1). 20 * 4^s triangles.
/// \throw Invalid_input for radius <= 0 or subdivisions outside [0, 7].
Labelled_surface<> make_sphere_surface(double radius, int subdivisions, const Point_3& centre = Point_3(0, 0, 0));

/// \brief Cylinder of `radius` along z from z = 0 to z = `length`, `segments` points around;
/// wall label 1 ("wall"), cap at z = 0 label 2 ("inlet"), cap at z = length label 3 ("outlet_1").
/// Wall rows about one edge apart, staggered by half a step; caps triangulated in concentric rings
/// (no fan). Planar caps, every vertex of a cap exactly at its z.
/// \throw Invalid_input for radius or length <= 0, segments < 6.
Labelled_surface<> make_capped_cylinder(double radius, double length, int segments);

/// \brief Capped Y-bifurcation: a parent cylinder (radius `radius`, along -z from the origin to
/// z = -`length`) and two daughter cylinders of radius `daughter_radius` leaving the origin at
/// +/- `half_angle_degrees` from +z in the x-z plane, each `length` long, all three meshed as one
/// closed surface. Labels: wall 1, parent cap 2 ("inlet"), daughter caps 3 and 4 ("outlet_1",
/// "outlet_2"). Built by meshing the union of the three capped cylinders as an implicit surface is
/// out of scope here: the surface is the boundary of a union computed with CGAL's corefinement.
/// \throw Invalid_input for bad dimensions; Algorithm_failure if the union cannot be computed.
Labelled_surface<> make_capped_y_bifurcation(double radius, double daughter_radius, double length,
                                             double half_angle_degrees, int segments);

/// \brief Voxels whose centre is inside `surface` get `label`, others 0. Grid: the surface's
/// bounding box grown by `margin_voxels` voxels, voxel size `spacing` mm, identity direction.
/// \throw Invalid_input: surface not closed, spacing <= 0; Resource_error for too many voxels.
image::Label_image voxelize_surface(const Surface_mesh& surface, double spacing, int margin_voxels = 2,
                                    std::uint8_t label = 1);

/// \brief Volume enclosed by a closed triangle surface (divergence theorem, mm^3).
double enclosed_volume(const Surface_mesh& surface);

} // namespace cgal_vasc::volume
