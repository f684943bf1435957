// libFuzzer target: every NatNet message parser, in every frame layout, must reject any
// datagram with a ParseError, never crash or allocate beyond the datagram's size.
#include <string_view>

#include "drivers/natnet/natnet.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace myolive::natnet;
  const std::string_view d(reinterpret_cast<const char*>(data), size);
  static FrameOfData frame;
  for (Version v : {Version{2, 5}, Version{2, 7}, Version{2, 9}, Version{2, 11}, Version{3, 0},
                    Version{4, 0}, Version{4, 1}}) {
    try {
      ParseFrame(d, v, &frame);
      EncodeFrame(frame, v);
    } catch (const ParseError&) {
    }
    try {
      ParseModelDef(d, v);
    } catch (const ParseError&) {
    }
  }
  try {
    ParseServerInfo(d);
  } catch (const ParseError&) {
  }
  try {
    ParseConnect(d);
  } catch (const ParseError&) {
  }
  return 0;
}
