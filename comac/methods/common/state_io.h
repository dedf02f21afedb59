// Small pieces of method state in a checkpoint: a generator and a list of counters.
#pragma once
#include <initializer_list>
#include <string>
#include <vector>

#include "autograd/checkpoint.h"
#include "tensor/random.h"

namespace comac::methods {

void put_rng(ag::Checkpoint& ck, const std::string& name, const Rng& rng);
void load_rng(const ag::Checkpoint& ck, const std::string& name, Rng& rng);
void put_counters(ag::Checkpoint& ck, const std::string& name, std::initializer_list<int64_t> values);
// The counters saved under `name`; their number must be `count`.
std::vector<int64_t> load_counters(const ag::Checkpoint& ck, const std::string& name, size_t count);

}  // namespace comac::methods
