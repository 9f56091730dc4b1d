// The committed SubmitJob fuzz seeds (tests/fuzz/corpus/submit_job, written
// by tests/fuzz/make_seeds.py) go through the checks the fuzz target makes
// (tests/fuzz/submit_job_fuzz.cc, docs/fuzzing.md): a defaults seed per job
// type that JobService::Submit accepts with every param present, so the
// fuzzer starts from valid params of every kind, and the two refused seeds
// are refused where they should be. Fails when a param or job type is added
// without re-running make_seeds.py.

#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "server/convert.h"
#include "server/pipelines/registry.h"
#include "server/request_checks.h"
#include "vantage/v1/job.pb.h"

namespace vantage::server {
namespace {

v1::SubmitJobRequest ReadSeed(const std::string& name) {
  const std::string path =
      std::string(VANTAGE_SOURCE_DIR) + "/tests/fuzz/corpus/submit_job/" + name;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  v1::SubmitJobRequest request;
  EXPECT_TRUE(in.good() || in.eof()) << path;
  EXPECT_FALSE(ss.str().empty()) << path << " is missing or empty";
  EXPECT_TRUE(request.ParseFromString(ss.str())) << path;
  return request;
}

TEST(SubmitJobFuzzSeeds, EveryJobTypeHasAnAcceptedSeedWithEveryParamSet) {
  for (const JobKind& kind : JobKinds()) {
    SCOPED_TRACE(kind.name);
    const v1::SubmitJobRequest request = ReadSeed(kind.name + "_defaults.pb");
    ASSERT_TRUE(ValidateSubmitJobFields(request).ok());
    auto found = FindJobKind(request.type());
    ASSERT_TRUE(found.ok()) << found.status();
    EXPECT_EQ(*found, &kind);
    auto params = SubmittedParams(request, kind);
    ASSERT_TRUE(params.ok()) << params.status();
    const google::protobuf::Message& p = **params;
    ASSERT_EQ(p.GetDescriptor(), kind.params_message);
    // Every field present, so that the fuzzer mutates each one.
    const auto* refl = p.GetReflection();
    for (int i = 0; i < kind.params_message->field_count(); ++i) {
      const auto* f = kind.params_message->field(i);
      EXPECT_TRUE(f->is_repeated() ? refl->FieldSize(p, f) > 0
                                   : refl->HasField(p, f))
          << f->name() << " is not set: re-run tests/fuzz/make_seeds.py";
    }
    EXPECT_TRUE(kind.validate(p).ok()) << kind.validate(p);
    // The worker's round trip (what the fuzz target aborts on).
    std::unique_ptr<google::protobuf::Message> back(p.New());
    ASSERT_TRUE(FromJson(ToJson(p), back.get()).ok());
    EXPECT_TRUE(kind.validate(*back).ok());
  }
}

TEST(SubmitJobFuzzSeeds, RefusedSeedsAreRefusedWhereTheyShouldBe) {
  const v1::SubmitJobRequest unknown = ReadSeed("unknown_type.pb");
  EXPECT_FALSE(FindJobKind(unknown.type()).ok());
  const v1::SubmitJobRequest wrong = ReadSeed("wrong_params.pb");
  auto kind = FindJobKind(wrong.type());
  ASSERT_TRUE(kind.ok()) << kind.status();
  EXPECT_EQ(SubmittedParams(wrong, **kind).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace vantage::server
