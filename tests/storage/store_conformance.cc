// Behaviour every storage::Store must have (storage/*.h contracts). Uses the
// interface only; implementations instantiate it (store_conformance.h).

#include "tests/storage/store_conformance.h"

#include <gmock/gmock.h>

#include <algorithm>
#include <atomic>
#include <set>
#include <thread>
#include <vector>

#include "tests/support/status_matchers.h"

namespace vantage::storage {
namespace {

using ::testing::_;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::vantage::testing::StatusIs;

SceneRecord Scene(const std::string& id, const std::string& key = "") {
  SceneRecord s;
  s.id = id;
  s.name = "name-" + id;
  s.kind = SceneKind::kWaypoints;
  s.format = "csv";
  s.crs = "EPSG:28992";
  s.size_bytes = int64_t{5} << 32;  // sizes are 64-bit end to end
  s.sha256 = "abc";
  s.blob_id = "blob-" + id;
  s.stats_json = "{\"element_count\":\"3\"}";
  s.created_at_ms = 1000;
  s.idempotency_key = key;
  return s;
}

NewJob Job(const std::string& scene, const std::string& key = "") {
  NewJob j;
  j.type = "route";
  j.scene_ids = {scene};
  j.params_json = "{\"seed\":\"7\",\"time_budget_s\":1.5}";
  j.idempotency_key = key;
  j.max_attempts = 2;
  return j;
}

std::vector<std::string> Ids(const JobPage& page) {
  std::vector<std::string> ids;
  for (const JobRecord& j : page.jobs) ids.push_back(j.id);
  return ids;
}

}  // namespace

void StoreConformanceTest::SetUp() {
  auto s = GetParam().open(dir_.path());
  ASSERT_OK(s);
  store_ = std::move(*s);
  ASSERT_OK(store_->PutScene(Scene("s1")));
}

std::unique_ptr<Store> StoreConformanceTest::OpenAgain() {
  auto s = GetParam().open(dir_.path());
  EXPECT_OK(s);
  return s.ok() ? std::move(*s) : nullptr;
}

namespace {

// --- SceneStore ---

TEST_P(StoreConformanceTest, ScenesRoundTrip) {
  auto s = store_->GetScene("s1");
  ASSERT_OK(s);
  EXPECT_EQ(s->name, "name-s1");
  EXPECT_EQ(s->kind, SceneKind::kWaypoints);
  EXPECT_EQ(s->format, "csv");
  EXPECT_EQ(s->crs, "EPSG:28992");
  EXPECT_EQ(s->size_bytes, int64_t{5} << 32);
  EXPECT_EQ(s->sha256, "abc");
  EXPECT_EQ(s->blob_id, "blob-s1");
  EXPECT_EQ(s->stats_json, "{\"element_count\":\"3\"}");
  EXPECT_EQ(s->created_at_ms, 1000);
  EXPECT_EQ(s->idempotency_key, "");
  EXPECT_THAT(store_->GetScene("nope"),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("nope")));
  EXPECT_THAT(store_->PutScene(Scene("s1")),
              StatusIs(absl::StatusCode::kAlreadyExists, _));
}

TEST_P(StoreConformanceTest, SceneIdempotencyKeyIsUniqueAndFindable) {
  ASSERT_OK(store_->PutScene(Scene("s2", "upload-1")));
  ASSERT_OK(store_->PutScene(Scene("s3")));  // empty keys never collide
  auto found = store_->FindSceneByIdempotencyKey("upload-1");
  ASSERT_OK(found);
  ASSERT_TRUE(found->has_value());
  EXPECT_EQ((*found)->id, "s2");
  EXPECT_EQ((*found)->idempotency_key, "upload-1");
  EXPECT_EQ(store_->GetScene("s2")->idempotency_key, "upload-1");
  EXPECT_THAT(store_->PutScene(Scene("s4", "upload-1")),
              StatusIs(absl::StatusCode::kAlreadyExists, HasSubstr("s2")));
  EXPECT_THAT(store_->GetScene("s4"), StatusIs(absl::StatusCode::kNotFound, _));
  auto none = store_->FindSceneByIdempotencyKey("upload-2");
  ASSERT_OK(none);
  EXPECT_FALSE(none->has_value());
  EXPECT_THAT(store_->FindSceneByIdempotencyKey(""),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  // Deleting the scene frees its key.
  ASSERT_OK(store_->DeleteScene("s2"));
  EXPECT_FALSE(store_->FindSceneByIdempotencyKey("upload-1")->has_value());
  EXPECT_OK(store_->PutScene(Scene("s5", "upload-1")));
}

TEST_P(StoreConformanceTest, ListsScenesNewestFirstInPages) {
  for (int i = 2; i <= 5; ++i) {
    ASSERT_OK(store_->PutScene(Scene("s" + std::to_string(i))));
  }
  auto p1 = store_->ListScenes(3, "");
  ASSERT_OK(p1);
  ASSERT_EQ(p1->scenes.size(), 3u);
  EXPECT_EQ(p1->scenes[0].id, "s5");
  ASSERT_FALSE(p1->next_page_token.empty());
  auto p2 = store_->ListScenes(3, p1->next_page_token);
  ASSERT_OK(p2);
  ASSERT_EQ(p2->scenes.size(), 2u);
  EXPECT_EQ(p2->scenes[1].id, "s1");
  EXPECT_TRUE(p2->next_page_token.empty());
  EXPECT_THAT(store_->ListScenes(0, ""),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  EXPECT_THAT(store_->ListScenes(1001, ""),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  EXPECT_THAT(store_->ListScenes(5, "garbage"),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
}

TEST_P(StoreConformanceTest, DeleteSceneRefusedWhileAJobUsesIt) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(a);
  EXPECT_THAT(
      store_->DeleteScene("s1"),
      StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr(a->job.id)));
  ASSERT_OK(store_->RequestCancel(a->job.id, 2));
  auto del = store_->DeleteScene("s1");
  ASSERT_OK(del);
  EXPECT_EQ(del->blob_id, "blob-s1");
  EXPECT_THAT(store_->DeleteScene("s1"),
              StatusIs(absl::StatusCode::kNotFound, _));
  // History keeps the id.
  EXPECT_THAT(store_->GetJob(a->job.id)->scene_ids, ElementsAre("s1"));
}

TEST_P(StoreConformanceTest, ListsTheBlobIdsOfAllScenes) {
  ASSERT_OK(store_->PutScene(Scene("s2")));
  auto ids = store_->ListSceneBlobIds();
  ASSERT_OK(ids);
  EXPECT_THAT(*ids, ::testing::UnorderedElementsAre("blob-s1", "blob-s2"));
}

// --- JobQueue: jobs ---

TEST_P(StoreConformanceTest, SubmitStoresTheRequestVerbatimWithAQueuedEvent) {
  NewJob job = Job("s1");
  job.labels = {{"work_order", "WO-17"}, {"district", "Noord"}};
  ASSERT_OK(store_->PutScene(Scene("s2")));
  job.scene_ids = {"s2", "s1"};  // order is meaningful
  auto out = store_->SubmitJob(job, 2000);
  ASSERT_OK(out);
  EXPECT_TRUE(out->created);
  EXPECT_EQ(out->job.state, JobState::kQueued);
  EXPECT_EQ(out->job.type, "route");
  EXPECT_EQ(out->job.params_json, job.params_json);
  EXPECT_THAT(out->job.scene_ids, ElementsAre("s2", "s1"));
  EXPECT_EQ(out->job.labels, job.labels);
  EXPECT_EQ(out->job.max_attempts, 2);
  EXPECT_EQ(out->job.created_at_ms, 2000);
  auto got = store_->GetJob(out->job.id);
  ASSERT_OK(got);
  EXPECT_EQ(got->labels, job.labels);
  EXPECT_THAT(got->scene_ids, ElementsAre("s2", "s1"));
  auto events = store_->ListEvents(out->job.id, 0, 10);
  ASSERT_OK(events);
  ASSERT_EQ(events->size(), 1u);
  EXPECT_EQ((*events)[0].seq, 1);
  EXPECT_EQ((*events)[0].kind, kEventState);
  EXPECT_THAT((*events)[0].payload_json, HasSubstr("QUEUED"));
  EXPECT_THAT(store_->GetJob("job-nope"),
              StatusIs(absl::StatusCode::kNotFound, _));
}

TEST_P(StoreConformanceTest, SubmitRejectsUnknownScenesAndEmptyLabelKeys) {
  EXPECT_THAT(store_->SubmitJob(Job("missing"), 1),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("missing")));
  NewJob job = Job("s1");
  job.labels = {{"", "x"}};
  EXPECT_THAT(store_->SubmitJob(job, 1),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  EXPECT_THAT(Ids(*store_->ListJobs({}, 10, "")), IsEmpty());
}

TEST_P(StoreConformanceTest, IdempotencyKeyReturnsTheSameJob) {
  NewJob job = Job("s1", "k1");
  job.labels = {{"work_order", "WO-1"}};
  auto a = store_->SubmitJob(job, 1);
  auto b = store_->SubmitJob(job, 2);
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_TRUE(a->created);
  EXPECT_FALSE(b->created);
  EXPECT_EQ(a->job.id, b->job.id);
  EXPECT_EQ(b->job.created_at_ms, 1);
  auto c = store_->SubmitJob(Job("s1", "k2"), 3);
  ASSERT_OK(c);
  EXPECT_NE(c->job.id, a->job.id);
}

TEST_P(StoreConformanceTest, IdempotencyKeyWithADifferentRequestIsRefused) {
  ASSERT_OK(store_->PutScene(Scene("s2")));
  NewJob first = Job("s1", "k");
  first.labels = {{"work_order", "WO-1"}};
  auto a = store_->SubmitJob(first, 1);
  ASSERT_OK(a);
  std::vector<NewJob> variants(4, first);
  variants[0].type = "repair";
  variants[1].scene_ids = {"s2"};
  variants[2].params_json = "{\"seed\":\"8\"}";
  variants[3].labels = {{"work_order", "WO-2"}};
  for (const NewJob& v : variants) {
    EXPECT_THAT(
        store_->SubmitJob(v, 2),
        StatusIs(absl::StatusCode::kAlreadyExists,
                 HasSubstr("idempotency key 'k' was already used for job " +
                           a->job.id +
                           " with different type/scenes/params/labels")));
  }
  EXPECT_EQ(Ids(*store_->ListJobs({}, 10, "")).size(), 1u);
}

TEST_P(StoreConformanceTest, ListsJobsByStateTypeAndLabels) {
  NewJob route = Job("s1");
  route.labels = {{"work_order", "WO-1"}, {"district", "Noord"}};
  NewJob repair = Job("s1");
  repair.type = "repair";
  repair.labels = {{"work_order", "WO-1"}};
  NewJob other = Job("s1");
  other.labels = {{"work_order", "WO-2"}};
  auto a = store_->SubmitJob(route, 1);
  auto b = store_->SubmitJob(repair, 2);
  auto c = store_->SubmitJob(other, 3);
  ASSERT_OK(a);
  ASSERT_OK(b);
  ASSERT_OK(c);
  ASSERT_OK(store_->RequestCancel(c->job.id, 4));

  EXPECT_THAT(Ids(*store_->ListJobs({}, 10, "")),
              ElementsAre(c->job.id, b->job.id, a->job.id));
  JobFilter queued;
  queued.states = {JobState::kQueued};
  EXPECT_THAT(Ids(*store_->ListJobs(queued, 10, "")),
              ElementsAre(b->job.id, a->job.id));
  JobFilter by_type;
  by_type.types = {"route"};
  EXPECT_THAT(Ids(*store_->ListJobs(by_type, 10, "")),
              ElementsAre(c->job.id, a->job.id));
  JobFilter wo1;
  wo1.labels = {{"work_order", "WO-1"}};
  EXPECT_THAT(Ids(*store_->ListJobs(wo1, 10, "")),
              ElementsAre(b->job.id, a->job.id));
  JobFilter both_labels;
  both_labels.labels = {{"work_order", "WO-1"}, {"district", "Noord"}};
  EXPECT_THAT(Ids(*store_->ListJobs(both_labels, 10, "")),
              ElementsAre(a->job.id));
  JobFilter wrong_value;
  wrong_value.labels = {{"district", "Zuid"}};
  EXPECT_THAT(Ids(*store_->ListJobs(wrong_value, 10, "")), IsEmpty());
  JobFilter everything;
  everything.states = {JobState::kQueued};
  everything.types = {"route"};
  everything.labels = {{"work_order", "WO-1"}};
  EXPECT_THAT(Ids(*store_->ListJobs(everything, 10, "")),
              ElementsAre(a->job.id));

  // Paging keeps the filter.
  auto p1 = store_->ListJobs(wo1, 1, "");
  ASSERT_OK(p1);
  EXPECT_THAT(Ids(*p1), ElementsAre(b->job.id));
  ASSERT_FALSE(p1->next_page_token.empty());
  auto p2 = store_->ListJobs(wo1, 1, p1->next_page_token);
  ASSERT_OK(p2);
  EXPECT_THAT(Ids(*p2), ElementsAre(a->job.id));
  EXPECT_TRUE(p2->next_page_token.empty());
  EXPECT_EQ(p2->jobs[0].labels, route.labels);
  EXPECT_THAT(store_->ListJobs({}, 0, ""),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  EXPECT_THAT(store_->ListJobs({}, 10, "x"),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
}

// Several states or types: a job in any of them (OR), newest first, and
// the union of the single-value queries; paging keeps the filter.
TEST_P(StoreConformanceTest, ListsJobsInAnyOfSeveralStatesAndTypes) {
  NewJob route = Job("s1");
  NewJob repair = Job("s1");
  repair.type = "repair";
  NewJob reconstruct = Job("s1");
  reconstruct.type = "reconstruct";
  auto a = store_->SubmitJob(route, 1);
  auto b = store_->SubmitJob(repair, 2);
  auto c = store_->SubmitJob(reconstruct, 3);
  auto d = store_->SubmitJob(route, 4);
  ASSERT_OK(a);
  ASSERT_OK(b);
  ASSERT_OK(c);
  ASSERT_OK(d);
  ASSERT_OK(store_->RequestCancel(c->job.id, 5));
  // Two of the three queued ones run; one stays QUEUED.
  std::set<std::string> running;
  for (int k = 0; k < 2; ++k) {
    auto leased = store_->LeaseNextJob("w", 6 + k, 60'000, {});
    ASSERT_OK(leased);
    ASSERT_TRUE(leased->has_value());
    running.insert((*leased)->id);
  }

  const auto ids = [&](JobFilter f, int page_size = 10) {
    std::vector<std::string> out;
    std::string token;
    do {
      auto page = store_->ListJobs(f, page_size, token);
      EXPECT_OK(page);
      if (!page.ok()) break;
      for (const auto& j : page->jobs) out.push_back(j.id);
      token = page->next_page_token;
    } while (!token.empty());
    return out;
  };
  const auto in_state = [&](JobState s) {
    JobFilter f;
    f.states = {s};
    return ids(f);
  };
  JobFilter several;
  several.states = {JobState::kQueued, JobState::kRunning};
  const std::vector<std::string> got = ids(several);
  // The union of the single-state queries, newest first.
  std::vector<std::string> want;
  for (const std::string& id : {d->job.id, c->job.id, b->job.id, a->job.id}) {
    for (const JobState s : several.states) {
      const auto one = in_state(s);
      if (std::find(one.begin(), one.end(), id) != one.end())
        want.push_back(id);
    }
  }
  EXPECT_EQ(got, want);
  EXPECT_EQ(got.size(), 3u);  // all but the cancelled one
  EXPECT_EQ(std::find(got.begin(), got.end(), c->job.id), got.end());
  for (const auto& id : running) {
    EXPECT_NE(std::find(got.begin(), got.end(), id), got.end());
  }
  // One page at a time gives the same.
  EXPECT_EQ(ids(several, 1), got);
  // Every state at once is every job; a state twice counts once.
  JobFilter all_states;
  all_states.states = {JobState::kQueued,    JobState::kRunning,
                       JobState::kSucceeded, JobState::kFailed,
                       JobState::kCancelled, JobState::kQueued};
  EXPECT_THAT(ids(all_states),
              ElementsAre(d->job.id, c->job.id, b->job.id, a->job.id));
  JobFilter none_match;
  none_match.states = {JobState::kSucceeded, JobState::kFailed};
  EXPECT_THAT(ids(none_match), IsEmpty());

  JobFilter types;
  types.types = {"repair", "reconstruct"};
  EXPECT_THAT(ids(types), ElementsAre(c->job.id, b->job.id));
  // States and types together: both must match.
  JobFilter both;
  both.states = {JobState::kCancelled, JobState::kQueued};
  both.types = {"reconstruct", "route"};
  std::vector<std::string> want_both;
  for (const auto& j : {*d, *c, *b, *a}) {
    auto now = store_->GetJob(j.job.id);
    ASSERT_OK(now);
    if ((now->state == JobState::kCancelled ||
         now->state == JobState::kQueued) &&
        (now->type == "reconstruct" || now->type == "route"))
      want_both.push_back(now->id);
  }
  EXPECT_EQ(ids(both), want_both);
  EXPECT_FALSE(want_both.empty());
}

TEST_P(StoreConformanceTest, DeleteJobRemovesItsEventsArtifactsAndKey) {
  auto a = store_->SubmitJob(Job("s1", "k"), 1);
  ASSERT_OK(a);
  auto leased = store_->LeaseNextJob("w", 2, 1000, {});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  EXPECT_THAT(store_->DeleteJob(a->job.id),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  JobCompletion done;
  done.artifacts.push_back({"mission/0", "application/json", "{}"});
  done.events.emplace_back(kEventState,
                           StateEventJson(JobState::kSucceeded, 1, ""));
  ASSERT_OK(store_->CompleteJob(a->job.id, LeaseOf(**leased), done, 3));

  ASSERT_OK(store_->DeleteJob(a->job.id));
  EXPECT_THAT(store_->GetJob(a->job.id),
              StatusIs(absl::StatusCode::kNotFound, _));
  EXPECT_THAT(*store_->ListEvents(a->job.id, 0, 100), IsEmpty());
  EXPECT_THAT(store_->GetArtifact(a->job.id, "mission/0"),
              StatusIs(absl::StatusCode::kNotFound, _));
  EXPECT_THAT(store_->ListArtifacts(a->job.id),
              StatusIs(absl::StatusCode::kNotFound, _));
  EXPECT_THAT(store_->DeleteJob(a->job.id),
              StatusIs(absl::StatusCode::kNotFound, _));
  // The key is free again: a new job, not the deleted one.
  auto again = store_->SubmitJob(Job("s1", "k"), 4);
  ASSERT_OK(again);
  EXPECT_TRUE(again->created);
  // A queued job can be deleted (nobody holds a lease on it); its scene is
  // then free to delete.
  ASSERT_OK(store_->DeleteJob(again->job.id));
  EXPECT_OK(store_->DeleteScene("s1"));
}

// --- JobQueue: lease protocol ---

TEST_P(StoreConformanceTest, LeaseHeartbeatComplete) {
  auto sub = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);
  auto leased = store_->LeaseNextJob("w", 10, 1000, {});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  const JobRecord& j = **leased;
  EXPECT_EQ(j.state, JobState::kRunning);
  EXPECT_EQ(j.attempt, 1);
  EXPECT_EQ(j.lease_owner, "w");
  EXPECT_EQ(j.lease_token, 1);  // the first lease of the job
  EXPECT_EQ(j.lease_expires_at_ms, 1010);
  EXPECT_EQ(j.started_at_ms, 10);
  auto again = store_->LeaseNextJob("w2", 11, 1000, {});
  ASSERT_OK(again);
  EXPECT_FALSE(again->has_value());

  const Lease lease = LeaseOf(j);
  const Lease intruder{"intruder", j.lease_token};
  auto hb = store_->Heartbeat(j.id, lease, 500, 1000);
  ASSERT_OK(hb);
  EXPECT_FALSE(*hb);
  EXPECT_EQ(store_->GetJob(j.id)->lease_expires_at_ms, 1500);
  EXPECT_THAT(
      store_->Heartbeat(j.id, intruder, 500, 1000),
      StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("lost")));
  EXPECT_THAT(store_->AppendEvent(j.id, intruder, kEventProgress, "{}", 501),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  ASSERT_OK(store_->AppendEvent(j.id, lease, kEventProgress,
                                "{\"stage\":\"x\"}", 502));

  JobCompletion done;
  done.result_json = "{\"mission_count\":1}";
  done.artifacts.push_back(
      {"mission/0", "application/json", std::string("\0bin", 4)});
  done.events.emplace_back(kEventState,
                           StateEventJson(JobState::kSucceeded, 1, ""));
  EXPECT_THAT(store_->CompleteJob(j.id, intruder, done, 600),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  JobCompletion not_terminal = done;
  not_terminal.state = JobState::kRunning;
  EXPECT_THAT(store_->CompleteJob(j.id, lease, not_terminal, 600),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
  ASSERT_OK(store_->CompleteJob(j.id, lease, done, 600));
  auto fin = store_->GetJob(j.id);
  ASSERT_OK(fin);
  EXPECT_EQ(fin->state, JobState::kSucceeded);
  EXPECT_EQ(fin->result_json, "{\"mission_count\":1}");
  EXPECT_EQ(fin->progress_json, "{\"stage\":\"x\"}");
  EXPECT_EQ(fin->finished_at_ms, 600);
  EXPECT_EQ(fin->lease_owner, "");
  EXPECT_EQ(fin->last_event_seq, 4);  // queued, running, progress, succeeded
  auto art = store_->GetArtifact(j.id, "mission/0");
  ASSERT_OK(art);
  EXPECT_EQ(art->media_type, "application/json");
  EXPECT_EQ(art->data, std::string("\0bin", 4));
  EXPECT_THAT(store_->GetArtifact(j.id, "mission/9"),
              StatusIs(absl::StatusCode::kNotFound, _));
  // The lease is gone with the job's end.
  EXPECT_THAT(store_->Heartbeat(j.id, lease, 700, 1000),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
}

// A district job hands its tiles their inputs as its own artifacts while
// it runs (docs/district.md): only under its lease, replaced by a later
// put or by the completion's artifact of the same name.
TEST_P(StoreConformanceTest, PutArtifactsWhileRunningUnderTheLeaseOnly) {
  ASSERT_OK(store_->SubmitJob(Job("s1"), 1));
  auto leased = store_->LeaseNextJob("w", 10, 1000, {});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  const JobRecord& j = **leased;
  const Lease lease = LeaseOf(j);
  EXPECT_THAT(store_->PutArtifacts(j.id, {"intruder", j.lease_token},
                                   {{"in/0", "application/json", "x"}}),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  EXPECT_THAT(store_->PutArtifacts(j.id, {j.lease_owner, j.lease_token + 1},
                                   {{"in/0", "application/json", "x"}}),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  EXPECT_THAT(store_->GetArtifact(j.id, "in/0"),
              StatusIs(absl::StatusCode::kNotFound, _));
  ASSERT_OK(store_->PutArtifacts(
      j.id, lease,
      {{"in/0", "application/json", "old"},
       {"in/1", "application/octet-stream", std::string("\0b", 2)}}));
  ASSERT_OK(
      store_->PutArtifacts(j.id, lease, {{"in/0", "application/json", "new"}}));
  auto a0 = store_->GetArtifact(j.id, "in/0");
  ASSERT_OK(a0);
  EXPECT_EQ(a0->data, "new");
  auto a1 = store_->GetArtifact(j.id, "in/1");
  ASSERT_OK(a1);
  EXPECT_EQ(a1->data, std::string("\0b", 2));
  EXPECT_EQ(a1->media_type, "application/octet-stream");
  EXPECT_EQ(store_->GetJob(j.id)->state, JobState::kRunning);
  JobCompletion done;
  done.artifacts.push_back({"in/1", "text/plain", "final"});
  done.events.emplace_back(kEventState,
                           StateEventJson(JobState::kSucceeded, 1, ""));
  ASSERT_OK(store_->CompleteJob(j.id, lease, done, 600));
  auto listed = store_->ListArtifacts(j.id);
  ASSERT_OK(listed);
  ASSERT_EQ(listed->size(), 2u);
  EXPECT_EQ(store_->GetArtifact(j.id, "in/1")->data, "final");
  // The lease ended with the job.
  EXPECT_THAT(
      store_->PutArtifacts(j.id, lease, {{"in/2", "application/json", "late"}}),
      StatusIs(absl::StatusCode::kFailedPrecondition, _));
}

TEST_P(StoreConformanceTest, LeasesTheOldestQueuedJobFirst) {
  auto a = store_->SubmitJob(Job("s1"), 5);
  auto b = store_->SubmitJob(Job("s1"), 3);
  ASSERT_OK(a);
  ASSERT_OK(b);
  auto first = store_->LeaseNextJob("w", 10, 1000, {});
  ASSERT_OK(first);
  ASSERT_TRUE(first->has_value());
  EXPECT_EQ((*first)->id, b->job.id);
}

TEST_P(StoreConformanceTest,
       ExpiredLeasesAreRequeuedThenFailedAfterMaxAttempts) {
  auto sub = store_->SubmitJob(Job("s1"), 1);  // max_attempts 2
  ASSERT_OK(sub);
  auto first = store_->LeaseNextJob("w1", 100, 1000, {});
  ASSERT_OK(first);
  ASSERT_TRUE(first->has_value());
  auto n = store_->ReapExpiredLeases(1099);  // not yet expired
  ASSERT_OK(n);
  EXPECT_EQ(*n, 0);
  n = store_->ReapExpiredLeases(1101);
  ASSERT_OK(n);
  EXPECT_EQ(*n, 1);
  auto j = store_->GetJob(sub->job.id);
  EXPECT_EQ(j->state, JobState::kQueued);
  EXPECT_EQ(j->attempt, 1);
  EXPECT_EQ(j->params_json, Job("s1").params_json);  // byte for byte

  auto second = store_->LeaseNextJob("w2", 2000, 1000, {});
  ASSERT_OK(second);
  ASSERT_TRUE(second->has_value());
  EXPECT_EQ((*second)->attempt, 2);
  EXPECT_EQ((*second)->lease_token, 2);
  // The first worker comes back from the dead: it no longer owns the job.
  EXPECT_THAT(store_->Heartbeat(j->id, LeaseOf(**first), 2001, 1000),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  n = store_->ReapExpiredLeases(5000);
  ASSERT_OK(n);
  j = store_->GetJob(sub->job.id);
  EXPECT_EQ(j->state, JobState::kFailed);
  EXPECT_THAT(j->error, HasSubstr("attempt 2 of 2"));
  auto events = store_->ListEvents(j->id, 0, 100);
  ASSERT_OK(events);
  EXPECT_THAT(events->back().payload_json, HasSubstr("FAILED"));
}

TEST_P(StoreConformanceTest, ReleaseDoesNotCountTheAttempt) {
  auto sub = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);
  auto leased = store_->LeaseNextJob("w", 10, 1000, {});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  EXPECT_THAT(
      store_->ReleaseJob(sub->job.id, Lease{"other", (*leased)->lease_token},
                         "shutdown", 20),
      StatusIs(absl::StatusCode::kFailedPrecondition, _));
  ASSERT_OK(store_->ReleaseJob(sub->job.id, LeaseOf(**leased), "shutdown", 20));
  auto j = store_->GetJob(sub->job.id);
  EXPECT_EQ(j->state, JobState::kQueued);
  EXPECT_EQ(j->attempt, 0);
  EXPECT_EQ(j->lease_owner, "");
  auto events = store_->ListEvents(j->id, 0, 100);
  EXPECT_THAT(events->back().payload_json, HasSubstr("shutdown"));
}

// Fencing (storage/job_queue.h, Lease): the worker whose lease was reaped
// comes back while the same owner string holds a newer lease (a restarted
// replica, a retried lease). Every write with the old token is refused and
// leaves no trace; the new lease still writes.
TEST_P(StoreConformanceTest,
       AStaleLeaseTokenWritesNothingEvenWithTheSameOwner) {
  auto sub = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);
  const std::string id = sub->job.id;
  auto first = store_->LeaseNextJob("w", 10, 100, {});
  ASSERT_OK(first);
  ASSERT_TRUE(first->has_value());
  const Lease stale = LeaseOf(**first);
  auto n = store_->ReapExpiredLeases(1000);
  ASSERT_OK(n);
  ASSERT_EQ(*n, 1);
  auto second = store_->LeaseNextJob("w", 1001, 100000, {});
  ASSERT_OK(second);
  ASSERT_TRUE(second->has_value());
  const Lease fresh = LeaseOf(**second);
  ASSERT_EQ(fresh.owner, stale.owner);
  ASSERT_GT(fresh.token, stale.token);

  auto before = store_->GetJob(id);
  ASSERT_OK(before);
  auto events_before = store_->ListEvents(id, 0, 1000);
  ASSERT_OK(events_before);

  EXPECT_THAT(store_->Heartbeat(id, stale, 1002, 999999),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  EXPECT_THAT(
      store_->AppendEvent(id, stale, kEventProgress, "{\"stale\":1}", 1003),
      StatusIs(absl::StatusCode::kFailedPrecondition, _));
  JobCompletion done;
  done.result_json = "{\"stale\":true}";
  done.artifacts.push_back({"mission/0", "application/json", "stale"});
  done.events.emplace_back(kEventResult, done.result_json);
  done.events.emplace_back(kEventState,
                           StateEventJson(JobState::kSucceeded, 1, ""));
  EXPECT_THAT(store_->CompleteJob(id, stale, done, 1004),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  EXPECT_THAT(store_->ReleaseJob(id, stale, "stale", 1005),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  // A token from the future is no better.
  EXPECT_THAT(store_->Heartbeat(id, Lease{"w", fresh.token + 1}, 1006, 10),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));

  auto after = store_->GetJob(id);
  ASSERT_OK(after);
  EXPECT_EQ(after->state, JobState::kRunning);
  EXPECT_EQ(after->lease_token, fresh.token);
  EXPECT_EQ(after->lease_expires_at_ms, before->lease_expires_at_ms);
  EXPECT_EQ(after->last_event_seq, before->last_event_seq);
  EXPECT_EQ(after->progress_json, before->progress_json);
  EXPECT_EQ(after->result_json, "");
  EXPECT_EQ(store_->ListEvents(id, 0, 1000)->size(), events_before->size());
  EXPECT_THAT(*store_->ListArtifacts(id), IsEmpty());

  // The current lease is untouched by all that and completes.
  auto hb = store_->Heartbeat(id, fresh, 1010, 100000);
  ASSERT_OK(hb);
  ASSERT_OK(store_->AppendEvent(id, fresh, kEventProgress, "{}", 1011));
  done.result_json = "{\"fresh\":true}";
  ASSERT_OK(store_->CompleteJob(id, fresh, done, 1012));
  EXPECT_EQ(store_->GetJob(id)->result_json, "{\"fresh\":true}");
  EXPECT_EQ(store_->GetJob(id)->lease_token, fresh.token);  // kept at the end
}

// Released and leased again by the same owner: the released lease's token
// is stale too.
TEST_P(StoreConformanceTest, ReleasedLeaseTokenIsStaleAfterReLease) {
  auto sub = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);
  auto first = store_->LeaseNextJob("w", 10, 1000, {});
  ASSERT_OK(first);
  ASSERT_TRUE(first->has_value());
  ASSERT_OK(store_->ReleaseJob(sub->job.id, LeaseOf(**first), "shutdown", 11));
  auto second = store_->LeaseNextJob("w", 12, 1000, {});
  ASSERT_OK(second);
  ASSERT_TRUE(second->has_value());
  EXPECT_EQ((*second)->lease_token, (*first)->lease_token + 1);
  EXPECT_THAT(store_->CompleteJob(sub->job.id, LeaseOf(**first), {}, 13),
              StatusIs(absl::StatusCode::kFailedPrecondition, _));
  EXPECT_EQ(store_->GetJob(sub->job.id)->state, JobState::kRunning);
  ASSERT_OK(store_->CompleteJob(sub->job.id, LeaseOf(**second), {}, 14));
}

// A replica leases only the job types it runs (rolling updates: an older
// replica leaves a newer job type queued for the replicas that know it).
TEST_P(StoreConformanceTest, LeaseTakesOnlyTheGivenTypes) {
  NewJob future = Job("s1");
  future.type = "reconstruct";
  auto f = store_->SubmitJob(future, 1);
  auto r = store_->SubmitJob(Job("s1"), 2);
  ASSERT_OK(f);
  ASSERT_OK(r);
  auto none = store_->LeaseNextJob("old", 3, 1000, {"repair"});
  ASSERT_OK(none);
  EXPECT_FALSE(none->has_value());
  auto leased = store_->LeaseNextJob("old", 3, 1000, {"repair", r->job.type});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  EXPECT_EQ((*leased)->id, r->job.id);  // not the older reconstruct job
  auto any = store_->LeaseNextJob("new", 4, 1000, {});
  ASSERT_OK(any);
  ASSERT_TRUE(any->has_value());
  EXPECT_EQ((*any)->id, f->job.id);
}

TEST_P(StoreConformanceTest, CancelQueuedAtOnceRunningCooperatively) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  auto b = store_->SubmitJob(Job("s1"), 2);
  auto leased = store_->LeaseNextJob("w", 3, 1000, {});  // takes a (oldest)
  ASSERT_OK(leased);
  EXPECT_EQ((*leased)->id, a->job.id);
  auto cb = store_->RequestCancel(b->job.id, 4);
  ASSERT_OK(cb);
  EXPECT_EQ(cb->state, JobState::kCancelled);
  EXPECT_THAT(store_->ListEvents(b->job.id, 0, 10)->back().payload_json,
              HasSubstr("CANCELLED"));
  auto ca = store_->RequestCancel(a->job.id, 5);
  ASSERT_OK(ca);
  EXPECT_EQ(ca->state, JobState::kRunning);
  EXPECT_TRUE(ca->cancel_requested);
  auto hb = store_->Heartbeat(a->job.id, LeaseOf(**leased), 6, 1000);
  ASSERT_OK(hb);
  EXPECT_TRUE(*hb);
  EXPECT_THAT(store_->RequestCancel(b->job.id, 7),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("already ended")));
  EXPECT_THAT(store_->RequestCancel("job-nope", 7),
              StatusIs(absl::StatusCode::kNotFound, _));
}

// The worker dies after the cancel was requested: reaping its lease must
// end the job CANCELLED, not run it again.
TEST_P(StoreConformanceTest, ReaperEndsACancelledJobInsteadOfRequeueingIt) {
  NewJob job = Job("s1");
  job.max_attempts = 3;
  auto sub = store_->SubmitJob(job, 1);
  ASSERT_OK(sub);
  ASSERT_OK(store_->LeaseNextJob("w", 10, 100, {}));
  ASSERT_OK(store_->RequestCancel(sub->job.id, 20));
  auto n = store_->ReapExpiredLeases(1000);
  ASSERT_OK(n);
  EXPECT_EQ(*n, 1);
  auto j = store_->GetJob(sub->job.id);
  ASSERT_OK(j);
  EXPECT_EQ(j->state, JobState::kCancelled);
  EXPECT_EQ(j->finished_at_ms, 1000);
  EXPECT_EQ(j->lease_owner, "");
  EXPECT_THAT(store_->ListEvents(j->id, 0, 100)->back().payload_json,
              HasSubstr("CANCELLED"));
  auto next = store_->LeaseNextJob("w2", 1001, 100, {});
  ASSERT_OK(next);
  EXPECT_FALSE(next->has_value());
}

// At the last attempt the old reaper ended a cancelled job FAILED.
TEST_P(StoreConformanceTest,
       ReaperEndsACancelledLastAttemptCancelledNotFailed) {
  NewJob job = Job("s1");
  job.max_attempts = 1;
  auto sub = store_->SubmitJob(job, 1);
  ASSERT_OK(sub);
  ASSERT_OK(store_->LeaseNextJob("w", 10, 100, {}));
  ASSERT_OK(store_->RequestCancel(sub->job.id, 20));
  ASSERT_OK(store_->ReapExpiredLeases(1000));
  EXPECT_EQ(store_->GetJob(sub->job.id)->state, JobState::kCancelled);
}

TEST_P(StoreConformanceTest, ReleaseEndsACancelledJobInsteadOfRequeueingIt) {
  auto sub = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);
  auto leased = store_->LeaseNextJob("w", 10, 1000, {});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  ASSERT_OK(store_->RequestCancel(sub->job.id, 20));
  ASSERT_OK(store_->ReleaseJob(sub->job.id, LeaseOf(**leased), "shutdown", 30));
  auto j = store_->GetJob(sub->job.id);
  ASSERT_OK(j);
  EXPECT_EQ(j->state, JobState::kCancelled);
  EXPECT_THAT(store_->ListEvents(j->id, 0, 100)->back().payload_json,
              HasSubstr("CANCELLED"));
  auto next = store_->LeaseNextJob("w2", 40, 1000, {});
  ASSERT_OK(next);
  EXPECT_FALSE(next->has_value());
}

TEST_P(StoreConformanceTest, TwoReplicasNeverLeaseAJobTwice) {
  std::unique_ptr<Store> other = OpenAgain();
  ASSERT_NE(other, nullptr);
  constexpr int kJobs = 40;
  for (int i = 0; i < kJobs; ++i) ASSERT_OK(store_->SubmitJob(Job("s1"), i));
  std::vector<std::string> got[2];
  std::vector<std::thread> threads;
  Store* stores[2] = {store_.get(), other.get()};
  for (int r = 0; r < 2; ++r) {
    threads.emplace_back([&, r] {
      while (true) {
        auto j =
            stores[r]->LeaseNextJob("w" + std::to_string(r), 100, 1000, {});
        if (!j.ok() || !j->has_value()) return;
        got[r].push_back((*j)->id);
      }
    });
  }
  for (auto& t : threads) t.join();
  std::set<std::string> all(got[0].begin(), got[0].end());
  all.insert(got[1].begin(), got[1].end());
  EXPECT_EQ(got[0].size() + got[1].size(), static_cast<size_t>(kJobs));
  EXPECT_EQ(all.size(), static_cast<size_t>(kJobs));
}

// --- EventLog ---

TEST_P(StoreConformanceTest, EventsResumeAfterASequenceNumber) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(a);
  for (int i = 0; i < 5; ++i) {
    auto seq = store_->AppendEvent(a->job.id, {}, kEventIntermediate,
                                   "{\"i\":" + std::to_string(i) + "}", 2 + i);
    ASSERT_OK(seq);
    EXPECT_EQ(*seq, 2 + i);
  }
  auto tail = store_->ListEvents(a->job.id, 3, 100);
  ASSERT_OK(tail);
  ASSERT_EQ(tail->size(), 3u);
  EXPECT_EQ((*tail)[0].seq, 4);
  EXPECT_EQ((*tail)[0].job_id, a->job.id);
  EXPECT_EQ((*tail)[0].kind, kEventIntermediate);
  EXPECT_EQ((*tail)[0].payload_json, "{\"i\":2}");
  EXPECT_EQ((*tail)[0].time_ms, 4);
  EXPECT_EQ((*tail)[2].seq, 6);
  EXPECT_EQ(store_->ListEvents(a->job.id, 0, 2)->size(), 2u);
  EXPECT_EQ(store_->GetJob(a->job.id)->last_event_seq, 6);
  EXPECT_THAT(store_->AppendEvent("job-nope", {}, kEventIntermediate, "{}", 1),
              StatusIs(absl::StatusCode::kNotFound, _));
}

// --- ArtifactStore ---

TEST_P(StoreConformanceTest, ListsArtifactsWithTypesAndSizesByName) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(a);
  auto empty = store_->ListArtifacts(a->job.id);
  ASSERT_OK(empty);
  EXPECT_THAT(*empty, IsEmpty());
  auto leased = store_->LeaseNextJob("w", 2, 1000, {});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  JobCompletion done;
  done.artifacts.push_back({"mission/1", "application/json", "{\"a\":1}"});
  done.artifacts.push_back(
      {"mission/0", "application/vnd.kml", std::string(3000, '\0')});
  ASSERT_OK(store_->CompleteJob(a->job.id, LeaseOf(**leased), done, 3));
  auto list = store_->ListArtifacts(a->job.id);
  ASSERT_OK(list);
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].name, "mission/0");
  EXPECT_EQ((*list)[0].media_type, "application/vnd.kml");
  EXPECT_EQ((*list)[0].size_bytes, 3000);
  EXPECT_EQ((*list)[1].name, "mission/1");
  EXPECT_EQ((*list)[1].size_bytes, 7);
  EXPECT_THAT(store_->ListArtifacts("job-nope"),
              StatusIs(absl::StatusCode::kNotFound, _));
}

// --- the whole store ---

TEST_P(StoreConformanceTest, ConcurrentWritersLoseNothing) {
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) {
        const std::string key =
            "t" + std::to_string(t) + "-" + std::to_string(i);
        if (!store_->SubmitJob(Job("s1", key), i).ok()) ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  auto all = store_->ListJobs({}, 1000, "");
  ASSERT_OK(all);
  EXPECT_EQ(all->jobs.size(), 160u);
}

TEST_P(StoreConformanceTest, DataSurvivesReopening) {
  NewJob job = Job("s1", "k");
  job.labels = {{"work_order", "WO-9"}};
  auto a = store_->SubmitJob(job, 1);
  ASSERT_OK(a);
  ASSERT_OK(store_->PutScene(Scene("s2", "upload-k")));
  store_.reset();
  store_ = OpenAgain();
  ASSERT_NE(store_, nullptr);
  auto j = store_->GetJob(a->job.id);
  ASSERT_OK(j);
  EXPECT_EQ(j->labels, job.labels);
  EXPECT_EQ(j->idempotency_key, "k");
  EXPECT_TRUE(store_->FindSceneByIdempotencyKey("upload-k")->has_value());
}

}  // namespace
}  // namespace vantage::storage
