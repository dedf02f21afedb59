// Lock-free hand-over of the newest of a stream of values from one writer thread to one reader
// thread, over three slots the caller owns (a triple buffer). The writer fills back() and
// publishes it; the reader, when it wants, takes the newest published slot as its front(). The
// writer never waits for the reader nor the reader for the writer, a slot being written is
// never read, and a value published and not taken is replaced by the next (only the newest
// matters: frames to the adapting thread, weights to the predicting one).
#pragma once
#include <atomic>

namespace comac {

class TripleIndex {
 public:
  // Writer side.
  int back() const { return back_; }
  // back()'s contents are complete: they become the newest; the writer gets another slot.
  void publish() { back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kSlot; }

  // Reader side.
  int front() const { return front_; }
  // Is a slot published that the reader has not taken?
  bool fresh() const { return (middle_.load(std::memory_order_acquire) & kFresh) != 0; }
  // Takes the newest published slot as front(), if there is one; returns whether it did.
  bool take() {
    if (!fresh()) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kSlot;
    return true;
  }

 private:
  static constexpr int kSlot = 3, kFresh = 4;
  alignas(64) std::atomic<int> middle_{1};
  alignas(64) int back_ = 0;   // the writer's
  alignas(64) int front_ = 2;  // the reader's
};

}  // namespace comac
