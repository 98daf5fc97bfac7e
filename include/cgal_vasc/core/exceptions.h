/// \file exceptions.h
/// \brief The one exceptions header of cgal_vasc.
///
/// Two error tiers (see doc/ARCHITECTURE.md): bad input and failed solves throw one of the
/// typed exceptions below, always on (never compiled out under NDEBUG), with a message that says
/// what was wrong and where; internal invariants use CGAL_assertion.
#pragma once

#include <stdexcept>
#include <string>

namespace cgal_vasc {

/// \brief Base of every exception thrown by cgal_vasc. `what()` is a one-line message.
class Error : public std::runtime_error {
public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// \brief A file cannot be opened, read or written (missing file, permission, disk full).
class Io_error : public Error {
public:
  using Error::Error;
};

/// \brief A file is readable but its content is malformed: wrong magic, truncated data,
/// inconsistent header, absurd dimensions, unsupported voxel type, NaN/Inf where not allowed.
class Format_error : public Error {
public:
  using Error::Error;
};

/// \brief A caller passed an argument or data that the algorithm cannot accept: empty image,
/// seed outside the image, non-manifold surface where a manifold one is required, a parameter
/// out of range.
class Invalid_input : public Error {
public:
  using Error::Error;
};

/// \brief A request would need more memory (or another resource) than allowed; raised before
/// allocating, with the number needed in the message.
class Resource_error : public Error {
public:
  using Error::Error;
};

/// \brief An algorithm ran on valid input but could not produce a valid result (a solver that did
/// not converge, a mesher that stalled, a post-condition check that failed).
class Algorithm_failure : public Error {
public:
  using Error::Error;
};

} // namespace cgal_vasc
