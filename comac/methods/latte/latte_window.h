// Latte's sliding window: the last frames of the sequence (their LiDAR points, ego poses and
// the teacher's softmax of each modality made when each was the current frame), which the
// current frame's ST voxels gather. Online, the window holds only frames already seen: the
// current frame and the `size - 1` before it. A new sequence (another world frame) empties it;
// a frame without a camera is not added (the window's frames all have both modalities).
#pragma once
#include <deque>
#include <string>

#include "autograd/checkpoint.h"
#include "comac/data/frame.h"

namespace comac::methods {

struct WindowFrame {
  Tensor points;           // [n, 4] as the frame had them (LiDAR coordinates)
  data::Mat44 pose{};      // world-from-LiDAR
  Tensor prob2d, prob3d;   // [n, K] the teacher's softmax then
};

class LatteWindow {
 public:
  explicit LatteWindow(int64_t size) : size_(size) {}
  // Before a frame: empties the window when the frame starts another sequence.
  void begin(const data::Frame& f);
  // After a frame: keeps it (with the teacher's probabilities), dropping the oldest beyond size - 1.
  void push(const data::Frame& f, const Tensor& prob2d, const Tensor& prob3d);
  const std::deque<WindowFrame>& past() const { return past_; }
  void save(ag::Checkpoint& ck, const std::string& prefix) const;
  void load(const ag::Checkpoint& ck, const std::string& prefix);

 private:
  int64_t size_;
  std::string sequence_;
  std::deque<WindowFrame> past_;
};

}  // namespace comac::methods
