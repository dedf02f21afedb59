// Shape: up to 4 dimensions, row-major. Value type, no heap.
#pragma once
#include <cstdint>
#include <initializer_list>
#include <string>

namespace comac {

class Shape {
 public:
  static constexpr int kMaxDims = 4;
  Shape() = default;
  Shape(std::initializer_list<int64_t> dims);
  static Shape of(const int64_t* dims, int ndim);

  int ndim() const { return ndim_; }
  int64_t operator[](int d) const { return dims_[d]; }
  int64_t& operator[](int d) { return dims_[d]; }
  int64_t numel() const;
  // dims after the first: the row size of a [rows, ...] tensor.
  int64_t inner() const;
  bool operator==(const Shape& o) const;
  bool operator!=(const Shape& o) const { return !(*this == o); }
  std::string str() const;  // "[2, 3, 4]"

 private:
  int64_t dims_[kMaxDims] = {0, 0, 0, 0};
  int ndim_ = 0;
};

}  // namespace comac
