// The bad-input table of doc/robustness.md: one TEST_CASE per row, named "B<nn> ...". Each runs the
// `vasc` tool (or a reader) on a malformed input and checks the exit code, that the one-line
// message names the file and the problem, and that nothing is left under the output name.
#include "bad_input_files.h"
#include "test_support.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/surface_io.h>
#include <cgal_vasc/io/volume_io.h>
#include <cgal_vasc/segment/paint.h>

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using cgal_vasc::test::Temp_dir;
using namespace cgal_vasc::test;
using Catch::Matchers::Contains;

namespace {

/// Runs a shell command line (the tool path is substituted for "@VASC@") and captures its output.
Tool_result run_shell(std::string line) {
  const std::string tool = std::string("\"") + CGAL_VASC_TOOL + "\"";
  for (std::size_t at; (at = line.find("@VASC@")) != std::string::npos;)
    line.replace(at, 6, tool);
  Tool_result r;
  FILE* pipe = ::popen(("(" + line + ") 2>&1").c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0)
    r.output.append(buffer, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// No file named `output`, nor any `output.partial-*`, in the output's folder.
void check_no_output(const fs::path& output) {
  if (output.empty())
    return;
  INFO("output " << output.string());
  std::error_code ec;
  CHECK_FALSE((fs::exists(output, ec) && fs::is_regular_file(output, ec)));
  const fs::path folder = output.parent_path().empty() ? fs::path(".") : output.parent_path();
  if (fs::is_directory(folder, ec))
    for (const auto& e : fs::directory_iterator(folder, ec))
      CHECK(e.path().filename().string().rfind(output.filename().string() + ".partial", 0) != 0);
}

/// The tool refused: exit code 1 (vasc's error exit; a crash gives -1 or a signal code), exactly one
/// error line, every `needle` in the output, no sanitizer report, nothing under `output`.
void expect_refusal(const Tool_result& r, const std::vector<std::string>& needles, const fs::path& output = {}) {
  INFO("vasc output:\n" << r.output);
  CHECK(r.exit_code == 1);
  std::size_t error_lines = 0;
  for (std::size_t at = 0; (at = r.output.find(": error: ", at)) != std::string::npos; ++at)
    ++error_lines;
  CHECK(error_lines == 1);
  for (const auto& n : needles)
    CHECK_THAT(r.output, Contains(n));
  CHECK_THAT(r.output, !Contains("Sanitizer") && !Contains("runtime error") && !Contains("terminate called"));
  check_no_output(output);
}

/// The tool accepted: exit code 0, every needle in the output, no sanitizer report.
void expect_success(const Tool_result& r, const std::vector<std::string>& needles) {
  INFO("vasc output:\n" << r.output);
  CHECK(r.exit_code == 0);
  for (const auto& n : needles)
    CHECK_THAT(r.output, Contains(n));
  CHECK_THAT(r.output, !Contains("Sanitizer") && !Contains("runtime error"));
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// `vasc convert IN OUT.mha` on a file with these bytes: refused with the needles.
void convert_refuses(const std::string& name, const std::string& bytes, std::vector<std::string> needles) {
  Temp_dir dir("bad");
  const fs::path in = dir / name, out = dir / "out.mha";
  write_bytes(in, bytes);
  needles.push_back("'" + in.string() + "'");
  expect_refusal(run_vasc("convert " + q(in) + " " + q(out)), needles, out);
}

/// A reader throws `E` whose message names the file and has every needle.
template <class E, class F>
void reader_refuses(const fs::path& file, F&& read, const std::vector<std::string>& needles) {
  try {
    read(file);
    FAIL("the reader accepted " << file.string());
  } catch (const E& e) {
    const std::string m = e.what();
    INFO("message: " << m);
    CHECK_THAT(m, Contains(file.string()));
    std::string rest = m; // the needles are looked for outside the (random) file name
    for (std::size_t at; (at = rest.find(file.string())) != std::string::npos;)
      rest.erase(at, file.string().size());
    for (const auto& n : needles)
      CHECK_THAT(rest, Contains(n));
  }
}

std::string sphere_phantom(const Temp_dir& dir) {
  const fs::path p = dir / "sphere.nii";
  const auto r = run_vasc("phantom sphere " + q(p) + " --radius 3 --margin 2 --spacing 1,1,1");
  REQUIRE(r.exit_code == 0);
  return p.string();
}

const std::string ok_nifti = nifti_bytes({});

} // namespace

// ---- image headers and data ---------------------------------------------------------------------------
TEST_CASE("B01 NIfTI: truncated header", "[robustness][bad-input]") {
  convert_refuses("a.nii", ok_nifti.substr(0, 100), {"truncated NIfTI header (100 of 348 bytes)"});
}
TEST_CASE("B02 NIfTI: empty file", "[robustness][bad-input]") {
  convert_refuses("a.nii", "", {"truncated NIfTI header (0 of 348 bytes)"});
}
TEST_CASE("B03 NIfTI: wrong magic", "[robustness][bad-input]") {
  Nifti_spec s;
  s.magic = std::string("xyz\0", 4);
  convert_refuses("a.nii", nifti_bytes(s), {"wrong NIfTI magic"});
}
TEST_CASE("B04 NIfTI: oversized header (sizeof_hdr 540)", "[robustness][bad-input]") {
  Nifti_spec s;
  s.sizeof_hdr = 540;
  convert_refuses("a.nii", nifti_bytes(s), {"sizeof_hdr = 540"});
}
TEST_CASE("B05 NIfTI: vox_offset beyond the file", "[robustness][bad-input]") {
  Nifti_spec s;
  s.vox_offset = 1e6f;
  convert_refuses("a.nii", nifti_bytes(s), {"vox_offset 1e+06 is beyond the end of the data"});
}
TEST_CASE("B06 NIfTI: negative dimension", "[robustness][bad-input]") {
  Nifti_spec s;
  s.dims = {4, -4, 4};
  convert_refuses("a.nii", nifti_bytes(s), {"dim[2] = -4 (must be at least 1)"});
}
TEST_CASE("B07 NIfTI: zero dimension", "[robustness][bad-input]") {
  Nifti_spec s;
  s.dims = {4, 0, 4};
  convert_refuses("a.nii", nifti_bytes(s), {"dim[2] = 0 (must be at least 1)"});
}
TEST_CASE("B08 NIfTI: truncated voxel data", "[robustness][bad-input]") {
  Nifti_spec s;
  s.keep_bytes = 352 + 100;
  convert_refuses("a.nii", nifti_bytes(s), {"truncated", "needs 256 bytes", "the file has 100"});
}
TEST_CASE("B09 NIfTI: absurd dimensions 32767^3, refused before allocating", "[robustness][bad-input]") {
  Nifti_spec s;
  s.dims = {32767, 32767, 32767};
  s.voxels.assign(16, 0.f);
  convert_refuses("a.nii", nifti_bytes(s), {"32767x32767x32767", "exceed the limit", "refused before allocating"});
}
TEST_CASE("B10 MetaImage: dimensions whose product overflows size_t", "[robustness][bad-input]") {
  convert_refuses("a.mha",
                  metaimage_bytes("ObjectType = Image\nNDims = 3\nDimSize = 4294967296 4294967296 4294967296\n"
                                  "ElementType = MET_UCHAR\n",
                                  std::string(8, '\0')),
                  {"4294967296x4294967296x4294967296", "refused before allocating"});
}
TEST_CASE("B11 MetaImage: absurd dimensions 1e5^3", "[robustness][bad-input]") {
  convert_refuses("a.mha",
                  metaimage_bytes("ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\n"
                                  "ElementType = MET_UCHAR\n",
                                  std::string(8, '\0')),
                  {"100000x100000x100000", "exceed the limit"});
}
TEST_CASE("B12 MetaImage: missing data file", "[robustness][bad-input]") {
  convert_refuses("a.mhd",
                  "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = missing.raw\n",
                  {"missing.raw", "does not exist"});
}
TEST_CASE("B13 MetaImage: unsupported voxel type", "[robustness][bad-input]") {
  convert_refuses("a.mha",
                  metaimage_bytes("ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_LONG_LONG\n",
                                  std::string(64, '\0')),
                  {"unsupported voxel type", "MET_LONG_LONG"});
}
TEST_CASE("B14 MetaImage: no DimSize", "[robustness][bad-input]") {
  convert_refuses("a.mha", metaimage_bytes("ObjectType = Image\nNDims = 3\nElementType = MET_UCHAR\n", std::string(8, '\0')),
                  {"no DimSize"});
}
TEST_CASE("B15 MetaImage: non-numeric dimension", "[robustness][bad-input]") {
  convert_refuses("a.mha",
                  metaimage_bytes("ObjectType = Image\nNDims = 3\nDimSize = 2 x 2\nElementType = MET_UCHAR\n", std::string(8, '\0')),
                  {"DimSize 'x' is not an integer"});
}
TEST_CASE("B16 MetaImage: zero spacing", "[robustness][bad-input]") {
  convert_refuses("a.mha",
                  metaimage_bytes("ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementSpacing = 1 0 1\n"
                                  "ElementType = MET_UCHAR\n",
                                  std::string(8, '\0')),
                  {"spacing along axis 1 is 0"});
}
TEST_CASE("B17 MetaImage: oversized header (a 200 kB line)", "[robustness][bad-input]") {
  convert_refuses("a.mha",
                  metaimage_bytes("ObjectType = Image\nNDims = 3\nDimSize = " + std::string(200000, '9') +
                                      " 2 2\nElementType = MET_UCHAR\n",
                                  std::string(8, '\0')),
                  {"oversized MetaImage header", "line 3"});
}
TEST_CASE("B18 NaN voxel", "[robustness][bad-input]") {
  Nifti_spec s;
  s.voxels.assign(64, 0.f);
  s.voxels[0] = std::nanf("");
  convert_refuses("a.nii", nifti_bytes(s), {"1 voxel is NaN or infinite, the first at (0, 0, 0)"});
}
TEST_CASE("B19 Inf voxel", "[robustness][bad-input]") {
  Nifti_spec s;
  s.voxels.assign(64, 0.f);
  s.voxels[10] = INFINITY;
  convert_refuses("a.nii", nifti_bytes(s), {"1 voxel is NaN or infinite, the first at (2, 2, 0)"});
}
TEST_CASE("B20 .nii.gz: corrupt gzip (CRC)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const fs::path gz = dir / "a.nii.gz";
  REQUIRE(run_vasc("convert " + q(source_file("data/phantom_carotid.nii.gz")) + " " + q(dir / "b.nii")).exit_code == 0);
  REQUIRE(run_shell("gzip -c " + q(dir / "b.nii") + " > " + q(gz)).exit_code == 0);
  std::string bytes = cgal_vasc::read_file_bytes(gz);
  bytes[bytes.size() - 8] = char(bytes[bytes.size() - 8] ^ 0xff);
  convert_refuses("a.nii.gz", bytes, {"corrupt compressed data"});
}
TEST_CASE("B21 .nii.gz: truncated gzip", "[robustness][bad-input]") {
  const std::string bytes = cgal_vasc::read_file_bytes(source_file("data/phantom_carotid.nii.gz"));
  convert_refuses("a.nii.gz", bytes.substr(0, bytes.size() / 2), {"compressed data is truncated"});
}
TEST_CASE("B22 .nii.gz: a zip bomb (header claims 2000^3 floats)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  Nifti_spec s;
  s.dims = {2000, 2000, 2000};
  write_bytes(dir / "b.nii", nifti_bytes(s)); // 4 MB of zeros: compresses to a few kB
  REQUIRE(run_shell("gzip -c " + q(dir / "b.nii") + " > " + q(dir / "a.nii.gz")).exit_code == 0);
  const auto r = run_vasc("convert " + q(dir / "a.nii.gz") + " " + q(dir / "out.mha"));
  expect_refusal(r, {q(dir / "a.nii.gz"), "needs 32000000000 bytes", "more than the compressed file can hold"},
                 dir / "out.mha");
}
TEST_CASE("B23 INR: truncated header", "[robustness][bad-input]") {
  convert_refuses("a.inr", inr_bytes().substr(0, 100), {"truncated INRIMAGE header"});
}
TEST_CASE("B24 INR: wrong magic", "[robustness][bad-input]") {
  convert_refuses("a.inr", inr_bytes("#INRIMAGE-9#{"), {"not an INRIMAGE-4 file"});
}
TEST_CASE("B25 VTK legacy: wrong magic", "[robustness][bad-input]") {
  convert_refuses("a.vtk", "# vtk DataFile Versio 3.0\nx\nBINARY\nDATASET STRUCTURED_POINTS\n", {"not a VTK legacy file"});
}
TEST_CASE("B26 VTK legacy: POINT_DATA disagrees with DIMENSIONS", "[robustness][bad-input]") {
  convert_refuses("a.vtk",
                  "# vtk DataFile Version 3.0\nx\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nSPACING 1 1 1\n"
                  "ORIGIN 0 0 0\nPOINT_DATA 9\nSCALARS s unsigned_char 1\nLOOKUP_TABLE default\n" +
                      std::string(9, '\0'),
                  {"POINT_DATA 9 for DIMENSIONS 2x2x2"});
}
TEST_CASE("B27 VTK XML image: truncated XML", "[robustness][bad-input]") {
  convert_refuses("a.vti",
                  "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1",
                  {"truncated XML"});
}
TEST_CASE("B28 image: unknown extension", "[robustness][bad-input]") {
  convert_refuses("a.xyz", "hello", {"unknown image format '.xyz'"});
}
TEST_CASE("B29 image: missing input file", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  expect_refusal(run_vasc("convert " + q(dir / "none.nii") + " " + q(dir / "out.mha")),
                 {q(dir / "none.nii"), "no such file"}, dir / "out.mha");
}

// ---- output paths (the tests run as root: chmod does not stop root, so these use paths no one can write)
TEST_CASE("B30 output under a regular file", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  write_bytes(dir / "in.nii", ok_nifti);
  write_bytes(dir / "file", "x");
  expect_refusal(run_vasc("convert " + q(dir / "in.nii") + " " + q(dir / "file" / "out.mha")),
                 {"cannot create output file", (dir / "file" / "out.mha").string(), "Not a directory"});
}
TEST_CASE("B31 output name is a directory", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  write_bytes(dir / "in.nii", ok_nifti);
  fs::create_directory(dir / "out.mha");
  expect_refusal(run_vasc("convert " + q(dir / "in.nii") + " " + q(dir / "out.mha")),
                 {(dir / "out.mha").string(), "it is a directory"});
  CHECK(fs::is_directory(dir / "out.mha"));
  CHECK(fs::is_empty(dir / "out.mha"));
}
TEST_CASE("B32 output under /proc (not writable, even by root)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  write_bytes(dir / "in.nii", ok_nifti);
  expect_refusal(run_vasc("convert " + q(dir / "in.nii") + " /proc/cgal_vasc_out.mha"),
                 {"cannot create output file '/proc/cgal_vasc_out.mha'"}, "/proc/cgal_vasc_out.mha");
}
TEST_CASE("B33 output in a missing folder", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  write_bytes(dir / "in.nii", ok_nifti);
  expect_refusal(run_vasc("convert " + q(dir / "in.nii") + " " + q(dir / "no" / "out.mha")),
                 {"cannot create output file", "No such file or directory"}, dir / "no" / "out.mha");
}
TEST_CASE("B34 the disk fills while writing (file size limit, ulimit -f)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  Nifti_spec s;
  s.dims = {100, 100, 100}; // 4 MB of float32 zeros
  write_bytes(dir / "in.nii", nifti_bytes(s));
  // 1000 blocks of 512 bytes may be written; SIGXFSZ ignored: the write then fails with EFBIG.
  const auto r = run_shell("ulimit -f 1000; trap '' XFSZ; @VASC@ convert --no-compress " + q(dir / "in.nii") + " " +
                           q(dir / "out.mha"));
  expect_refusal(r, {"writing '" + (dir / "out.mha").string() + "' failed (disk full or I/O error"}, dir / "out.mha");
}
TEST_CASE("B35 the disk is full (out.mha -> /dev/full)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  write_bytes(dir / "in.nii", ok_nifti);
  REQUIRE(fs::is_character_file("/dev/full"));
  fs::create_symlink("/dev/full", dir / "full.mha"); // the extension names the format
  const auto r = run_vasc("convert --no-compress " + q(dir / "in.nii") + " " + q(dir / "full.mha"));
  expect_refusal(r, {"writing '" + (dir / "full.mha").string() + "' failed (disk full or I/O error: No space left on device)"});
  // Written in place: neither the link nor the device replaced by a renamed temporary file.
  CHECK(fs::is_symlink(dir / "full.mha"));
  CHECK(fs::read_symlink(dir / "full.mha") == "/dev/full");
  CHECK(fs::is_character_file("/dev/full"));
  for (const auto& e : fs::directory_iterator(dir.path()))
    CHECK(e.path().filename().string().find(".partial") == std::string::npos);
}

// ---- segmentation --------------------------------------------------------------------------------------
TEST_CASE("B36 seed outside the image", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 50,50,50"),
                 {"seed 1", "(50, 50, 50)", "outside the image of 11x11x11 voxels"}, dir / "l.nii");
}
TEST_CASE("B37 seed at a negative index", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed -1,2,2"),
                 {"(-1, 2, 2)", "outside the image"}, dir / "l.nii");
}
TEST_CASE("B38 world seed outside the image", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed-world 1000,0,0"),
                 {"(1000, 0, 0) mm", "outside the image"}, dir / "l.nii");
}
TEST_CASE("B39 seed outside the intensity range", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 0,0,0 --i-min 0.5"),
                 {"seed 1 at voxel (0, 0, 0) has intensity 0.000000, outside its range [0.500000, 1.000000]"},
                 dir / "l.nii");
}
TEST_CASE("B40 empty intensity range (I_min > I_max)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 5,5,5 --i-min 2"),
                 {"outside its range [2.000000, 1.000000]"}, dir / "l.nii");
}
TEST_CASE("B41 empty image (every voxel 0)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  Nifti_spec s;
  s.dims = {8, 8, 8};
  write_bytes(dir / "zero.nii", nifti_bytes(s));
  expect_refusal(run_vasc("segment " + q(dir / "zero.nii") + " " + q(dir / "l.nii") + " --seed 2,2,2"),
                 {"zero.nii: the image is constant (every voxel is 0.000000)"}, dir / "l.nii");
}
TEST_CASE("B42 all-foreground segmentation (the range includes the background)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 5,5,5 --i-min 0"),
                 {"the segmentation covers every voxel of the image"}, dir / "l.nii");
}
TEST_CASE("B43 empty segmentation", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 5,5,5 --binarize 2,3"),
                 {"the segmentation is empty"}, dir / "l.nii");
}
TEST_CASE("B44 tessellating an empty label image", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  Nifti_spec s;
  s.dims = {8, 8, 8};
  write_bytes(dir / "zero.nii", nifti_bytes(s));
  expect_refusal(run_vasc("tessellate " + q(dir / "zero.nii") + " " + q(dir / "s.off")),
                 {"zero.nii: the surface is empty"}, dir / "s.off");
}
TEST_CASE("B45 all-foreground label image: tessellated as the image's box, valid", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  Nifti_spec s;
  s.dims = {8, 8, 8};
  s.voxels.assign(512, 1.f);
  write_bytes(dir / "ones.nii", nifti_bytes(s));
  expect_success(run_vasc("tessellate " + q(dir / "ones.nii") + " " + q(dir / "s.off")),
                 {"closed, 2-manifold, outward, no self-intersection", "volume 512"});
}
TEST_CASE("B46 paint file missing", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 5,5,5 --paint " + q(dir / "none.paint")),
                 {q(dir / "none.paint"), "no such file"}, dir / "l.nii");
}
TEST_CASE("B47 paint file: bad units", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  write_bytes(dir / "a.paint", "# cuts\nsphere 0 inches 1 2 3 4\n");
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 5,5,5 --paint " + q(dir / "a.paint")),
                 {"a.paint, line 2", "units 'inches' are neither mm nor voxels"}, dir / "l.nii");
}
TEST_CASE("B48 paint script: unknown shape, missing number, negative radius, value out of range",
          "[robustness][bad-input]") {
  using cgal_vasc::segment::parse_paint_script;
  const std::vector<std::pair<std::string, std::string>> cases{
      {"cone 1 mm 0 0 0 1", "line 1"},
      {"box 1 mm 0 0 0 1 1", "line 1"},
      {"\nsphere 1 mm 0 0 0 -2", "line 2"},
      {"sphere 300 mm 0 0 0 2", "line 1"},
      {"sphere 1 mm 0 0 nan 2", "line 1"}};
  for (const auto& [text, where] : cases) {
    INFO("script: " << text);
    try {
      (void)parse_paint_script(text, "script.paint");
      FAIL("accepted");
    } catch (const cgal_vasc::Format_error& e) {
      CHECK_THAT(std::string(e.what()), Contains("script.paint") && Contains(where));
    }
  }
}
TEST_CASE("B49 crop box low > high", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto img = sphere_phantom(dir);
  expect_refusal(run_vasc("segment " + img + " " + q(dir / "l.nii") + " --seed 5,5,5 --crop 5,5,5,2,2,2"),
                 {"crop: voxel box low > high along axis 0"}, dir / "l.nii");
}

