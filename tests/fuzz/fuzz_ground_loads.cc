// libFuzzer target: OpenSim per-foot ground reactions and ExternalLoads XML. The input is a
// MOT/STO text, optionally followed by a NUL byte and an ExternalLoads document; every input
// must be taken or rejected with a FormatError, never crash.
#include <sstream>
#include <string>

#include "drivers/replay/forces_file.h"
#include "formats/opensim_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const myolive::biomech::Model model = [] {
    myolive::biomech::Model m;
    for (const char* name : {"pelvis", "foot_r", "foot_l"}) {
      myolive::biomech::Body b;
      b.name = name;
      b.parent = myolive::biomech::BodyIndex(m.bodies.empty() ? -1 : 0);
      m.bodies.push_back(b);
    }
    m.feet = {myolive::biomech::BodyIndex(1), myolive::biomech::BodyIndex(2)};
    return m;
  }();
  const std::string all(reinterpret_cast<const char*>(data), size);
  const size_t nul = all.find('\0');
  std::istringstream in(all.substr(0, nul));
  try {
    const myolive::files::TimeSeries mot = myolive::files::ReadStorage(in, "fuzz.mot");
    if (nul == std::string::npos)
      (void)myolive::replay::GroundLoadsFromStorage(model, mot);
    else
      (void)myolive::replay::GroundLoadsFromXmlText(model, mot, myolive::files::UpAxis::kY, all.substr(nul + 1), "fuzz.xml");
  } catch (const myolive::files::FormatError&) {
  }
  return 0;
}
