// A progress line: redrawn in place on a terminal, printed every ~10% otherwise (logs, CI).
#pragma once
#include <cstdint>
#include <string>

namespace comac::cli {

class Progress {
 public:
  Progress(std::string label, int64_t total);
  // done of total, with a free-text suffix (loss, speed).
  void update(int64_t done, const std::string& suffix);
  void finish(const std::string& suffix);

 private:
  std::string label_;
  int64_t total_;
  bool tty_;
  int last_decile_ = -1;
};

std::string format_ms(double ms);  // "12.3 ms" / "1.23 s"

}  // namespace comac::cli
