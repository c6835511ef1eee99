// Fuzzes the tank-acceleration table reader: any bytes are either refused with a ConfigError
// or give a table of finite values at increasing times, three columns of one length.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "sloshsph/case.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const sloshsph::AccelerationTable table =
        sloshsph::parse_acceleration_table(in, "fuzz.csv", "/phases/0/tank_acceleration/table");
    if (table.t.empty() || table.span.size() != table.t.size() ||
        table.normal.size() != table.t.size())
      std::abort();
    for (std::size_t i = 0; i < table.t.size(); ++i) {
      if (!std::isfinite(table.t[i]) || !std::isfinite(table.span[i]) ||
          !std::isfinite(table.normal[i]) || (i > 0 && !(table.t[i] > table.t[i - 1])))
        std::abort();
    }
  } catch (const sloshsph::ConfigError&) {
  }
  return 0;
}
