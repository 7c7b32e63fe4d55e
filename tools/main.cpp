// airlane: train and run a learned air-traffic controller on a vectorized batch sector simulator
#include <fmt/format.h>

#include <omp.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/threads.hpp"
#include "tools/commands.hpp"
#include "train/comm.hpp"

namespace airlane::tools {
int g_exit_code = 0;
}

namespace {

// under mpirun: MPI up; ranks other than 0 do the same work silently and write no files
void start_ranks(int* argc, char*** argv) {
  airlane::train::Comm::init_mpi(argc, argv);
  // the ranks on one host share its cores (unless OMP_NUM_THREADS or --threads says otherwise)
  const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  if (airlane::train::Comm::world().size() > 1 && local && !std::getenv("OMP_NUM_THREADS")) {
    omp_set_num_threads(std::max(1, omp_get_num_procs() / std::max(1, std::atoi(local))));
  }
  if (airlane::train::Comm::world().rank() > 0) {
    if (!std::freopen("/dev/null", "w", stdout)) std::perror("/dev/null");
  }
}

// the exit code; a failing rank of an MPI run ends them all (the others may wait in a collective)
int finish(int code) {
  const airlane::train::Comm& comm = airlane::train::Comm::world();
  if (code != 0 && comm.size() > 1) comm.abort(code);
  airlane::train::Comm::finalize_mpi();
  return code;
}

int fail(int code, const char* what) {
  const airlane::train::Comm& comm = airlane::train::Comm::world();
  if (comm.size() > 1)
    std::fprintf(stderr, "error (rank %d of %d): %s\n", comm.rank(), comm.size(), what);
  else
    std::fprintf(stderr, "error: %s\n", what);
  return finish(code);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace airlane;
  core::ensure_passive_waiting(argv);  // before anything else: it may exec this program again
  start_ranks(&argc, &argv);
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
  tools::add_robustness(app);
  tools::add_safety(app);
  tools::add_ceiling(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return finish(app.exit(e));
  } catch (const CLI::CallForAllHelp& e) {
    return finish(app.exit(e));
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return finish(2);
  } catch (const core::InputError& e) {  // scenarios, configs, options, checkpoints
    return fail(2, e.what());
  } catch (const core::IoError& e) {
    return fail(1, e.what());
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
  // a training stopped by a signal ends with 130/143 on every rank together: no abort needed
  int code = tools::g_exit_code;
  if (code >= 128) {
    train::Comm::finalize_mpi();
    return code;
  }
  return finish(code);
}
