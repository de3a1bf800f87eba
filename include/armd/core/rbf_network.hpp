// One-dimensional RBF network of hat functions that learns friction as a function of
// joint velocity (2-28)-(2-30), one per joint.
//
// Symbols:
//   h        lattice density [s/rad]; node k is centred at k/h rad/s
//   k_min..k_max  node indices (k_max - k_min + 1 nodes, at most kMaxRbfNodes)
//   c_k      node coefficient [N m]
//   g(x)     hat basis 1 - |x| for |x| < 1, else 0
//   gamma_c  learning gain
#pragma once

#include <array>
#include <cstdint>

namespace armd {

constexpr int kMaxRbfNodes = 256;

struct RbfLattice {
  double h = 10.5;
  int k_min = -20;
  int k_max = 20;
  int nodeCount() const { return k_max - k_min + 1; }
};

class RbfNetwork {
 public:
  // Sizes the lattice and zeroes the coefficients. Returns false if the lattice does not
  // fit (h <= 0, k_max < k_min or more than kMaxRbfNodes nodes).
  bool configure(const RbfLattice& lattice);

  // f(v) = sum_k c_k g(h v - k) (2-29); v is saturated to the lattice edge. noexcept, O(1).
  double evaluate(double velocity_rad_s) const noexcept;

  // One trapezoidal step of dc_k/dt = -gamma_c g(h v - k) s_delta (2-30).
  // A velocity outside the lattice is saturated to the edge node and counted.
  void adapt(double velocity_rad_s, double s_delta, double gamma_c, double dt_s) noexcept;

  // Forget the previous derivative (start of a new adaptation interval).
  void resetIntegrator() noexcept { previous_count_ = 0; }

  const RbfLattice& lattice() const { return lattice_; }
  int nodeCount() const { return lattice_.nodeCount(); }
  double coefficient(int node) const { return coefficients_[node]; }
  void setCoefficient(int node, double value) { coefficients_[node] = value; }
  std::uint64_t outOfRangeVisits() const { return out_of_range_visits_; }
  double minVelocity() const { return lattice_.k_min / lattice_.h; }
  double maxVelocity() const { return lattice_.k_max / lattice_.h; }

  // The hat weights g(h v - k) (2-28) of the (at most two) nodes active at v, saturated
  // to the lattice edge as evaluate() and adapt() do; node is the index from k_min.
  // Public for offline identification (armd identify), which builds its observation
  // matrix from this very basis.
  struct Activation {
    int node[2];
    double weight[2];
    int count;
  };
  Activation activation(double velocity_rad_s) const noexcept;

 private:
  RbfLattice lattice_;
  std::array<double, kMaxRbfNodes> coefficients_{};
  // Previous cycle's nonzero derivatives (at most two nodes), for the trapezoidal rule.
  int previous_node_[2] = {0, 0};
  double previous_rate_[2] = {0.0, 0.0};
  int previous_count_ = 0;
  std::uint64_t out_of_range_visits_ = 0;
};

}  // namespace armd
