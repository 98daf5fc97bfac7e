// NIfTI-1 single-file images (.nii, .nii.gz): reader and writer.
//
// Geometry (doc/io.md): the sform is used when sform_code > 0, else the qform when
// qform_code > 0, else diag(pixdim) with origin 0 (NIfTI "method 1"). NIfTI's world is RAS;
// cgal_vasc's is LPS, so the first two rows of the affine are negated. Spatial units (xyzt_units)
// are converted to mm. scl_slope/scl_inter become Any_image::slope/intercept (slope 0 or
// non-finite means "no rescale", as nibabel writes it).
#include <cgal_vasc/io/internal/image_formats.h>

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/internal/data_source.h>

#include <cmath>
#include <cstring>

namespace cgal_vasc::io::internal {

namespace {

constexpr std::size_t header_size = 348;

struct Nifti_type {
  std::int16_t code;
  Voxel_type type;
};
constexpr Nifti_type nifti_types[] = {{2, Voxel_type::u8},   {256, Voxel_type::i8},  {512, Voxel_type::u16},
                                      {4, Voxel_type::i16},  {768, Voxel_type::u32}, {8, Voxel_type::i32},
                                      {16, Voxel_type::f32}, {64, Voxel_type::f64}};

const char* nifti_type_name(std::int16_t code) {
  switch (code) {
  case 1: return "binary (1 bit)";
  case 32: return "complex64";
  case 128: return "RGB24";
  case 1024: return "int64";
  case 1280: return "uint64";
  case 1536: return "float128";
  case 1792: return "complex128";
  case 2048: return "complex256";
  case 2304: return "RGBA32";
  default: return "unknown";
  }
}

/// Rotation matrix of a unit quaternion (b, c, d), a = sqrt(1 - b^2 - c^2 - d^2) (nifti1.h).
Mat3 quaternion_matrix(double b, double c, double d) {
  double a = 1.0 - (b * b + c * c + d * d);
  if (a < 1e-7) { // a is ~0: 180 degree rotation; renormalise (b, c, d)
    const double s = 1.0 / std::sqrt(b * b + c * c + d * d);
    b *= s;
    c *= s;
    d *= s;
    a = 0.0;
  } else {
    a = std::sqrt(a);
  }
  return {a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c),
          2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b),
          2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b};
}

/// Quaternion (b, c, d) of a proper rotation matrix R (a >= 0), as nifti_mat44_to_quatern.
std::array<double, 3> matrix_quaternion(const Mat3& r) {
  const double r11 = r[0], r12 = r[1], r13 = r[2], r21 = r[3], r22 = r[4], r23 = r[5], r31 = r[6], r32 = r[7],
               r33 = r[8];
  double a = r11 + r22 + r33 + 1.0, b, c, d;
  if (a > 0.5) {
    a = 0.5 * std::sqrt(a);
    b = 0.25 * (r32 - r23) / a;
    c = 0.25 * (r13 - r31) / a;
    d = 0.25 * (r21 - r12) / a;
  } else {
    const double xd = 1.0 + r11 - (r22 + r33), yd = 1.0 + r22 - (r11 + r33), zd = 1.0 + r33 - (r11 + r22);
    if (xd > 1.0) {
      b = 0.5 * std::sqrt(xd);
      c = 0.25 * (r12 + r21) / b;
      d = 0.25 * (r13 + r31) / b;
      a = 0.25 * (r32 - r23) / b;
    } else if (yd > 1.0) {
      c = 0.5 * std::sqrt(yd);
      b = 0.25 * (r12 + r21) / c;
      d = 0.25 * (r23 + r32) / c;
      a = 0.25 * (r13 - r31) / c;
    } else {
      d = 0.5 * std::sqrt(zd);
      b = 0.25 * (r13 + r31) / d;
      c = 0.25 * (r23 + r32) / d;
      a = 0.25 * (r21 - r12) / d;
    }
    if (a < 0.0) {
      b = -b;
      c = -c;
      d = -d;
    }
  }
  return {b, c, d};
}

