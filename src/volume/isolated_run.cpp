// Forked, time-limited execution (see include/cgal_vasc/volume/isolated_run.h).
#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/volume/isolated_run.h>

#include <cerrno>
#include <cstring>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

namespace cgal_vasc::volume {

namespace {
bool write_all(int fd, const char* data, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR)
        continue;
      return false;
    }
    data += w;
    n -= std::size_t(w);
  }
  return true;
}
} // namespace

Isolated_result run_isolated(const std::function<std::string()>& work, double time_limit_seconds) {
  Isolated_result result;
  int fds[2];
  if (::pipe(fds) != 0) {
    result.message = std::string("pipe() failed: ") + std::strerror(errno);
    return result;
  }
  const Stopwatch clock;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    result.message = std::string("fork() failed: ") + std::strerror(errno);
    return result;
  }
  if (pid == 0) {
    ::close(fds[0]);
    // The parent's crash handlers (a test framework's, a debugger's) must not run in the child.
    for (int sig : {SIGSEGV, SIGABRT, SIGFPE, SIGILL, SIGBUS, SIGTERM, SIGINT})
      ::signal(sig, SIG_DFL);
    int code = 0;
    std::string payload;
    try {
      payload = work();
    } catch (const std::exception& e) {
      payload = e.what();
      code = 2;
    } catch (...) {
      payload = "unknown exception";
      code = 2;
    }
    const std::uint64_t n = payload.size();
    const bool ok = write_all(fds[1], reinterpret_cast<const char*>(&n), sizeof n) &&
                    write_all(fds[1], payload.data(), payload.size());
    ::close(fds[1]);
    ::_exit(ok ? code : 3);
  }
  ::close(fds[1]);
  std::string bytes;
  char buffer[1 << 16];
  bool timed_out = false;
  for (;;) {
    int wait_ms = -1;
    if (time_limit_seconds > 0.0) {
      const double left = time_limit_seconds - clock.seconds();
      if (left <= 0.0) {
        timed_out = true;
        break;
      }
      wait_ms = int(std::min(left * 1000.0 + 1.0, 1e9));
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, wait_ms);
    if (ready < 0) {
      if (errno == EINTR)
        continue;
      break;
    }
    if (ready == 0)
      continue; // the loop re-checks the deadline
    const ssize_t r = ::read(fds[0], buffer, sizeof buffer);
    if (r < 0) {
      if (errno == EINTR)
        continue;
      break;
    }
    if (r == 0)
      break; // end of file: the child closed the pipe
    bytes.append(buffer, std::size_t(r));
  }
  ::close(fds[0]);
  if (timed_out)
    ::kill(pid, SIGKILL);
  int status = 0;
  rusage usage{};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  result.seconds = clock.seconds();
  result.peak_rss_bytes = std::uint64_t(usage.ru_maxrss) * 1024u;
  if (timed_out) {
    result.status = Isolated_result::Status::timed_out;
    result.message = "did not finish within " + std::to_string(time_limit_seconds) + " s and was killed";
    return result;
  }
  if (WIFSIGNALED(status)) {
    result.status = Isolated_result::Status::crashed;
    result.signal = WTERMSIG(status);
    result.message = std::string("crashed with signal ") + std::to_string(result.signal) + " (" +
                     ::strsignal(result.signal) + ")";
    return result;
  }
  result.status = Isolated_result::Status::finished;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::uint64_t n = 0;
  if (bytes.size() >= sizeof n) {
    std::memcpy(&n, bytes.data(), sizeof n);
    if (bytes.size() - sizeof n == n)
      result.payload = bytes.substr(sizeof n);
    else if (result.exit_code == 0)
      result.exit_code = 3;
  } else if (result.exit_code == 0) {
    result.exit_code = 3;
  }
  if (result.exit_code == 3)
    result.message = "the child process could not send its result back";
  else if (result.exit_code != 0)
    result.message = result.payload;
  return result;
}

namespace {
template <class T>
void put(std::string& out, const T& x) {
  out.append(reinterpret_cast<const char*>(&x), sizeof x);
}
template <class T>
void put_vector(std::string& out, const std::vector<T>& v) {
  put(out, std::uint64_t(v.size()));
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
struct Reader {
  const std::string& bytes;
  std::size_t at = 0;
  template <class T>
  T get() {
    if (bytes.size() - at < sizeof(T))
      throw Format_error("serialized volume mesh: truncated at byte " + std::to_string(at));
    T x;
    std::memcpy(&x, bytes.data() + at, sizeof x);
    at += sizeof x;
    return x;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    if (n > (bytes.size() - at) / sizeof(T))
      throw Format_error("serialized volume mesh: array of " + std::to_string(n) + " entries exceeds the data");
    std::vector<T> v(n);
    if (n > 0) // an empty vector's data() may be null, and memcpy from/to null is undefined even for 0 bytes
      std::memcpy(v.data(), bytes.data() + at, n * sizeof(T));
    at += n * sizeof(T);
    return v;
  }
};
constexpr std::uint32_t magic = 0x564d5348; // "VMSH"
} // namespace

std::string serialize_volume_mesh(const Volume_mesh& m) {
  std::string out;
  put(out, magic);
  put_vector(out, m.points);
  put_vector(out, m.tetrahedra);
  put_vector(out, m.boundary_faces);
  put_vector(out, m.boundary_labels);
  put_vector(out, m.regions);
  put(out, std::uint64_t(m.label_names.size()));
  for (const auto& [id, name] : m.label_names) {
    put(out, id);
    put(out, std::uint64_t(name.size()));
    out += name;
  }
  return out;
}

Volume_mesh deserialize_volume_mesh(const std::string& bytes) {
  Reader in{bytes};
  if (in.get<std::uint32_t>() != magic)
    throw Format_error("serialized volume mesh: wrong magic number");
  Volume_mesh m;
  m.points = in.get_vector<std::array<double, 3>>();
  m.tetrahedra = in.get_vector<std::array<std::uint32_t, 4>>();
  m.boundary_faces = in.get_vector<std::array<std::uint32_t, 3>>();
  m.boundary_labels = in.get_vector<int>();
  m.regions = in.get_vector<int>();
  const auto n = in.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < n; ++i) {
    const int id = in.get<int>();
    const auto len = in.get<std::uint64_t>();
    if (len > bytes.size() - in.at)
      throw Format_error("serialized volume mesh: truncated label name");
    m.label_names[id] = bytes.substr(in.at, len);
    in.at += len;
  }
  return m;
}

} // namespace cgal_vasc::volume
