// One declaration per option (common/option_table.h): loading, checks and documentation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clic/common/options_loader.h"
#include "clic/estimator/options.h"

namespace clic {
namespace {

using ::testing::HasSubstr;

#define TEST_OPTIONS(X)                                                                          \
  X(opt, double, gain, 2.0, "m", x > 0, "a positive gain")                                       \
  X(req, int, count, 0, "", x >= 1 && x <= 9, "a required count")                               \
  X(opt, std::string, mode, "fast", "", (OneOf(x, "fast", "exact")), "the mode")                  \
  X(opt, clic::factor::LossOptions, loss, (clic::factor::LossOptions{"huber", 3.0}), "", true, "a loss")

struct TestOptions {
  TEST_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(TEST_OPTIONS)
};

std::string ErrorOf(const std::string& yaml) {
  try {
    TestOptions o;
    LoadOptions(Config::FromString(yaml, "t.yaml"), "s", &o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(OptionTable, DefaultsFileValuesAndSubsections) {
  TestOptions o;
  EXPECT_EQ(o.gain, 2.0);
  EXPECT_EQ(o.loss.scale, 3.0);
  const Config c = Config::FromString("s:\n  count: 3\n  loss:\n    type: cauchy\n", "t.yaml");
  LoadOptions(c, "s", &o);
  EXPECT_EQ(o.count, 3);
  EXPECT_EQ(o.gain, 2.0);             // absent: the default
  EXPECT_EQ(o.loss.type, "cauchy");   // s.loss.type
  EXPECT_EQ(o.loss.scale, 3.0);
  EXPECT_TRUE(c.UnusedKeys().empty());
  EXPECT_THAT(c.EffectiveYaml(), HasSubstr("gain: 2"));  // the defaults used are in config_used.yaml
}

TEST(OptionTable, MissingRequiredBadValuesAndEnumsAreErrorsThatSayWhatIsAllowed) {
  EXPECT_THAT(ErrorOf("s:\n  gain: 1\n"), HasSubstr("missing required key 's.count'"));
  const std::string range = ErrorOf("s:\n  count: 12\n");
  EXPECT_THAT(range, HasSubstr("s.count = 12 is not allowed: it must be >= 1 and <= 9"));
  EXPECT_THAT(range, HasSubstr("t.yaml"));
  EXPECT_THAT(ErrorOf("s:\n  count: 1\n  gain: -1\n"), HasSubstr("s.gain = -1 is not allowed: it must be > 0"));
  EXPECT_THAT(ErrorOf("s:\n  count: 1\n  mode: quick\n"), HasSubstr("s.mode = quick is not allowed: it must be one of: fast, exact"));
  EXPECT_THAT(ErrorOf("s:\n  count: 1\n  loss:\n    type: l1\n"), HasSubstr("one of: huber, cauchy, none"));
  EXPECT_EQ(ErrorOf("s:\n  count: 1\n"), "");
}

TEST(OptionTable, DescribeListsEveryOptionWithItsDefaultUnitAndAllowedValues) {
  std::vector<OptionRow> rows;
  DescribeOptions<TestOptions>("s", &rows);
  ASSERT_EQ(rows.size(), 5u);  // the subsection's two options in place of it
  EXPECT_EQ(rows[0].key, "s.gain");
  EXPECT_EQ(rows[0].default_value, "2");
  EXPECT_EQ(rows[0].unit, "m");
  EXPECT_EQ(rows[0].allowed, "> 0");
  EXPECT_EQ(rows[1].default_value, "(required)");
  EXPECT_EQ(rows[2].allowed, "one of: fast, exact");
  EXPECT_EQ(rows[3].key, "s.loss.type");
  EXPECT_EQ(rows[4].default_value, "3");
}

TEST(OptionTable, TheSolverEnumRefusesAnUnknownLinearSolverNamingTheAllowedOnes) {
  estimator::SolverOptions o;
  try {
    LoadOptions(Config::FromString("solver:\n  linear_solver: cholmod\n", "c.yaml"), "solver", &o);
    FAIL() << "an unknown linear solver was accepted";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("dense_normal_cholesky, dense_qr, dense_schur, sparse_normal_cholesky"));
  }
}

}  // namespace
}  // namespace clic
