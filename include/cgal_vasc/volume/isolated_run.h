/// \file isolated_run.h
/// \brief Run a piece of work in a forked child process with a time limit, and get back its bytes,
/// how it ended and its resource usage (wall time, the child's peak resident set from wait4).
///
/// Used by the TetGen backend (a hang or a crash of TetGen must not take the caller down) and by
/// `vasc bench volume` (one child per mesher, so peak memory is per mesher). POSIX only.
#pragma once

#include <cgal_vasc/volume/volume_mesh.h>

#include <cstdint>
#include <functional>
#include <string>

namespace cgal_vasc::volume {

struct Isolated_result {
  enum class Status { finished, timed_out, crashed, failed_to_start };
  Status status = Status::failed_to_start;
  int exit_code = 0;       ///< exit status of the child when it finished
  int signal = 0;          ///< the signal that killed it when it crashed
  std::string payload;     ///< what the child's function returned
  double seconds = 0.0;    ///< wall time, fork to exit
  std::uint64_t peak_rss_bytes = 0; ///< the child's ru_maxrss (includes pages shared with the parent at fork)
  std::string message;     ///< one line for the error message when not finished
};

/// \brief Forks; the child runs `work` and sends its return value back through a pipe, then
/// `_exit(0)`; an exception in `work` becomes exit code 2 with its what() as payload. The parent
/// waits at most `time_limit_seconds` (<= 0: no limit) and SIGKILLs the child after that.
Isolated_result run_isolated(const std::function<std::string()>& work, double time_limit_seconds);

/// \brief Binary (native-endian) serialisation of a Volume_mesh, for moving it between processes.
std::string serialize_volume_mesh(const Volume_mesh& mesh);
/// \throw Format_error when the bytes are truncated or inconsistent.
Volume_mesh deserialize_volume_mesh(const std::string& bytes);

} // namespace cgal_vasc::volume
