#include <gtest/gtest.h>

#include "armd/runtime/learned_params.hpp"
#include "armd/runtime/yaml_reader.hpp"
#include "../support/test_util.hpp"

namespace armd {
namespace {

using test::TempDir;

AdaptiveController trainedController() {
  ControllerSettings s;
  AdaptiveController c;
  EXPECT_TRUE(c.configure(s));
  Vec9 a;
  a << 1.01, 0.02, 0.97, -0.001, 0.002, 0.003, 0.0004, -3.1, 0.2191234567890123;
  c.setAHat(a);
  for (int i = 0; i < 2; ++i)
    for (int n = 0; n < c.rbf(i).nodeCount(); ++n) c.rbf(i).setCoefficient(n, 0.01 * (n - 20) + i * 1e-7);
  c.hinge(1).set(0.25, -0.125);
  return c;
}

std::string errorOf(const std::string& path) {
  try {
    loadLearnedParams(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(LearnedParams, RoundTripIsExact) {
  TempDir dir;
  const AdaptiveController c = trainedController();
  saveLearnedParams(dir / "p.yaml", captureLearnedParams(c, "config/x.yaml", 600.0));
  const LearnedParams p = loadLearnedParams(dir / "p.yaml");
  EXPECT_EQ(p.a_hat, c.aHat());
  EXPECT_EQ(p.source_config, "config/x.yaml");
  EXPECT_EQ(p.trained_s, 600.0);
  AdaptiveController d;
  ASSERT_TRUE(d.configure(ControllerSettings{}));
  applyLearnedParams(p, dir / "p.yaml", &d);
  for (int i = 0; i < 2; ++i)
    for (int n = 0; n < d.rbf(i).nodeCount(); ++n) EXPECT_EQ(d.rbf(i).coefficient(n), c.rbf(i).coefficient(n));
  EXPECT_EQ(d.hinge(1).negative(), -0.125);
  EXPECT_FALSE(test::exists(dir / "p.yaml.tmp." + std::to_string(::getpid())));
}

TEST(LearnedParams, TruncatedCorruptOrMismatchedFilesAreRejectedWithFileAndKey) {
  TempDir dir;
  const std::string good = learnedParamsToYaml(captureLearnedParams(trainedController(), "c.yaml", 1.0));
  // Truncated in the middle of joint 2's coefficients.
  test::writeFile(dir / "t.yaml", good.substr(0, good.rfind("rbf_coefficients_nm") + 40));
  std::string err = errorOf(dir / "t.yaml");
  EXPECT_NE(err.find(dir / "t.yaml"), std::string::npos) << err;
  EXPECT_FALSE(err.empty());
  // Truncated before joint 2.
  test::writeFile(dir / "t2.yaml", good.substr(0, good.find("joint2")));
  err = errorOf(dir / "t2.yaml");
  EXPECT_NE(err.find("joint2: missing"), std::string::npos) << err;
  // Wrong dimension.
  std::string bad = good;
  bad.replace(bad.find("parameters: 9"), 13, "parameters: 8");
  test::writeFile(dir / "d.yaml", bad);
  err = errorOf(dir / "d.yaml");
  EXPECT_NE(err.find("parameters: expected 9 parameters"), std::string::npos) << err;
  // Wrong format version.
  bad = good;
  bad.replace(bad.find("armd_learned_params: 1"), 22, "armd_learned_params: 7");
  test::writeFile(dir / "v.yaml", bad);
  EXPECT_NE(errorOf(dir / "v.yaml").find("format 7 is not supported"), std::string::npos);
  // Non-finite value.
  bad = good;
  bad.replace(bad.find("a_hat: [") + 8, 0, ".nan, ");
  test::writeFile(dir / "n.yaml", bad);
  EXPECT_NE(errorOf(dir / "n.yaml").find("a_hat"), std::string::npos);
  // An integer beyond int (found by fuzz_learned_params: converting it was undefined).
  bad = good;
  bad.replace(bad.find("joints: 2"), 9, "joints: 33333333329");
  test::writeFile(dir / "i.yaml", bad);
  EXPECT_NE(errorOf(dir / "i.yaml").find(":7: joints: integer out of range"), std::string::npos) << errorOf(dir / "i.yaml");
  // Not a learned-parameter file at all.
  test::writeFile(dir / "x.yaml", "run: {rate_hz: 3000}\n");
  EXPECT_NE(errorOf(dir / "x.yaml").find("not an armd learned-parameter file"), std::string::npos);
  // A lattice that differs from the controller's.
  const LearnedParams p = loadLearnedParams([&] {
    test::writeFile(dir / "g.yaml", good);
    return dir / "g.yaml";
  }());
  ControllerSettings other;
  other.rbf[0].h = 20.0;
  AdaptiveController c;
  ASSERT_TRUE(c.configure(other));
  try {
    applyLearnedParams(p, dir / "g.yaml", &c);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("joint1: RBF lattice"), std::string::npos) << e.what();
  }
  EXPECT_EQ(c.aHat(), Vec9::Zero());  // nothing installed
}

// estimator.torque_scale's JR3 calibration (issue 28 item 6) rides beside the friction:
// absent is uncalibrated (a file from before it loads), present round-trips, out of range
// or malformed is refused naming the file, line and key.
TEST(LearnedParams, TorqueScaleRoundTripsAndABadOneIsRefusedWithFileAndKey) {
  TempDir dir;
  LearnedParams p = captureLearnedParams(trainedController(), "c.yaml", 1.0);
  const std::string uncalibrated = learnedParamsToYaml(p);
  EXPECT_EQ(uncalibrated.find("torque_scale"), std::string::npos);
  test::writeFile(dir / "u.yaml", uncalibrated);
  EXPECT_FALSE(loadLearnedParams(dir / "u.yaml").torque_scale_calibrated);
  p.torque_scale_calibrated = true;
  p.torque_scale = Vec2(1.0512345678901234, 0.9187654321);
  const std::string good = learnedParamsToYaml(p);
  test::writeFile(dir / "c.yaml", good);
  const LearnedParams back = loadLearnedParams(dir / "c.yaml");
  EXPECT_TRUE(back.torque_scale_calibrated);
  EXPECT_EQ(back.torque_scale, p.torque_scale);
  for (const std::string& value : {"[3.0, 1.0]", "[1.0]", "[0.1, 1.0]", "[.nan, 1.0]", "1.05"}) {
    std::string bad = good;
    const auto at = bad.find("torque_scale: [");
    bad.replace(at + 14, bad.find(']', at) + 1 - (at + 14), value);
    test::writeFile(dir / "b.yaml", bad);
    const std::string err = errorOf(dir / "b.yaml");
    EXPECT_NE(err.find(dir / "b.yaml"), std::string::npos) << value << ": " << err;
    EXPECT_NE(err.find("torque_scale"), std::string::npos) << value << ": " << err;
  }
}

}  // namespace
}  // namespace armd
