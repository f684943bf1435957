// A recorded trial of synthetic frames (raw points and a result), through the recorder, for
// the storage and archive tests.
#pragma once

#include <memory>
#include <string>

#include "storage/recorder.h"

namespace myolive::testing {

// `frames` frames at 100 Hz into the store at `where`; the trial's id. With `subject`, the
// trial is that subject's (it must exist).
inline int64_t RecordSyntheticTrial(const std::string& where, const std::string& name, int frames,
                                    const std::string& subject = "") {
  storage::Recorder r(where);
  const int64_t t = r.Start({name, subject, "olga", 100});
  for (int n = 0; n < frames; ++n) {
    v1::RawFrame raw;
    raw.set_number(n), raw.set_time(0.01 * n);
    for (int i = 0; i < 120; ++i) raw.add_points(0.001f * i + n + static_cast<float>(t));
    v1::ServerMessage m;
    v1::Frame* f = m.mutable_frame();
    f->set_number(n), f->set_time(0.01 * n);
    for (int i = 0; i < 40; ++i) f->add_coordinates(0.01f * i + n), f->add_efforts(i - n);
    for (int i = 0; i < 86; ++i) f->add_muscle_activations(static_cast<float>((i + n) % 100) / 100);
    r.Push(raw, std::make_shared<const std::string>(m.SerializeAsString()));
  }
  r.Stop("{\"subjectMass\":61}");
  return t;
}

}  // namespace myolive::testing
