#include "comac/cli/args.h"

namespace comac::cli {
int cmd_train_toy(int argc, char** argv) {
  Args args("train-toy", "train a small 2D segmentation net on synthetic shapes");
  if (!args.parse(argc, argv)) return 0;
  return 0;
}
}  // namespace comac::cli
