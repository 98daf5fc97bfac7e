#include <cgal_vasc/io/compression.h>

#include <cgal_vasc/core/exceptions.h>

#include <zlib.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cstring>
#include <limits>

namespace cgal_vasc::io {

namespace {

// zlib counts bytes in uInt (32 bits): feed and drain huge buffers in chunks of at most this.
constexpr std::size_t max_chunk = std::size_t(1) << 30;

std::string zlib_message(int code, const z_stream& zs) {
  std::string m;
  switch (code) {
  case Z_DATA_ERROR: m = "corrupt compressed data"; break;
  case Z_MEM_ERROR: m = "out of memory while inflating"; break;
  case Z_BUF_ERROR: m = "compressed data is truncated"; break;
  case Z_STREAM_ERROR: m = "invalid compression stream state"; break;
  case Z_NEED_DICT: m = "compressed data needs a preset dictionary (unsupported)"; break;
  default: m = "zlib error " + std::to_string(code); break;
  }
  if (zs.msg)
    m += std::string(" (") + zs.msg + ")";
  return m;
}

// RAII for an inflate stream.
struct Inflater {
  z_stream zs{};
  bool open = false;
  explicit Inflater(int window_bits, const std::string& what) {
    const int rc = inflateInit2(&zs, window_bits);
    if (rc != Z_OK)
      throw Resource_error(what + ": cannot initialise zlib (" + std::to_string(rc) + ")");
    open = true;
  }
  ~Inflater() {
    if (open)
      inflateEnd(&zs);
  }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
};

/// Gives the stream the next chunk of `data` (at most max_chunk: zlib counts in 32 bits) once it has
/// used the previous one.
void feed(z_stream& zs, std::string_view data, std::size_t& in_pos) {
  if (zs.avail_in == 0 && in_pos < data.size()) {
    const std::size_t n = std::min(max_chunk, data.size() - in_pos);
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + in_pos));
    zs.avail_in = static_cast<uInt>(n);
    in_pos += n;
  }
}

/// Inflates one stream of `data` starting at `in_pos` (windowBits 15: zlib, 15+16: gzip) into
/// `out` from `out_pos`, growing `out` up to max_size. Returns the input position after the stream.
std::size_t inflate_stream(std::string_view data, std::size_t in_pos, int window_bits, std::string& out,
                           std::size_t& out_pos, std::uint64_t max_size, const std::string& what) {
  Inflater inf(window_bits, what);
  z_stream& zs = inf.zs;
  int rc = Z_OK;
  for (;;) {
    feed(zs, data, in_pos);
    if (out_pos == out.size()) {
      if (out.size() >= max_size)
        throw Resource_error(what + ": decompressed data exceeds the limit of " + std::to_string(max_size) +
                             " bytes");
      const std::uint64_t grown = std::max<std::uint64_t>(out.size() * 2, 1 << 16);
      out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(grown, max_size)));
    }
    const std::size_t room = std::min(max_chunk, out.size() - out_pos);
    zs.next_out = reinterpret_cast<Bytef*>(&out[out_pos]);
    zs.avail_out = static_cast<uInt>(room);
    rc = inflate(&zs, Z_NO_FLUSH);
    out_pos += room - zs.avail_out;
    if (rc == Z_STREAM_END)
      break;
    if (rc == Z_OK)
      continue;
    if (rc == Z_BUF_ERROR) {
      if (zs.avail_in == 0 && in_pos >= data.size())
        throw Format_error(what + ": compressed data is truncated");
      continue; // no progress only because the output was full: loop grows it
    }
    throw Format_error(what + ": " + zlib_message(rc, zs));
  }
  return in_pos - zs.avail_in;
}

std::string deflate_all(std::string_view data, int level, int window_bits) {
  z_stream zs{};
  level = std::clamp(level, 0, 9);
  if (deflateInit2(&zs, level, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw Resource_error("cannot initialise zlib for compression");
  std::string out;
  // deflateBound is exact for one call; for huge inputs fed in chunks, add a margin per chunk.
  const std::size_t chunks = data.size() / max_chunk + 1;
  const std::size_t per_chunk = std::min(data.size(), max_chunk);
  out.resize(chunks * static_cast<std::size_t>(deflateBound(&zs, static_cast<uLong>(per_chunk))) + 64);
  std::size_t in_pos = 0, out_pos = 0;
  int rc = Z_OK;
  do {
    feed(zs, data, in_pos);
    if (out_pos == out.size())
      out.resize(out.size() * 2);
    const std::size_t room = std::min(max_chunk, out.size() - out_pos);
    zs.next_out = reinterpret_cast<Bytef*>(&out[out_pos]);
    zs.avail_out = static_cast<uInt>(room);
    rc = deflate(&zs, in_pos >= data.size() ? Z_FINISH : Z_NO_FLUSH);
    out_pos += room - zs.avail_out;
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
      deflateEnd(&zs);
      throw Resource_error("zlib compression failed (" + std::to_string(rc) + ")");
    }
  } while (rc != Z_STREAM_END);
  deflateEnd(&zs);
  out.resize(out_pos);
  return out;
}

constexpr char b64_alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::array<signed char, 256> make_b64_table() {
  std::array<signed char, 256> t{};
  t.fill(-1);
  for (int i = 0; i < 64; ++i)
    t[static_cast<unsigned char>(b64_alphabet[i])] = static_cast<signed char>(i);
  return t;
}

} // namespace