double det3(const Mat3& m) {
  return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

bool is_orthonormal(const Mat3& m) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double dot = 0;
      for (int r = 0; r < 3; ++r)
        dot += m[3 * r + a] * m[3 * r + b];
      if (std::abs(dot - (a == b ? 1.0 : 0.0)) > 1e-6)
        return false;
    }
  return true;
}

} // namespace

Any_image read_nifti(const std::filesystem::path& path) {
  const std::string what = "'" + path.string() + "'";
  Data_source source(path, 1 << 16);
  const std::string_view bytes = source.head();
  if (bytes.size() < header_size)
    throw Format_error(what + ": truncated NIfTI header (" + std::to_string(bytes.size()) + " of 348 bytes)");
  Endian order = Endian::little;
  const auto sizeof_hdr_le = read_le<std::int32_t>(bytes, 0, what);
  if (sizeof_hdr_le == 348)
    order = Endian::little;
  else if (byte_swapped(sizeof_hdr_le) == 348)
    order = Endian::big;
  else if (sizeof_hdr_le == 540 || byte_swapped(sizeof_hdr_le) == 540)
    throw Format_error(what + ": NIfTI-2 files are not supported (sizeof_hdr = 540); convert to NIfTI-1");
  else
    throw Format_error(what + ": not a NIfTI-1 file (sizeof_hdr is " + std::to_string(sizeof_hdr_le) +
                       ", expected 348)");
  const std::string_view magic(bytes.data() + 344, 4);
  if (magic == std::string_view("ni1\0", 4))
    throw Format_error(what + ": a NIfTI .hdr/.img pair header (magic 'ni1'); only single-file .nii is supported");
  if (magic != std::string_view("n+1\0", 4))
    throw Format_error(what + ": wrong NIfTI magic (expected 'n+1'; Analyze 7.5 files are not supported)");
  const auto rd16 = [&](std::size_t o) { return read_value<std::int16_t>(bytes, o, order, what); };
  const auto rdf = [&](std::size_t o) { return static_cast<double>(read_value<float>(bytes, o, order, what)); };

  std::int16_t dim[8];
  for (int i = 0; i < 8; ++i)
    dim[i] = rd16(40 + 2 * std::size_t(i));
  if (dim[0] < 1 || dim[0] > 7)
    throw Format_error(what + ": dim[0] = " + std::to_string(dim[0]) + " is not a number of dimensions in 1..7");
  std::array<std::int64_t, 3> dims{1, 1, 1};
  for (int i = 1; i <= dim[0]; ++i) {
    if (dim[i] < 1)
      throw Format_error(what + ": dim[" + std::to_string(i) + "] = " + std::to_string(dim[i]) +
                         " (must be at least 1)");
    if (i <= 3)
      dims[std::size_t(i - 1)] = dim[i];
    else if (dim[i] > 1)
      throw Format_error(what + ": " + std::to_string(dim[0]) + "-dimensional image (dim[" + std::to_string(i) +
                         "] = " + std::to_string(dim[i]) + "); only 3D images are supported");
  }
  const std::int16_t datatype = rd16(70), bitpix = rd16(72);
  Voxel_type type = Voxel_type::u8;
  bool known = false;
  for (const auto& t : nifti_types)
    if (t.code == datatype) {
      type = t.type;
      known = true;
    }
  if (!known)
    throw Format_error(what + ": unsupported NIfTI datatype " + std::to_string(datatype) + " (" +
                       nifti_type_name(datatype) + ")");
  if (bitpix != std::int16_t(8 * voxel_size(type)))
    throw Format_error(what + ": inconsistent header: bitpix " + std::to_string(bitpix) + " for datatype " +
                       std::to_string(datatype) + " (" + image::voxel_type_name(type) + ")");

  double pixdim[8];
  for (int i = 0; i < 8; ++i)
    pixdim[i] = rdf(76 + 4 * std::size_t(i));
  const double vox_offset = rdf(108);
  double slope = rdf(112), intercept = rdf(116);
  const unsigned char xyzt_units = static_cast<unsigned char>(bytes[123]);
  const std::int16_t qform_code = rd16(252), sform_code = rd16(254);

  double unit = 1.0; // to mm
  switch (xyzt_units & 0x07) {
  case 1: unit = 1000.0; break; // metre
  case 3: unit = 0.001; break;  // micron
  default: break;               // 0 (unknown, taken as mm) or 2 (mm)
  }

  Mat3 affine{};   // RAS, columns = index axes (spacing included)
  Vec3 offset{};   // RAS
  if (sform_code > 0) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        affine[3 * r + c] = rdf(280 + 16 * std::size_t(r) + 4 * std::size_t(c));
      offset[r] = rdf(280 + 16 * std::size_t(r) + 12);
    }
  } else if (qform_code > 0) {
    const Mat3 rot = quaternion_matrix(rdf(256), rdf(260), rdf(264));
    const double qfac = pixdim[0] < 0 ? -1.0 : 1.0;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        affine[3 * r + c] = rot[3 * r + c] * std::abs(pixdim[c + 1]) * (c == 2 ? qfac : 1.0);
    offset = {rdf(268), rdf(272), rdf(276)};
  } else {
    for (int c = 0; c < 3; ++c)
      affine[4 * c] = std::abs(pixdim[c + 1]);
  }
  // Units, then RAS -> LPS (negate x and y rows).
  Vec3 spacing{}, origin{};
  Mat3 direction{};
  for (int r = 0; r < 3; ++r) {
    const double flip = r < 2 ? -1.0 : 1.0;
    origin[r] = flip * offset[r] * unit;
    for (int c = 0; c < 3; ++c)
      affine[3 * r + c] *= flip * unit;
  }
  for (int c = 0; c < 3; ++c) {
    const double n = std::sqrt(affine[c] * affine[c] + affine[3 + c] * affine[3 + c] + affine[6 + c] * affine[6 + c]);
    spacing[c] = n;
    for (int r = 0; r < 3; ++r)
      direction[3 * r + c] = (n > 0 ? affine[3 * r + c] / n : (r == c ? 1.0 : 0.0)) + 0.0; // no -0
  }
  for (double& o : origin)
    o += 0.0;
  if (!(std::isfinite(slope) && std::isfinite(intercept)) || slope == 0.0) {
    slope = 1.0;
    intercept = 0.0;
  }
  const Image_geometry g = checked_geometry(dims, spacing, origin, direction, what);

  if (!std::isfinite(vox_offset) || vox_offset < double(header_size) || vox_offset != std::floor(vox_offset))
    throw Format_error(what + ": inconsistent header: vox_offset " + format_number(vox_offset) +
                       " is not an integer of at least 348");
  // Compared as doubles before the conversion: a float vox_offset may be far beyond any integer type
  // (found by fuzzing: 4.5e30 converted to size_t is undefined behaviour).
  if (source.size_known() && vox_offset > double(source.size()))
    throw Format_error(what + ": inconsistent header: vox_offset " + format_number(static_cast<float>(vox_offset)) +
                       " is beyond the end of the data (" + std::to_string(source.size()) + " bytes)");
  if (vox_offset > double(source.max_content_size()))
    throw Format_error(what + ": inconsistent header: vox_offset " + format_number(static_cast<float>(vox_offset)) +
                       " is beyond what the compressed file can hold (at most " +
                       std::to_string(source.max_content_size()) + " bytes)");
  const auto start = static_cast<std::uint64_t>(vox_offset);
  const std::uint64_t need = data_bytes(g, type);
  if (need > source.max_content_size() - start)
    throw Format_error(what + ": truncated: the voxel data needs " + std::to_string(need) + " bytes after offset " +
                       std::to_string(start) + (source.size_known() ? ", the file has " + std::to_string(source.size() - start)
                                                                    : ", more than the compressed file can hold"));
  Any_image im = allocate_image(type, g);
  source.read(start, static_cast<std::size_t>(need), voxel_data(im), what);
  source.finish(what);
  to_native_in_place(voxel_data(im), g.voxel_count(), voxel_size(type), order);
  im.slope = slope;
  im.intercept = intercept;
  return im;
}

