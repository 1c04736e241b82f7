#include "clic/common/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace clic {
namespace {

using ::testing::HasSubstr;

class RecordingSink : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override { lines.emplace_back(level, std::string(message)); }
  std::vector<std::pair<LogLevel, std::string>> lines;
};

/// The message of the ConfigError thrown by f ("" if none).
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kYaml = R"(
estimator:
  eta: 6
  window_s: 0.1
  gyro_noise: 1e-3
  use_loop: true
  max_iterations: 10
  name: /clic/estimator
  weights: [1, 2.5, 3]
lidars:
  - topic: /velodyne_points
    type: velodyne
    T_imu_lidar: [1, 0, 0, 0.1,
                  0, 1, 0, 0.2,
                  0, 0, 1, 0.3,
                  0, 0, 0, 1]
  - topic: /livox/lidar
    type: livox
    T_imu_lidar: [0, -1, 0, 1,  1, 0, 0, 2,  0, 0, 1, 3,  0, 0, 0, 1]
gravity: [0, 0, -9.81]
)";

TEST(Config, GetReturnsTheFileValueOrTheDefault) {
  const Config cfg = Config::FromString(kYaml, "test.yaml");
  EXPECT_EQ(cfg.Source(), "test.yaml");
  EXPECT_DOUBLE_EQ(cfg.Get("estimator.eta", 1.0), 6.0);
  EXPECT_DOUBLE_EQ(cfg.Get("estimator.window_s", 9.0), 0.1);
  EXPECT_DOUBLE_EQ(cfg.Get("estimator.gyro_noise", 9.0), 1e-3);
  EXPECT_TRUE(cfg.Get("estimator.use_loop", false));
  EXPECT_EQ(cfg.Get("estimator.max_iterations", 1), 10);
  EXPECT_EQ(cfg.Get<int64_t>("estimator.max_iterations", 1), 10);
  EXPECT_EQ(cfg.Get("estimator.name", "x"), "/clic/estimator");
  EXPECT_EQ(cfg.Get("estimator.max_iterations", "x"), "10");  // any scalar reads as a string
  EXPECT_EQ(cfg.Get("estimator.weights", std::vector<double>{}), (std::vector<double>{1, 2.5, 3}));
  // Absent keys give the default.
  EXPECT_DOUBLE_EQ(cfg.Get("estimator.absent", 4.5), 4.5);
  EXPECT_EQ(cfg.Get("absent.deep.key", 7), 7);
  EXPECT_EQ(cfg.Get<std::string>("absent_string", "dflt"), "dflt");
  EXPECT_EQ(cfg.Get("absent_list", std::vector<std::string>{"a", "b"}), (std::vector<std::string>{"a", "b"}));
  // A path through a scalar or past the end of a sequence is absent.
  EXPECT_EQ(cfg.Get("estimator.eta.sub", 3), 3);
  EXPECT_EQ(cfg.Get("lidars.5.topic", "none"), "none");
  EXPECT_TRUE(cfg.Has("estimator.eta"));
  EXPECT_FALSE(cfg.Has("estimator.nope"));
}

TEST(Config, RequireThrowsNamingTheKeyAndTheFile) {
  const Config cfg = Config::FromString("imu:\n  topic: /imu\n  rate_hz: 200\n", "my_config.yaml");
  EXPECT_EQ(cfg.Require<std::string>("imu.topic"), "/imu");
  EXPECT_EQ(cfg.Require<int>("imu.rate_hz"), 200);
  const std::string msg = ErrorOf([&] { cfg.Require<double>("imu.noise.acc"); });
  EXPECT_EQ(msg, "missing required key 'imu.noise.acc' in my_config.yaml");
  // A near unread key is pointed out.
  const Config typo = Config::FromString("imu:\n  topik: /imu\n", "t.yaml");
  EXPECT_THAT(ErrorOf([&] { typo.Require<std::string>("imu.topic"); }),
              HasSubstr("missing required key 'imu.topic' in t.yaml (found 'imu.topik' -- a typo?)"));
}

