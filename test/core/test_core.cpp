// Tests of the foundation: image geometry, atomic output files, exceptions, the vasc driver.
#include "test_support.h"

#include <cgal_vasc/core/atomic_file.h>
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/image/any_image.h>
#include <cgal_vasc/image/image.h>

#include <fstream>

using namespace cgal_vasc;
using namespace cgal_vasc::image;

TEST_CASE("image geometry: index <-> world is exact and inverts", "[core][image]") {
  Image_geometry g;
  g.dims = {10, 20, 30};
  g.spacing = {0.5, 0.75, 2.0};
  g.origin = {-10.0, 5.0, 1.0};
  // A rotation of 90 degrees about z: i goes to +y, j goes to -x.
  g.direction = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  const Vec3 w = g.index_to_world(Index3{2, 4, 3});
  CHECK(w[0] == Approx(-10.0 - 4 * 0.75));
  CHECK(w[1] == Approx(5.0 + 2 * 0.5));
  CHECK(w[2] == Approx(1.0 + 3 * 2.0));
  const Vec3 back = g.world_to_index(w);
  CHECK(back[0] == Approx(2.0));
  CHECK(back[1] == Approx(4.0));
  CHECK(back[2] == Approx(3.0));
  CHECK(g.nearest_index(w) == Index3{2, 4, 3});
  CHECK(g.voxel_volume() == Approx(0.5 * 0.75 * 2.0));
  CHECK(g.linear(g.index_of(1234)) == 1234);
}

TEST_CASE("image geometry: bad dimensions are refused before allocating", "[core][image][bad-input]") {
  Image_geometry g;
  g.dims = {0, 10, 10};
  CHECK_THROWS_AS(Image<float>(g), Invalid_input);
  g.dims = {std::size_t(1) << 40, std::size_t(1) << 40, 2};
  CHECK_THROWS_AS(Image<float>(g), Resource_error);
  g.dims = {std::size_t(-1), std::size_t(-1), std::size_t(-1)}; // the product overflows size_t
  CHECK_THROWS_AS(Image<float>(g), Resource_error);
  g.dims = {4, 4, 4};
  g.spacing = {1.0, 0.0, 1.0};
  CHECK_THROWS_AS(Image<float>(g), Invalid_input);
  g.spacing = {1.0, std::nan(""), 1.0};
  CHECK_THROWS_AS(Image<float>(g), Invalid_input);
}

TEST_CASE("image: checked access outside the grid throws", "[core][image][bad-input]") {
  Image_geometry g;
  g.dims = {3, 3, 3};
  Image<std::uint8_t> im(g, 7);
  CHECK(im.at(Index3{2, 2, 2}) == 7);
  CHECK_THROWS_AS(im.at(Index3{3, 0, 0}), Invalid_input);
  CHECK_THROWS_AS(im.at(Index3{-1, 0, 0}), Invalid_input);
  CHECK(im.value_or(Index3{-1, 0, 0}, 9) == 9);
}

TEST_CASE("any image: rescale and label conversion", "[core][image]") {
  Image_geometry g;
  g.dims = {2, 1, 1};
  Image<std::uint8_t> im(g, std::vector<std::uint8_t>{3, 10});
  Any_image any{Any_image::Variant(im), 2.0, -1.0};
  CHECK(any.voxel_type() == Voxel_type::u8);
  const auto f = to_float(any);
  CHECK(f[0] == Approx(5.0f));
  CHECK(f[1] == Approx(19.0f));
  CHECK(to_labels(any, "x")[1] == 19);
  Any_image gray{Any_image::Variant(Image<float>(g, std::vector<float>{0.5f, 1.0f}))};
  CHECK_THROWS_AS(to_labels(gray, "gray"), Invalid_input);
}

TEST_CASE("atomic output file: nothing under the final name unless committed", "[core][io]") {
  test::Temp_dir dir("atomic");
  const auto target = dir / "out.txt";
  {
    Atomic_output_file f(target);
    f.stream() << "partial";
    CHECK(std::filesystem::exists(f.temporary_path()));
    CHECK_FALSE(std::filesystem::exists(target));
  } // destroyed without commit: as if the writer had thrown
  CHECK_FALSE(std::filesystem::exists(target));
  CHECK(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator{}) == 0);
  {
    Atomic_output_file f(target);
    f.stream() << "complete";
    f.commit();
  }
  CHECK(read_file_bytes(target) == "complete");
  CHECK_THROWS_AS(Atomic_output_file(dir / "no_such_dir" / "x.txt"), Io_error);
  CHECK_THROWS_AS(read_file_bytes(dir / "missing.nii"), Io_error);
  CHECK(full_extension("a/b.NII.GZ") == ".nii.gz");
  CHECK(full_extension("a/b.mha") == ".mha");
  CHECK(full_extension("a/b") == "");
}

TEST_CASE("vasc driver: help, unknown command, exit codes", "[core][tool]") {
  auto help = test::run_vasc("--help");
  CHECK(help.exit_code == 0);
  CHECK(help.output.find("Cebral") != std::string::npos);
  auto unknown = test::run_vasc("no-such-stage");
  CHECK(unknown.exit_code != 0);
  auto none = test::run_vasc("");
  CHECK(none.exit_code != 0);
}
