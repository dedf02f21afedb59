// E-Test: a finished sequence re-scored with the weights the method reached at its end
// (predict only, no update), on a fresh stream of that sequence alone.
#pragma once
#include <string>

#include "comac/data/stream_config.h"
#include "comac/eval/segment_eval.h"
#include "comac/methods/method.h"

namespace comac::methods {

eval::SequenceScores etest_sequence(Method& method, const data::StreamConfig& config, const std::string& sequence);

}  // namespace comac::methods
