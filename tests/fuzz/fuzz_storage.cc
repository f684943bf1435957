// libFuzzer target: the MOT/STO reader must reject any input with a FormatError, never crash.
#include <sstream>
#include <string>

#include "formats/opensim_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto t = myolive::files::ReadStorage(in, "fuzz.sto");
    std::ostringstream out;
    myolive::files::WriteStorage(out, t);
  } catch (const myolive::files::FormatError&) {
  }
  return 0;
}
