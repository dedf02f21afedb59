// Pictures of a frame for people: the label image in the class palette, the projected points
// coloured by class over the (dimmed) image, and per-point colours for PLY files.
#pragma once
#include <vector>

#include "comac/data/classes.h"
#include "comac/data/frame.h"
#include "comac/data/io/png.h"

namespace comac::data {

// [H, W] labels in the palette (ignore: black).
Rgb8Image label_image_rgb(const IntTensor& label_image, const ClassSet& classes);
// The image dimmed to 50 %, each point a dot (2 x 2 from 400 px wide) in its class colour (ignored points grey).
// Without an image: on black, frame.height x frame.width.
Rgb8Image overlay_points(const Frame& frame, const IntTensor& point_classes, const ClassSet& classes);
std::vector<Rgb8> point_colours(const IntTensor& point_classes, int64_t n, const ClassSet& classes);

}  // namespace comac::data