void write_nifti(const std::filesystem::path& path, const Any_image& image, const Image_write_options& options) {
  const Image_geometry& g = image.geometry();
  for (int a = 0; a < 3; ++a)
    if (g.dims[a] > 32767)
      throw Invalid_input("'" + path.string() + "': NIfTI-1 cannot hold a dimension of " +
                          std::to_string(g.dims[a]) + " (at most 32767)");
  const Voxel_type type = image.voxel_type();
  std::int16_t datatype = 0;
  for (const auto& t : nifti_types)
    if (t.type == type)
      datatype = t.code;

  std::string h(352, '\0');
  auto put = [&](std::size_t offset, auto value) { std::memcpy(&h[offset], &value, sizeof value); };
  // Written in the machine's byte order (little-endian on every platform we build for); readers
  // detect the order from sizeof_hdr.
  put(0, std::int32_t(348));
  put(40, std::int16_t(3));
  for (int a = 0; a < 3; ++a)
    put(42 + 2 * std::size_t(a), static_cast<std::int16_t>(g.dims[a]));
  for (int a = 3; a < 7; ++a)
    put(42 + 2 * std::size_t(a), std::int16_t(1));
  put(70, datatype);
  put(72, static_cast<std::int16_t>(8 * voxel_size(type)));

  // LPS -> RAS: negate the x and y rows of D diag(spacing) and of the origin.
  Mat3 affine = g.index_to_world_matrix();
  Vec3 offset = g.origin;
  Mat3 rot = g.direction;
  for (int r = 0; r < 2; ++r) {
    offset[r] = -offset[r];
    for (int c = 0; c < 3; ++c) {
      affine[3 * r + c] = -affine[3 * r + c];
      rot[3 * r + c] = -rot[3 * r + c];
    }
  }
  const bool orthonormal = is_orthonormal(rot);
  double qfac = 1.0;
  if (orthonormal && det3(rot) < 0) {
    qfac = -1.0;
    for (int r = 0; r < 3; ++r)
      rot[3 * r + 2] = -rot[3 * r + 2];
  }
  put(76, static_cast<float>(qfac));
  for (int a = 0; a < 3; ++a)
    put(80 + 4 * std::size_t(a), static_cast<float>(g.spacing[a]));
  for (int a = 3; a < 7; ++a)
    put(80 + 4 * std::size_t(a), 1.0f);
  put(108, 352.0f);
  put(112, static_cast<float>(image.has_rescale() ? image.slope : 1.0));
  put(116, static_cast<float>(image.has_rescale() ? image.intercept : 0.0));
  h[123] = 2 | 8; // mm, seconds
  const char descrip[] = "cgal_vasc";
  std::memcpy(&h[148], descrip, sizeof descrip - 1);
  put(252, std::int16_t(orthonormal ? 1 : 0)); // qform_code: scanner anatomical
  put(254, std::int16_t(1));                   // sform_code: scanner anatomical
  if (orthonormal) {
    const auto q = matrix_quaternion(rot);
    for (int a = 0; a < 3; ++a)
      put(256 + 4 * std::size_t(a), static_cast<float>(q[a]));
  }
  for (int a = 0; a < 3; ++a)
    put(268 + 4 * std::size_t(a), static_cast<float>(offset[a]));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      put(280 + 16 * std::size_t(r) + 4 * std::size_t(c), static_cast<float>(affine[3 * r + c]));
    put(280 + 16 * std::size_t(r) + 12, static_cast<float>(offset[r]));
  }
  std::memcpy(&h[344], "n+1\0", 4);
  // Bytes 348..351: no extensions.

  const std::size_t data_size = static_cast<std::size_t>(data_bytes(g, type));
  const char* data = static_cast<const char*>(voxel_data(image));
  Atomic_output_file out(path);
  if (full_extension(path) == ".nii.gz") {
    std::string whole;
    whole.reserve(h.size() + data_size);
    whole.append(h);
    whole.append(data, data_size);
    const std::string gz = gzip_compress(whole, options.compression_level);
    out.stream().write(gz.data(), static_cast<std::streamsize>(gz.size()));
  } else {
    out.stream().write(h.data(), static_cast<std::streamsize>(h.size()));
    out.stream().write(data, static_cast<std::streamsize>(data_size));
  }
  out.commit();
}

} // namespace cgal_vasc::io::internal
