/// \file lattice_tables.h
/// \brief Tables of the 256 configurations of the 2x2x2 voxels around a lattice vertex, used by
/// the direct tessellation (internal; exposed for tests).
///
/// Voxel b = dx + 2 dy + 4 dz of the block around lattice vertex V is voxel V - 1 + (dx, dy, dz);
/// the configuration has bit b set when that voxel is inside. Face slot axis * 8 + b_low is the
/// face between voxels b_low and b_low + e_axis (bit `axis` of b_low is 0). Half-axis a * 2 + d is
/// the lattice edge from V toward -e_a (d = 0) or +e_a (d = 1).
#pragma once

#include <cstdint>

namespace cgal_vasc::surface::internal {

struct Lattice_vertex_tables {
  std::uint8_t circuits[256];        ///< number of circuits (vertex copies) of each configuration
  std::int8_t circuit[256][24];      ///< circuit of each boundary face slot, -1 if not a boundary face
  std::uint8_t diagonal[256][6];     ///< 1 if the half-axis edge has two diagonal inside voxels
  double direction[256][4][3];       ///< unit direction from V to the centroid of each circuit's face centres
};

const Lattice_vertex_tables& lattice_vertex_tables();

} // namespace cgal_vasc::surface::internal