bool is_gzip(std::string_view b) {
  return b.size() >= 2 && static_cast<unsigned char>(b[0]) == 0x1f && static_cast<unsigned char>(b[1]) == 0x8b;
}

bool is_zlib(std::string_view b) {
  if (b.size() < 2)
    return false;
  const unsigned cmf = static_cast<unsigned char>(b[0]), flg = static_cast<unsigned char>(b[1]);
  return (cmf & 0x0f) == 8 && (cmf >> 4) <= 7 && ((cmf << 8) | flg) % 31 == 0;
}

std::string gzip_decompress(std::string_view data, const std::string& what, std::uint64_t max_size) {
  if (!is_gzip(data))
    throw Format_error(what + ": not a gzip file (wrong magic number)");
  std::string out;
  // The trailer's ISIZE is the size modulo 2^32 of the last member: a good first guess.
  if (data.size() >= 18) {
    const auto* p = reinterpret_cast<const unsigned char*>(data.data() + data.size() - 4);
    const std::uint64_t isize = std::uint64_t(p[0]) | std::uint64_t(p[1]) << 8 | std::uint64_t(p[2]) << 16 |
                                std::uint64_t(p[3]) << 24;
    // A truncated or corrupt file has garbage there: never trust it beyond deflate's best ratio
    // (about 1032:1), so that a bad file cannot make us allocate gigabytes up front.
    const std::uint64_t bound = std::uint64_t(data.size()) * 1032 + 1024;
    out.resize(static_cast<std::size_t>(std::min({std::max<std::uint64_t>(isize, 1), bound, max_size})));
  }
  std::size_t in_pos = 0, out_pos = 0;
  while (in_pos < data.size()) {
    if (!is_gzip(data.substr(in_pos))) {
      // Trailing zero padding after the last member is tolerated (as gzip(1) does).
      if (std::all_of(data.begin() + static_cast<std::ptrdiff_t>(in_pos), data.end(), [](char c) { return c == 0; }))
        break;
      throw Format_error(what + ": trailing garbage after the gzip data");
    }
    in_pos = inflate_stream(data, in_pos, 15 + 16, out, out_pos, max_size, what);
  }
  out.resize(out_pos);
  return out;
}

std::string gzip_compress(std::string_view data, int level) { return deflate_all(data, level, 15 + 16); }

std::string gunzip_if_needed(std::string bytes, const std::string& what, std::uint64_t max_size) {
  if (is_gzip(bytes))
    return gzip_decompress(bytes, what, max_size);
  return bytes;
}

void zlib_decompress_into(std::string_view data, void* out, std::size_t expected_size, const std::string& what) {
  if (data.empty())
    throw Format_error(what + ": compressed data is empty");
  // Inflate straight into the caller's buffer through a non-owning view of it.
  Inflater inf(15, what);
  z_stream& zs = inf.zs;
  std::size_t in_pos = 0, out_pos = 0;
  auto* dst = static_cast<unsigned char*>(out);
  for (;;) {
    feed(zs, data, in_pos);
    unsigned char probe = 0;
    std::size_t room = 0;
    if (out_pos == expected_size) {
      zs.next_out = &probe;
      zs.avail_out = 1;
    } else {
      room = std::min(max_chunk, expected_size - out_pos);
      zs.next_out = dst + out_pos;
      zs.avail_out = static_cast<uInt>(room);
    }
    const int rc = inflate(&zs, Z_NO_FLUSH);
    if (room == 0) {
      if (zs.avail_out == 0)
        throw Format_error(what + ": compressed data inflates to more than the expected " +
                           std::to_string(expected_size) + " bytes");
    } else {
      out_pos += room - zs.avail_out;
    }
    if (rc == Z_STREAM_END) {
      if (out_pos != expected_size)
        throw Format_error(what + ": compressed data is truncated (" + std::to_string(out_pos) + " of " +
                           std::to_string(expected_size) + " bytes inflated)");
      return;
    }
    if (rc == Z_OK)
      continue;
    if (rc == Z_BUF_ERROR && !(zs.avail_in == 0 && in_pos >= data.size()))
      continue;
    if (rc == Z_BUF_ERROR)
      throw Format_error(what + ": compressed data is truncated (" + std::to_string(out_pos) + " of " +
                         std::to_string(expected_size) + " bytes inflated)");
    throw Format_error(what + ": " + zlib_message(rc, zs));
  }
}

