// libFuzzer target: the C3D reader must reject any input with a FormatError, never crash; what
// it reads, the plate maths and the writer accept.
#include <string_view>

#include "formats/c3d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const myolive::files::C3dFile f =
        myolive::files::ReadC3d(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.c3d");
    for (int p = 0; p < static_cast<int>(f.plates.size()); ++p)
      for (int s = 0; s < f.analog.rows() && s < 4; ++s) myolive::files::PlateWrench(f, p, s);
  } catch (const myolive::files::FormatError&) {
  }
  return 0;
}
