// Fuzzes the case parser: any bytes are either refused with a ConfigError naming the key (or
// are not JSON), or give a case whose resource estimate is finite. Any other exception, a
// crash or a sanitizer report is a finding.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>

#include "sloshsph/case.hpp"
#include "sloshsph/config.hpp"
#include "sloshsph/run.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const sloshsph::Json document =
      sloshsph::Json::parse(data, data + size, /*callback=*/nullptr, /*allow_exceptions=*/false);
  if (document.is_discarded()) return 0;
  // Acceleration tables are looked up beside the case; the corpus's cases name none that
  // exist there, so a table reference exercises the "cannot open" path.
  const std::filesystem::path case_dir = std::filesystem::temp_directory_path();
  try {
    const sloshsph::CaseSpec spec =
        sloshsph::parse_case(document, case_dir, sloshsph::pass_over_in_situ_output());
    const sloshsph::ResourceEstimate estimate = sloshsph::estimate_resources(spec);
    if (!std::isfinite(estimate.bytes) || estimate.bytes < 0.0) std::abort();
  } catch (const sloshsph::ConfigError&) {
  }
  return 0;
}
