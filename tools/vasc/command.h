/// \file command.h
/// \brief The `vasc` driver's command registry: each stage's subcommand lives in its own
/// tools/vasc/cmd_<stage>.cpp and registers itself with VASC_COMMAND. Tools are thin: parse options
/// into the parameters struct, call the library, report, throw cgal_vasc::Error on failure.
#pragma once

#include <cgal_vasc/core/logger.h>

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace vasc {

/// \brief One subcommand: `setup` adds its options to `app` and sets `app.callback(...)`.
struct Command_spec {
  const char* name;
  int order;           ///< position in `vasc --help` (pipeline order: 10 image, 20 segment, 30 surface, ...)
  const char* summary; ///< one line for `vasc --help`
  void (*setup)(CLI::App& app);
};

int register_command(const Command_spec& spec);
std::vector<Command_spec> registered_commands(); ///< sorted by order, then name

/// \brief Options shared by every subcommand (set by main before the callback runs).
struct Global_options {
  bool quiet = false;
  bool verbose = false;
};
Global_options& global_options();

/// \brief The logger every command uses: stderr, a progress bar only on a terminal, silent with --quiet.
cgal_vasc::Logger& logger();

/// \brief Parses "x,y,z" into three doubles. \throw cgal_vasc::Invalid_input naming `what`.
std::array<double, 3> parse_triplet(const std::string& text, const std::string& what);
/// \brief Parses exactly `count` finite comma- or space-separated numbers; Invalid_input names `what`.
std::vector<double> parse_numbers(const std::string& text, std::size_t count, const std::string& what);

} // namespace vasc

#define VASC_CONCAT_INNER(a, b) a##b
#define VASC_CONCAT(a, b) VASC_CONCAT_INNER(a, b)
/// \brief Registers a subcommand at static-initialisation time (the cmd_*.cpp files are compiled
/// into the vasc executable itself, so the registrations are never dropped by the linker).
#define VASC_COMMAND(NAME, ORDER, SUMMARY, SETUP)                                                    \
  static const int VASC_CONCAT(vasc_command_registration_, __LINE__) =                              \
      ::vasc::register_command(::vasc::Command_spec{NAME, ORDER, SUMMARY, SETUP})
