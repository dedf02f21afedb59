// BasicTensor<T>: a dense, row-major, contiguous tensor of up to 4 dimensions over a shared
// Storage. Views (reshape, a slice of the first dimension) share the storage; copies are
// explicit (clone, copy_from). Tensor = float32; IntTensor / LongTensor index tensors.
#pragma once
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>

#include "tensor/error.h"
#include "tensor/shape.h"
#include "tensor/storage.h"

namespace comac {

class Arena;

template <class T>
class BasicTensor {
  static_assert(std::is_trivially_copyable_v<T>, "tensor elements are plain values");

 public:
  BasicTensor() = default;
  BasicTensor(const BasicTensor& o) : st_(o.st_), offset_(o.offset_), shape_(o.shape_) {
    if (st_) st_->retain();
  }
  BasicTensor(BasicTensor&& o) noexcept : st_(o.st_), offset_(o.offset_), shape_(o.shape_) {
    o.st_ = nullptr;
  }
  BasicTensor& operator=(const BasicTensor& o) {
    if (o.st_) o.st_->retain();
    if (st_) st_->release();
    st_ = o.st_;
    offset_ = o.offset_;
    shape_ = o.shape_;
    return *this;
  }
  BasicTensor& operator=(BasicTensor&& o) noexcept {
    if (this != &o) {
      if (st_) st_->release();
      st_ = o.st_;
      offset_ = o.offset_;
      shape_ = o.shape_;
      o.st_ = nullptr;
    }
    return *this;
  }
  ~BasicTensor() {
    if (st_) st_->release();
  }

  // Uninitialised storage from the pool.
  static BasicTensor empty(const Shape& shape) {
    BasicTensor t;
    t.st_ = Storage::create(static_cast<size_t>(shape.numel()) * sizeof(T));
    t.shape_ = shape;
    return t;
  }
  static BasicTensor zeros(const Shape& shape) {
    BasicTensor t = empty(shape);
    t.zero();
    return t;
  }
  static BasicTensor full(const Shape& shape, T value) {
    BasicTensor t = empty(shape);
    t.fill(value);
    return t;
  }
  // Wraps memory the caller owns and keeps alive (no copy, no free).
  static BasicTensor wrap(T* data, const Shape& shape) {
    BasicTensor t;
    t.st_ = Storage::wrap(data, static_cast<size_t>(shape.numel()) * sizeof(T));
    t.shape_ = shape;
    return t;
  }
  // Temporary in the arena: valid until the arena's next reset().
  static BasicTensor in_arena(Arena& arena, const Shape& shape);

  bool defined() const { return st_ != nullptr; }
  const Shape& shape() const { return shape_; }
  int dim() const { return shape_.ndim(); }
  int64_t size(int d) const {
    COMAC_CHECK(d >= 0 && d < shape_.ndim(), "tensor: dimension ", d, " of a tensor of shape ", shape_.str());
    return shape_[d];
  }
  int64_t numel() const { return shape_.numel(); }
  T* data() { return st_ ? static_cast<T*>(st_->data()) + offset_ : nullptr; }
  const T* data() const { return st_ ? static_cast<const T*>(st_->data()) + offset_ : nullptr; }
  T& operator[](int64_t i) { return data()[i]; }
  const T& operator[](int64_t i) const { return data()[i]; }
  // Element access by index along each dimension (unchecked, for kernels and tests).
  T& at(int64_t i, int64_t j) { return data()[i * shape_[1] + j]; }
  const T& at(int64_t i, int64_t j) const { return data()[i * shape_[1] + j]; }
  T& at(int64_t n, int64_t c, int64_t h, int64_t w) {
    return data()[((n * shape_[1] + c) * shape_[2] + h) * shape_[3] + w];
  }
  const T& at(int64_t n, int64_t c, int64_t h, int64_t w) const {
    return data()[((n * shape_[1] + c) * shape_[2] + h) * shape_[3] + w];
  }

