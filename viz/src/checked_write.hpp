#pragma once
// VTK writers report failures through their error code, not by throwing: this turns a failed
// Write() into the solver's OutputError, which names the file and the reason.
#include <vtkAlgorithm.h>
#include <vtkErrorCode.h>

#include <filesystem>

#include "sloshsph/output_file.hpp"

namespace sloshsph::viz {

// Writes with writer (its file name set to file); OutputError if it failed.
template <class Writer>
void write_checked(Writer* writer, const std::filesystem::path& file) {
  writer->SetFileName(file.string().c_str());
  writer->Write();
  const unsigned long code = writer->GetErrorCode();
  if (code == vtkErrorCode::NoError) return;
  throw OutputError(file, code == vtkErrorCode::OutOfDiskSpaceError
                              ? "no space left on device"
                              : vtkErrorCode::GetStringFromErrorCode(code));
}

}  // namespace sloshsph::viz