TEST(Config, NestedAndSequencePaths) {
  const Config cfg = Config::FromString(kYaml, "test.yaml");
  ASSERT_EQ(cfg.Size("lidars"), 2u);
  EXPECT_EQ(cfg.Size("absent"), 0u);
  EXPECT_EQ(cfg.Require<std::string>("lidars.0.topic"), "/velodyne_points");
  EXPECT_EQ(cfg.Require<std::string>("lidars.1.topic"), "/livox/lidar");
  EXPECT_EQ(cfg.Size("estimator.weights"), 3u);
  EXPECT_DOUBLE_EQ(cfg.Require<double>("estimator.weights.1"), 2.5);
  const Eigen::Matrix4d T = cfg.Require<Eigen::Matrix4d>("lidars.1.T_imu_lidar");
  Eigen::Matrix4d expected;
  expected << 0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1;
  EXPECT_EQ(T, expected);
  EXPECT_THAT(ErrorOf([&] { cfg.Size("estimator.eta"); }), HasSubstr("expected a sequence"));
}

TEST(Config, ParsesVector3dAndRowMajorMatrix4d) {
  const Config cfg = Config::FromString(kYaml + std::string("T_rows:\n  - [1, 0, 0, 5]\n  - [0, 1, 0, 6]\n"
                                                            "  - [0, 0, 1, 7]\n  - [0, 0, 0, 1]\n"),
                                        "test.yaml");
  EXPECT_EQ(cfg.Require<Eigen::Vector3d>("gravity"), Eigen::Vector3d(0, 0, -9.81));
  const Eigen::Matrix4d T = cfg.Require<Eigen::Matrix4d>("lidars.0.T_imu_lidar");
  EXPECT_EQ((T.topLeftCorner<3, 3>()), Eigen::Matrix3d::Identity());
  EXPECT_EQ((T.topRightCorner<3, 1>()), Eigen::Vector3d(0.1, 0.2, 0.3));  // row-major: translation is the 4th column
  EXPECT_EQ(T.row(3), Eigen::RowVector4d(0, 0, 0, 1));
  const Eigen::Matrix4d R = cfg.Require<Eigen::Matrix4d>("T_rows");  // Kalibr-style 4 rows of 4
  EXPECT_EQ((R.topRightCorner<3, 1>()), Eigen::Vector3d(5, 6, 7));
  EXPECT_EQ(cfg.Get("absent_T", Eigen::Matrix4d::Identity().eval()), Eigen::Matrix4d::Identity());
}

TEST(Config, ParsesNumberAndBoolForms) {
  const Config cfg = Config::FromString(
      "a: 1e-3\nb: -2.5E+2\nc: +7\nd: .inf\ne: -.inf\nf: True\ng: FALSE\nh: 6\ni: -9000000000\nj: '42'\n", "n.yaml");
  EXPECT_DOUBLE_EQ(cfg.Require<double>("a"), 1e-3);
  EXPECT_DOUBLE_EQ(cfg.Require<double>("b"), -250.0);
  EXPECT_EQ(cfg.Require<int>("c"), 7);
  EXPECT_TRUE(std::isinf(cfg.Require<double>("d")) && cfg.Require<double>("d") > 0);
  EXPECT_TRUE(std::isinf(cfg.Require<double>("e")) && cfg.Require<double>("e") < 0);
  EXPECT_TRUE(cfg.Require<bool>("f"));
  EXPECT_FALSE(cfg.Require<bool>("g"));
  EXPECT_DOUBLE_EQ(cfg.Require<double>("h"), 6.0);  // an integer is a valid double
  EXPECT_EQ(cfg.Require<int64_t>("i"), -9000000000LL);
  EXPECT_EQ(cfg.Require<std::string>("j"), "42");
  EXPECT_EQ(cfg.Require<int>("j"), 42);  // quoting does not change how a value is read
}

