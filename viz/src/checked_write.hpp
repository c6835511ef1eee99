#pragma once
// VTK writers report failures through their error code, not by throwing: this turns a failed
// Write() into the solver's OutputError, which names the file and the reason.
#include <vtkAlgorithm.h>
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkNew.h>

#include <filesystem>

#include "sloshsph/output_file.hpp"

namespace sloshsph::viz {

// Writes with writer (its file name set to file); OutputError if it failed. VTK's own error
// report (the writer's, and its pipeline's dump of the failed request) is kept off the terminal
// while it writes: the OutputError says the same in one line.
template <class Writer>
void write_checked(Writer* writer, const std::filesystem::path& file) {
  writer->SetFileName(file.string().c_str());
  vtkNew<vtkCallbackCommand> quiet;  // an observer of ErrorEvent stops VTK from printing it
  vtkObject* const reporters[] = {writer, writer->GetExecutive()};
  unsigned long tags[2];
  for (int k = 0; k < 2; ++k) tags[k] = reporters[k]->AddObserver(vtkCommand::ErrorEvent, quiet);
  writer->Write();
  for (int k = 0; k < 2; ++k) reporters[k]->RemoveObserver(tags[k]);
  const unsigned long code = writer->GetErrorCode();
  if (code == vtkErrorCode::NoError) return;
  throw OutputError(file, code == vtkErrorCode::OutOfDiskSpaceError
                              ? "no space left on device"
                              : vtkErrorCode::GetStringFromErrorCode(code));
}

}  // namespace sloshsph::viz
