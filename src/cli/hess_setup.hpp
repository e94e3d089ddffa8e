// The two-eye set-up shared by hess and three-step: MODEL (the --eye eye, with the clinical
// flags), the fellow eye, Hering's normal reference, the fixing eye and the gaze grid.
#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "cli/model_args.hpp"
#include "clinic/clinic.hpp"

namespace strabo::cli {

struct HessArgs {
  ModelArgs margs;
  std::string fellow, reference, fixing = "healthy", grid = "3x3", hering = "command";
  double range = 20;
  double head_tilt_deg = 0;
};

/// Adds MODEL, --eye, the pulley and clinical flags, --fellow, --reference, --fixing,
/// --hering and (with `chart`) --grid, --range, --head-tilt.
void addHessArgs(CLI::App& app, HessArgs& args, bool chart = true);

struct HessSetup {
  clinic::BinocularSetup setup;
  EyeSide fixing = EyeSide::Left;
  int n = 3;                   ///< grid size (n×n)
  std::string reference_path;  ///< the model file Hering's reference was built from
};

/// Reads and builds both eyes. @throws Error for bad values (naming the flag).
HessSetup buildHessSetup(const HessArgs& args);

}  // namespace strabo::cli