TEST(Config, WrongTypesThrowNamingKeyTypeAndFile) {
  const Config cfg = Config::FromString(
      "est:\n  eta: abc\n  n: 3.5\n  big: 3000000000\n  flag: yes\n  empty:\n  map: {a: 1}\n"
      "  list: [1, x, 3]\n  v2: [1, 2]\n"
      "T15: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0]\n"
      "Tbad: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 2, 1]\n"
      "Trow: [[1, 0, 0, 0], [0, 1, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
      "types.yaml");
  EXPECT_EQ(ErrorOf([&] { cfg.Get("est.eta", 1.0); }),
            "key 'est.eta' in types.yaml (line 2): expected double, got 'abc'");
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.n", 1); }), HasSubstr("key 'est.n' in types.yaml (line 3): expected int"));
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.big", 1); }), HasSubstr("expected int, got '3000000000'"));
  EXPECT_EQ(cfg.Get<int64_t>("est.big", 1), 3000000000LL);
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.flag", false); }), HasSubstr("expected bool (true/false), got 'yes'"));
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.empty", 2.0); }), HasSubstr("key 'est.empty' in types.yaml"));
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.empty", 2.0); }), HasSubstr("got null"));
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.map", "s"); }), HasSubstr("expected string, got a map"));
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.eta", std::vector<double>{}); }), HasSubstr("expected list of doubles"));
  EXPECT_THAT(ErrorOf([&] { cfg.Get("est.list", std::vector<int>{}); }), HasSubstr("element 1 is 'x'"));
  EXPECT_THAT(ErrorOf([&] { cfg.Require<Eigen::Vector3d>("est.v2"); }),
              HasSubstr("expected 3-vector (sequence of 3 numbers), got a sequence of 2 elements"));
  const std::string t15 = ErrorOf([&] { cfg.Require<Eigen::Matrix4d>("T15"); });
  EXPECT_THAT(t15, HasSubstr("key 'T15' in types.yaml"));
  EXPECT_THAT(t15, HasSubstr("expected 4x4 transform"));
  EXPECT_THAT(t15, HasSubstr("got a sequence of 15 elements"));
  EXPECT_THAT(ErrorOf([&] { cfg.Require<Eigen::Matrix4d>("Tbad"); }), HasSubstr("not [0, 0, 0, 1]"));
  EXPECT_THAT(ErrorOf([&] { cfg.Require<Eigen::Matrix4d>("Trow"); }), HasSubstr("row 1 has 3 elements"));
  // A wrong type never falls back to the default, also with Get.
  EXPECT_THROW(cfg.Get("est.eta", 6.0), ConfigError);
}

