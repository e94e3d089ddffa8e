// --jobs and --mpi: how fit, plan and sweep spread their independent evaluations.
#pragma once
#include <CLI/CLI.hpp>

#include <memory>

#include "fit/dispatcher.hpp"

namespace strabo::cli {

struct DispatchArgs {
  int jobs = 1;
  bool mpi = false;
};
void addDispatchArgs(CLI::App& app, DispatchArgs& args);
/// @throws Error for --jobs out of [1, 256] or --mpi with --jobs > 1 (a usage error).
void checkDispatchArgs(const DispatchArgs& args);

/// The dispatcher the flags ask for. `writer` is false on MPI ranks other than 0: those ranks
/// compute alongside rank 0 but write no output, and their standard error is silenced (rank 0
/// reports for all). @throws Error for --jobs out of [1, 256], --mpi with --jobs > 1, or --mpi
/// in a build without MPI.
struct Dispatch {
  std::unique_ptr<fit::Dispatcher> dispatcher;
  bool writer = true;
};
Dispatch makeDispatch(const DispatchArgs& args);

}  // namespace strabo::cli
