// Stream: the frames of a benchmark in order, sequence after sequence, produced lazily one at a
// time (a simulated sequence builds its scene when it starts) or read from disk (a sequence with
// a path is a SemanticKITTI folder). Options: reversed sequence order, frames per sequence,
// image size, a single sequence.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "comac/data/classes.h"
#include "comac/data/frame.h"
#include "comac/data/geometry/camera_calib.h"
#include "comac/data/stream_config.h"

namespace comac::data {

struct StreamOptions {
  bool reverse = false;         // play the sequences last to first (frames stay in order)
  int64_t frames = 0;           // > 0: frames per sequence (parts of one trajectory stay consistent)
  int64_t width = 0, height = 0;  // > 0: image size
  std::string sequence;         // non-empty: only this sequence
  std::string classes;          // non-empty: class set override (s2s / s2w)
};

class Stream {
 public:
  explicit Stream(StreamConfig config, const StreamOptions& options = {});
  ~Stream();
  Stream(Stream&&) noexcept;

  const ClassSet& classes() const { return *classes_; }
  const StreamConfig& config() const { return config_; }  // after the options
  const std::vector<SequenceSpec>& sequences() const { return config_.sequences; }  // play order
  int64_t total_frames() const;

  // The next frame; false at the end of the stream.
  bool next(Frame& out);
  void rewind();
  // Positions the stream so that next() returns the frame after the first `frames` frames of
  // the play order (resuming an interrupted run). Past the end: next() returns false.
  void seek(int64_t frames);
  // The sequence of the last frame returned, and its calibration.
  const SequenceSpec& current_sequence() const;
  const Calib& current_calib() const;

 private:
  struct Source;
  void open(size_t sequence);
  StreamConfig config_;
  const ClassSet* classes_;
  std::unique_ptr<Source> source_;
  size_t seq_ = 0;
  int64_t frame_ = 0;
  bool opened_ = false;
};

}  // namespace comac::data
