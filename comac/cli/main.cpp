#include "comac/cli/commands.h"

int main(int argc, char** argv) { return comac::cli::run_main(argc, argv); }
