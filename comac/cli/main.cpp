#include "comac/cli/commands.h"
#include "tensor/threads.h"

int main(int argc, char** argv) {
  comac::ensure_passive_wait_policy(argc, argv);
  return comac::cli::run_main(argc, argv);
}