std::string zlib_decompress(std::string_view data, std::size_t expected_size, const std::string& what) {
  std::string out(expected_size, '\0');
  zlib_decompress_into(data, out.data(), expected_size, what);
  return out;
}

std::string zlib_decompress(std::string_view data, const std::string& what, std::uint64_t max_size) {
  if (data.empty())
    throw Format_error(what + ": compressed data is empty");
  std::string out;
  out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(std::max<std::size_t>(data.size() * 4, 1024), max_size)));
  std::size_t out_pos = 0;
  inflate_stream(data, 0, 15, out, out_pos, max_size, what);
  out.resize(out_pos);
  return out;
}

std::string zlib_compress(std::string_view data, int level) { return deflate_all(data, level, 15); }

std::uint32_t crc32(std::string_view data, std::uint32_t crc) {
  uLong c = crc;
  std::size_t pos = 0;
  while (pos < data.size()) {
    const std::size_t n = std::min(max_chunk, data.size() - pos);
    c = ::crc32(c, reinterpret_cast<const Bytef*>(data.data() + pos), static_cast<uInt>(n));
    pos += n;
  }
  return static_cast<std::uint32_t>(c);
}

std::size_t base64_decoded_size(std::size_t encoded_length) { return encoded_length / 4 * 3; }

std::string base64_encode(std::string_view data) {
  std::string out;
  out.resize((data.size() + 2) / 3 * 4);
  const auto* in = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t full = data.size() / 3 * 3;
  char* o = out.data();
  for (std::size_t i = 0; i < full; i += 3) {
    const std::uint32_t v = std::uint32_t(in[i]) << 16 | std::uint32_t(in[i + 1]) << 8 | in[i + 2];
    *o++ = b64_alphabet[v >> 18];
    *o++ = b64_alphabet[(v >> 12) & 63];
    *o++ = b64_alphabet[(v >> 6) & 63];
    *o++ = b64_alphabet[v & 63];
  }
  const std::size_t rest = data.size() - full;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t(in[full]) << 16;
    if (rest == 2)
      v |= std::uint32_t(in[full + 1]) << 8;
    *o++ = b64_alphabet[v >> 18];
    *o++ = b64_alphabet[(v >> 12) & 63];
    *o++ = rest == 2 ? b64_alphabet[(v >> 6) & 63] : '=';
    *o++ = '=';
  }
  return out;
}

std::string base64_decode(std::string_view text, const std::string& what) {
  static const std::array<signed char, 256> table = make_b64_table();
  std::string out;
  out.resize(text.size() / 4 * 3 + 3);
  char* o = out.data();
  std::uint32_t quad[4];
  int n = 0;     // characters in the current group
  int pad = 0;   // '=' in the current group
  std::size_t position = 0;
  for (std::size_t idx = 0; idx < text.size(); ++idx) {
    const unsigned char c = static_cast<unsigned char>(text[idx]);
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v')
      continue;
    ++position;
    if (c == '=') {
      if (n < 2)
        throw Format_error(what + ": misplaced '=' padding in base64 data (character " + std::to_string(position) + ")");
      ++pad;
      quad[n++] = 0;
    } else {
      const signed char v = table[c];
      if (v < 0)
        throw Format_error(what + ": invalid character '" + std::string(1, static_cast<char>(c)) +
                           "' in base64 data (character " + std::to_string(position) + ")");
      if (pad > 0)
        throw Format_error(what + ": base64 data continues after '=' padding inside a group");
      quad[n++] = static_cast<std::uint32_t>(v);
    }
    if (n == 4) {
      const std::uint32_t v = quad[0] << 18 | quad[1] << 12 | quad[2] << 6 | quad[3];
      *o++ = static_cast<char>(v >> 16);
      if (pad < 2)
        *o++ = static_cast<char>((v >> 8) & 0xff);
      if (pad < 1)
        *o++ = static_cast<char>(v & 0xff);
      n = 0;
      pad = 0;
    }
  }
  if (n != 0)
    throw Format_error(what + ": base64 data length is not a multiple of 4 (" + std::to_string(n) +
                       " characters left over)");
  out.resize(static_cast<std::size_t>(o - out.data()));
  return out;
}

} // namespace cgal_vasc::io
