// Review servers on the archive (archive issue): a lab server records a trial and pushes it in
// the background; two review servers on that archive list it, play it and export it alike (the
// same bytes as the lab's own server gives), share the archive's users and sessions; a session
// is not valid on a review server of another archive; a review server has no live stream.
#include <gtest/gtest.h>

#include "tests/api/demo_server.h"
#include "tests/storage/stores.h"
#include "tests/wait_until.h"

#include "storage/archive.h"
#include "storage/trials.h"

namespace myolive::api {
namespace {

using namespace std::chrono_literals;
using namespace testing_server;
using myolive::testing::WaitUntil;

std::vector<std::pair<http::field, std::string>> As(const std::string& cookie_or_bearer) {
  if (cookie_or_bearer.rfind("Bearer ", 0) == 0) return {{http::field::authorization, cookie_or_bearer}};
  return {{http::field::cookie, cookie_or_bearer}};
}

struct ReviewServer {
  storage::Database db;
  Server server;
  uint16_t port;
  ReviewServer(const std::string& archive, const biomech::Model* model)
      : db(archive), server(nullptr, [&] {
          ServerOptions o;
          o.port = 0;
          o.db = &db;
          o.review_model = model;
          return o;
        }()),
        port(server.Start()) {}
};

TEST(ReviewServer, TwoOnOneArchiveListPlayAndExportWhatALabPushed) {
  MYOLIVE_NEED_POSTGRES(pg);
  const std::string archive_at = pg->NewDatabase(), other_at = pg->NewDatabase();
  for (const std::string& a : {archive_at, other_at}) {  // the archive's users (and another archive's)
    storage::Database db(a);
    storage::AddUser(db, "rita", storage::Role::kReviewer, "reviewer-password");
  }
  // The lab: records 1.5 s, stops; its archiver pushes the trial.
  const std::string lab_file = myolive::testing::TempDb("review-lab.db");
  storage::Database lab(lab_file);
  const storage::User olga = storage::AddUser(lab, "olga", storage::Role::kOperator, "operator-password");
  const std::string op = "Bearer " + storage::IssueToken(lab, olga, storage::TokenKind::kApi, 600);
  storage::Recorder recorder(lab_file);
  storage::ArchiverOptions ao;
  ao.poll_s = 0.1;
  ao.log = [](const std::string&) {};
  storage::Archiver archiver(lab_file, archive_at, ao);
  DemoServer demo(&lab, &recorder, pipeline::TrackerFilter::kEkfK, [&](ServerOptions* o) { o->archiver = &archiver; });
  ASSERT_TRUE(WaitUntil([&] { return StatusOf(demo.port, As(op)).state() == v1::TRACKING; }, 20s, 50ms));
  int status = 0;
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"startRecording\":{\"trialName\":\"walk\"}}", &status, As(op));
  ASSERT_EQ(status, 200);
  ASSERT_TRUE(WaitUntil([&] { return StatusOf(demo.port, As(op)).recorded_frames() >= 150; }, 20s, 50ms));
  Get(demo.port, "/api/v1/live/commands", http::verb::post, "{\"stopRecording\":{}}", &status, As(op));
  ASSERT_EQ(status, 200);
  ASSERT_TRUE(WaitUntil([&] { return StatusOf(demo.port, As(op)).archive().pushed() == 1; }, 20s, 50ms))
      << StatusOf(demo.port, As(op)).archive().ShortDebugString();
  const v1::ArchiveStatus pushed = StatusOf(demo.port, As(op)).archive();
  EXPECT_EQ(pushed.pending(), 0u);
  EXPECT_TRUE(pushed.connected());
  const v1::TrialRecord lab_trial = storage::ListTrials(lab, {}).trials(0);
  const std::string lab_frames = Get(demo.port, "/api/v1/trials/" + std::to_string(lab_trial.id()) + "/frames?from=0.2&to=0.9",
                                     http::verb::get, "", &status, As(op));
  ASSERT_EQ(status, 200);
  const std::string lab_c3d = Get(demo.port, "/api/v1/trials/" + std::to_string(lab_trial.id()) + "/export?what=markers&format=c3d",
                                  http::verb::get, "", &status, As(op));
  ASSERT_EQ(status, 200);

  const biomech::Model model = DefaultModel();
  ReviewServer one(archive_at, &model), two(archive_at, &model), elsewhere(other_at, &model);
  // A reviewer logs in on one; the same session works on two (sessions live in the archive).
  std::string cookie;
  Get(one.port, "/api/v1/login", http::verb::post, "{\"name\":\"rita\",\"password\":\"reviewer-password\"}", &status, {},
      &cookie);
  ASSERT_EQ(status, 200);
  cookie = cookie.substr(0, cookie.find(';'));
  for (const ReviewServer* r : {&one, &two}) {
    const v1::Status st = StatusOf(r->port, As(cookie));
    EXPECT_TRUE(st.review());
    storage::Database& adb = const_cast<ReviewServer*>(r)->db;
    const v1::TrialList list = storage::ListTrials(adb, {});
    ASSERT_EQ(list.trials_size(), 1);
    const v1::TrialRecord& t = list.trials(0);
    EXPECT_EQ(t.name(), "walk");
    EXPECT_EQ(t.frames(), lab_trial.frames());
    const std::string listed = Get(r->port, "/api/v1/trials", http::verb::get, "", &status, As(cookie));
    EXPECT_EQ(status, 200);
    EXPECT_NE(listed.find("\"walk\""), std::string::npos) << listed;
    const std::string id = std::to_string(t.id());
    EXPECT_EQ(Get(r->port, "/api/v1/trials/" + id + "/frames?from=0.2&to=0.9", http::verb::get, "", &status, As(cookie)),
              lab_frames);
    EXPECT_EQ(status, 200);
    EXPECT_EQ(Get(r->port, "/api/v1/trials/" + id + "/export?what=markers&format=c3d", http::verb::get, "", &status,
                  As(cookie)),
              lab_c3d);
    EXPECT_EQ(status, 200);
    EXPECT_NE(Get(r->port, "/api/v1/model", http::verb::get, "", &status, As(cookie)).find("\"bodies\""), std::string::npos);
    EXPECT_EQ(status, 200);
    Get(r->port, "/api/v1/live/commands", http::verb::post, "{\"stopRecording\":{}}", &status, As(cookie));
    EXPECT_EQ(status, 403);  // a reviewer; and an operator would get 404: no live stream
  }
  // Not valid on a review server of another archive, not even with the same user name there.
  Get(elsewhere.port, "/api/v1/trials", http::verb::get, "", &status, As(cookie));
  EXPECT_EQ(status, 401);
  // No WebSocket live stream on a review server.
  EXPECT_THROW(Client c(one.port, cookie, "http://127.0.0.1:" + std::to_string(one.port)), boost::system::system_error);
  // Logging out on two ends the session on one as well.
  Get(two.port, "/api/v1/logout", http::verb::post, "", &status, As(cookie));
  EXPECT_EQ(status, 200);
  Get(one.port, "/api/v1/trials", http::verb::get, "", &status, As(cookie));
  EXPECT_EQ(status, 401);
}

}  // namespace
}  // namespace myolive::api
