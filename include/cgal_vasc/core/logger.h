/// \file logger.h
/// \brief Progress and messages go through a Logger passed in, never through scattered prints.
///
/// Algorithms take a `Logger&` (default: `null_logger()`, which prints nothing). Tools pass a
/// `Stream_logger` on stderr, quiet when stderr is not a terminal or with `--quiet`.
#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace cgal_vasc {

class Logger {
public:
  enum class Level { quiet = 0, info = 1, verbose = 2 };
  virtual ~Logger() = default;
  /// \brief A one-line message at a given level.
  virtual void message(Level level, const std::string& text) = 0;
  /// \brief Progress of the current piece of work: `done` out of `total` (total may be 0: unknown).
  virtual void progress(const std::string& what, std::uint64_t done, std::uint64_t total) = 0;
  /// \brief The current piece of work is over (clears a progress bar).
  virtual void progress_end() = 0;

  void info(const std::string& text) { message(Level::info, text); }
  void verbose(const std::string& text) { message(Level::verbose, text); }
};

/// \brief A logger that drops everything.
Logger& null_logger();

/// \brief Writes messages to a stream; draws a progress bar only when `show_bar` is set (a
/// terminal). Progress updates are throttled to about 10 per second.
class Stream_logger final : public Logger {
public:
  Stream_logger(std::ostream& out, Level level, bool show_bar);
  void message(Level level, const std::string& text) override;
  void progress(const std::string& what, std::uint64_t done, std::uint64_t total) override;
  void progress_end() override;

private:
  std::ostream& m_out;
  Level m_level;
  bool m_show_bar;
  bool m_bar_drawn = false;
  std::chrono::steady_clock::time_point m_last_draw{};
};

/// \brief Wall-clock stopwatch in seconds.
class Stopwatch {
public:
  Stopwatch() : m_start(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
  }
  void restart() { m_start = std::chrono::steady_clock::now(); }

private:
  std::chrono::steady_clock::time_point m_start;
};

/// \brief Peak resident set size of this process so far, in bytes (0 if unknown).
std::uint64_t peak_memory_bytes();

} // namespace cgal_vasc
