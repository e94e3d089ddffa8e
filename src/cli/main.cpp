// strabo: one program, one subcommand per file (see command.hpp).
#include <cstring>
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"

namespace strabo::cli {

int registerCommand(const Command& command) {
  auto& list = const_cast<std::vector<Command>&>(commands());
  list.push_back(command);
  return static_cast<int>(list.size());
}

const std::vector<Command>& commands() {
  static std::vector<Command> list;
  return list;
}

}  // namespace strabo::cli

namespace {
void printUsage() {
  std::cout << "strabo — simulator of the human oculomotor plant\n\n"
               "usage: strabo <command> [options]   (strabo <command> --help for details)\n\n"
               "commands:\n";
  for (const auto& c : strabo::cli::commands())
    std::cout << "  " << c.name << std::string(c.name.size() < 18 ? 18 - c.name.size() : 1, ' ')
              << c.summary << "\n";
  std::cout << "\noptions: --help, --version\n"
               "exit codes: 0 success, 1 runtime failure, 2 usage error\n"
               "\nexample: strabo equilibrium models/normal_idealized.urdf --innervation LR=+0.1 "
               "--out eq.json\n";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    printUsage();
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version") || !std::strcmp(argv[1], "version")) {
    std::cout << "strabo " << strabo::cli::version() << "\n";
    std::cout.flush();
    return std::cout ? 0 : 1;
  }
  for (const auto& c : strabo::cli::commands()) {
    if (c.name == argv[1]) {
      std::string prog = std::string("strabo ") + argv[1];
      argv[1] = prog.data();
      return c.run(argc - 1, argv + 1);
    }
  }
  std::vector<std::string> names;
  for (const auto& c : strabo::cli::commands()) names.push_back(c.name);
  const std::string guess = strabo::cli::suggest(argv[1], names);
  std::cerr << "strabo: unknown command '" << argv[1] << "'"
            << (guess.empty() ? "" : "; did you mean '" + guess + "'?") << " (run strabo --help)\n";
  return 2;
}
