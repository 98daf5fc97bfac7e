/// \file image_io.h
/// \brief Read and write 3D images; the format is chosen from the file name.
///
/// Formats: NIfTI-1 (.nii, .nii.gz), MetaImage (.mha, .mhd + raw, zlib data), INRIMAGE-4 (.inr,
/// .inr.gz), VTK legacy STRUCTURED_POINTS (.vtk), VTK XML ImageData (.vti). World coordinates are
/// converted to LPS (see image/image.h and doc/image.md).
#pragma once

#include <cgal_vasc/image/any_image.h>

#include <filesystem>

namespace cgal_vasc::io {

/// \brief Reads an image.
/// \throw Io_error if the file cannot be read; Format_error if it is malformed (the message
/// names the file and the problem); Resource_error for absurd dimensions, before allocating.
image::Any_image read_image(const std::filesystem::path& path);

/// \brief Writes an image (atomically: temporary name, then rename).
/// \throw Io_error, or Invalid_input if the format cannot hold the voxel type.
void write_image(const std::filesystem::path& path, const image::Any_image& image);

/// \brief Convenience: writes a typed image.
template <class T>
void write_image(const std::filesystem::path& path, const image::Image<T>& image) {
  image::Any_image any{image::Any_image::Variant(image)};
  write_image(path, any);
}

} // namespace cgal_vasc::io
