// The trainer's report images (see images.cpp): PNG writing through libpng, the paper's Figure 1
// style violation overlays, and the Hausdorff-versus-horizon plot through PLplot.
#pragma once

#include <string>
#include <vector>

namespace lol_trainer {

// An RGB image, row-major, 3 bytes per pixel.
struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
};

// Throws std::runtime_error naming the path on failure.
void write_png(const std::string& path, const Image& image);

// A (3, size, size) frame in [-1, 1] as an image, each pixel a scale x scale block.
Image frame_image(const float* frame, int size, int scale);

// Two frames side by side (a gap between them); on the right one, red where `emerged` (size*size,
// non-zero = a boundary outside the light cone of the left frame) and blue where `vanished` (a
// boundary of the left frame with no successor), blended over the frame.
Image violation_pair(const float* left, const float* right, int size,
                     const std::vector<unsigned char>& emerged,
                     const std::vector<unsigned char>& vanished, int scale);

// Images stacked vertically with a gap (for several pairs in one file).
Image stack(const std::vector<Image>& images, int gap);

struct Series {
  std::string label;           // e.g. "lambda = 0"
  std::vector<double> mean;    // per horizon 1 .. n
  std::vector<double> spread;  // per horizon: half-width of the band drawn (e.g. std over seeds)
};

// Hausdorff distance against horizon, one line (and band) per series, to a PNG.
void write_hausdorff_plot(const std::string& path, const std::vector<Series>& series,
                          const std::string& title);

}  // namespace lol_trainer
