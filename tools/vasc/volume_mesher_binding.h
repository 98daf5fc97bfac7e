/// \file volume_mesher_binding.h
/// \brief Binds the volume meshers this build has (TetGen in its AGPL target, CGAL Mesh_3, our
/// advancing front) to the pipeline's Volume_mesher callback. Compiled into `vasc` and the tests,
/// never into the library, so the library stays free of the TetGen licence.
#pragma once

#include <cgal_vasc/pipeline/pipeline.h>

namespace vasc {
/// \brief The mesher named by `parameters.mesher` at call time.
/// \throw cgal_vasc::Invalid_input when this build lacks it.
cgal_vasc::pipeline::Volume_mesher make_volume_mesher();
} // namespace vasc
