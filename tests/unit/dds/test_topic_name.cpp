#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "rwbc/dds/topic_name.hpp"
#include "rwbc/dds/topics.hpp"

namespace rwbc::dds {
namespace {

TEST(TopicName, WithoutNamespace) {
  EXPECT_EQ(TopicName("", topics::kPlantSensors), "rwbc/plant/sensors");
  EXPECT_EQ(TopicName("", topics::kState), "rwbc/state");
}

TEST(TopicName, WithNamespace) {
  EXPECT_EQ(TopicName("justin2", topics::kPlantSensors), "justin2/rwbc/plant/sensors");
  EXPECT_EQ(TopicName("lab_a/justin", topics::kStatus), "lab_a/justin/rwbc/status");
}

std::string ErrorOf(std::string_view ns, std::string_view suffix) {
  try {
    (void)TopicName(ns, suffix);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

TEST(TopicName, RejectsBadNamespaces) {
  for (const char* bad :
       {"/justin", "justin/", "a//b", "jus tin", "justin-2", "2justin", "ü", "a.b", "rwbc*"}) {
    EXPECT_NE(ErrorOf(bad, "state"), "") << "accepted namespace '" << bad << "'";
    EXPECT_NE(ValidateNamespace(bad), "") << bad;
  }
  EXPECT_EQ(ValidateNamespace(""), "");
  EXPECT_EQ(ValidateNamespace("justin_2"), "");
  EXPECT_EQ(ValidateNamespace(std::string(64, 'a')).empty(), false) << "64-character segment";
}

TEST(TopicName, ErrorNamesCharacterAndPosition) {
  const std::string error = ErrorOf("justin-2", "state");
  EXPECT_NE(error.find("'justin-2'"), std::string::npos) << error;
  EXPECT_NE(error.find("'-'"), std::string::npos) << error;
  EXPECT_NE(error.find("position 6"), std::string::npos) << error;
}

TEST(TopicName, RejectsBadSuffixes) {
  EXPECT_NE(ErrorOf("", ""), "");
  EXPECT_NE(ErrorOf("", "/state"), "");
  EXPECT_NE(ErrorOf("", "plant//sensors"), "");
  EXPECT_NE(ErrorOf("", "plant sensors"), "");
}

}  // namespace
}  // namespace rwbc::dds
