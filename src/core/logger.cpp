#include <cgal_vasc/core/logger.h>
#include <cgal_vasc/core/cpu_time.h>

#include <algorithm>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <sys/resource.h>
#include <time.h>

namespace cgal_vasc {

namespace {
class Null_logger final : public Logger {
public:
  void message(Level, const std::string&) override {}
  void progress(const std::string&, std::uint64_t, std::uint64_t) override {}
  void progress_end() override {}
};
} // namespace

Logger& null_logger() {
  static Null_logger logger;
  return logger;
}

Stream_logger::Stream_logger(std::ostream& out, Level level, bool show_bar)
    : m_out(out), m_level(level), m_show_bar(show_bar && level != Level::quiet) {}

void Stream_logger::message(Level level, const std::string& text) {
  if (static_cast<int>(level) > static_cast<int>(m_level))
    return;
  if (m_bar_drawn) {
    m_out << "\r\033[K";
    m_bar_drawn = false;
  }
  m_out << text << '\n' << std::flush;
}

void Stream_logger::progress(const std::string& what, std::uint64_t done, std::uint64_t total) {
  if (!m_show_bar)
    return;
  const auto now = std::chrono::steady_clock::now();
  if (m_bar_drawn && now - m_last_draw < std::chrono::milliseconds(100) && done != total)
    return;
  m_last_draw = now;
  std::ostringstream line;
  line << "\r\033[K  " << what << ' ';
  if (total > 0) {
    const double f = std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
    const int width = 30;
    const int filled = static_cast<int>(f * width);
    line << '[' << std::string(filled, '#') << std::string(width - filled, '.') << "] "
         << std::setw(3) << static_cast<int>(f * 100) << '%';
  } else {
    line << done;
  }
  m_out << line.str() << std::flush;
  m_bar_drawn = true;
}

void Stream_logger::progress_end() {
  if (m_bar_drawn) {
    m_out << "\r\033[K" << std::flush;
    m_bar_drawn = false;
  }
}

double thread_cpu_seconds() {
  timespec t{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) != 0)
    return 0.0;
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

std::uint64_t peak_memory_bytes() {
  struct rusage usage {};
  if (getrusage(RUSAGE_SELF, &usage) != 0)
    return 0;
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024u; // Linux: kilobytes
}

} // namespace cgal_vasc
