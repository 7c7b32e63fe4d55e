// airlane: train and run a learned air-traffic controller on a vectorized batch sector simulator
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {
int g_exit_code = 0;
}

int main(int argc, char** argv) {
  using namespace airlane;
  CLI::App app{"airlane: vectorized batch sector simulator and DD-MARL trainer"};
  app.require_subcommand(1);
  tools::add_sim(app);
  tools::add_bench(app);
  tools::add_scenario(app);
  tools::add_train(app);
  tools::add_eval(app);
  tools::add_export(app);
  tools::add_render(app);
  tools::add_plot(app);
  tools::add_capacity(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const core::InputError& e) {  // scenarios, configs, options, checkpoints
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const core::IoError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return tools::g_exit_code;
}
