// Reading what was recorded (review over REST, export): subjects, sessions, trials and their
// frames. Every filter is a bound parameter.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "myolive/v1/live.pb.h"
#include "myolive/v1/subject.pb.h"
#include "storage/database.h"

namespace myolive::storage {

struct TrialFilter {
  int64_t session_id = 0;   // 0: any
  std::string name;         // substring; empty: any
  std::string subject_code; // empty: any
  int limit = 1000;
};

v1::SubjectList ListSubjects(Database& db, const std::string& code_substring = "");
// Throws DatabaseError on a duplicate code, std::invalid_argument on an empty one.
v1::SubjectRecord AddSubject(Database& db, const v1::SubjectRecord& subject);
std::optional<v1::SubjectRecord> FindSubject(Database& db, const std::string& code);
// Calibrations: append-only per subject; the latest is the one used.
void StoreCalibration(Database& db, const std::string& code, const v1::Subject& calibration);
std::optional<v1::Subject> LatestCalibration(Database& db, const std::string& code);
int CountCalibrations(Database& db, const std::string& code);
v1::SessionList ListSessions(Database& db, const std::string& subject_code = "");
v1::TrialList ListTrials(Database& db, const TrialFilter& filter);
std::optional<v1::TrialRecord> GetTrial(Database& db, int64_t id);  // with its events
// Deletes a trial with its raw and result frames, events and annotations, and the trials
// reprocessed from it (they read its raw frames). False when there is no such trial.
bool DeleteTrial(Database& db, int64_t id);
// Result frames with from ≤ time ≤ to (s) and a number above `after`, in order, at most
// `limit`: a long trial is read in pages, each starting after the last number of the one before.
std::vector<v1::Frame> ReadResultFrames(Database& db, int64_t trial, double from, double to,
                                        int limit = 100000, int64_t after = -1);
std::vector<v1::RawFrame> ReadRawFrames(Database& db, int64_t trial, double from, double to,
                                        int limit = 100000, int64_t after = -1);

}  // namespace myolive::storage
