// INRIMAGE-4 (.inr, .inr.gz), the format of CGAL's image examples.
//
// Geometry (doc/io.md): the format has spacing VX/VY/VZ and (CGAL >= 4) origin TX/TY/TZ, no
// direction: world = (TX, TY, TZ) + diag(VX, VY, VZ) index, identity direction, taken as LPS.
#include <cgal_vasc/io/internal/image_formats.h>

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/io/compression.h>
#include <cgal_vasc/io/internal/data_source.h>

#include <map>

namespace cgal_vasc::io::internal {

namespace {
constexpr std::string_view inr_magic = "#INRIMAGE-4#{";
constexpr std::string_view inr_end = "##}\n";
} // namespace

Any_image read_inrimage(const std::filesystem::path& path) {
  const std::string what = "'" + path.string() + "'";
  Data_source source(path, 1 << 16);
  const std::string_view bytes = source.head();
  if (bytes.compare(0, inr_magic.size(), inr_magic) != 0)
    throw Format_error(what + ": not an INRIMAGE-4 file (wrong magic: expected '#INRIMAGE-4#{')");
  const std::size_t end = bytes.find(inr_end);
  if (end == std::string::npos)
    throw Format_error(what + ": truncated INRIMAGE header (no '##}' line)");
  const std::size_t header_length = (end + inr_end.size() + 255) / 256 * 256;
  std::map<std::string, std::string> keys;
  std::size_t pos = inr_magic.size();
  while (pos < end) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos || eol > end)
      eol = end;
    const std::string_view line = trim(std::string_view(bytes).substr(pos, eol - pos));
    pos = eol + 1;
    if (line.empty() || line.front() == '#')
      continue;
    const auto eq = line.find('=');
    if (eq == std::string_view::npos)
      throw Format_error(what + ": malformed INRIMAGE header line '" + std::string(line.substr(0, 60)) + "'");
    keys[std::string(trim(line.substr(0, eq)))] = std::string(trim(line.substr(eq + 1)));
  }
  auto get = [&](const char* k) -> const std::string* {
    const auto it = keys.find(k);
    return it == keys.end() ? nullptr : &it->second;
  };
  std::array<std::int64_t, 3> dims{};
  const char* dim_keys[3] = {"XDIM", "YDIM", "ZDIM"};
  for (int a = 0; a < 3; ++a) {
    const auto* v = get(dim_keys[a]);
    if (!v)
      throw Format_error(what + ": INRIMAGE header has no " + dim_keys[a]);
    dims[std::size_t(a)] = parse_int(*v, what, dim_keys[a]);
  }
  if (const auto* v = get("VDIM"); v && parse_int(*v, what, "VDIM") != 1)
    throw Format_error(what + ": unsupported voxel type: VDIM = " + *v + " (only scalar images)");
  const auto* type_text = get("TYPE");
  if (!type_text)
    throw Format_error(what + ": INRIMAGE header has no TYPE");
  const auto* pix_text = get("PIXSIZE");
  if (!pix_text)
    throw Format_error(what + ": INRIMAGE header has no PIXSIZE");
  const auto pix_parts = split_blanks(*pix_text);
  if (pix_parts.empty())
    throw Format_error(what + ": PIXSIZE is empty");
  const std::int64_t bits = parse_int(pix_parts[0], what, "PIXSIZE");
  const std::string type_name = lower(*type_text);
  Voxel_type type;
  if (type_name == "float" && bits == 32)
    type = Voxel_type::f32;
  else if (type_name == "float" && bits == 64)
    type = Voxel_type::f64;
  else if (type_name == "unsigned fixed" && bits == 8)
    type = Voxel_type::u8;
  else if (type_name == "unsigned fixed" && bits == 16)
    type = Voxel_type::u16;
  else if (type_name == "unsigned fixed" && bits == 32)
    type = Voxel_type::u32;
  else if (type_name == "signed fixed" && bits == 8)
    type = Voxel_type::i8;
  else if (type_name == "signed fixed" && bits == 16)
    type = Voxel_type::i16;
  else if (type_name == "signed fixed" && bits == 32)
    type = Voxel_type::i32;
  else
    throw Format_error(what + ": unsupported voxel type TYPE=" + *type_text + " PIXSIZE=" + *pix_text);
  if (const auto* s = get("SCALE"); s && trim(*s) != "2**0")
    throw Format_error(what + ": unsupported fixed-point SCALE=" + *s + " (only 2**0)");
  Endian order = Endian::little;
  if (const auto* cpu = get("CPU")) {
    const std::string c = lower(*cpu);
    if (c == "sun" || c == "sgi")
      order = Endian::big;
    else if (c != "decm" && c != "alpha" && c != "pc")
      throw Format_error(what + ": unknown CPU=" + *cpu + " (expected decm, alpha, pc, sun or sgi)");
  }
  Vec3 spacing{1, 1, 1}, origin{0, 0, 0};
  const char* vkeys[3] = {"VX", "VY", "VZ"};
  const char* tkeys[3] = {"TX", "TY", "TZ"};
  for (int a = 0; a < 3; ++a) {
    if (const auto* v = get(vkeys[a]))
      spacing[std::size_t(a)] = parse_double(*v, what, vkeys[a]);
    if (const auto* v = get(tkeys[a]))
      origin[std::size_t(a)] = parse_double(*v, what, tkeys[a]);
  }
  const Image_geometry g = checked_geometry(dims, spacing, origin, {1, 0, 0, 0, 1, 0, 0, 0, 1}, what);
  const std::uint64_t need = data_bytes(g, type);
  if (header_length + need > source.max_content_size())
    throw Format_error(what + ": truncated: the voxel data needs " + std::to_string(need) + " bytes after the " +
                       std::to_string(header_length) + "-byte header, the file has " +
                       (source.size_known() ? std::to_string(source.size() > header_length ? source.size() - header_length : 0)
                                            : std::string("less")));
  Any_image im = allocate_image(type, g);
  source.read(header_length, static_cast<std::size_t>(need), voxel_data(im), what);
  source.finish(what);
  to_native_in_place(voxel_data(im), g.voxel_count(), voxel_size(type), order);
  return im;
}

