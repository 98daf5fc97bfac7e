/// \file fuzz_read.h
/// \brief What a fuzz target does with one input, shared by the libFuzzer targets (fuzz_reader.cpp)
/// and the test that replays the seed corpus and the regression files (test/robustness/).
/// `fuzz_read(format, scratch, bytes)` writes the bytes to `scratch` (a file with the format's
/// extension) and reads them back with the library's reader. It returns normally when the reader
/// accepted the bytes, throws cgal_vasc::Error when it refused them; anything else is a bug.
/// Define CGAL_VASC_FUZZ_NO_PIPELINE where the pipeline (the config reader) is not linked.
#pragma once

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/image_io.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/io/volume_io.h>
#include <cgal_vasc/segment/paint.h>
#ifndef CGAL_VASC_FUZZ_NO_PIPELINE
#include <cgal_vasc/pipeline/pipeline.h>
#endif

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cgal_vasc::fuzz {

/// The formats with a fuzz target (fuzz/CMakeLists.txt), named as the folders of fuzz/corpus.
inline const std::vector<std::string>& formats() {
  static const std::vector<std::string> f{"nii", "nii_gz", "mha", "inr", "inr_gz", "vtk", "vti", "stl", "off",
                                          "ply", "obj", "vtp", "vtu", "msh", "mesh", "config", "paint"};
  return f;
}

/// The file extension of a format ("nii_gz" -> ".nii.gz").
inline std::string extension(const std::string& f) {
  if (f == "nii_gz") return ".nii.gz";
  if (f == "inr_gz") return ".inr.gz";
  if (f == "config") return ".json";
  return "." + f;
}

/// A bug that is not a refusal (thrown by the checks below; the fuzz targets trap on it).
struct Invariant_violation : std::logic_error {
  using std::logic_error::logic_error;
};

inline void write_scratch(const std::filesystem::path& path, std::string_view bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f)
    throw std::runtime_error("cannot write the scratch file " + path.string());
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) {
    std::fclose(f);
    throw std::runtime_error("cannot write the scratch file " + path.string());
  }
  std::fclose(f);
}

/// Reads `bytes` as `format` (gzip-compressing them first for nii_gz and inr_gz).
inline void fuzz_read(const std::string& f, const std::filesystem::path& scratch, std::string_view bytes) {
  if (f == "paint") {
    (void)segment::parse_paint_script(std::string(bytes), "fuzz.paint");
    return;
  }
  std::string compressed;
  if (f == "nii_gz" || f == "inr_gz") {
    compressed = io::gzip_compress(bytes, 1);
    bytes = compressed;
  }
  write_scratch(scratch, bytes);
  if (f == "nii" || f == "nii_gz" || f == "mha" || f == "inr" || f == "inr_gz" || f == "vtk" || f == "vti") {
    io::Image_read_options o;
    o.allow_non_finite = true;
    const auto image = io::read_image(scratch, o);
    (void)io::find_non_finite(image);
  } else if (f == "stl" || f == "off" || f == "ply" || f == "obj" || f == "vtp") {
    const auto soup = io::read_triangle_soup(scratch);
    for (const auto& t : soup.triangles)
      for (auto v : t)
        if (v >= soup.points.size())
          throw Invariant_violation("a triangle index is beyond the points");
    if (!soup.labels.empty() && soup.labels.size() != soup.triangles.size())
      throw Invariant_violation("labels and triangles differ in number");
  } else if (f == "vtu" || f == "msh" || f == "mesh") {
    const auto mesh = io::read_volume_mesh(scratch);
    for (const auto& t : mesh.tetrahedra)
      for (auto v : t)
        if (v >= mesh.points.size())
          throw Invariant_violation("a tetrahedron index is beyond the points");
    for (const auto& t : mesh.boundary_faces)
      for (auto v : t)
        if (v >= mesh.points.size())
          throw Invariant_violation("a boundary face index is beyond the points");
  } else if (f == "config") {
#ifndef CGAL_VASC_FUZZ_NO_PIPELINE
    (void)pipeline::read_pipeline_config(scratch);
#endif
  } else {
    throw std::invalid_argument("unknown fuzz format " + f);
  }
}

} // namespace cgal_vasc::fuzz
