#include "tests/support/test_support.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace comac::test {

std::string shared_data_dir() {
  const char* env = std::getenv("COMAC_SHARED_DATA");
  std::string d = env ? env : "../shared/data";
  struct stat st;
  if (::stat(d.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) return "";
  return d;
}

bool under_emulation() {
  const char* env = std::getenv("COMAC_EMULATED");
  return env && std::strcmp(env, "0") != 0 && env[0] != '\0';
}

std::string temp_dir(const std::string& tag) {
  std::string base = std::filesystem::temp_directory_path().string() + "/comac-test-" + tag + "-" +
                     std::to_string(::getpid());
  std::filesystem::remove_all(base);
  std::filesystem::create_directories(base);
  return base;
}

Tensor random_tensor(const Shape& s, Rng& rng, float lo, float hi) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.uniform(lo, hi);
  return t;
}

double max_scaled_error(const Tensor& a, const Tensor& b, double atol, double rtol) {
  COMAC_CHECK(a.shape() == b.shape(), "max_scaled_error: ", a.shape().str(), " vs ", b.shape().str());
  double worst = 0.0;
  for (int64_t i = 0; i < a.numel(); ++i) {
    double e = std::fabs(static_cast<double>(a[i]) - b[i]) / (atol + rtol * std::fabs(static_cast<double>(b[i])));
    if (!std::isfinite(e)) return INFINITY;
    if (e > worst) worst = e;
  }
  return worst;
}

double rel_to_max(const Tensor& a, const Tensor& b) {
  COMAC_CHECK(a.shape() == b.shape(), "rel_to_max: ", a.shape().str(), " vs ", b.shape().str());
  double e = 0.0, mx = 0.0;
  for (int64_t i = 0; i < a.numel(); ++i) {
    const double d = std::fabs(static_cast<double>(a[i]) - b[i]);
    if (!std::isfinite(d)) return INFINITY;
    e = std::max(e, d);
    mx = std::max(mx, std::fabs(static_cast<double>(b[i])));
  }
  return e / std::max(mx, 1e-30);
}

double max_abs_diff(const Tensor& a, const Tensor& b) {
  COMAC_CHECK(a.shape() == b.shape(), "max_abs_diff: ", a.shape().str(), " vs ", b.shape().str());
  double worst = 0.0;
  for (int64_t i = 0; i < a.numel(); ++i) {
    double e = std::fabs(static_cast<double>(a[i]) - b[i]);
    if (!std::isfinite(e)) return INFINITY;
    if (e > worst) worst = e;
  }
  return worst;
}

bool bitwise_equal(const Tensor& a, const Tensor& b) {
  return a.shape() == b.shape() && std::memcmp(a.data(), b.data(), sizeof(float) * a.numel()) == 0;
}

}  // namespace comac::test