TEST(Config, OverridesReplaceCreateAndAppend) {
  Config cfg = Config::FromString(kYaml, "test.yaml");
  cfg.ApplyOverrides({"estimator.eta=8.5", "estimator.new_key=3", "lidars.1.topic=/points", "gravity=[1, 2, 3]",
                      "new.section.list=[4,5]", "lidars.2.topic=/third", "estimator.name=", "sensors.0.id=7",
                      "estimator.use_loop=false", "estimator.weights.0=9"});
  EXPECT_DOUBLE_EQ(cfg.Require<double>("estimator.eta"), 8.5);
  EXPECT_EQ(cfg.Require<int>("estimator.new_key"), 3);
  EXPECT_EQ(cfg.Require<std::string>("lidars.1.topic"), "/points");
  EXPECT_EQ(cfg.Require<std::string>("lidars.1.type"), "livox");  // siblings are kept
  EXPECT_EQ(cfg.Require<Eigen::Vector3d>("gravity"), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(cfg.Require<std::vector<int>>("new.section.list"), (std::vector<int>{4, 5}));
  EXPECT_EQ(cfg.Size("lidars"), 3u);
  EXPECT_EQ(cfg.Require<std::string>("lidars.2.topic"), "/third");
  EXPECT_EQ(cfg.Require<std::string>("estimator.name"), "");
  EXPECT_EQ(cfg.Size("sensors"), 1u);
  EXPECT_EQ(cfg.Require<int>("sensors.0.id"), 7);
  EXPECT_FALSE(cfg.Require<bool>("estimator.use_loop"));
  EXPECT_EQ(cfg.Require<std::vector<double>>("estimator.weights"), (std::vector<double>{9, 2.5, 3}));
  // A wrong-typed override is reported as coming from the override.
  cfg.ApplyOverrides({"estimator.window_s=abc"});
  EXPECT_THAT(ErrorOf([&] { cfg.Get("estimator.window_s", 0.0); }),
              HasSubstr("in test.yaml (set by override 'estimator.window_s=abc'): expected double, got 'abc'"));
}

TEST(Config, MalformedOverridesThrow) {
  Config cfg = Config::FromString(kYaml, "test.yaml");
  EXPECT_THAT(ErrorOf([&] { cfg.ApplyOverrides({"estimator.eta"}); }),
              HasSubstr("malformed override 'estimator.eta' for test.yaml"));
  EXPECT_THROW(cfg.ApplyOverrides({"=5"}), ConfigError);
  EXPECT_THROW(cfg.ApplyOverrides({"estimator..eta=5"}), ConfigError);
  EXPECT_THAT(ErrorOf([&] { cfg.ApplyOverrides({"lidars.7.topic=/x"}); }), HasSubstr("past the end of 'lidars'"));
  EXPECT_THAT(ErrorOf([&] { cfg.ApplyOverrides({"lidars.first.topic=/x"}); }), HasSubstr("is not an index"));
  EXPECT_THAT(ErrorOf([&] { cfg.ApplyOverrides({"estimator.eta.x=1"}); }),
              HasSubstr("'estimator.eta' is a value"));
  EXPECT_THAT(ErrorOf([&] { cfg.ApplyOverrides({"estimator.weights=[1, 2"}); }),
              HasSubstr("cannot parse the value of override"));
  EXPECT_DOUBLE_EQ(cfg.Require<double>("estimator.eta"), 6.0);  // the document is unchanged
}

TEST(Config, UnusedKeysListsExactlyTheUnreadLeaves) {
  Config cfg = Config::FromString(R"(
estimator:
  eta: 6
  etta: 7
  weights: [1, 2]
  loop: {}
lidars:
  - topik: /velodyne_points
    T_imu_lidar: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
  - topic: /livox
    extra: {a: 1, b: [1, 2]}
imu:
  topic: /imu
)",
                                  "u.yaml");
  cfg.ApplyOverrides({"estimator.unread_override=1", "imu.topic=/imu2"});
  cfg.Get("estimator.eta", 0.0);
  cfg.Get("estimator.weights", std::vector<double>{});
  for (size_t i = 0; i < cfg.Size("lidars"); ++i) {
    cfg.Get("lidars." + std::to_string(i) + ".topic", "/points");
    cfg.Get("lidars." + std::to_string(i) + ".T_imu_lidar", Eigen::Matrix4d::Identity().eval());
  }
  cfg.Has("imu");  // a map: its leaves are not covered
  EXPECT_EQ(cfg.UnusedKeys(), (std::vector<std::string>{"estimator.etta", "estimator.loop", "estimator.unread_override",
                                                         "imu.topic", "lidars.0.topik", "lidars.1.extra.a",
                                                         "lidars.1.extra.b"}));
  cfg.Has("estimator.loop");
  cfg.Get("imu.topic", "");
  cfg.Get("lidars.1.extra.b.0", 0);  // an element read covers its list
  EXPECT_EQ(cfg.UnusedKeys(), (std::vector<std::string>{"estimator.etta", "estimator.unread_override",
                                                         "lidars.0.topik", "lidars.1.extra.a"}));
}

TEST(Config, WarnUnusedLogsEachUnusedKeyOnce) {
  const Config cfg = Config::FromString("a:\n  used: 1\n  typo_key: 2\nlidars:\n  - topik: /x\n", "w.yaml");
  cfg.Get("a.used", 0);
  cfg.Get("lidars.0.topic", "/points");
  auto sink = std::make_shared<RecordingSink>();
  const Logger log(sink);
  cfg.WarnUnused(log);
  cfg.WarnUnused(log);  // not repeated
  ASSERT_EQ(sink->lines.size(), 2u);
  EXPECT_EQ(sink->lines[0].first, LogLevel::kWarn);
  EXPECT_EQ(sink->lines[0].second, "config w.yaml: unknown key 'a.typo_key' (ignored) -- a typo?");
  EXPECT_EQ(sink->lines[1].first, LogLevel::kWarn);
  EXPECT_EQ(sink->lines[1].second,
            "config w.yaml: unknown key 'lidars.0.topik' (ignored) -- a typo? Did you mean 'lidars.0.topic'?");
}

