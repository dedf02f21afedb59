#include "comac/methods/runner/etest.h"

#include "comac/data/stream.h"

namespace comac::methods {

eval::SequenceScores etest_sequence(Method& method, const data::StreamConfig& config, const std::string& sequence) {
  data::StreamOptions so;
  so.sequence = sequence;
  data::Stream again(config, so);
  eval::SequenceScores es;
  es.name = sequence;
  data::Frame g;
  while (again.next(g)) {
    FrameResult fr = method.predict(g);
    eval::score_frame(es.scores, fr.prob2d, fr.prob3d, g.labels);
    es.frames++;
  }
  return es;
}

}  // namespace comac::methods
