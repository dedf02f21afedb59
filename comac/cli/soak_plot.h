// The picture of several soaks side by side: the xM mIoU of each window of frames over the
// whole run, one line per soak result (comac soak --plot), the resets of a guarded run marked.
#pragma once
#include <string>
#include <vector>

namespace comac::cli {

// `inputs`: soak results JSON files, each "FILE" (named by its method and guard) or
// "NAME=FILE". Every result must have per-window mIoU and the same window; writes a PNG to
// `png` and a CSV beside it (same stem), one column per input, and prints a Markdown table of
// each run against the first (e.g. Source): its mIoU, the mean of its windows, its worst
// window minus the first's, how many windows fall below the first's, its resets.
void plot_soaks(const std::vector<std::string>& inputs, const std::string& png);

}  // namespace comac::cli