TEST(Config, EffectiveYamlRoundTripsWithDefaults) {
  Config cfg = Config::FromString(kYaml, "test.yaml");
  cfg.ApplyOverrides({"estimator.eta=8", "lidars.1.topic=/points"});
  struct Values {
    double eta, window, gyro, absent_d, third;
    bool loop, absent_b;
    int iters, absent_i;
    int64_t absent_l;
    std::string name, topic0, topic1, absent_s, absent_empty, absent_true, absent_num;
    std::vector<double> weights, absent_w;
    std::vector<int> absent_vi;
    std::vector<std::string> absent_vs;
    Eigen::Vector3d gravity, absent_v3;
    Eigen::Matrix4d T0, T1, absent_T;
  };
  Eigen::Matrix4d T_default = Eigen::Matrix4d::Identity();
  T_default.topRightCorner<3, 1>() << 0.1, -2e-7, 1.0 / 3.0;
  const auto read = [&](const Config& c, double k) {  // k scales the defaults: they must not matter on re-read
    Values v;
    v.eta = c.Get("estimator.eta", k);
    v.window = c.Get("estimator.window_s", k);
    v.gyro = c.Get("estimator.gyro_noise", k);
    v.absent_d = c.Get("estimator.absent_double", 0.1 * k);
    v.third = c.Get("estimator.absent_third", 1.0 / (3.0 * k));
    v.loop = c.Get("estimator.use_loop", k < 0);
    v.absent_b = c.Get("estimator.absent_bool", k > 0);
    v.iters = c.Get("estimator.max_iterations", static_cast<int>(k));
    v.absent_i = c.Get("absent.int", static_cast<int>(-5 * k));
    v.absent_l = c.Get<int64_t>("absent.int64", static_cast<int64_t>(k * 1e12));
    v.name = c.Get("estimator.name", "n");
    v.topic0 = c.Get("lidars.0.topic", "t");
    v.topic1 = c.Get("lidars.1.topic", "t");
    v.absent_s = c.Get<std::string>("lidars.1.absent_frame", k > 0 ? "livox frame: #1" : "x");
    v.absent_empty = c.Get<std::string>("absent.empty", k > 0 ? "" : "x");
    v.absent_true = c.Get<std::string>("absent.true_string", k > 0 ? "true" : "x");
    v.absent_num = c.Get<std::string>("absent.num_string", k > 0 ? "1e5" : "x");
    v.weights = c.Get("estimator.weights", std::vector<double>{k});
    v.absent_w = c.Get("absent.weights", std::vector<double>{k, 0.25, -1e-9});
    v.absent_vi = c.Get("absent.ints", std::vector<int>{static_cast<int>(k), 2});
    v.absent_vs = c.Get("absent.strings", std::vector<std::string>{k > 0 ? "a b" : "x", "null", ""});
    v.gravity = c.Get("gravity", Eigen::Vector3d(k, k, k));
    v.absent_v3 = c.Get("absent.v3", Eigen::Vector3d(k, 0.5, 1e300));
    v.T0 = c.Get("lidars.0.T_imu_lidar", Eigen::Matrix4d::Zero().eval());
    v.T1 = c.Get("lidars.1.T_imu_lidar", Eigen::Matrix4d::Zero().eval());
    v.absent_T = c.Get("lidars.1.T_absent", k > 0 ? T_default : Eigen::Matrix4d::Zero().eval());
    return v;
  };
  const Values a = read(cfg, 1.0);
  const std::string yaml = cfg.EffectiveYaml();
  SCOPED_TRACE(yaml);
  const Config back = Config::FromString(yaml, "config_used.yaml");
  const Values b = read(back, -2.0);
  EXPECT_EQ(a.eta, 8.0);
  EXPECT_EQ(a.topic1, "/points");
  EXPECT_EQ(a.eta, b.eta);
  EXPECT_EQ(a.window, b.window);
  EXPECT_EQ(a.gyro, b.gyro);
  EXPECT_EQ(a.absent_d, b.absent_d);
  EXPECT_EQ(a.third, b.third);  // shortest exact representation of doubles
  EXPECT_EQ(a.loop, b.loop);
  EXPECT_EQ(a.absent_b, b.absent_b);
  EXPECT_EQ(a.iters, b.iters);
  EXPECT_EQ(a.absent_i, b.absent_i);
  EXPECT_EQ(a.absent_l, b.absent_l);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.topic0, b.topic0);
  EXPECT_EQ(a.topic1, b.topic1);
  EXPECT_EQ(a.absent_s, b.absent_s);
  EXPECT_EQ(a.absent_empty, b.absent_empty);
  EXPECT_EQ(a.absent_true, b.absent_true);
  EXPECT_EQ(a.absent_num, b.absent_num);
  EXPECT_EQ(a.weights, b.weights);
  EXPECT_EQ(a.absent_w, b.absent_w);
  EXPECT_EQ(a.absent_vi, b.absent_vi);
  EXPECT_EQ(a.absent_vs, b.absent_vs);
  EXPECT_EQ(a.gravity, b.gravity);
  EXPECT_EQ(a.absent_v3, b.absent_v3);
  EXPECT_EQ(a.T0, b.T0);
  EXPECT_EQ(a.T1, b.T1);
  EXPECT_EQ(a.absent_T, b.absent_T);
  EXPECT_EQ(a.absent_T, T_default);
  // Nothing but what was read is in it, so re-reading the same keys leaves nothing unused,
  // while the original's unread keys are listed as comments.
  EXPECT_EQ(back.UnusedKeys(), std::vector<std::string>{});
  EXPECT_EQ(cfg.UnusedKeys(), (std::vector<std::string>{"lidars.0.type", "lidars.1.type"}));
  EXPECT_THAT(yaml, HasSubstr("# unused key (ignored): lidars.0.type\n"));
  // String defaults that other YAML readers would take for a bool or a number stay quoted.
  EXPECT_THAT(yaml, HasSubstr("true_string: \"true\"\n"));
  EXPECT_THAT(yaml, HasSubstr("num_string: \"1e5\"\n"));
  EXPECT_EQ(back.EffectiveYaml().substr(back.EffectiveYaml().find('\n')),
            yaml.substr(yaml.find('\n'), yaml.find("# unused") - yaml.find('\n')));  // a fixed point
}

