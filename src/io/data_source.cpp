#include <cgal_vasc/io/internal/data_source.h>

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/io/compression.h>

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace cgal_vasc::io::internal {

namespace {

void pread_all(int fd, std::uint64_t offset, std::size_t n, char* out, const std::filesystem::path& path) {
  while (n > 0) {
    const std::size_t chunk = std::min<std::size_t>(n, std::size_t(1) << 30);
    const ssize_t got = ::pread(fd, out, chunk, static_cast<off_t>(offset));
    if (got < 0) {
      if (errno == EINTR)
        continue;
      throw Io_error("cannot read '" + path.string() + "': " + std::strerror(errno));
    }
    if (got == 0)
      throw Io_error("'" + path.string() + "' became shorter while being read");
    out += got;
    offset += std::uint64_t(got);
    n -= std::size_t(got);
  }
}

} // namespace

/// Streaming gzip inflation of the whole compressed file (held in memory: it is the small one).
struct Data_source::Gz {
  std::string compressed;
  z_stream zs{};
  bool open = false;
  bool ended = false;        // all members inflated
  std::uint64_t produced = 0; // content bytes produced so far
  std::string what;

  ~Gz() {
    if (open)
      inflateEnd(&zs);
  }
  /// Inflates up to n bytes into out; returns the count (less than n only at the end).
  std::size_t pull(char* out, std::size_t n) {
    std::size_t done = 0;
    while (done < n && !ended) {
      const std::size_t room = std::min<std::size_t>(n - done, std::size_t(1) << 30);
      zs.next_out = reinterpret_cast<Bytef*>(out + done);
      zs.avail_out = static_cast<uInt>(room);
      const int rc = inflate(&zs, Z_NO_FLUSH);
      const std::size_t got = room - zs.avail_out;
      done += got;
      produced += got;
      if (rc == Z_STREAM_END) {
        // Another member may follow (concatenated gzip files); trailing zeros are tolerated.
        const std::size_t used = compressed.size() - zs.avail_in;
        const std::string_view rest = std::string_view(compressed).substr(used);
        if (rest.size() >= 2 && is_gzip(rest)) {
          inflateReset(&zs);
          continue;
        }
        if (!std::all_of(rest.begin(), rest.end(), [](char c) { return c == 0; }))
          throw Format_error(what + ": trailing garbage after the gzip data");
        ended = true;
        break;
      }
      if (rc == Z_OK)
        continue;
      if (rc == Z_BUF_ERROR && zs.avail_in == 0)
        throw Format_error(what + ": compressed data is truncated");
      if (rc == Z_BUF_ERROR)
        continue;
      throw Format_error(what + ": corrupt compressed data" + (zs.msg ? std::string(" (") + zs.msg + ")" : ""));
    }
    return done;
  }
};

Data_source::Data_source(const std::filesystem::path& path, std::size_t head_bytes) : m_path(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Io_error("'" + path.string() + "': no such file");
  if (std::filesystem::is_directory(path, ec))
    throw Io_error("'" + path.string() + "' is a directory, not a file");
  m_fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (m_fd < 0)
    throw Io_error("cannot open '" + path.string() + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(m_fd, &st) != 0)
    throw Io_error("cannot stat '" + path.string() + "': " + std::strerror(errno));
  const std::uint64_t file_size = std::uint64_t(st.st_size);
  char magic[2] = {0, 0};
  if (file_size >= 2)
    pread_all(m_fd, 0, 2, magic, path);
  m_gzip = is_gzip(std::string_view(magic, 2));
  if (!m_gzip) {
    m_size = file_size;
    m_size_known = true;
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(file_size, head_bytes));
    m_head.resize(n);
    pread_all(m_fd, 0, n, m_head.data(), path);
    m_head_is_all = n == file_size;
    return;
  }
  m_gz = std::make_unique<Gz>();
  m_gz->what = "'" + path.string() + "'";
  m_gz->compressed.resize(static_cast<std::size_t>(file_size));
  pread_all(m_fd, 0, m_gz->compressed.size(), m_gz->compressed.data(), path);
  ::close(m_fd);
  m_fd = -1;
  if (inflateInit2(&m_gz->zs, 15 + 16) != Z_OK)
    throw Resource_error(m_gz->what + ": cannot initialise zlib");
  m_gz->open = true;
  m_gz->zs.next_in = reinterpret_cast<Bytef*>(m_gz->compressed.data());
  m_gz->zs.avail_in = static_cast<uInt>(std::min<std::size_t>(m_gz->compressed.size(), 0xffffffffu));
  if (m_gz->compressed.size() > 0xffffffffu)
    throw Resource_error(m_gz->what + ": compressed files above 4 GiB are not supported");
  m_head.resize(head_bytes);
  m_head.resize(m_gz->pull(m_head.data(), head_bytes));
  m_head_is_all = m_gz->ended;
  if (m_head_is_all) {
    m_size = m_head.size();
    m_size_known = true;
  }
}