  // A view with another shape and the same elements; one dimension may be -1 (inferred).
  BasicTensor reshape(std::initializer_list<int64_t> dims) const {
    int64_t d[Shape::kMaxDims];
    int n = 0, infer = -1;
    int64_t known = 1;
    COMAC_CHECK(dims.size() <= Shape::kMaxDims, "reshape: ", dims.size(), " dimensions, at most 4");
    for (int64_t v : dims) {
      if (v == -1) {
        COMAC_CHECK(infer < 0, "reshape of ", shape_.str(), ": more than one -1");
        infer = n;
      } else {
        known *= v;
      }
      d[n++] = v;
    }
    if (infer >= 0) {
      COMAC_CHECK(known > 0 && numel() % known == 0, "reshape of ", shape_.str(), ": cannot infer -1");
      d[infer] = numel() / known;
    }
    return reshape(Shape::of(d, n));
  }
  BasicTensor reshape(const Shape& s) const {
    COMAC_CHECK(s.numel() == numel(), "reshape: ", shape_.str(), " (", numel(), " elements) to ",
                s.str(), " (", s.numel(), " elements)");
    BasicTensor t(*this);
    t.shape_ = s;
    return t;
  }
  // Rows [begin, end) of the first dimension, as a view.
  BasicTensor slice(int64_t begin, int64_t end) const {
    COMAC_CHECK(dim() >= 1, "slice of a 0-dimensional tensor");
    COMAC_CHECK(0 <= begin && begin <= end && end <= shape_[0], "slice [", begin, ", ", end,
                ") out of range for shape ", shape_.str());
    BasicTensor t(*this);
    t.offset_ += begin * shape_.inner();
    t.shape_[0] = end - begin;
    return t;
  }
  // Row i of the first dimension, with that dimension dropped.
  BasicTensor select(int64_t i) const {
    COMAC_CHECK(dim() >= 1, "select on a 0-dimensional tensor");
    COMAC_CHECK(0 <= i && i < shape_[0], "select ", i, " out of range for shape ", shape_.str());
    int64_t d[Shape::kMaxDims];
    for (int k = 1; k < dim(); ++k) d[k - 1] = shape_[k];
    BasicTensor t(*this);
    t.offset_ += i * shape_.inner();
    t.shape_ = Shape::of(d, dim() - 1);
    return t;
  }

  BasicTensor clone() const {
    BasicTensor t = empty(shape_);
    if (numel()) std::memcpy(t.data(), data(), sizeof(T) * numel());
    return t;
  }
  void copy_from(const BasicTensor& o) {
    COMAC_CHECK(o.shape_ == shape_, "copy_from: shape ", o.shape_.str(), " into ", shape_.str());
    if (numel() && o.data() != data()) std::memmove(data(), o.data(), sizeof(T) * numel());
  }
  void fill(T v) {
    T* p = data();
    for (int64_t i = 0, n = numel(); i < n; ++i) p[i] = v;
  }
  void zero() {
    if (numel()) std::memset(static_cast<void*>(data()), 0, sizeof(T) * numel());
  }
  // True when both views share one storage (aliasing check for kernels).
  bool shares_storage(const BasicTensor& o) const { return st_ && st_ == o.st_; }
  int use_count() const { return st_ ? st_->use_count() : 0; }

 private:
  Storage* st_ = nullptr;
  int64_t offset_ = 0;  // in elements
  Shape shape_;
};

using Tensor = BasicTensor<float>;
using IntTensor = BasicTensor<int32_t>;
using LongTensor = BasicTensor<int64_t>;

// Throws a comac::Error naming `what` unless `t` has exactly `expected` shape.
template <class T>
void check_shape(const BasicTensor<T>& t, const Shape& expected, const char* what) {
  COMAC_CHECK(t.shape() == expected, what, ": shape ", t.shape().str(), ", expected ", expected.str());
}
// Throws unless `t` has `ndim` dimensions.
template <class T>
void check_ndim(const BasicTensor<T>& t, int ndim, const char* what) {
  COMAC_CHECK(t.dim() == ndim, what, ": expected ", ndim, " dimensions, got shape ", t.shape().str());
}

}  // namespace comac

#include "tensor/arena.h"

namespace comac {
template <class T>
BasicTensor<T> BasicTensor<T>::in_arena(Arena& arena, const Shape& shape) {
  T* p = arena.alloc<T>(static_cast<size_t>(shape.numel()));
  return wrap(p, shape);
}
}  // namespace comac
