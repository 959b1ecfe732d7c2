#include "stereocell/core/error.h"

#include "stereocell/core/options.h"

#include <gtest/gtest.h>

namespace stereocell {
namespace {

struct DemoOptions {
  int num_disparities = 64;
  bool Check(std::string* error) const {
    if (num_disparities % 16 != 0) {
      return ViolatedConstraint(error,
                                "DemoOptions",
                                "num_disparities",
                                num_disparities,
                                "num_disparities % 16 == 0");
    }
    return true;
  }
};

TEST(Error, CheckThrowsInvalidArgumentWithLocationAndContext) {
  try {
    const int x = 3;
    STEREOCELL_CHECK(x > 5) << "x was " << x;
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("[error_test.cc:"), std::string::npos) << message;
    EXPECT_NE(message.find("Check failed: x > 5"), std::string::npos);
    EXPECT_NE(message.find("x was 3"), std::string::npos);
  }
}

TEST(Error, PassingCheckDoesNotThrow) {
  EXPECT_NO_THROW(STEREOCELL_CHECK(1 + 1 == 2) << "never shown");
}

TEST(Error, OptionsCheckNamesFieldValueAndRule) {
  DemoOptions options;
  options.num_disparities = 100;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_EQ(error,
            "Invalid configuration. DemoOptions::num_disparities = 100. "
            "Violated constraint: num_disparities % 16 == 0");
  EXPECT_THROW(CheckOptionsOrThrow(options), InvalidConfiguration);
  EXPECT_EQ(ExitCodeFor(InvalidConfiguration("x")), ExitCode::kUsage);
  EXPECT_EQ(ExitCodeFor(InvalidArgument("x")), ExitCode::kFailure);
  options.num_disparities = 96;
  EXPECT_NO_THROW(CheckOptionsOrThrow(options));
}

TEST(Error, ExitCodesFollowTheCliContract) {
  EXPECT_EQ(ExitCodeFor(IoError::Missing("a.png")), ExitCode::kBadInput);
  EXPECT_EQ(ExitCodeFor(InvalidInput::InFile("a.png", "x")),
            ExitCode::kBadInput);
  EXPECT_EQ(ExitCodeFor(NotConverged("x")), ExitCode::kFailure);
  EXPECT_EQ(ExitCodeFor(std::runtime_error("x")), ExitCode::kFailure);
  EXPECT_EQ(std::string(IoError::Missing("a.png").what()).rfind("'a.png'", 0),
            0u);
}

}  // namespace
}  // namespace stereocell
