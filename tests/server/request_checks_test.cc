#include "server/request_checks.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/common/params.h"

namespace vantage::server {
namespace {

std::string FirstField(const absl::Status& s) {
  const auto v = params::FieldViolations(s);
  return v.empty() ? "" : v.front().first;
}

TEST(ValidateSubmitJobFields, AcceptsLimitsAndNamesTheFieldBeyond) {
  v1::SubmitJobRequest req;
  req.set_idempotency_key(std::string(kMaxIdempotencyKey, 'k'));
  (*req.mutable_labels())["work_order.id-7"] = std::string(256, 'v');
  EXPECT_TRUE(ValidateSubmitJobFields(req).ok());

  req.set_idempotency_key(std::string(kMaxIdempotencyKey + 1, 'k'));
  EXPECT_EQ(FirstField(ValidateSubmitJobFields(req)), "idempotency_key");
}

TEST(ValidateLabels, RefusesBadKeysLongValuesAndTooMany) {
  google::protobuf::Map<std::string, std::string> labels;
  labels["Upper"] = "x";
  EXPECT_EQ(FirstField(ValidateLabels(labels)), "labels.Upper");
  labels.clear();
  labels[""] = "x";
  EXPECT_EQ(FirstField(ValidateLabels(labels)), "labels.");
  labels.clear();
  labels[std::string(64, 'a')] = "x";
  EXPECT_FALSE(ValidateLabels(labels).ok());
  labels.clear();
  labels["k"] = std::string(kMaxLabelValue + 1, 'v');
  EXPECT_EQ(FirstField(ValidateLabels(labels)), "labels.k");
  labels.clear();
  for (size_t i = 0; i <= kMaxLabels; ++i) labels["k" + std::to_string(i)] = "";
  EXPECT_EQ(FirstField(ValidateLabels(labels)), "labels");
  labels.clear();
  for (int i = 0; i < 20; ++i)
    labels["k" + std::to_string(i)] = std::string(250, 'v');  // > 4 KiB
  EXPECT_EQ(FirstField(ValidateLabels(labels)), "labels");
}

TEST(ValidateSceneMetadata, NeedsAKnownCrsAndBoundedStrings) {
  v1::SceneMetadata m;
  m.set_name("delft");
  EXPECT_EQ(FirstField(ValidateSceneMetadata(m)), "metadata.crs");
  m.set_crs("EPSG:7415");
  EXPECT_TRUE(ValidateSceneMetadata(m).ok());
  m.set_crs("local");
  EXPECT_TRUE(ValidateSceneMetadata(m).ok());
  m.set_crs("EPSG:999999999");
  EXPECT_EQ(FirstField(ValidateSceneMetadata(m)), "metadata.crs");
  m.set_crs("LOCAL");
  m.set_file_name(std::string(257, 'f'));
  EXPECT_EQ(FirstField(ValidateSceneMetadata(m)), "metadata.file_name");
  m.clear_file_name();
  m.set_name(std::string(257, 'n'));
  EXPECT_EQ(FirstField(ValidateSceneMetadata(m)), "metadata.name");
  m.clear_name();
  m.set_idempotency_key(std::string(129, 'k'));
  EXPECT_EQ(FirstField(ValidateSceneMetadata(m)), "metadata.idempotency_key");
}

}  // namespace
}  // namespace vantage::server
