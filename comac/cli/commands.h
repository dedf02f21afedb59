// The subcommands of the `comac` tool. Each lives in its own file (cmd_<name>.cpp) and is
// listed once in commands.cpp.
#pragma once
#include <string>
#include <vector>

namespace comac::cli {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);  // argv: the words after the subcommand name
};

const std::vector<Command>& commands();
// Runs `comac <argv...>`; returns the exit code. Errors print "comac: error: ..." and give 1.
int run_main(int argc, char** argv);

}  // namespace comac::cli
