// MetaImage (.mha with the data in the same file, .mhd with the data in a separate file).
//
// Geometry (doc/io.md): world (LPS, as ITK reads it) = Offset + D diag(ElementSpacing) index,
// where TransformMatrix lists the direction of axis 0, then axis 1, then axis 2 (ITK's
// MetaImageIO: TransformMatrix[3 i + j] = D[j][i]). Note that VMTK places its surfaces
// differently: see io/vmtk_convention.h.
#include <cgal_vasc/io/internal/image_formats.h>

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/internal/data_source.h>

#include <cmath>
#include <cstring>
#include <map>
#include <memory>

namespace cgal_vasc::io::internal {

namespace {

struct Met_type {
  const char* name;
  Voxel_type type;
};
constexpr Met_type met_types[] = {{"MET_UCHAR", Voxel_type::u8},   {"MET_CHAR", Voxel_type::i8},
                                  {"MET_USHORT", Voxel_type::u16}, {"MET_SHORT", Voxel_type::i16},
                                  {"MET_UINT", Voxel_type::u32},   {"MET_INT", Voxel_type::i32},
                                  {"MET_FLOAT", Voxel_type::f32},  {"MET_DOUBLE", Voxel_type::f64}};

bool is_true(const std::string& v) {
  const std::string l = lower(trim(v));
  return l == "true" || l == "1" || l == "yes";
}

std::vector<double> numbers(const std::string& value, std::size_t count, const std::string& what,
                            const std::string& key) {
  const auto parts = split_blanks(value);
  if (parts.size() < count)
    throw Format_error(what + ": " + key + " has " + std::to_string(parts.size()) + " values, expected " +
                       std::to_string(count));
  std::vector<double> v;
  for (std::size_t i = 0; i < count; ++i)
    v.push_back(parse_double(parts[i], what, key));
  return v;
}

/// ITK-style anatomical orientation code of a direction matrix: for each axis the letter of the
/// side it comes from (identity is "RAI"; aorta.mha's diag(-1, -1, 1) is "LPI").
std::string orientation_code(const Mat3& d) {
  std::string code;
  for (int c = 0; c < 3; ++c) {
    int best = 0;
    for (int r = 1; r < 3; ++r)
      if (std::abs(d[3 * r + c]) > std::abs(d[3 * best + c]))
        best = r;
    const bool positive = d[3 * best + c] > 0;
    const char letters[3][2] = {{'R', 'L'}, {'A', 'P'}, {'I', 'S'}};
    code.push_back(letters[best][positive ? 0 : 1]);
  }
  return code;
}

} // namespace

Any_image read_metaimage(const std::filesystem::path& path) {
  const std::string what = "'" + path.string() + "'";
  Data_source source(path, 1 << 20);
  // MetaImage compresses its voxel data itself (CompressedData = True); a gzipped .mha/.mhd is not
  // MetaImage, and its content size is unknown until inflated, which the offsets below rely on.
  if (source.gzip())
    throw Format_error(what + ": not a MetaImage file (wrong magic: gzip data; MetaImage compresses with "
                              "CompressedData = True)");
  const std::string_view bytes = source.head();
  std::map<std::string, std::string> keys; // lower-case key -> value
  std::size_t pos = 0;
  std::size_t data_start = std::string::npos;
  std::size_t lines = 0;
  while (pos < bytes.size()) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos)
      eol = bytes.size();
    const std::string_view line = trim(bytes.substr(pos, eol - pos));
    pos = std::min(bytes.size(), eol + 1);
    if (line.empty())
      continue;
    if (++lines > 10000)
      throw Format_error(what + ": oversized MetaImage header (more than 10000 lines before ElementDataFile)");
    if (line.size() > 100000)
      throw Format_error(what + ": oversized MetaImage header (line " + std::to_string(lines) + " is longer than " +
                         "100000 bytes)");
    const auto eq = line.find('=');
    if (eq == std::string_view::npos) {
      if (lines == 1)
        throw Format_error(what + ": not a MetaImage file (the first line is not 'Key = Value')");
      throw Format_error(what + ": malformed MetaImage header line '" + std::string(line.substr(0, 60)) + "'");
    }
    const std::string key = lower(trim(line.substr(0, eq)));
    const std::string value(trim(line.substr(eq + 1)));
    if (lines == 1 && key != "objecttype" && key != "ndims")
      throw Format_error(what + ": not a MetaImage file (wrong magic: first key '" + key +
                         "', expected ObjectType or NDims)");
    keys[key] = value;
    if (key == "elementdatafile") {
      data_start = pos;
      break;
    }
  }
  if (data_start == std::string::npos)
    throw Format_error(what + ": truncated MetaImage header (no ElementDataFile line)");
  auto get = [&](const std::string& k) -> const std::string* {
    const auto it = keys.find(k);
    return it == keys.end() ? nullptr : &it->second;
  };
  if (const auto* o = get("objecttype"); o && lower(*o) != "image")
    throw Format_error(what + ": MetaImage ObjectType is '" + *o + "', not Image");
  const auto* nd = get("ndims");
  if (!nd)
    throw Format_error(what + ": MetaImage header has no NDims");
  const std::int64_t ndims = parse_int(*nd, what, "NDims");
  if (ndims < 1 || ndims > 4)
    throw Format_error(what + ": NDims = " + std::to_string(ndims) + " (only 1 to 3 dimensions are supported)");
  const std::size_t n = static_cast<std::size_t>(ndims);
  const auto* ds = get("dimsize");
  if (!ds)
    throw Format_error(what + ": MetaImage header has no DimSize");
  const auto dim_parts = split_blanks(*ds);
  if (dim_parts.size() < n)
    throw Format_error(what + ": DimSize has " + std::to_string(dim_parts.size()) + " values for NDims = " +
                       std::to_string(n));
  std::array<std::int64_t, 3> dims{1, 1, 1};
  for (std::size_t a = 0; a < n; ++a) {
    const std::int64_t d = parse_int(dim_parts[a], what, "DimSize");
    if (a < 3)
      dims[a] = d;
    else if (d != 1)
      throw Format_error(what + ": 4D image (DimSize[3] = " + std::to_string(d) + "); only 3D images are supported");
  }
  Vec3 spacing{1, 1, 1}, origin{0, 0, 0};
  Mat3 direction{1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::size_t ng = std::min<std::size_t>(n, 3);
  const std::string* sp = get("elementspacing");
  if (!sp)
    sp = get("elementsize");
  if (sp) {
    const auto v = numbers(*sp, ng, what, "ElementSpacing");
    for (std::size_t a = 0; a < ng; ++a)
      spacing[a] = v[a];
  }
  const std::string* off = get("offset");
  if (!off)
    off = get("origin");
  if (!off)
    off = get("position");
  if (off) {
    const auto v = numbers(*off, ng, what, "Offset");
    for (std::size_t a = 0; a < ng; ++a)
      origin[a] = v[a];
  }
  const std::string* tm = get("transformmatrix");
  if (!tm)
    tm = get("rotation");
  if (!tm)
    tm = get("orientation");
  if (tm) {
    const auto v = numbers(*tm, n * n, what, "TransformMatrix");
    for (std::size_t axis = 0; axis < ng; ++axis)
      for (std::size_t r = 0; r < ng; ++r)
        direction[3 * r + axis] = v[axis * n + r];
  }
  if (const auto* ch = get("elementnumberofchannels"); ch && parse_int(*ch, what, "ElementNumberOfChannels") != 1)
    throw Format_error(what + ": unsupported voxel type: " + *ch + " channels per voxel (only scalar images)");
  const auto* et = get("elementtype");
  if (!et)
    throw Format_error(what + ": MetaImage header has no ElementType");
  Voxel_type type = Voxel_type::u8;
  bool known = false;
  for (const auto& t : met_types)
    if (*et == t.name) {
      type = t.type;
      known = true;
    }
  if (!known)
    throw Format_error(what + ": unsupported voxel type ElementType = " + *et +
                       " (supported: MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, "
                       "MET_DOUBLE)");
  Endian order = Endian::little;
  const std::string* msb = get("elementbyteordermsb");
  if (!msb)
    msb = get("binarydatabyteordermsb");
  if (msb && is_true(*msb))
    order = Endian::big;
  const bool binary = !get("binarydata") || is_true(*get("binarydata"));
  const bool compressed = get("compresseddata") && is_true(*get("compresseddata"));
  std::int64_t header_skip = 0;
  if (const auto* hs = get("headersize"))
    header_skip = parse_int(*hs, what, "HeaderSize");

  const Image_geometry g = checked_geometry(dims, spacing, origin, direction, what);
  const std::uint64_t need = data_bytes(g, type);

  // Where the voxel data lives: after the header (LOCAL) or in another file.
  const std::string& file = keys["elementdatafile"];
  std::unique_ptr<Data_source> external;
  Data_source* data = &source;
  std::uint64_t offset = data_start;
  std::string data_name = what;
  if (lower(file) != "local") {
    if (lower(file) == "list" || file.find('%') != std::string::npos)
      throw Format_error(what + ": ElementDataFile '" + file + "' (one file per slice) is not supported");
    std::filesystem::path data_path = file;
    if (data_path.is_relative())
      data_path = path.parent_path() / data_path;
    data_name = "'" + data_path.string() + "' (data file of " + what + ")";
    std::error_code ec;
    if (!std::filesystem::exists(data_path, ec))
      throw Io_error(what + ": its data file '" + data_path.string() + "' (ElementDataFile) does not exist");
    external = std::make_unique<Data_source>(data_path, 1 << 16);
    if (external->gzip())
      throw Format_error(data_name + ": gzip-compressed data files are not MetaImage (use CompressedData = True)");
    data = external.get();
    offset = 0;
  }
  const std::uint64_t available = data->size() - std::min(data->size(), offset);
  if (header_skip == -1) { // data at the end of the file
    if (compressed)
      throw Format_error(what + ": HeaderSize = -1 cannot be used with CompressedData");
    if (available < need)
      throw Format_error(data_name + ": truncated: " + std::to_string(available) + " bytes for " +
                         std::to_string(need) + " bytes of voxel data");
    offset = data->size() - need;
  } else if (header_skip > 0) {
    if (std::uint64_t(header_skip) > available)
      throw Format_error(data_name + ": HeaderSize " + std::to_string(header_skip) + " is beyond the end of the data");
    offset += std::uint64_t(header_skip);
  } else if (header_skip < 0) {
    throw Format_error(what + ": HeaderSize = " + std::to_string(header_skip) + " is invalid");
  }
  const std::uint64_t rest = data->size() - offset;

  if (!binary) {
    if (rest > (std::uint64_t(1) << 36))
      throw Resource_error(data_name + ": ASCII data of " + std::to_string(rest) + " bytes is too large");
    std::string text(static_cast<std::size_t>(rest), '\0');
    data->read(offset, text.size(), text.data(), data_name);
    Any_image im = allocate_image(type, g);
    std::size_t p = 0;
    parse_ascii_values(text, p, g.voxel_count(), type, voxel_data(im), data_name);
    return im;
  }
  if (compressed) {
    std::uint64_t csize = rest;
    if (const auto* cs = get("compresseddatasize")) {
      const std::int64_t c = parse_int(*cs, what, "CompressedDataSize");
      if (c <= 0 || std::uint64_t(c) > rest)
        throw Format_error(data_name + ": truncated: CompressedDataSize is " + std::to_string(c) + " but " +
                           std::to_string(rest) + " bytes follow the header");
      csize = std::uint64_t(c);
    }
    // Deflate cannot compress better than about 1032:1: refuse absurd claims before allocating.
    if (need / 1032 > csize + 64)
      throw Format_error(data_name + ": inconsistent header: " + std::to_string(csize) +
                         " compressed bytes cannot hold DimSize " + std::to_string(dims[0]) + "x" +
                         std::to_string(dims[1]) + "x" + std::to_string(dims[2]) + " (" + std::to_string(need) +
                         " bytes)");
    std::string z(static_cast<std::size_t>(csize), '\0');
    data->read(offset, z.size(), z.data(), data_name);
    Any_image im = allocate_image(type, g);
    zlib_decompress_into(z, voxel_data(im), static_cast<std::size_t>(need), data_name);
    to_native_in_place(voxel_data(im), g.voxel_count(), voxel_size(type), order);
    return im;
  }
  if (rest < need)
    throw Format_error(data_name + ": truncated: the voxel data needs " + std::to_string(need) + " bytes (DimSize " +
                       std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                       ", " + *et + "), the file has " + std::to_string(rest));
  Any_image im = allocate_image(type, g);
  data->read(offset, static_cast<std::size_t>(need), voxel_data(im), data_name);
  to_native_in_place(voxel_data(im), g.voxel_count(), voxel_size(type), order);
  return im;
}

