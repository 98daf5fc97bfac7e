// vasc run: the whole pipeline, image to labelled tetrahedral mesh, with the report.
#include "command.h"
#include "volume_mesher_binding.h"

#include <cgal_vasc/core/exceptions.h>
#include <cgal_vasc/pipeline/pipeline.h>

#include <filesystem>
#include <iostream>
#include <sstream>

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

} // namespace

VASC_COMMAND("run", 1, "The whole pipeline: image -> labelled tetrahedral mesh, with out/report.html", setup);
