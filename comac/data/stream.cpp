#include "comac/data/stream.h"

#include <algorithm>

#include "comac/data/kitti/semantic_kitti.h"
#include "comac/data/simulator_hook.h"
#include "tensor/error.h"

namespace comac::data {

// One sequence's frames: simulated or read from a SemanticKITTI folder.
struct Stream::Source {
  std::unique_ptr<SimulatedSequence> sim;
  std::unique_ptr<kitti::SemanticKittiSequence> disk;
  int64_t frames = 0;
  void load(int64_t i, Frame& out) {
    if (sim)
      sim->render(i, out);
    else
      disk->load(i, out);
  }
  const Calib& calib() const { return sim ? sim->calib() : disk->calib(); }
};

Stream::Stream(StreamConfig config, const StreamOptions& o) : config_(std::move(config)) {
  if (!o.classes.empty()) config_.classes = o.classes;
  classes_ = &class_set(config_.classes);
  if (o.width > 0) config_.width = o.width;
  if (o.height > 0) config_.height = o.height;
  if (o.frames > 0)
    for (auto& s : config_.sequences) s.frames = o.frames;
  if (!o.sequence.empty()) {
    std::vector<SequenceSpec> keep;
    std::string names;
    for (auto& s : config_.sequences) {
      if (s.name == o.sequence) keep.push_back(s);
      names += (names.empty() ? "" : ", ") + s.name;
    }
    COMAC_CHECK(!keep.empty(), "stream ", config_.name, ": no sequence '", o.sequence, "' (it has: ", names, ")");
    config_.sequences = keep;
  }
  if (o.reverse) std::reverse(config_.sequences.begin(), config_.sequences.end());
  // A folder's sequence holds what is on disk: its count is the frames it has, not the cap
  // it was given (total_frames and current_sequence().frames tell the truth).
  for (auto& s : config_.sequences)
    if (!s.path.empty()) s.frames = std::min(s.frames, kitti::count_sequence_frames(s.path));
}

Stream::~Stream() = default;
Stream::Stream(Stream&&) noexcept = default;

int64_t Stream::total_frames() const {
  int64_t n = 0;
  for (auto& s : config_.sequences) n += s.frames;
  return n;
}

void Stream::open(size_t i) {
  const SequenceSpec& s = config_.sequences[i];
  source_ = std::make_unique<Source>();
  if (s.path.empty()) {
    source_->sim = make_simulated_sequence(s, config_.width, config_.height, *classes_, config_.name);
    source_->frames = s.frames;
  } else {
    source_->disk = std::make_unique<kitti::SemanticKittiSequence>(s.path, *classes_, s.name);
    source_->frames = std::min(s.frames, source_->disk->num_frames());
  }
  seq_ = i;
  frame_ = 0;
  opened_ = true;
}

bool Stream::next(Frame& out) {
  if (!opened_) {
    if (config_.sequences.empty()) return false;
    open(0);
  }
  while (frame_ >= source_->frames) {
    if (seq_ + 1 >= config_.sequences.size()) return false;
    open(seq_ + 1);
  }
  source_->load(frame_, out);
  ++frame_;
  return true;
}

void Stream::rewind() {
  source_.reset();
  opened_ = false;
  seq_ = 0;
  frame_ = 0;
}

void Stream::seek(int64_t frames) {
  COMAC_CHECK(frames >= 0, "stream ", config_.name, ": seek to frame ", frames);
  rewind();
  int64_t left = frames;
  for (size_t i = 0; i < config_.sequences.size(); ++i) {
    open(i);  // a simulated sequence builds its scene here; a disk one learns its frame count
    if (left < source_->frames) {
      frame_ = left;
      return;
    }
    left -= source_->frames;
  }
  if (opened_) frame_ = source_->frames;  // at the end
}

const SequenceSpec& Stream::current_sequence() const {
  COMAC_CHECK(opened_, "stream ", config_.name, ": no frame read yet");
  return config_.sequences[seq_];
}

const Calib& Stream::current_calib() const {
  COMAC_CHECK(opened_, "stream ", config_.name, ": no frame read yet");
  return source_->calib();
}

}  // namespace comac::data
