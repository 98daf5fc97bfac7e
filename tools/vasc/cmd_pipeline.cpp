// vasc run: the whole pipeline, image to labelled tetrahedral mesh, with the report.
#include "command.h"
#include "volume_mesher_binding.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/pipeline/pipeline.h>

#include <cgal_vasc/core/atomic_file.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

namespace {

using namespace cgal_vasc;

struct Run_cli {
  std::string config_path;
  std::string output;
  std::string input;
  std::string from = "segment";
  std::string to = "report";
  std::string mesher;
  bool print_config = false;
};

void run(const Run_cli& cli) {
  pipeline::Pipeline_config config;
  if (!cli.config_path.empty()) {
    config = pipeline::read_pipeline_config(cli.config_path);
  } else if (!std::filesystem::exists(config.input)) {
    // `vasc run` from another folder than the source tree still finds the bundled phantom.
    const auto bundled = std::filesystem::path(CGAL_VASC_SOURCE_DIR) / config.input;
    if (std::filesystem::exists(bundled))
      config.input = bundled.string();
  }
  if (!cli.input.empty())
    config.input = cli.input;
  if (!cli.output.empty())
    config.output = cli.output;
  if (!cli.mesher.empty())
    config.volume.mesher = cli.mesher;
  if (cli.print_config) {
    std::cout << pipeline::config_to_json(config).dump(2) << '\n';
    return;
  }
  pipeline::Run_options options;
  options.from = pipeline::parse_stage(cli.from);
  options.to = pipeline::parse_stage(cli.to);
  if (int(options.to) < int(options.from))
    throw Invalid_input("--to " + cli.to + " comes before --from " + cli.from);
  options.mesher = vasc::make_volume_mesher();
  auto& log = vasc::logger();
  Stopwatch clock;
  const auto result = pipeline::run_pipeline(config, options, log);
  std::string made;
  if (!result.mesh.empty())
    made += "; mesh " + result.mesh.string();
  if (!result.report_html.empty())
    made += "; report " + result.report_html.string();
  if (made.empty())
    made = "; files in " + config.output;
  std::ostringstream took;
  took.precision(3);
  took << clock.seconds();
  log.info("vasc run: done in " + took.str() + " s" + made);
}

void setup(CLI::App& app) {
  auto cli = std::make_shared<Run_cli>();
  app.add_option("CONFIG", cli->config_path,
                 "Pipeline configuration (JSON; `vasc run --print-config` writes a complete one). Without it: the "
                 "bundled phantom data/phantom_carotid.nii.gz with the defaults")
      ->check(CLI::ExistingFile);
  app.add_option("-i,--input", cli->input,
                 "Input image (overrides the config's \"input\"; relative to the current folder)");
  app.add_option("-o,--out", cli->output, "Output folder (overrides the config's \"output\"; default out/)");
  app.add_option("--from", cli->from,
                 "Restart from this stage, reading the files the previous stages left: segment, tessellate, smooth, "
                 "improve, cap, volume, report");
  app.add_option("--to", cli->to, "Stop after this stage");
  app.add_option("--mesher", cli->mesher, "Volume mesher (overrides volume.mesher): tetgen | mesh3 | aft");
  app.add_flag("--print-config", cli->print_config, "Print the complete configuration (defaults included) and exit");
  app.callback([cli] { run(*cli); });
}


// ---- vasc bench pipeline ---------------------------------------------------------------------------
// Runs `vasc run CONFIG --quiet --out DIR/NAME` for each config, one child process each (the peak
// memory the report records is the process's own peak RSS, so every config gets a fresh process),
// and prints one table of per-stage time and peak memory from the reports.
struct Bench_cli {
  std::vector<std::string> configs;
  std::string out;
};

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s)
    q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string self_path() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec)
    throw Io_error("vasc bench pipeline: cannot find the vasc executable (/proc/self/exe): " + ec.message());
  return p.string();
}