// ---- surfaces: `vasc check` names the defect; the stages refuse what they cannot take ---------------------
namespace {
struct Surface_case {
  std::string name;
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<int, 3>> faces;
};

fs::path write_off(const Temp_dir& dir, const std::string& name, const std::vector<std::array<double, 3>>& p,
                   const std::vector<std::array<int, 3>>& f) {
  const fs::path path = dir / (name + ".off");
  write_bytes(path, off_bytes(p, f));
  return path;
}

void check_refuses(const std::string& name, const std::vector<std::array<double, 3>>& p,
                   const std::vector<std::array<int, 3>>& f, const std::vector<std::string>& needles) {
  Temp_dir dir("bad");
  const auto path = write_off(dir, name, p, f);
  auto all = needles;
  all.push_back(path.string() + " is not a valid closed 2-manifold");
  expect_refusal(run_vasc("check " + q(path)), all);
}

std::vector<std::array<double, 3>> concat(std::vector<std::array<double, 3>> a, const std::vector<std::array<double, 3>>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
std::vector<std::array<int, 3>> concat(std::vector<std::array<int, 3>> a, const std::vector<std::array<int, 3>>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
} // namespace

TEST_CASE("B50 surface with a hole", "[robustness][bad-input]") {
  auto f = octahedron_faces();
  f.pop_back();
  check_refuses("hole", octahedron_points(), f, {"open boundary: border edge"});
}
TEST_CASE("B51 surface with a non-manifold edge", "[robustness][bad-input]") {
  auto p = octahedron_points();
  p.push_back({0.5, 1, 1});
  p.push_back({0.5, 1, -1});
  check_refuses("nonmanifold", p, concat(octahedron_faces(), {{0, 2, 6}, {2, 0, 7}}), {"non-manifold edge", "4 triangles"});
}
TEST_CASE("B52 self-intersecting surface", "[robustness][bad-input]") {
  check_refuses("selfint", concat(octahedron_points(), octahedron_points(1, 0.5)),
                concat(octahedron_faces(), octahedron_faces(6)), {"self-intersection: faces"});
}
TEST_CASE("B53 zero-area face", "[robustness][bad-input]") {
  auto p = octahedron_points();
  p.push_back({0.5, 0.5, 0}); // on edge 0-2: (0, 6, 2) is collinear
  auto f = octahedron_faces();
  f[0] = {0, 6, 4};
  f.push_back({6, 2, 4});
  f.push_back({0, 2, 6});
  check_refuses("zero_area", p, f, {"degenerate face"});
}
TEST_CASE("B54 duplicate face", "[robustness][bad-input]") {
  auto f = octahedron_faces();
  f.push_back(f[0]);
  check_refuses("dup", octahedron_points(), f, {"non-manifold edge", "3 triangles"});
}
TEST_CASE("B55 inverted orientation", "[robustness][bad-input]") {
  auto f = octahedron_faces();
  for (auto& t : f)
    std::swap(t[1], t[2]);
  check_refuses("inverted", octahedron_points(), f, {"is oriented inward: signed volume -1.333333"});
}
TEST_CASE("B56 multiple shells: accepted, both reported", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto path = write_off(dir, "two", concat(octahedron_points(), octahedron_points(1, 5)),
                              concat(octahedron_faces(), octahedron_faces(6)));
  expect_success(run_vasc("check " + q(path)), {"2.6666667 mm^3"});
  const auto r = run_vasc("check --json " + q(path));
  expect_success(r, {"\"components\""});
}
namespace {
/// The "volume: X mm^3" of `vasc check`.
double checked_volume(const fs::path& surface) {
  const auto r = run_vasc("check " + q(surface));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto at = r.output.find("\nvolume:");
  REQUIRE(at != std::string::npos);
  return std::stod(r.output.substr(at + 8));
}

/// smooth and improve an icosphere (radius `scale`, 320 faces) at this scale: valid outputs whose
/// volume relative to the input does not depend on the scale.
std::array<double, 2> relative_volumes(double scale) {
  Temp_dir dir("scale");
  const auto in = write_off(dir, "ico", icosphere_points(2, scale), icosphere_faces(2));
  const double v0 = checked_volume(in);
  CHECK(v0 == Approx(4.0 / 3.0 * M_PI * scale * scale * scale).epsilon(0.05));
  expect_success(run_vasc("smooth " + q(in) + " " + q(dir / "s.off")), {});
  expect_success(run_vasc("improve " + q(in) + " " + q(dir / "i.off")), {});
  return {checked_volume(dir / "s.off") / v0, checked_volume(dir / "i.off") / v0};
}
} // namespace

TEST_CASE("B57 coordinates at 1e-9 mm: check, smooth and improve behave as at 1 mm", "[robustness][bad-input]") {
  const auto unit = relative_volumes(1);
  const auto tiny = relative_volumes(1e-9);
  CHECK(tiny[0] == Approx(unit[0]).epsilon(1e-6));
  CHECK(tiny[1] == Approx(unit[1]).epsilon(1e-6));
  CHECK(unit[0] > 0.8); // lambda|mu neither collapses it nor blows it up (measured: +8.7% here)
  CHECK(unit[0] < 1.25);
}
TEST_CASE("B58 coordinates at 1e9 mm: check, smooth and improve behave as at 1 mm", "[robustness][bad-input]") {
  const auto unit = relative_volumes(1);
  const auto huge = relative_volumes(1e9);
  CHECK(huge[0] == Approx(unit[0]).epsilon(1e-6));
  CHECK(huge[1] == Approx(unit[1]).epsilon(1e-6));
}
TEST_CASE("B59 empty surface: smooth refuses", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto in = write_off(dir, "empty", {}, {});
  expect_refusal(run_vasc("smooth " + q(in) + " " + q(dir / "s.off")), {in.string(), "no triangle"}, dir / "s.off");
}
TEST_CASE("B60 empty surface: cap refuses", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  const auto in = write_off(dir, "empty", {}, {});
  expect_refusal(run_vasc("cap " + q(in) + " " + q(dir / "c.off")), {q(in), "the surface has no triangle"}, dir / "c.off");
  check_no_output(dir / "c.off.labels.json");
}
TEST_CASE("B61 non-manifold surface: smooth refuses instead of cracking it", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  auto p = octahedron_points();
  p.push_back({0.5, 1, 1});
  p.push_back({0.5, 1, -1});
  const auto in = write_off(dir, "nm", p, concat(octahedron_faces(), {{0, 2, 6}, {2, 0, 7}}));
  expect_refusal(run_vasc("smooth " + q(in) + " " + q(dir / "s.off")), {in.string(), "non-manifold"}, dir / "s.off");
  expect_refusal(run_vasc("improve " + q(in) + " " + q(dir / "i.off")), {in.string(), "non-manifold"}, dir / "i.off");
}
TEST_CASE("B62 quadrilateral face", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  write_bytes(dir / "quad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  // vasc check triangulates polygons (io::read_triangle_soup); a lone quad is then an open surface.
  expect_refusal(run_vasc("check " + q(dir / "quad.off")), {"quad.off", "border edge"});
}

// ---- surface and volume mesh readers (io::read_triangle_soup, io::read_volume_mesh) -----------------------
namespace {
// The reader throws a typed error naming the file, and `vasc check` (which reads surfaces and
// volume meshes) exits 1 with one error line naming the file and the problem.
void tool_check_refuses(const fs::path& file, std::vector<std::string> needles) {
  needles.push_back(file.string());
  expect_refusal(run_vasc("check " + q(file)), needles);
}
void soup_refuses(const std::string& name, const std::string& bytes, const std::vector<std::string>& needles) {
  Temp_dir dir("bad");
  write_bytes(dir / name, bytes);
  reader_refuses<cgal_vasc::Error>(dir / name, [](const fs::path& p) { (void)cgal_vasc::io::read_triangle_soup(p); },
                                   needles);
  tool_check_refuses(dir / name, needles);
}
void volume_refuses(const std::string& name, const std::string& bytes, const std::vector<std::string>& needles) {
  Temp_dir dir("bad");
  write_bytes(dir / name, bytes);
  reader_refuses<cgal_vasc::Error>(dir / name, [](const fs::path& p) { (void)cgal_vasc::io::read_volume_mesh(p); },
                                   needles);
  tool_check_refuses(dir / name, needles);
}
} // namespace

TEST_CASE("B63 STL binary: truncated (1000 triangles announced)", "[robustness][bad-input]") {
  std::string stl(80, '\0');
  const std::uint32_t n = 1000;
  stl.append(reinterpret_cast<const char*>(&n), 4);
  stl.append(100, '\0');
  soup_refuses("a.stl", stl, {"1000"});
}
TEST_CASE("B64 OFF: vertex index out of range", "[robustness][bad-input]") {
  auto f = octahedron_faces();
  f.back() = {0, 3, 9};
  soup_refuses("a.off", off_bytes(octahedron_points(), f), {"9"});
}
TEST_CASE("B65 OFF: NaN coordinate", "[robustness][bad-input]") {
  soup_refuses("a.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", {"not finite"});
}
TEST_CASE("B66 OFF: truncated vertex list", "[robustness][bad-input]") {
  soup_refuses("a.off", "OFF\n6 8 0\n1 0 0\n-1 0 0\n", {"truncated"});
}
TEST_CASE("B67 PLY: absurd vertex count", "[robustness][bad-input]") {
  soup_refuses("a.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nend_header\n", {});
}
TEST_CASE("B68 OBJ: face index beyond the vertices", "[robustness][bad-input]") {
  soup_refuses("a.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n", {"7"});
}
TEST_CASE("B69 VTK XML poly data: truncated XML", "[robustness][bad-input]") {
  soup_refuses("a.vtp", "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"3\"", {});
}
TEST_CASE("B70 PLY: wrong magic", "[robustness][bad-input]") {
  soup_refuses("a.ply", "plx\nformat ascii 1.0\nend_header\n", {});
}
TEST_CASE("B71 Gmsh MSH: element node beyond the nodes", "[robustness][bad-input]") {
  volume_refuses("a.msh",
                 "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n"
                 "$Elements\n1\n1 4 2 1 1 1 2 3 99\n$EndElements\n",
                 {"99"});
}
TEST_CASE("B72 Medit: truncated tetrahedra", "[robustness][bad-input]") {
  volume_refuses("a.mesh",
                 "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTetrahedra\n5\n1 2 3 4 1\n",
                 {});
}
TEST_CASE("B73 VTK XML unstructured grid: truncated XML", "[robustness][bad-input]") {
  volume_refuses("a.vtu", "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" Number", {});
}
TEST_CASE("B74 Gmsh MSH: wrong magic", "[robustness][bad-input]") {
  volume_refuses("a.msh", "$MeshFormatX\n4.1 0 8\n", {});
}

// ---- memory --------------------------------------------------------------------------------------------
TEST_CASE("B78 an image larger than the memory available is refused before allocating", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  Nifti_spec s;
  s.dims = {100, 100, 100}; // 4,000,000 bytes of float32
  write_bytes(dir / "in.nii", nifti_bytes(s));
  // CGAL_VASC_MEMORY_LIMIT caps what the readers count as available (MemAvailable + SwapFree).
  const auto r = run_shell("CGAL_VASC_MEMORY_LIMIT=1000000 @VASC@ convert " + q(dir / "in.nii") + " " + q(dir / "out.mha"));
  expect_refusal(r, {q(dir / "in.nii"), "100x100x100 voxels of 4 bytes needs 4000000 bytes",
                     "more than the 1000000 bytes of memory available; refused before allocating"},
                 dir / "out.mha");
  expect_success(run_vasc("convert " + q(dir / "in.nii") + " " + q(dir / "out.mha")), {"wrote"});
}

// ---- found by fuzzing (test/robustness/regressions/ keeps the fuzzer's inputs) -------------------------
TEST_CASE("B79 NIfTI: vox_offset 4.5e30, beyond every integer type (fuzz finding)", "[robustness][bad-input]") {
  // The reader converted the float vox_offset to size_t before comparing it with the file size:
  // undefined behaviour (UBSan: "outside the range of representable values").
  Nifti_spec s;
  s.vox_offset = 4.54319e30f;
  convert_refuses("a.nii", nifti_bytes(s), {"vox_offset 4.54319e+30 is beyond the end of the data"});
  const std::string kept = cgal_vasc::read_file_bytes(
      source_file("test/robustness/regressions/nii/nii-crash-444d22277d524a958616f249502f3782d4a3d32a"));
  convert_refuses("b.nii", kept, {"vox_offset 4.543193e+30 is beyond the end of the data (772 bytes)"});
}
TEST_CASE("B80 .nii.gz: vox_offset 1e20, the inflated size unknown", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  Nifti_spec s;
  s.dims = {64, 64, 64}; // 1 MB of zeros: more than the reader's 64 kB head, so the size is unknown
  s.vox_offset = 1e20f;
  write_bytes(dir / "b.nii", nifti_bytes(s));
  REQUIRE(run_shell("gzip -c " + q(dir / "b.nii") + " > " + q(dir / "a.nii.gz")).exit_code == 0);
  expect_refusal(run_vasc("convert " + q(dir / "a.nii.gz") + " " + q(dir / "out.mha")),
                 {q(dir / "a.nii.gz"), "vox_offset 1e+20 is beyond what the compressed file can hold"}, dir / "out.mha");
}
TEST_CASE("B81 MetaImage: a gzipped .mha (was an internal error: a 2^64-byte string)", "[robustness][bad-input]") {
  Temp_dir dir("bad");
  // CompressedData with more than the 1 MB head after it: the content size of the gzip stream is
  // unknown, and the reader computed the compressed size as 0 - offset.
  std::string data(1 << 21, '\0');
  for (std::size_t i = 0; i < data.size(); ++i)
    data[i] = char((i * 2654435761u) >> 13);
  write_bytes(dir / "b.mha", metaimage_bytes("ObjectType = Image\nNDims = 3\nDimSize = 8 8 8\nElementType = MET_UCHAR\n"
                                             "CompressedData = True\n", data));
  REQUIRE(run_shell("gzip -c " + q(dir / "b.mha") + " > " + q(dir / "a.mha")).exit_code == 0);
  expect_refusal(run_vasc("convert " + q(dir / "a.mha") + " " + q(dir / "out.nii")),
                 {q(dir / "a.mha"), "not a MetaImage file (wrong magic: gzip data"}, dir / "out.nii");
}
TEST_CASE("B83 PLY: a face label outside int (fuzz finding of a CI run)", "[robustness][bad-input]") {
  // The reader converted the label property (a double) to int: undefined behaviour (UBSan).
  Temp_dir dir("bad");
  const fs::path in = dir / "a.ply";
  write_bytes(in, cgal_vasc::read_file_bytes(source_file("test/robustness/regressions/ply/label-out-of-int-range.ply")));
  expect_refusal(run_vasc("check " + q(in)), {q(in), "label 888888888888885.000000 is not an int"});
}

// ---- the table itself ------------------------------------------------------------------------------------
TEST_CASE("bad-input table: at least 40 rows, each with its TEST_CASE", "[robustness][bad-input]") {
  // Every row "| Bnn | ..." of doc/robustness.md names a TEST_CASE("Bnn ...") of this folder.
  const std::string doc = cgal_vasc::read_file_bytes(source_file("doc/robustness.md"));
  std::string tests;
  for (const char* f : {"test/robustness/test_bad_input.cpp", "test/robustness/test_bad_config.cpp"})
    tests += cgal_vasc::read_file_bytes(source_file(f));
  std::size_t rows = 0;
  for (std::size_t at = 0; (at = doc.find("\n| B", at)) != std::string::npos; ++at) {
    const std::string id = doc.substr(at + 3, doc.find(' ', at + 3) - (at + 3));
    INFO("row " << id);
    CHECK(tests.find("TEST_CASE(\"" + id + " ") != std::string::npos);
    ++rows;
  }
  CHECK(rows >= 40);
}
