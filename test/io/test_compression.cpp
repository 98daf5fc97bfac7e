// Tests of the io stage's byte-level helpers: gzip, zlib, base64, CRC-32, byte order.
#include "test_support.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/byte_order.h>
#include <cgal_vasc/io/compression.h>

#include <random>

using namespace cgal_vasc;
using namespace cgal_vasc::io;

namespace {
std::string random_bytes(std::size_t n, unsigned seed, int alphabet = 256) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, alphabet - 1);
  std::string s(n, '\0');
  for (auto& c : s)
    c = static_cast<char>(d(rng));
  return s;
}
bool message_has(const std::exception& e, const std::string& part) {
  return std::string(e.what()).find(part) != std::string::npos;
}
} // namespace

TEST_CASE("gzip: round trip, magic detection, multi-member", "[io][compression]") {
  for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(1000), std::size_t(300000)}) {
    const std::string data = random_bytes(n, 7u + unsigned(n), 5);
    const std::string gz = gzip_compress(data);
    CHECK(is_gzip(gz));
    CHECK_FALSE(is_gzip(data.substr(0, std::min<std::size_t>(data.size(), 1))));
    CHECK(gzip_decompress(gz, "x") == data);
    CHECK(gunzip_if_needed(gz, "x") == data);
    if (!is_gzip(data))
      CHECK(gunzip_if_needed(data, "x") == data);
  }
  // Two concatenated members inflate to the concatenation (as gzip -d does).
  const std::string a = "first member ", b = random_bytes(5000, 3);
  CHECK(gzip_decompress(gzip_compress(a) + gzip_compress(b, 9), "x") == a + b);
  // Level 0 (stored) also round-trips.
  CHECK(gzip_decompress(gzip_compress(b, 0), "x") == b);
}

TEST_CASE("gzip: corrupt, truncated and wrong-magic data are refused, naming the file", "[io][compression][bad-input]") {
  const std::string data = random_bytes(100000, 11, 4);
  const std::string gz = gzip_compress(data);
  try {
    gzip_decompress(gz.substr(0, gz.size() / 2), "scan.nii.gz");
    FAIL("truncated gzip accepted");
  } catch (const Format_error& e) {
    CHECK(message_has(e, "scan.nii.gz"));
    CHECK(message_has(e, "truncated"));
  }
  // Truncated inside the 8-byte trailer (CRC/size).
  CHECK_THROWS_AS(gzip_decompress(gz.substr(0, gz.size() - 3), "t.gz"), Format_error);
  // A flipped byte in the deflate data or in the CRC.
  std::string bad = gz;
  bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x55);
  CHECK_THROWS_AS(gzip_decompress(bad, "flip.gz"), Format_error);
  bad = gz;
  bad[bad.size() - 6] = static_cast<char>(bad[bad.size() - 6] ^ 1);
  CHECK_THROWS_AS(gzip_decompress(bad, "crc.gz"), Format_error);
  try {
    gzip_decompress("plain text", "notgz.nii.gz");
    FAIL("non-gzip accepted");
  } catch (const Format_error& e) {
    CHECK(message_has(e, "notgz.nii.gz"));
    CHECK(message_has(e, "magic"));
  }
  CHECK_THROWS_AS(gzip_decompress(gz + "garbage", "trail.gz"), Format_error);
  // Zero padding after the last member is tolerated.
  CHECK(gzip_decompress(gz + std::string(16, '\0'), "pad.gz") == data);
  // A bomb: the limit is checked while inflating.
  const std::string zeros(1 << 20, '\0');
  CHECK_THROWS_AS(gzip_decompress(gzip_compress(zeros), "bomb.gz", 1000), Resource_error);
}

TEST_CASE("zlib: round trip with known and unknown size", "[io][compression]") {
  const std::string data = random_bytes(200000, 5, 7);
  const std::string z = zlib_compress(data);
  CHECK(is_zlib(z));
  CHECK_FALSE(is_gzip(z));
  CHECK(zlib_decompress(z, data.size(), "x") == data);
  CHECK(zlib_decompress(z, "x") == data);
  std::string into(data.size(), '\0');
  zlib_decompress_into(z, into.data(), into.size(), "x");
  CHECK(into == data);
  CHECK(zlib_decompress(zlib_compress(""), 0, "empty") == "");
}

TEST_CASE("zlib: wrong expected size, corruption and truncation are Format_error", "[io][compression][bad-input]") {
  const std::string data = random_bytes(50000, 9, 3);
  const std::string z = zlib_compress(data);
  try {
    zlib_decompress(z, data.size() + 10, "aorta.mha");
    FAIL("short stream accepted");
  } catch (const Format_error& e) {
    CHECK(message_has(e, "aorta.mha"));
    CHECK(message_has(e, "truncated"));
  }
  try {
    zlib_decompress(z, data.size() - 10, "aorta.mha");
    FAIL("long stream accepted");
  } catch (const Format_error& e) {
    CHECK(message_has(e, "aorta.mha"));
    CHECK(message_has(e, "more than"));
  }
  CHECK_THROWS_AS(zlib_decompress(z.substr(0, z.size() - 20), data.size(), "cut"), Format_error);
  CHECK_THROWS_AS(zlib_decompress(z.substr(0, z.size() - 2), data.size(), "adler"), Format_error);
  CHECK_THROWS_AS(zlib_decompress(z.substr(0, z.size() / 3), "cut"), Format_error);
  std::string bad = z;
  bad[0] = 0x12; // not a zlib header
  CHECK_THROWS_AS(zlib_decompress(bad, data.size(), "hdr"), Format_error);
  bad = z;
  bad[z.size() / 2] = static_cast<char>(bad[z.size() / 2] ^ 0xff);
  CHECK_THROWS_AS(zlib_decompress(bad, data.size(), "flip"), Format_error);
  CHECK_THROWS_AS(zlib_decompress("", 10, "empty"), Format_error);
  CHECK_THROWS_AS(zlib_decompress(zlib_compress(std::string(1 << 20, 'a')), "bomb", 4096), Resource_error);
}