void write_inrimage(const std::filesystem::path& path, const Any_image& input, const Image_write_options& options) {
  const Any_image image = without_rescale(input);
  const Image_geometry& g = image.geometry();
  if (!is_identity(g.direction))
    throw Invalid_input("'" + path.string() +
                        "': INRIMAGE cannot store a direction matrix (this image is not axis-aligned with "
                        "identity direction); write .mha, .nii or .vti instead");
  const Voxel_type type = image.voxel_type();
  std::string type_name;
  switch (type) {
  case Voxel_type::f32:
  case Voxel_type::f64: type_name = "float"; break;
  case Voxel_type::u8:
  case Voxel_type::u16:
  case Voxel_type::u32: type_name = "unsigned fixed"; break;
  default: type_name = "signed fixed"; break;
  }
  std::string h(inr_magic);
  h += "\nXDIM=" + std::to_string(g.dims[0]) + "\nYDIM=" + std::to_string(g.dims[1]) +
       "\nZDIM=" + std::to_string(g.dims[2]) + "\nVDIM=1\nTYPE=" + type_name +
       "\nPIXSIZE=" + std::to_string(8 * voxel_size(type)) + " bits\n";
  if (type_name != "float")
    h += "SCALE=2**0\n";
  h += std::string("CPU=") + (native_endian == Endian::big ? "sun" : "decm") + "\n";
  h += "VX=" + format_number(g.spacing[0]) + "\nVY=" + format_number(g.spacing[1]) +
       "\nVZ=" + format_number(g.spacing[2]) + "\n";
  if (g.origin[0] != 0 || g.origin[1] != 0 || g.origin[2] != 0)
    h += "TX=" + format_number(g.origin[0]) + "\nTY=" + format_number(g.origin[1]) +
         "\nTZ=" + format_number(g.origin[2]) + "\n";
  const std::size_t total = (h.size() + inr_end.size() + 255) / 256 * 256;
  h.append(total - h.size() - inr_end.size(), '\n');
  h += inr_end;
  const std::size_t size = static_cast<std::size_t>(data_bytes(g, type));
  const char* data = static_cast<const char*>(voxel_data(image));
  Atomic_output_file out(path);
  if (full_extension(path) == ".inr.gz") {
    std::string whole;
    whole.reserve(h.size() + size);
    whole.append(h);
    whole.append(data, size);
    const std::string gz = gzip_compress(whole, options.compression_level);
    out.stream().write(gz.data(), static_cast<std::streamsize>(gz.size()));
  } else {
    out.stream().write(h.data(), static_cast<std::streamsize>(h.size()));
    out.stream().write(data, static_cast<std::streamsize>(size));
  }
  out.commit();
}

} // namespace cgal_vasc::io::internal
