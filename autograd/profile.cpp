#include "autograd/profile.h"

#include <cstring>

#include "tensor/error.h"

namespace comac::ag {

namespace {
thread_local OpProfile* t_profile = nullptr;
}

OpProfile* active_profile() { return t_profile; }

ProfileScope::ProfileScope(OpProfile& p) : prev_(t_profile) {
  t_profile = &p;
  p.mark();
}
ProfileScope::~ProfileScope() { t_profile = prev_; }

OpTimes& OpProfile::entry(const char* op) {
  for (int i = 0; i < n_; ++i)
    if (ops_[i].op == op || std::strcmp(ops_[i].op, op) == 0) return ops_[i];
  COMAC_CHECK(n_ < kMaxOps, "OpProfile: more than ", kMaxOps, " distinct ops (at '", op, "')");
  ops_[n_].op = op;
  return ops_[n_++];
}

void OpProfile::charge_forward(const char* op) {
  const Clock::time_point now = Clock::now();
  OpTimes& e = entry(op);
  e.forward_s += std::chrono::duration<double>(now - last_).count();
  e.forward_calls++;
  last_ = now;
}

void OpProfile::add_backward(const char* op, double seconds) {
  OpTimes& e = entry(op);
  e.backward_s += seconds;
  e.backward_calls++;
}

void OpProfile::clear() {
  for (int i = 0; i < n_; ++i) ops_[i] = OpTimes{};
  n_ = 0;
  mark();
}

const OpTimes* OpProfile::find(const char* op) const {
  for (int i = 0; i < n_; ++i)
    if (std::strcmp(ops_[i].op, op) == 0) return &ops_[i];
  return nullptr;
}

}  // namespace comac::ag
