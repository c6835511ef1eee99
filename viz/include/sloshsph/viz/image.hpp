#pragma once
// Plain RGB images, for capturing renders and comparing them with stored baselines.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace sloshsph::viz {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3, rows top first
};

Image read_png(const std::filesystem::path& file);
void write_png(const Image& image, const std::filesystem::path& file);

struct ImageDifference {
  bool same_size = false;
  double mean_error = 0.0;          // mean over pixels of the largest channel difference (0..255)
  double max_error = 0.0;           // largest channel difference anywhere (0..255)
  double fraction_differing = 0.0;  // share of pixels whose difference exceeds the tolerance
  Image difference;                 // |a - b| per channel, amplified for viewing
};

// Per-pixel comparison in the spirit of VTK's regression tests. A pixel "differs" when any
// channel changes by more than pixel_tolerance; anti-aliasing noise stays below that.
ImageDifference compare_images(const Image& a, const Image& b, int pixel_tolerance = 24);

}  // namespace sloshsph::viz
