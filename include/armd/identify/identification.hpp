// Offline identification of the arm's base parameters and friction from a logged run by
// weighted least squares: Gautier and Khalil's inverse-dynamics method (docs/identify.md).
//
//   positions q --zero-phase low-pass--> q_f --central differences--> dq, ddq
//   observation W(q_f, dq, ddq) = [ Y (A-17) | hats of joint 1 (2-28) | hats of joint 2 |
//                                   hinge B+ B- of joint 1 | of joint 2 ]
//   W's columns and the torque through the same zero-phase low-pass (parallel filtering),
//   then decimated; tau = W x + rho solved by least squares, each joint's rows weighted
//   by 1 / sigma_j, sigma_j from an unweighted first pass; cov(x) = sigma^2 (W^T W)^-1.
//
// Symbols (SI): q [rad], dq [rad/s], ddq [rad/s^2], tau [N m], x = [a1..a9 | c_1,k | c_2,k |
// B1+ B1- B2+ B2-] (a as; c, B [N m]), sigma_j [N m], rate [Hz].
//
// Offline and allocation-tolerant (dynamic Eigen, std::vector): never used in the cycle.
// Links armd_core only; the regressor, the RBF basis and the hinge terms are the
// controller's own code (arm_model.hpp, rbf_network.hpp, hinge_friction.hpp).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "armd/core/hinge_friction.hpp"
#include "armd/core/rbf_network.hpp"
#include "armd/core/sos_filter.hpp"
#include "armd/core/types.hpp"

namespace armd::identify {

// The parametrisation, mirroring the controller's: its lattices and hinge settings.
struct ModelLayout {
  RbfLattice rbf[kJoints];
  HingeSettings hinge;  // hinge.enabled adds B+ and B- per joint

