#include "sloshsph/viz/image.hpp"

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "checked_write.hpp"

namespace sloshsph::viz {

Image read_png(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw std::runtime_error("no such image: " + file.string());
  vtkNew<vtkPNGReader> reader;
  reader->SetFileName(file.string().c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  const int channels = data->GetNumberOfScalarComponents();
  if (data->GetScalarType() != VTK_UNSIGNED_CHAR || channels < 3) {
    throw std::runtime_error("expected an 8-bit RGB(A) PNG: " + file.string());
  }
  Image image;
  image.width = dims[0];
  image.height = dims[1];
  image.rgb.resize(static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]) * 3);
  const auto* source = static_cast<const std::uint8_t*>(data->GetScalarPointer());
  for (int y = 0; y < dims[1]; ++y) {
    for (int x = 0; x < dims[0]; ++x) {
      const std::size_t from =
          (static_cast<std::size_t>(dims[1] - 1 - y) * static_cast<std::size_t>(dims[0]) +
           static_cast<std::size_t>(x)) *
          static_cast<std::size_t>(channels);
      const std::size_t to = (static_cast<std::size_t>(y) * static_cast<std::size_t>(dims[0]) +
                              static_cast<std::size_t>(x)) *
                             3;
      std::memcpy(image.rgb.data() + to, source + from, 3);
    }
  }
  return image;
}

void write_png(const Image& image, const std::filesystem::path& file) {
  vtkNew<vtkImageData> data;
  data->SetDimensions(image.width, image.height, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* target = static_cast<std::uint8_t*>(data->GetScalarPointer());
  const std::size_t row = static_cast<std::size_t>(image.width) * 3;
  for (int y = 0; y < image.height; ++y) {
    std::memcpy(target + row * static_cast<std::size_t>(image.height - 1 - y),
                image.rgb.data() + row * static_cast<std::size_t>(y), row);
  }
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputData(data);
  write_checked(writer.GetPointer(), file);
}

ImageDifference compare_images(const Image& a, const Image& b, int pixel_tolerance) {
  ImageDifference result;
  result.same_size = a.width == b.width && a.height == b.height;
  if (!result.same_size) {
    result.mean_error = result.max_error = 255.0;
    result.fraction_differing = 1.0;
    return result;
  }
  result.difference.width = a.width;
  result.difference.height = a.height;
  result.difference.rgb.resize(a.rgb.size());
  const std::size_t pixels = a.rgb.size() / 3;
  std::size_t differing = 0;
  double total = 0.0;
  int largest = 0;
  for (std::size_t p = 0; p < pixels; ++p) {
    int pixel_error = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      const int d = std::abs(int{a.rgb[3 * p + c]} - int{b.rgb[3 * p + c]});
      pixel_error = std::max(pixel_error, d);
      result.difference.rgb[3 * p + c] = static_cast<std::uint8_t>(std::min(255, 4 * d));
    }
    total += pixel_error;
    largest = std::max(largest, pixel_error);
    if (pixel_error > pixel_tolerance) ++differing;
  }
  result.mean_error = pixels ? total / static_cast<double>(pixels) : 0.0;
  result.max_error = largest;
  result.fraction_differing =
      pixels ? static_cast<double>(differing) / static_cast<double>(pixels) : 0.0;
  return result;
}

}  // namespace sloshsph::viz