void bench_pipeline(const Bench_cli& cli) {
  namespace fs = std::filesystem;
  std::vector<std::string> configs = cli.configs;
  if (configs.empty()) {
    const fs::path examples = fs::path(CGAL_VASC_SOURCE_DIR) / "examples";
    if (fs::is_directory(examples))
      for (const auto& e : fs::directory_iterator(examples))
        if (e.path().extension() == ".json")
          configs.push_back(e.path().string());
    std::sort(configs.begin(), configs.end());
    if (configs.empty())
      throw Invalid_input("vasc bench pipeline: no config given and none in " + examples.string());
  }
  const fs::path out = cli.out.empty() ? fs::temp_directory_path() / ("cgal_vasc_bench_pipeline_" + std::to_string(::getpid()))
                                       : fs::path(cli.out);
  fs::create_directories(out);
  const std::string vasc = self_path();
  // the stages report.json times (the report itself is written after its table is made)
  const char* stages[] = {"segment", "tessellate", "smooth", "improve", "cap", "remesh", "volume"};
  std::ostringstream table;
  table << "| config | input voxels |";
  for (const char* s : stages)
    table << " " << s << " s |";
  table << " total s | peak memory MB | capped triangles | tetrahedra | caps | checks |\n|---|---|";
  for (std::size_t i = 0; i < std::size(stages) + 6; ++i)
    table << "---|";
  table << "\n";
  int failed = 0;
  for (const auto& config : configs) {
    const std::string name = fs::path(config).stem().string();
    const fs::path dir = out / name;
    vasc::logger().info("vasc bench pipeline: " + config + " -> " + dir.string());
    Stopwatch clock;
    const std::string command = quoted(vasc) + " run " + quoted(config) + " --quiet --out " + quoted(dir.string());
    const int status = std::system(command.c_str());
    const double wall = clock.seconds();
    table << "| " << name << " |";
    const fs::path report = dir / "report.json";
    if (!fs::exists(report)) {
      table << " (no report: exit status " << status << ") |\n";
      ++failed;
      continue;
    }
    const auto j = nlohmann::json::parse(read_file_bytes(report));
    const auto& dims = j["input"]["dims"];
    table << " " << dims[0].get<long>() << "x" << dims[1].get<long>() << "x" << dims[2].get<long>() << " |";
    double peak = 0;
    for (const auto& st : j["stages"]) {
      std::ostringstream cell;
      cell << std::fixed << std::setprecision(2) << st["seconds"].get<double>();
      table << " " << (st["ran"].get<bool>() ? cell.str() : "-") << " |";
      peak = std::max(peak, st["peak_memory_mb"].get<double>());
    }
    table << " " << std::fixed << std::setprecision(1) << wall << " | " << std::setprecision(0) << peak << " |";
    std::size_t caps = 0;
    std::size_t triangles = 0;
    if (j.contains("labels"))
      for (const auto& l : j["labels"]) {
        triangles += l["faces"].get<std::size_t>();
        caps += l["id"].get<int>() != 1;
      }
    std::size_t passed = 0, checks = 0;
    for (const auto& c : j["checks"]) {
      ++checks;
      passed += c["pass"].get<bool>();
    }
    const long tets = j.contains("volume_quality") ? j["volume_quality"].value("tetrahedra", 0L) : 0L;
    table << " " << triangles << " | " << tets << " | " << caps << " | " << passed << "/" << checks << " |\n";
    failed += !j["ok"].get<bool>();
  }
  std::cout << "vasc bench pipeline: one child process per config, " << ::sysconf(_SC_NPROCESSORS_ONLN)
            << " cores; peak memory = peak RSS of the vasc process (TetGen runs in a forked child, not counted)\n"
            << table.str();
  std::cout << "outputs in " << out.string() << "\n";
  if (failed)
    throw Error("vasc bench pipeline: " + std::to_string(failed) + " of " + std::to_string(configs.size()) +
                " configs did not give a valid mesh");
}

void setup_bench(CLI::App& app) {
  auto cli = std::make_shared<Bench_cli>();
  app.add_option("CONFIG", cli->configs, "Pipeline configs (default: every examples/*.json of the source tree)");
  app.add_option("-o,--out", cli->out, "Folder for the outputs, one subfolder per config (default: a temporary folder)");
  app.callback([cli] { bench_pipeline(*cli); });
}
} // namespace

VASC_COMMAND("bench pipeline", 990, "The whole pipeline on each example config: per-stage time and peak memory", setup_bench);
VASC_COMMAND("run", 1, "The whole pipeline: image -> labelled tetrahedral mesh, with out/report.html", setup);
