#include <gtest/gtest.h>

#include <cmath>

#include "armd/core/rbf_network.hpp"

namespace armd {
namespace {

RbfNetwork makeNet(double h = 10.0, int k_min = -5, int k_max = 5) {
  RbfNetwork net;
  EXPECT_TRUE(net.configure(RbfLattice{h, k_min, k_max}));
  return net;
}

TEST(RbfNetwork, RejectsLatticesThatDoNotFit) {
  RbfNetwork net;
  EXPECT_FALSE(net.configure(RbfLattice{0.0, -1, 1}));
  EXPECT_FALSE(net.configure(RbfLattice{10.0, 3, 2}));
  EXPECT_FALSE(net.configure(RbfLattice{10.0, -200, 200}));
  EXPECT_TRUE(net.configure(RbfLattice{100.0, -100, 100}));  // Table A.2's 201 nodes fit
}

TEST(RbfNetwork, InterpolatesLinearlyBetweenNodeCentres) {
  RbfNetwork net = makeNet();
  for (int n = 0; n < net.nodeCount(); ++n) net.setCoefficient(n, (n - 5) * (n - 5) * 0.1);  // c_k = 0.1 k^2
  // At node centres the output is the coefficient; in between it is linear (hat basis).
  EXPECT_DOUBLE_EQ(net.evaluate(0.3), 0.9);
  EXPECT_DOUBLE_EQ(net.evaluate(-0.2), 0.4);
  EXPECT_NEAR(net.evaluate(0.125), 0.75 * 0.1 + 0.25 * 0.4, 1e-15);
  EXPECT_NEAR(net.evaluate(-0.37), 0.3 * 0.9 + 0.7 * 1.6, 1e-12);
  // Saturated to the edge node outside the lattice (no out-of-bounds access).
  EXPECT_DOUBLE_EQ(net.evaluate(7.0), 2.5);
  EXPECT_DOUBLE_EQ(net.evaluate(-7.0), 2.5);
  EXPECT_DOUBLE_EQ(net.evaluate(std::nan("")), 2.5);
}

TEST(RbfNetwork, AdaptUpdatesOnlyTheTwoActiveNodesWithTheTrapezoidalRule) {
  RbfNetwork net = makeNet();
  const double gamma = 100.0, dt = 0.001, s = 0.02;
  net.adapt(0.125, s, gamma, dt);  // nodes 1 (w 0.75) and 2 (w 0.25), k = 1, 2
  // First step: previous rate is zero, so c += dt/2 * rate.
  EXPECT_NEAR(net.coefficient(6), 0.5 * dt * (-gamma * 0.75 * s), 1e-15);
  EXPECT_NEAR(net.coefficient(7), 0.5 * dt * (-gamma * 0.25 * s), 1e-15);
  for (int n = 0; n < net.nodeCount(); ++n) {
    if (n != 6 && n != 7) {
      EXPECT_EQ(net.coefficient(n), 0.0);
    }
  }
  // Second step at another node: the previous rate's half lands on the old nodes.
  net.adapt(-0.3, s, gamma, dt);  // node k = -3 only (index 2)
  EXPECT_NEAR(net.coefficient(6), dt * (-gamma * 0.75 * s), 1e-15);
  EXPECT_NEAR(net.coefficient(2), 0.5 * dt * (-gamma * s), 1e-15);
  EXPECT_EQ(net.outOfRangeVisits(), 0u);
}

TEST(RbfNetwork, LearnsAStaticMapByGradientDescent) {
  // Drive s_delta = f_hat(v) - f(v): the gradient law (2-30) then converges to the map.
  RbfNetwork net = makeNet(10.0, -10, 10);
  auto truth = [](double v) { return 0.3 * v + 0.1 * v * v * v; };
  double v = -1.0;
  for (int n = 0; n < 400000; ++n) {
    v += 0.0007;
    if (v > 1.0) v = -1.0;
    net.adapt(v, net.evaluate(v) - truth(v), 50.0, 0.01);
  }
  for (double x = -0.95; x <= 0.95; x += 0.01) {
    // Linear interpolation error of the cubic between nodes spaced 0.1 is below 1e-3.
    EXPECT_NEAR(net.evaluate(x), truth(x), 2e-3) << x;
  }
}

TEST(RbfNetwork, CountsOutOfRangeVisitsAndSaturates) {
  RbfNetwork net = makeNet();  // h = 10, nodes k = -5..5 (index 0..10): |v| <= 0.5 rad/s
  const int edge = net.nodeCount() - 1;
  // 0.9 rad/s is x = 9, saturated to k = 5: the edge node takes the whole rate
  // -gamma g s = -10 with g = 1, half of it in this first trapezoidal step: -0.05.
  net.adapt(0.9, 1.0, 10.0, 0.01);
  EXPECT_EQ(net.outOfRangeVisits(), 1u);
  EXPECT_DOUBLE_EQ(net.coefficient(edge), -0.05);
  net.resetIntegrator();
  net.adapt(-2.0, 1.0, 10.0, 0.01);  // the other edge, k = -5
  EXPECT_EQ(net.outOfRangeVisits(), 2u);
  EXPECT_DOUBLE_EQ(net.coefficient(0), -0.05);
  EXPECT_DOUBLE_EQ(net.coefficient(edge), -0.05);  // the reset dropped the previous rate
  for (int n = 1; n < edge; ++n) EXPECT_EQ(net.coefficient(n), 0.0) << n;
  // Inside the lattice: not counted.
  net.resetIntegrator();
  net.adapt(0.45, 1.0, 10.0, 0.01);  // x = 4.5: nodes k = 4 and 5, weight 0.5 each
  EXPECT_EQ(net.outOfRangeVisits(), 2u);
  EXPECT_DOUBLE_EQ(net.coefficient(edge - 1), -0.025);
  EXPECT_DOUBLE_EQ(net.coefficient(edge), -0.075);
  EXPECT_DOUBLE_EQ(net.evaluate(0.9), net.coefficient(edge));  // evaluated saturated as well
  EXPECT_DOUBLE_EQ(net.evaluate(-2.0), net.coefficient(0));
}

}  // namespace
}  // namespace armd