std::uint64_t Data_source::max_content_size() const {
  if (m_size_known)
    return m_size;
  return std::uint64_t(m_gz->compressed.size()) * 1032 + 1024;
}

Data_source::~Data_source() {
  if (m_fd >= 0)
    ::close(m_fd);
}

void Data_source::read(std::uint64_t offset, std::size_t n, void* out_void, const std::string& what) {
  char* out = static_cast<char*>(out_void);
  // Part inside the head.
  if (offset < m_head.size()) {
    const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(n, m_head.size() - offset));
    std::memcpy(out, m_head.data() + offset, k);
    out += k;
    offset += k;
    n -= k;
  }
  if (n == 0)
    return;
  if (!m_gzip) {
    if (offset > m_size || m_size - offset < n)
      throw Format_error(what + ": truncated: need " + std::to_string(n) + " bytes at offset " + std::to_string(offset) +
                         ", the file has " + std::to_string(m_size));
    pread_all(m_fd, offset, n, out, m_path);
    return;
  }
  if (offset < m_gz->produced)
    throw Invalid_input(what + ": internal error: backwards read in a gzip stream");
  // Skip to offset, then inflate straight into out.
  std::vector<char> scratch;
  while (m_gz->produced < offset && !m_gz->ended) {
    scratch.resize(std::size_t(1) << 16);
    m_gz->pull(scratch.data(), static_cast<std::size_t>(std::min<std::uint64_t>(scratch.size(), offset - m_gz->produced)));
  }
  const std::size_t got = m_gz->produced == offset ? m_gz->pull(out, n) : 0;
  if (got < n)
    throw Format_error(what + ": truncated: need " + std::to_string(n) + " bytes at offset " + std::to_string(offset) +
                       ", the inflated data has " + std::to_string(m_gz->produced));
}

void Data_source::finish(const std::string& what) {
  if (!m_gzip)
    return;
  std::vector<char> scratch(std::size_t(1) << 16);
  while (!m_gz->ended)
    m_gz->pull(scratch.data(), scratch.size());
  (void)what;
}

std::string Data_source::all(const std::string& what) {
  if (m_head_is_all)
    return m_head;
  if (!m_gzip) {
    std::string s(static_cast<std::size_t>(m_size), '\0');
    std::memcpy(s.data(), m_head.data(), m_head.size());
    pread_all(m_fd, m_head.size(), s.size() - m_head.size(), s.data() + m_head.size(), m_path);
    return s;
  }
  std::string s = m_head;
  std::size_t pos = s.size();
  while (!m_gz->ended) {
    s.resize(std::max<std::size_t>(s.size() * 2, 1 << 16));
    pos += m_gz->pull(s.data() + pos, s.size() - pos);
  }
  s.resize(pos);
  (void)what;
  return s;
}

} // namespace cgal_vasc::io::internal