  int rbfColumn(int joint, int node) const;   // column of joint's node (index from k_min)
  int hingeColumn(int joint, int term) const; // term 0 = B+, 1 = B-; -1 without hinge
  int columns() const;
  // With the hinge terms as a Coulomb step (hinge.coulomb_step), each joint's zero-velocity
  // node (k = 0) is held at 0: the hats sum to one (a partition of unity) and B+ / B- to one
  // outside |dq| < band_low, so a constant could otherwise move between the network and the
  // hinge terms, seen only by the few samples inside that band. The hinge terms then carry
  // the step, the network the rest. Band-limited hinge terms (B+ / B- only inside
  // [band_low, band_high]) are not such a sum: there the node is fitted, as the controller
  // learns it.
  bool heldAtZero(int column) const;
  std::string columnName(int column) const;   // "a1", "rbf1_k-3", "hinge2_pos", ...
};

// Zero-phase low-pass (filtfilt): `sos` run forward, then backward, over the signal
// extended at each end by its odd reflection of `pad` samples (the start-up transient
// falls there). Returns x unchanged if it has fewer than 2 samples.
std::vector<double> zeroPhaseFilter(const SosCoefficients& sos, const std::vector<double>& x, int pad);

// dx/dt by central differences, (x[i+1] - x[i-1]) / (2 dt); one-sided at the ends.
std::vector<double> centralDifference(const std::vector<double>& x, double dt_s);

// One column of W over all samples: its joint-1 and joint-2 rows, from the filtered state.
void observationColumn(const ModelLayout& layout, int column, const std::vector<double> q[kJoints],
                       const std::vector<double> dq[kJoints], const std::vector<double> ddq[kJoints],
                       std::vector<double> rows[kJoints]);

// Weighted least squares (Gautier and Khalil).
struct WlsResult {
  Eigen::VectorXd x;               // identified parameters (0 where not identifiable)
  Eigen::VectorXd std_dev;         // sigma_x, NaN where not identifiable
  Eigen::VectorXd rel_std_pct;     // 100 sigma_x / |x|
  std::vector<bool> identifiable;  // false: column zero (not excited) or dependent on the others
  Vec2 sigma_nm = Vec2::Zero();    // sigma_j of the unweighted pass, the rows' weights 1/sigma_j
  double sigma_weighted = 0.0;     // sigma of the weighted residual (about 1)
  int rank = 0;                    // columns solved for
  double condition = 0.0;          // condition number of the weighted, column-scaled W
  Vec2 residual_rms_nm = Vec2::Zero();  // per joint, of the weighted solution
};

// Solves tau = W x. `row_joint[r]` says which joint row r is (0 or 1). Columns whose norm
// is below 1e-12 of the largest, or that column-pivoted QR finds dependent (relative
// threshold 1e-10), are left out and marked not identifiable. False with a message for
// mismatched sizes, fewer rows per joint than columns, or a non-finite entry.
bool weightedLeastSquares(const Eigen::MatrixXd& w, const Eigen::VectorXd& tau, const std::vector<int>& row_joint,
                          WlsResult* result, std::string* error);

// The whole method on one log: the signals at `rate_hz`, per sample whether it is used
// for the fit (training) or for validation.
struct LogSignals {
  double rate_hz = 0.0;
  std::vector<double> q[kJoints];    // measured positions [rad]
  std::vector<double> tau[kJoints];  // torque [N m]
  std::vector<bool> train;           // fit on these samples
  std::vector<bool> validate;        // report the prediction error on these
  // Per sample, its contiguous segment (a new number where the phase or the adaptation gate
  // changes): the filters run within each segment, and 3 / cut-off seconds at both ends of
  // each are left out (the filters' transients). Empty: the whole record is one segment.
  std::vector<int> segment;
  // The torque scale's samples (issue 28 item 6, torque_scale.hpp; empty: none): filtered as
  // the others, W and the torque returned on them (Identification::*_calibrate), with the
  // JR3's joint torque and force beside them through the same low-pass.
  std::vector<bool> calibrate;
  std::vector<double> external_nm[kJoints];  // (J^T f_JR3)_j per sample [N m]
  std::vector<double> force_n;               // |f_JR3| per sample [N]
};

// A segment's samples [begin, end).
struct Segment {
  std::size_t begin = 0, end = 0;
};

// The segments of `log` (LogSignals::segment) that hold a training or validation sample and
// are longer than 2 edge samples: the only ones filtered and fitted.
std::vector<Segment> usableSegments(const LogSignals& log, std::size_t edge);

struct IdentifySettings {
  double cutoff_hz = 10.0;       // the zero-phase low-pass of q, of W's columns and of tau
  double fit_rate_hz = 25.0;     // decimated to about this rate (Gautier: 2.5 x the cut-off)
  // A second pass whose joint-j rows leave out the samples with |dq_j| below this [rad/s]:
  // where a harmonic drive's position ripple (n cycles per output turn) falls inside the
  // cut-off, below 2 pi cutoff_hz / n, it is a disturbance the feedback answers, correlated
  // with q'' and biasing a1, a3 (docs/identify.md). The hat nodes inside that band and the
  // hinge terms keep the first pass's values. 0 = one pass on every sample.
  Vec2 exclude_below_rad_s = Vec2::Zero();
};

struct Identification {
  WlsResult wls;
  int decimation = 1;            // every decimation-th sample is kept
  int segments = 0;              // the segments filtered and fitted (usableSegments)
  int upsampling = 1;            // the log was interpolated by this factor for the regressor (upsampledLog)
  int train_rows[kJoints] = {0, 0};  // decimated training samples of each joint (its rows)
  int validate_rows = 0;             // decimated validation samples (each gives two rows)
  int train_rows_second_pass[kJoints] = {0, 0};  // with an exclusion: the rows of the second pass
  std::vector<bool> fixed_by_first_pass;         // columns the second pass took from the first
  Eigen::MatrixXd w_train;       // W on the decimated training samples (train_rows[0] joint-1 rows, then joint 2's)
  Eigen::VectorXd tau_train;     // the filtered torque there
  Eigen::MatrixXd w_validate;    // W on the decimated validation samples (joint 1 rows, then joint 2)
  Eigen::VectorXd tau_validate;  // the filtered torque there
  std::vector<std::size_t> validate_samples;  // which samples of the log those rows are
  // On the decimated calibration samples (LogSignals::calibrate; joint 1 rows, then joint 2):
  // W and the torque, and, per sample, the filtered J^T f_JR3, |f_JR3| and |dq|.
  Eigen::MatrixXd w_calibrate;
  Eigen::VectorXd tau_calibrate;
  std::vector<std::size_t> calibrate_samples;
  Eigen::VectorXd external_calibrate[kJoints], speed_calibrate[kJoints], force_calibrate;
  Vec2 velocity_min = Vec2::Zero(), velocity_max = Vec2::Zero();  // dq over the training samples
};

// Torque RMS (of W x - tau) per joint over rows stacked as [joint1_rows of joint 1; joint 2].
Vec2 torqueRmsError(const Eigen::MatrixXd& w, const Eigen::VectorXd& tau, const Eigen::VectorXd& x,
                    Eigen::Index joint1_rows);
Vec2 torqueRms(const Eigen::VectorXd& tau, Eigen::Index joint1_rows);

// A log below this rate is interpolated to it before W is formed (upsampledLog).
constexpr double kRegressorRateHz = 1000.0;

// The log at factor x its rate: q and tau by Catmull-Rom cubics through the samples (the
// k-th sample stays at k factor), masks and segments of the sample before. For a log that
// is band-limited (control.csv's filtered decimation): the regressor's nonlinear terms
// (the hinge step, the hats' kinks) then switch within 1 / (factor rate), not a whole log
// period off the torque's band-limited step.
LogSignals upsampledLog(const LogSignals& log, int factor);

// Per segment: filter, differentiate, build W, parallel-filter; then trim each segment's
// ends, decimate and solve. A log below kRegressorRateHz is first upsampled to it. False with a message (sizes that differ, a cut-off not below
// the Nyquist rate, too few training samples).
bool identify(const ModelLayout& layout, const LogSignals& log, const IdentifySettings& settings,
              Identification* out, std::string* error);

}  // namespace armd::identify
