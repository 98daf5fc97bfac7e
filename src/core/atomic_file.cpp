#include <cgal_vasc/core/atomic_file.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <unistd.h>

namespace cgal_vasc {

namespace fs = std::filesystem;

Atomic_output_file::Atomic_output_file(const fs::path& path) : m_final(path) {
  if (path.empty())
    throw Io_error("output path is empty");
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::is_directory(status))
    throw Io_error("cannot write output file '" + path.string() + "': it is a directory");
  m_temporary = path;
  // An existing device, FIFO or socket (/dev/stdout, /dev/full, a pipe) is written in place: renaming
  // a temporary file over it would replace the node itself (as root, /dev/full would become a file).
  if (!fs::exists(status) || fs::is_regular_file(status))
    m_temporary += ".partial-" + std::to_string(::getpid());
  m_stream.open(m_temporary, std::ios::binary | std::ios::trunc);
  if (!m_stream)
    throw Io_error("cannot create output file '" + path.string() + "': " + std::strerror(errno));
}

Atomic_output_file::~Atomic_output_file() {
  if (!m_committed && m_temporary != m_final) {
    m_stream.close();
    std::error_code ec;
    fs::remove(m_temporary, ec);
  }
}

void Atomic_output_file::commit() {
  errno = 0;
  m_stream.flush();
  const bool ok = static_cast<bool>(m_stream);
  m_stream.close();
  if (!ok || m_stream.fail())
    throw Io_error("writing '" + m_final.string() + "' failed (disk full or I/O error" +
                   (errno != 0 ? std::string(": ") + std::strerror(errno) : std::string()) + ")");
  if (m_temporary == m_final) { // a device or FIFO written in place
    m_committed = true;
    return;
  }
  std::error_code ec;
  fs::rename(m_temporary, m_final, ec);
  if (ec)
    throw Io_error("cannot rename '" + m_temporary.string() + "' to '" + m_final.string() +
                   "': " + ec.message());
  m_committed = true;
}

std::string read_file_bytes(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw Io_error("'" + path.string() + "': no such file");
  if (fs::is_directory(path, ec))
    throw Io_error("'" + path.string() + "' is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Io_error("cannot open '" + path.string() + "': " + std::strerror(errno));
  std::string bytes;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0)
    throw Io_error("cannot determine the size of '" + path.string() + "'");
  bytes.resize(static_cast<std::size_t>(size));
  in.seekg(0, std::ios::beg);
  if (size > 0 && !in.read(bytes.data(), size))
    throw Io_error("cannot read '" + path.string() + "'");
  return bytes;
}

std::string full_extension(const fs::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::string ext;
  auto strip = [&](std::string& n) {
    const auto dot = n.rfind('.');
    if (dot == std::string::npos || dot == 0)
      return std::string();
    std::string e = n.substr(dot);
    n.erase(dot);
    return e;
  };
  ext = strip(name);
  if (ext == ".gz")
    ext = strip(name) + ext;
  return ext;
}

} // namespace cgal_vasc
