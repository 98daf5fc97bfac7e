/// \file render.h
/// \brief A small software rasteriser for the report: a triangle surface drawn from a side,
/// orthographic, z-buffered, Lambert-shaded, faces coloured by boundary label. No GPU, no X
/// server, no extra dependency, deterministic pixels (see doc/pipeline.md for why not VTK).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cgal_vasc::pipeline {

/// \brief A triangle soup to draw (world mm); `labels` empty or one per triangle.
struct Render_mesh {
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<int> labels;
};

/// \brief An 8-bit RGB picture, rows top to bottom.
struct Rgb_picture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb; ///< 3 * width * height
};

/// \brief Which side the camera looks from (world LPS axes): anterior looks along +y (from the
/// patient's front), lateral along -x (from the patient's left), superior along -z (from above).
enum class View { anterior, lateral, superior };

struct Render_parameters {
  int size_px = 360;          ///< longest side of the picture, pixels
  bool draw_edges = false;    ///< darken triangle edges (useful below ~20 K triangles)
  std::array<std::uint8_t, 3> background{255, 255, 255};
};

/// \brief Colour of a boundary label (1 = wall: light red; caps: a fixed palette).
std::array<std::uint8_t, 3> label_colour(int label);

/// \brief Draws `mesh` from `view`. An empty mesh gives a blank picture.
Rgb_picture render_surface(const Render_mesh& mesh, View view, const Render_parameters& parameters = {});

/// \brief Places pictures side by side (tops aligned, gap of `gap_px` background pixels).
Rgb_picture side_by_side(const std::vector<Rgb_picture>& pictures, int gap_px = 8,
                         std::array<std::uint8_t, 3> background = {255, 255, 255});

} // namespace cgal_vasc::pipeline
