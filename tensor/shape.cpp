#include "tensor/shape.h"

#include "tensor/error.h"

namespace comac {

Shape::Shape(std::initializer_list<int64_t> dims) {
  COMAC_CHECK(dims.size() <= kMaxDims, "Shape: ", dims.size(), " dimensions, at most ", kMaxDims);
  for (int64_t d : dims) {
    COMAC_CHECK(d >= 0, "Shape: negative dimension ", d);
    dims_[ndim_++] = d;
  }
}

Shape Shape::of(const int64_t* dims, int ndim) {
  COMAC_CHECK(ndim >= 0 && ndim <= kMaxDims, "Shape: ", ndim, " dimensions, at most ", kMaxDims);
  Shape s;
  for (int i = 0; i < ndim; ++i) {
    COMAC_CHECK(dims[i] >= 0, "Shape: negative dimension ", dims[i]);
    s.dims_[i] = dims[i];
  }
  s.ndim_ = ndim;
  return s;
}

int64_t Shape::numel() const {
  int64_t n = 1;
  for (int i = 0; i < ndim_; ++i) n *= dims_[i];
  return n;
}

int64_t Shape::inner() const {
  int64_t n = 1;
  for (int i = 1; i < ndim_; ++i) n *= dims_[i];
  return n;
}

bool Shape::operator==(const Shape& o) const {
  if (ndim_ != o.ndim_) return false;
  for (int i = 0; i < ndim_; ++i)
    if (dims_[i] != o.dims_[i]) return false;
  return true;
}

std::string Shape::str() const {
  std::string s = "[";
  for (int i = 0; i < ndim_; ++i) {
    if (i) s += ", ";
    s += std::to_string(dims_[i]);
  }
  return s + "]";
}

}  // namespace comac