TEST(Config, EffectiveYamlKeepsTheFileOrderWithDefaultsAfter) {
  const Config cfg = Config::FromString("b:\n  y: 1\n  x: 2\na: 0.5\n", "o.yaml");
  cfg.Get("a", 0.0);
  cfg.Get("b.new", 3.0);
  cfg.Get("b.x", 0);
  cfg.Get("b.y", 0);
  cfg.Get("c.flag", true);
  cfg.Get("c.list", std::vector<int>{1, 2});
  const std::string yaml = cfg.EffectiveYaml();
  EXPECT_EQ(yaml.substr(yaml.find('\n') + 1), "b:\n  y: 1\n  x: 2\n  new: 3.0\na: 0.5\nc:\n  flag: true\n  list: [1, 2]\n");
  const std::string empty = Config::FromString("", "e.yaml").EffectiveYaml();
  EXPECT_EQ(empty.substr(empty.find('\n') + 1), "{}\n");
}

TEST(Config, MissingFileAndSyntaxErrorsAreClear) {
  EXPECT_THAT(ErrorOf([] { Config::FromFile("/nonexistent/dir/clic.yaml"); }),
              HasSubstr("cannot open config file '/nonexistent/dir/clic.yaml'"));
  EXPECT_THAT(ErrorOf([] { Config::FromFile("/tmp"); }), HasSubstr("is a directory"));
  const std::string syntax = ErrorOf([] { Config::FromString("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml"); });
  EXPECT_THAT(syntax, HasSubstr("cannot parse config bad.yaml: YAML error at line"));
  EXPECT_THAT(ErrorOf([] { Config::FromString("a:\n  b: 1\n   c: 2\n", "bad2.yaml"); }),
              HasSubstr("bad2.yaml: YAML error at line 3"));
  EXPECT_THAT(ErrorOf([] { Config::FromString("- 1\n- 2\n", "seq.yaml"); }), HasSubstr("top level must be a map"));
  EXPECT_THAT(ErrorOf([] { Config::FromString("a: 1\nb: 2\na: 3\n", "dup.yaml"); }),
              HasSubstr("config dup.yaml (line 3): duplicate key 'a'"));
  EXPECT_THAT(ErrorOf([] { Config::FromString("a:\n  b.c: 1\n", "dot.yaml"); }), HasSubstr("'a.b.c'"));
  EXPECT_EQ(Config::FromString("", "empty.yaml").UnusedKeys(), std::vector<std::string>{});
}

