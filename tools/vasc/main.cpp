// vasc: the cgal_vasc command-line driver, git-style subcommands (`vasc <stage> [options] ...`).
#include "command.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/core/version.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <unistd.h>

namespace vasc {

namespace {
std::vector<Command_spec>& registry() {
  static std::vector<Command_spec> commands;
  return commands;
}
std::unique_ptr<cgal_vasc::Stream_logger>& logger_instance() {
  static std::unique_ptr<cgal_vasc::Stream_logger> instance;
  return instance;
}
} // namespace

int register_command(const Command_spec& spec) {
  registry().push_back(spec);
  return static_cast<int>(registry().size());
}

std::vector<Command_spec> registered_commands() {
  auto commands = registry();
  std::sort(commands.begin(), commands.end(), [](const Command_spec& a, const Command_spec& b) {
    return a.order != b.order ? a.order < b.order : std::string(a.name) < b.name;
  });
  return commands;
}

Global_options& global_options() {
  static Global_options options;
  return options;
}

cgal_vasc::Logger& logger() {
  auto& instance = logger_instance();
  if (!instance) {
    const auto& g = global_options();
    const auto level = g.quiet ? cgal_vasc::Logger::Level::quiet
                               : (g.verbose ? cgal_vasc::Logger::Level::verbose : cgal_vasc::Logger::Level::info);
    instance = std::make_unique<cgal_vasc::Stream_logger>(std::cerr, level, ::isatty(2) != 0);
  }
  return *instance;
}

std::array<double, 3> parse_triplet(const std::string& text, const std::string& what) {
  std::array<double, 3> v{};
  std::string s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  for (auto& x : v)
    if (!(in >> x))
      throw cgal_vasc::Invalid_input(what + ": expected three numbers 'x,y,z', got '" + text + "'");
  std::string rest;
  if (in >> rest)
    throw cgal_vasc::Invalid_input(what + ": expected three numbers 'x,y,z', got '" + text + "'");
  return v;
}

std::vector<double> parse_numbers(const std::string& text, std::size_t count, const std::string& what) {
  std::string s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  std::vector<double> v;
  double x;
  while (in >> x)
    v.push_back(x);
  std::string rest;
  in.clear();
  if (v.size() != count || (in >> rest) || std::any_of(v.begin(), v.end(), [](double d) { return !std::isfinite(d); }))
    throw cgal_vasc::Invalid_input(what + ": expected " + std::to_string(count) + " comma-separated numbers, got '" + text + "'");
  return v;
}

} // namespace vasc

namespace {
std::string vasc_command_name(const CLI::App& app) {
  std::string name = "vasc";
  const CLI::App* level = &app;
  while (level) {
    const auto subs = level->get_subcommands();
    level = subs.empty() ? nullptr : subs.front();
    if (level)
      name += " " + level->get_name();
  }
  return name;
}
} // namespace

int main(int argc, char** argv) {
  CLI::App app{"vasc " CGAL_VASC_VERSION_STRING
               ": from medical images of arteries to anatomically accurate, CFD-ready finite element grids\n"
               "(cgal_vasc, after Cebral & Loehner 2001). Each stage reads and writes files so stages chain;\n"
               "`vasc <stage> --help` lists every option with its unit and default."};
  app.require_subcommand(1);
  app.fallthrough();
  app.option_defaults()->always_capture_default();
  auto& g = vasc::global_options();
  app.add_flag("-q,--quiet", g.quiet, "Print nothing but errors");
  app.add_flag("-v,--verbose", g.verbose, "Print more detail");
  app.set_version_flag("--version", std::string(CGAL_VASC_VERSION_STRING));

  // "bench image" registers `image` under a parent subcommand `bench`.
  for (const auto& spec : vasc::registered_commands()) {
    const std::string name = spec.name;
    CLI::App* parent = &app;
    std::string leaf = name;
    if (const auto space = name.find(' '); space != std::string::npos) {
      const std::string group = name.substr(0, space);
      leaf = name.substr(space + 1);
      parent = nullptr;
      for (auto* existing : app.get_subcommands({}))
        if (existing->get_name() == group)
          parent = existing;
      if (!parent) {
        parent = app.add_subcommand(group, group == "bench" ? "Benchmarks that print measured figures beside a reference"
                                                            : group + " commands");
        parent->require_subcommand(1);
      }
    }
    CLI::App* sub = parent->add_subcommand(leaf, spec.summary);
    sub->option_defaults()->always_capture_default();
    spec.setup(*sub);
  }

  std::string command = "vasc";
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const cgal_vasc::Error& e) {
    command = vasc_command_name(app);
    vasc::logger().progress_end();
    std::cerr << command << ": error: " << e.what() << '\n';
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << command << ": error: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    command = vasc_command_name(app);
    std::cerr << command << ": internal error: " << e.what() << '\n';
    return 4;
  }
  return 0;
}
