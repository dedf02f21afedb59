// Op profiler: where a network's time goes, per op name, without touching the ops. While a
// profile is active on a thread, make_result() charges the time since the previous op (or since
// mark()) to the forward of the op it wraps, and Tape::run_reverse() times each backward. Op
// names are string literals, so the table is a fixed array keyed by pointer: no allocation,
// and nothing happens at all when no profile is active (one thread-local load per op).
#pragma once
#include <chrono>
#include <cstdint>

namespace comac::ag {

struct OpTimes {
  const char* op = nullptr;
  double forward_s = 0.0, backward_s = 0.0;
  int64_t forward_calls = 0, backward_calls = 0;
};

class OpProfile {
 public:
  static constexpr int kMaxOps = 64;
  // Starts (or restarts) the clock for the next forward op.
  void mark() { last_ = Clock::now(); }
  void charge_forward(const char* op);
  void add_backward(const char* op, double seconds);
  void clear();
  int size() const { return n_; }
  const OpTimes& operator[](int i) const { return ops_[i]; }
  // The entry of `op` (compared by content), or null.
  const OpTimes* find(const char* op) const;

 private:
  using Clock = std::chrono::steady_clock;
  OpTimes& entry(const char* op);
  OpTimes ops_[kMaxOps];
  int n_ = 0;
  Clock::time_point last_ = Clock::now();
};

// The profile active on the calling thread (null: profiling off).
OpProfile* active_profile();
// Makes `p` the calling thread's profile for its scope (and marks its clock).
class ProfileScope {
 public:
  explicit ProfileScope(OpProfile& p);
  ~ProfileScope();
  ProfileScope(const ProfileScope&) = delete;
  ProfileScope& operator=(const ProfileScope&) = delete;

 private:
  OpProfile* prev_;
};

}  // namespace comac::ag
