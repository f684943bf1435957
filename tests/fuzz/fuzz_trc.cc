// libFuzzer target: the TRC reader must reject any input with a FormatError, never crash.
#include <sstream>
#include <string>

#include "formats/opensim_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto t = myolive::files::ReadTrc(in, "fuzz.trc");
    std::ostringstream out;
    myolive::files::WriteTrc(out, t, "fuzz.trc");  // what was read can be written
  } catch (const myolive::files::FormatError&) {
  }
  return 0;
}
