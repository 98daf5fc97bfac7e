// Thread CPU time for benchmarks (a small header of its own: logger.h is included everywhere).
#pragma once

namespace cgal_vasc {

/// \brief CPU time of the calling thread in seconds (CLOCK_THREAD_CPUTIME_ID; kernel time on its
/// behalf, e.g. page faults, included). Benchmarks use it: on a shared machine the time a thread
/// spends descheduled is not the operation's.
double thread_cpu_seconds();

/// \brief Thread CPU-time stopwatch in seconds (see thread_cpu_seconds).
class Cpu_stopwatch {
public:
  Cpu_stopwatch() : m_start(thread_cpu_seconds()) {}
  double seconds() const { return thread_cpu_seconds() - m_start; }
  void restart() { m_start = thread_cpu_seconds(); }

private:
  double m_start;
};

} // namespace cgal_vasc
