// A fixed probe of how much a condition degrades the sensors, independent of any model:
// image RMS contrast and edge energy of the luma (what a 2D network sees), the number of LiDAR
// returns in view and how many of them are real surfaces (labelled) rather than fog / rain.
#pragma once
#include <cstdint>

#include "comac/data/frame.h"

namespace comac::data::sim {

struct ProbeMeasures {
  double mean_luma = 0;
  double contrast = 0;     // standard deviation of the luma over the image
  double edge_energy = 0;  // mean |horizontal| + |vertical| luma difference between neighbours
  int64_t points = 0;          // LiDAR points in view
  int64_t labelled_points = 0; // of which hit a real surface (label != ignore)
};

ProbeMeasures probe(const Frame& frame);

}  // namespace comac::data::sim