void write_metaimage(const std::filesystem::path& path, const Any_image& input, const Image_write_options& options) {
  const Any_image image = without_rescale(input);
  const Image_geometry& g = image.geometry();
  const Voxel_type type = image.voxel_type();
  const char* type_name = "";
  for (const auto& t : met_types)
    if (t.type == type)
      type_name = t.name;
  const bool local = full_extension(path) == ".mha";
  const std::size_t size = static_cast<std::size_t>(data_bytes(g, type));
  const std::string_view raw(static_cast<const char*>(voxel_data(image)), size);
  std::string compressed;
  if (options.compress)
    compressed = zlib_compress(raw, options.compression_level);
  const std::string_view payload = options.compress ? std::string_view(compressed) : raw;

  auto triple = [](const Vec3& v) {
    return format_number(v[0]) + " " + format_number(v[1]) + " " + format_number(v[2]);
  };
  std::string h;
  h += "ObjectType = Image\nNDims = 3\nBinaryData = True\n";
  h += std::string("BinaryDataByteOrderMSB = ") + (native_endian == Endian::big ? "True" : "False") + "\n";
  h += std::string("CompressedData = ") + (options.compress ? "True" : "False") + "\n";
  if (options.compress)
    h += "CompressedDataSize = " + std::to_string(compressed.size()) + "\n";
  h += "TransformMatrix =";
  for (int axis = 0; axis < 3; ++axis)
    for (int r = 0; r < 3; ++r)
      h += " " + format_number(g.direction[3 * std::size_t(r) + std::size_t(axis)]);
  h += "\nOffset = " + triple(g.origin) + "\n";
  h += "CenterOfRotation = 0 0 0\n";
  h += "AnatomicalOrientation = " + orientation_code(g.direction) + "\n";
  h += "ElementSpacing = " + triple(g.spacing) + "\n";
  h += "DimSize = " + std::to_string(g.dims[0]) + " " + std::to_string(g.dims[1]) + " " + std::to_string(g.dims[2]) + "\n";
  h += std::string("ElementType = ") + type_name + "\n";
  if (local) {
    h += "ElementDataFile = LOCAL\n";
    Atomic_output_file out(path);
    out.stream().write(h.data(), static_cast<std::streamsize>(h.size()));
    out.stream().write(payload.data(), static_cast<std::streamsize>(payload.size()));
    out.commit();
    return;
  }
  // .mhd: the data goes to <stem>.raw (or .zraw when compressed) next to the header.
  std::filesystem::path data_path = path;
  data_path.replace_extension(options.compress ? ".zraw" : ".raw");
  h += "ElementDataFile = " + data_path.filename().string() + "\n";
  Atomic_output_file data_out(data_path);
  data_out.stream().write(payload.data(), static_cast<std::streamsize>(payload.size()));
  Atomic_output_file header_out(path);
  header_out.stream().write(h.data(), static_cast<std::streamsize>(h.size()));
  data_out.commit();
  header_out.commit();
}

} // namespace cgal_vasc::io::internal
