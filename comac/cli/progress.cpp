#include "comac/cli/progress.h"

#include <unistd.h>

#include <cstdio>

namespace comac::cli {

Progress::Progress(std::string label, int64_t total)
    : label_(std::move(label)), total_(total > 0 ? total : 1), tty_(::isatty(STDOUT_FILENO)) {}

void Progress::update(int64_t done, const std::string& suffix) {
  const double frac = static_cast<double>(done) / static_cast<double>(total_);
  if (tty_) {
    const int width = 24, filled = static_cast<int>(frac * width + 0.5);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(width, '.');
    std::printf("\r%s [%s] %lld/%lld %s\033[K", label_.c_str(), bar.c_str(), (long long)done, (long long)total_,
                suffix.c_str());
    std::fflush(stdout);
    return;
  }
  const int decile = static_cast<int>(frac * 10);
  if (decile != last_decile_) {
    last_decile_ = decile;
    std::printf("%s %lld/%lld %s\n", label_.c_str(), (long long)done, (long long)total_, suffix.c_str());
    std::fflush(stdout);
  }
}

void Progress::finish(const std::string& suffix) {
  if (tty_) std::printf("\r%s done %s\033[K\n", label_.c_str(), suffix.c_str());
  else std::printf("%s done %s\n", label_.c_str(), suffix.c_str());
  std::fflush(stdout);
}

std::string format_ms(double ms) {
  char b[32];
  if (ms < 1000) std::snprintf(b, sizeof b, "%.1f ms", ms);
  else std::snprintf(b, sizeof b, "%.2f s", ms / 1000);
  return b;
}

}  // namespace comac::cli