TEST(Config, FromFileAndSaveEffective) {
  const std::string dir = ::testing::TempDir() + "clic_config_test_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/in.yaml";
  std::ofstream(path) << "estimator:\n  eta: 6\n";
  const Config cfg = Config::FromFile(path);
  EXPECT_EQ(cfg.Source(), path);
  EXPECT_EQ(cfg.Get("estimator.eta", 0.0), 6.0);
  EXPECT_EQ(cfg.Get("estimator.lambda", 0.25), 0.25);
  EXPECT_THAT(ErrorOf([&] { cfg.Require<int>("estimator.iters"); }), HasSubstr("in " + path));
  cfg.SaveEffective(dir + "/config_used.yaml");
  const Config back = Config::FromFile(dir + "/config_used.yaml");
  EXPECT_EQ(back.Require<double>("estimator.eta"), 6.0);
  EXPECT_EQ(back.Require<double>("estimator.lambda"), 0.25);
  EXPECT_THROW(cfg.SaveEffective(dir + "/no/such/dir/x.yaml"), ConfigError);
  std::filesystem::remove_all(dir);
}

TEST(Config, ABaseFileGivesTheKeysTheFileDoesNotSet) {
  const std::string dir = ::testing::TempDir() + "clic_config_base_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir + "/setup");
  std::ofstream(dir + "/root.yaml") << "solver:\n  rounds: 1\n  tol: 1e-4\nlidars:\n  - topic: /a\n";
  std::ofstream(dir + "/mid.yaml") << "base: root.yaml\nsolver:\n  tol: 1e-3\nvisual:\n  sigma: 2\n";
  std::ofstream(dir + "/setup/top.yaml") << "base: ../mid.yaml\nsolver:\n  threads: 2\nlidars:\n  - topic: /b\n  - topic: /c\n";
  const Config cfg = Config::FromFile(dir + "/setup/top.yaml");
  EXPECT_EQ(cfg.Get("solver.rounds", 0), 1);        // from the root
  EXPECT_EQ(cfg.Get("solver.tol", 0.0), 1e-3);      // the middle file over the root
  EXPECT_EQ(cfg.Get("solver.threads", 0), 2);       // the file itself
  EXPECT_EQ(cfg.Get("visual.sigma", 0.0), 2.0);
  ASSERT_EQ(cfg.Size("lidars"), 2u);                // a sequence is replaced, not merged
  EXPECT_EQ(cfg.Get<std::string>("lidars.0.topic", ""), "/b");
  EXPECT_EQ(cfg.Get<std::string>("lidars.1.topic", ""), "/c");
  EXPECT_TRUE(cfg.UnusedKeys().empty()) << "base is no unknown key";
  EXPECT_EQ(cfg.EffectiveYaml().find("base:"), std::string::npos) << cfg.EffectiveYaml();
  // A loop of bases and a missing base are errors naming the file.
  std::ofstream(dir + "/loop_a.yaml") << "base: loop_b.yaml\n";
  std::ofstream(dir + "/loop_b.yaml") << "base: loop_a.yaml\n";
  EXPECT_THAT(ErrorOf([&] { Config::FromFile(dir + "/loop_a.yaml"); }), HasSubstr("loops"));
  std::ofstream(dir + "/orphan.yaml") << "base: nowhere.yaml\n";
  EXPECT_THAT(ErrorOf([&] { Config::FromFile(dir + "/orphan.yaml"); }), HasSubstr("nowhere.yaml"));
  std::filesystem::remove_all(dir);
}

TEST(Config, CopiesShareTheBookkeeping) {
  const Config cfg = Config::FromString("a: 1\nb: 2\n", "c.yaml");
  const Config copy = cfg;  // e.g. handed to a module by value
  copy.Get("a", 0);
  EXPECT_EQ(cfg.UnusedKeys(), std::vector<std::string>{"b"});
  EXPECT_THAT(cfg.EffectiveYaml(), HasSubstr("a: 1"));
}

}  // namespace
}  // namespace clic