TEST_CASE("base64: RFC 4648 vectors, whitespace, concatenated padded blocks", "[io][compression]") {
  const std::pair<const char*, const char*> vectors[] = {{"", ""},         {"f", "Zg=="},         {"fo", "Zm8="},
                                                         {"foo", "Zm9v"}, {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="},
                                                         {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : vectors) {
    CHECK(base64_encode(plain) == coded);
    CHECK(base64_decode(coded, "x") == plain);
  }
  CHECK(base64_decode("Zm9v\n  YmFy\r\n", "x") == "foobar");
  CHECK(base64_decode("Zg==Zm8=", "x") == "ffo"); // VTK writes header and data as two padded blocks
  for (std::size_t n = 0; n < 40; ++n) {
    const std::string s = random_bytes(n, unsigned(n));
    CHECK(base64_decode(base64_encode(s), "x") == s);
    CHECK(base64_decoded_size(base64_encode(s).size()) >= s.size());
  }
}

TEST_CASE("base64: invalid text is Format_error naming the field", "[io][compression][bad-input]") {
  try {
    base64_decode("Zm9v*mFy", "image.vti DataArray 'scalars'");
    FAIL("invalid character accepted");
  } catch (const Format_error& e) {
    CHECK(message_has(e, "image.vti"));
    CHECK(message_has(e, "invalid character"));
  }
  CHECK_THROWS_AS(base64_decode("Zm9vY", "x"), Format_error);  // not a multiple of 4
  CHECK_THROWS_AS(base64_decode("Z===", "x"), Format_error);   // too much padding
  CHECK_THROWS_AS(base64_decode("Zg=a", "x"), Format_error);   // data after padding in a group
}

TEST_CASE("crc32: known values", "[io][compression]") {
  CHECK(crc32("") == 0u);
  CHECK(crc32("123456789") == 0xCBF43926u);
  CHECK(crc32("56789", crc32("1234")) == 0xCBF43926u);
}

TEST_CASE("byte order: swaps and bounds-checked reads", "[io][byte-order]") {
  CHECK(byte_swap(std::uint16_t(0x1234)) == 0x3412);
  CHECK(byte_swap(std::uint32_t(0x12345678u)) == 0x78563412u);
  CHECK(byte_swap(std::uint64_t(0x0102030405060708ull)) == 0x0807060504030201ull);
  CHECK(byte_swapped(byte_swapped(3.25)) == 3.25);
  CHECK(byte_swapped(std::int16_t(1)) == std::int16_t(256));

  const std::string buf("\x01\x02\x03\x04\x00\x00\x80\x3f", 8);
  CHECK(read_le<std::uint16_t>(buf, 0, "b") == 0x0201);
  CHECK(read_be<std::uint16_t>(buf, 0, "b") == 0x0102);
  CHECK(read_le<std::uint32_t>(buf, 0, "b") == 0x04030201u);
  CHECK(read_be<std::uint32_t>(buf, 0, "b") == 0x01020304u);
  CHECK(read_le<float>(buf, 4, "b") == 1.0f);
  CHECK(read_be<std::int8_t>(buf, 3, "b") == 4);
  try {
    (void)read_le<std::uint32_t>(buf, 6, "header of x.nii");
    FAIL("read past the end accepted");
  } catch (const Format_error& e) {
    CHECK(message_has(e, "x.nii"));
    CHECK(message_has(e, "truncated"));
  }
  CHECK_THROWS_AS(read_le<std::uint8_t>(buf, std::size_t(-1), "b"), Format_error);

  std::string out;
  append_value(out, std::uint32_t(0x01020304u), Endian::big);
  append_value(out, 1.0f, Endian::little);
  CHECK(out == std::string("\x01\x02\x03\x04\x00\x00\x80\x3f", 8));

  Byte_reader r(buf, Endian::big, "r");
  CHECK(r.read<std::uint16_t>() == 0x0102);
  r.set_order(Endian::little);
  CHECK(r.read<std::uint16_t>() == 0x0403);
  CHECK(r.bytes(4).size() == 4);
  CHECK(r.remaining() == 0);
  CHECK_THROWS_AS(r.read<std::uint8_t>(), Format_error);
  CHECK_THROWS_AS(r.seek(9), Format_error);

  std::vector<float> v{1.0f, -2.5f, 1e30f};
  std::vector<float> w = v;
  byte_swap_in_place(w.data(), w.size(), 4);
  CHECK(w[0] != v[0]);
  to_native_in_place(w.data(), w.size(), 4, native_endian == Endian::little ? Endian::big : Endian::little);
  CHECK(w == v);
  CHECK_THROWS_AS(byte_swap_in_place(w.data(), 1, 3), Invalid_input);
}
