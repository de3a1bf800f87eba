#include "armd/identify/identification.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "armd/core/arm_model.hpp"
#include "armd/core/elliptic_design.hpp"

namespace armd::identify {

int ModelLayout::rbfColumn(int joint, int node) const {
  return kParams + (joint == 0 ? 0 : rbf[0].nodeCount()) + node;
}

int ModelLayout::hingeColumn(int joint, int term) const {
  if (!hinge.enabled) return -1;
  return kParams + rbf[0].nodeCount() + rbf[1].nodeCount() + 2 * joint + term;
}

bool ModelLayout::heldAtZero(int column) const {
  if (!hinge.enabled || !hinge.coulomb_step) return false;
  for (int j = 0; j < kJoints; ++j)
    if (rbf[j].k_min <= 0 && rbf[j].k_max >= 0 && column == rbfColumn(j, -rbf[j].k_min)) return true;
  return false;
}

int ModelLayout::columns() const {
  return kParams + rbf[0].nodeCount() + rbf[1].nodeCount() + (hinge.enabled ? 2 * kJoints : 0);
}

std::string ModelLayout::columnName(int column) const {
  if (column < kParams) return "a" + std::to_string(column + 1);
  int c = column - kParams;
  for (int j = 0; j < kJoints; ++j) {
    if (c < rbf[j].nodeCount()) return "rbf" + std::to_string(j + 1) + "_k" + std::to_string(rbf[j].k_min + c);
    c -= rbf[j].nodeCount();
  }
  return "hinge" + std::to_string(c / 2 + 1) + (c % 2 == 0 ? "_pos" : "_neg");
}

std::vector<double> zeroPhaseFilter(const SosCoefficients& sos, const std::vector<double>& x, int pad) {
  const int n = static_cast<int>(x.size());
  if (n < 2) return x;
  pad = std::clamp(pad, 0, n - 1);
  // Odd reflection about each end point, as SciPy's filtfilt pads.
  std::vector<double> ext(static_cast<std::size_t>(n + 2 * pad));
  for (int i = 0; i < pad; ++i) ext[i] = 2.0 * x[0] - x[pad - i];
  std::copy(x.begin(), x.end(), ext.begin() + pad);
  for (int i = 1; i <= pad; ++i) ext[n + pad - 1 + i] = 2.0 * x[n - 1] - x[n - 1 - i];
  SosFilter f;
  f.configure(sos);
  f.reset(ext.front());
  for (double& v : ext) v = f.filter(v);  // forward
  f.reset(ext.back());
  for (auto it = ext.rbegin(); it != ext.rend(); ++it) *it = f.filter(*it);  // backward: zero phase
  return std::vector<double>(ext.begin() + pad, ext.begin() + pad + n);
}

std::vector<double> centralDifference(const std::vector<double>& x, double dt_s) {
  const std::size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  d[0] = (x[1] - x[0]) / dt_s;
  d[n - 1] = (x[n - 1] - x[n - 2]) / dt_s;
  for (std::size_t i = 1; i + 1 < n; ++i) d[i] = (x[i + 1] - x[i - 1]) / (2.0 * dt_s);
  return d;
}

void observationColumn(const ModelLayout& layout, int column, const std::vector<double> q[kJoints],
                       const std::vector<double> dq[kJoints], const std::vector<double> ddq[kJoints],
                       std::vector<double> rows[kJoints]) {
  const std::size_t n = q[0].size();
  for (int j = 0; j < kJoints; ++j) rows[j].assign(n, 0.0);
  if (column < kParams) {  // the controller's regressor
    for (std::size_t i = 0; i < n; ++i) {
      const Mat29 y = regressorEstimation(JointAngles(Vec2(q[0][i], q[1][i])), Vec2(dq[0][i], dq[1][i]),
                                          Vec2(ddq[0][i], ddq[1][i]));
      rows[0][i] = y(0, column);
      rows[1][i] = y(1, column);
    }
    return;
  }
  for (int j = 0; j < kJoints; ++j) {
    const int node = column - layout.rbfColumn(j, 0);
    if (node < 0 || node >= layout.rbf[j].nodeCount()) continue;
    RbfNetwork net;  // the controller's hat basis (2-28), saturated at the lattice edge
    net.configure(layout.rbf[j]);
    for (std::size_t i = 0; i < n; ++i) {
      const RbfNetwork::Activation act = net.activation(dq[j][i]);
      for (int a = 0; a < act.count; ++a)
        if (act.node[a] == node) rows[j][i] = act.weight[a];
    }
    return;
  }
  for (int j = 0; j < kJoints; ++j) {
    for (int term = 0; term < 2; ++term) {
      if (column != layout.hingeColumn(j, term)) continue;
      HingeFriction hinge;  // the controller's hinge terms: evaluate() with a unit coefficient
      hinge.configure(layout.hinge, j);
      hinge.set(term == 0 ? 1.0 : 0.0, term == 1 ? 1.0 : 0.0);
      // With presliding: B+ max(h, 0), B- max(-h, 0) of the direction state of the
      // (filtered) path, for any x_p > 0 (the search in presliding.cpp also tries distances
      // below what the estimators follow, to see where the residual's minimum lies).
      const double xp = layout.hinge.presliding_rad[j];
      DirectionState path;
      for (std::size_t i = 0; i < n; ++i) {
        const double h = xp > 0.0 ? path.advance(q[j][i], xp) : 0.0;
        rows[j][i] = xp > 0.0 ? hinge.evaluateAt(h) : hinge.evaluate(dq[j][i]);
      }
      return;
    }
  }
}

bool weightedLeastSquares(const Eigen::MatrixXd& w, const Eigen::VectorXd& tau, const std::vector<int>& row_joint,
                          WlsResult* result, std::string* error) {
  const Eigen::Index rows = w.rows(), cols = w.cols();
  if (cols == 0 || rows != tau.size() || rows != static_cast<Eigen::Index>(row_joint.size())) {
    *error = "observation matrix " + std::to_string(rows) + " x " + std::to_string(cols) + ", torque " +
             std::to_string(tau.size()) + ", joint labels " + std::to_string(row_joint.size()) + ": sizes differ";
    return false;
  }
  if (!w.allFinite() || !tau.allFinite()) {
    *error = "the observation matrix or the torque has a non-finite entry";
    return false;
  }
  Eigen::Index joint_rows[kJoints] = {0, 0};
  for (int j : row_joint) {
    if (j < 0 || j >= kJoints) {
      *error = "joint label " + std::to_string(j) + " is not 0 or 1";
      return false;
    }
    ++joint_rows[j];
  }
  // Columns scaled to unit norm: the pivoting and the rank decision see shapes, not units.
  const Eigen::VectorXd norms = w.colwise().norm().transpose();
  const double max_norm = norms.maxCoeff();
  std::vector<Eigen::Index> candidates;
  for (Eigen::Index c = 0; c < cols; ++c)
    if (norms[c] > 1e-12 * max_norm) candidates.push_back(c);
  Eigen::MatrixXd ws(rows, static_cast<Eigen::Index>(candidates.size()));
  for (std::size_t k = 0; k < candidates.size(); ++k) ws.col(k) = w.col(candidates[k]) / norms[candidates[k]];
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> pivoted(ws);
  pivoted.setThreshold(1e-10);
  const Eigen::Index rank = pivoted.rank();
  std::vector<Eigen::Index> kept;  // the independent columns (base parameters), in column order
  for (Eigen::Index k = 0; k < rank; ++k) kept.push_back(candidates[pivoted.colsPermutation().indices()[k]]);
  std::sort(kept.begin(), kept.end());
  const Eigen::Index p = static_cast<Eigen::Index>(kept.size());
  if (p == 0 || rows - p < 1 || joint_rows[0] == 0 || joint_rows[1] == 0) {
    *error = std::to_string(rows) + " rows (" + std::to_string(joint_rows[0]) + " / " +
             std::to_string(joint_rows[1]) + " per joint) for " + std::to_string(p) +
             " identifiable columns: too few samples";
    return false;
  }
  Eigen::MatrixXd wk(rows, p);
  Eigen::VectorXd scale(p);
  for (Eigen::Index k = 0; k < p; ++k) {
    scale[k] = norms[kept[k]];
    wk.col(k) = w.col(kept[k]) / scale[k];
  }
  // First pass, unweighted: sigma_j^2 = |rho_j|^2 / (r_j - p r_j / r), each joint's share
  // of the degrees of freedom.
  const Eigen::VectorXd x0 = wk.householderQr().solve(tau);
  const Eigen::VectorXd rho0 = tau - wk * x0;
  double sq[kJoints] = {0.0, 0.0};
  for (Eigen::Index r = 0; r < rows; ++r) sq[row_joint[r]] += rho0[r] * rho0[r];
  const double tau_rms = std::sqrt(tau.squaredNorm() / static_cast<double>(rows));
  for (int j = 0; j < kJoints; ++j) {
    const double dof = static_cast<double>(joint_rows[j]) * (1.0 - static_cast<double>(p) / static_cast<double>(rows));
    result->sigma_nm[j] = std::max(std::sqrt(sq[j] / dof), 1e-12 * std::max(tau_rms, 1e-300));
  }
  // Second pass: each joint's rows divided by sigma_j.
  Eigen::MatrixXd ww = wk;
  Eigen::VectorXd tw = tau;
  for (Eigen::Index r = 0; r < rows; ++r) {
    ww.row(r) /= result->sigma_nm[row_joint[r]];
    tw[r] /= result->sigma_nm[row_joint[r]];
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(ww);
  const Eigen::VectorXd xs = qr.solve(tw);
  const double sigma2 = (tw - ww * xs).squaredNorm() / static_cast<double>(rows - p);
  // cov = sigma^2 (W^T W)^-1 = sigma^2 R^-1 R^-T.
  const Eigen::MatrixXd r_upper = qr.matrixQR().topRows(p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd r_inv = r_upper.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::VectorXd var = sigma2 * r_inv.rowwise().squaredNorm();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(r_upper);
  const Eigen::VectorXd sv = svd.singularValues();

  result->x = Eigen::VectorXd::Zero(cols);
  result->std_dev = Eigen::VectorXd::Constant(cols, std::numeric_limits<double>::quiet_NaN());
  result->rel_std_pct = result->std_dev;
  result->identifiable.assign(static_cast<std::size_t>(cols), false);
  for (Eigen::Index k = 0; k < p; ++k) {
    const Eigen::Index c = kept[k];
    result->x[c] = xs[k] / scale[k];
    result->std_dev[c] = std::sqrt(var[k]) / scale[k];
    result->rel_std_pct[c] = 100.0 * result->std_dev[c] / std::abs(result->x[c]);
    result->identifiable[static_cast<std::size_t>(c)] = true;
  }
  result->sigma_weighted = std::sqrt(sigma2);
  result->rank = static_cast<int>(p);
  result->condition = sv[p - 1] > 0.0 ? sv[0] / sv[p - 1] : std::numeric_limits<double>::infinity();
  const Eigen::VectorXd rho = tau - w * result->x;
  double rsq[kJoints] = {0.0, 0.0};
  for (Eigen::Index r = 0; r < rows; ++r) rsq[row_joint[r]] += rho[r] * rho[r];
  for (int j = 0; j < kJoints; ++j) result->residual_rms_nm[j] = std::sqrt(rsq[j] / static_cast<double>(joint_rows[j]));
  return true;
}

Vec2 torqueRmsError(const Eigen::MatrixXd& w, const Eigen::VectorXd& tau, const Eigen::VectorXd& x,
                    Eigen::Index joint1_rows) {
  return torqueRms(tau - w * x, joint1_rows);
}

Vec2 torqueRms(const Eigen::VectorXd& tau, Eigen::Index joint1_rows) {
  const Eigen::Index rest = tau.size() - joint1_rows;  // [joint 1 rows; joint 2 rows]
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return Vec2(joint1_rows > 0 ? std::sqrt(tau.head(joint1_rows).squaredNorm() / static_cast<double>(joint1_rows)) : nan,
              rest > 0 ? std::sqrt(tau.tail(rest).squaredNorm() / static_cast<double>(rest)) : nan);
}

namespace {

// The second pass of an exclusion (IdentifySettings::exclude_below_rad_s): joint j's rows
// with |dq_j| >= the exclusion velocity only. What those rows cannot see stays at the first
// pass's value, moved to the torque side: the hat nodes whose whole support lies inside
// the excluded band and, where a band is excluded, the hinge terms (beyond the band they
// are constant and would trade with the hats' sum).
bool secondPass(const ModelLayout& layout, const IdentifySettings& settings, const std::vector<double> dq[kJoints],
                const std::vector<std::size_t> train_idx[kJoints], const Eigen::MatrixXd& w, const Eigen::VectorXd& tau,
                Identification* out, std::string* error) {
  const int cols = layout.columns();
  std::vector<bool>& fixed = out->fixed_by_first_pass;
  for (int j = 0; j < kJoints; ++j) {
    const double band = settings.exclude_below_rad_s[j];
    if (!(band > 0.0)) continue;
    for (int node = 0; node < layout.rbf[j].nodeCount(); ++node) {
      const int k = layout.rbf[j].k_min + node;
      if ((std::abs(k) + 1.0) / layout.rbf[j].h <= band) fixed[static_cast<std::size_t>(layout.rbfColumn(j, node))] = true;
    }
    if (layout.hinge.enabled) {
      fixed[static_cast<std::size_t>(layout.hingeColumn(j, 0))] = true;
      fixed[static_cast<std::size_t>(layout.hingeColumn(j, 1))] = true;
    }
  }
  const WlsResult first = out->wls;
  Eigen::VectorXd x_fixed = Eigen::VectorXd::Zero(cols);
  for (int c = 0; c < cols; ++c)
    if (fixed[static_cast<std::size_t>(c)]) x_fixed[c] = first.x[c];
  std::vector<Eigen::Index> rows;
  std::vector<int> row_joint;
  Eigen::Index r = 0;
  for (int j = 0; j < kJoints; ++j) {
    for (std::size_t k = 0; k < train_idx[j].size(); ++k, ++r) {
      if (std::abs(dq[j][train_idx[j][k]]) < settings.exclude_below_rad_s[j]) continue;
      rows.push_back(r);
      row_joint.push_back(j);
    }
  }
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd w2(m, cols);
  Eigen::VectorXd tau2(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    w2.row(i) = w.row(rows[static_cast<std::size_t>(i)]);
    tau2[i] = tau[rows[static_cast<std::size_t>(i)]] - w2.row(i).dot(x_fixed);
  }
  for (int c = 0; c < cols; ++c)
    if (fixed[static_cast<std::size_t>(c)]) w2.col(c).setZero();
  if (!weightedLeastSquares(w2, tau2, row_joint, &out->wls, error)) {
    *error = "second pass (|dq| >= the exclusion velocity): " + *error;
    return false;
  }
  for (int j = 0; j < kJoints; ++j) out->train_rows_second_pass[j] = 0;
  for (int j : row_joint) ++out->train_rows_second_pass[j];
  WlsResult& r2 = out->wls;
  for (int c = 0; c < cols; ++c) {
    if (!fixed[static_cast<std::size_t>(c)]) continue;
    r2.x[c] = first.x[c];
    r2.std_dev[c] = first.std_dev[c];
    r2.rel_std_pct[c] = first.rel_std_pct[c];
    r2.identifiable[static_cast<std::size_t>(c)] = first.identifiable[static_cast<std::size_t>(c)];
  }
  // The residual over all training rows, with the combined parameters.
  const Eigen::VectorXd rho = tau - w * r2.x;
  const Eigen::Index n1 = out->train_rows[0];
  r2.residual_rms_nm = Vec2(std::sqrt(rho.head(n1).squaredNorm() / static_cast<double>(n1)),
                            std::sqrt(rho.tail(rho.size() - n1).squaredNorm() / static_cast<double>(rho.size() - n1)));
  return true;
}

}  // namespace

namespace {

bool checkInputs(const LogSignals& log, std::string* error) {
  const std::size_t n = log.q[0].size();
  if (log.q[1].size() != n || log.tau[0].size() != n || log.tau[1].size() != n || log.train.size() != n ||
      log.validate.size() != n || (!log.segment.empty() && log.segment.size() != n)) {
    *error = "the positions, torques, phase masks and segments have different lengths";
    return false;
  }
  if (!log.calibrate.empty() && (log.calibrate.size() != n || log.external_nm[0].size() != n ||
                                 log.external_nm[1].size() != n || log.force_n.size() != n)) {
    *error = "the calibration mask, the JR3's joint torques and its force have different lengths from the positions";
    return false;
  }
  if (!(log.rate_hz > 0.0)) {
    *error = "log rate " + std::to_string(log.rate_hz) + " Hz is not positive";
    return false;
  }
  return true;
}

// The filtered state and torque, each segment filtered on its own (zeros elsewhere).
struct FilteredLog {
  std::vector<double> q[kJoints], dq[kJoints], ddq[kJoints], tau[kJoints];
  std::vector<double> external[kJoints], force;  // with a calibration phase only
};

// f(slice) on each usable segment's samples, written back in place; the rest left 0.
template <class F>
std::vector<double> perSegment(const std::vector<Segment>& segments, const std::vector<double>& x, F&& f) {
  std::vector<double> out(x.size(), 0.0);
  for (const Segment& seg : segments) {
    const std::vector<double> slice(x.begin() + static_cast<std::ptrdiff_t>(seg.begin),
                                    x.begin() + static_cast<std::ptrdiff_t>(seg.end));
    const std::vector<double> y = f(slice);
    std::copy(y.begin(), y.end(), out.begin() + static_cast<std::ptrdiff_t>(seg.begin));
  }
  return out;
}

FilteredLog filterLog(const SosCoefficients& sos, const LogSignals& log, const std::vector<Segment>& segments, int pad) {
  const double dt_s = 1.0 / log.rate_hz;
  const auto lowpass = [&](const std::vector<double>& x) { return zeroPhaseFilter(sos, x, pad); };
  const auto diff = [&](const std::vector<double>& x) { return centralDifference(x, dt_s); };
  FilteredLog f;
  for (int j = 0; j < kJoints; ++j) {
    f.q[j] = perSegment(segments, log.q[j], lowpass);
    f.dq[j] = perSegment(segments, f.q[j], diff);
    f.ddq[j] = perSegment(segments, f.dq[j], diff);
    f.tau[j] = perSegment(segments, log.tau[j], lowpass);
    if (!log.calibrate.empty()) f.external[j] = perSegment(segments, log.external_nm[j], lowpass);
  }
  if (!log.calibrate.empty()) f.force = perSegment(segments, log.force_n, lowpass);
  return f;
}

// The training and validation samples: inside a segment, `edge` samples from either end,
// every decimation-th of the record.
bool selectSamples(const LogSignals& log, const std::vector<Segment>& segments, std::size_t edge, int cols,
                   std::vector<std::size_t> train_idx[kJoints], std::vector<std::size_t>* val_idx,
                   Identification* out, std::string* error) {
  const auto every = static_cast<std::size_t>(out->decimation);
  out->calibrate_samples.clear();
  for (const Segment& seg : segments) {
    for (std::size_t i = seg.begin + edge; i + edge < seg.end; ++i) {
      if (i % every != 0) continue;
      for (int j = 0; j < kJoints; ++j)
        if (log.train[i]) train_idx[j].push_back(i);
      if (log.validate[i]) val_idx->push_back(i);
      if (!log.calibrate.empty() && log.calibrate[i]) out->calibrate_samples.push_back(i);
    }
  }
  for (int j = 0; j < kJoints; ++j) {
    if (static_cast<int>(train_idx[j].size()) <= cols / 2) {
      *error = std::to_string(train_idx[j].size()) + " training samples of joint " + std::to_string(j + 1) +
               " after decimation by " + std::to_string(out->decimation) + " and " + std::to_string(edge) +
               " samples trimmed at each end of " + std::to_string(segments.size()) + " segment(s), for " +
               std::to_string(cols) + " columns: too few";
      return false;
    }
    out->train_rows[j] = static_cast<int>(train_idx[j].size());
  }
  out->validate_rows = static_cast<int>(val_idx->size());
  out->validate_samples = *val_idx;
  return true;
}

// W and the torque on the selected samples, every column parallel-filtered per segment.
void buildObservation(const ModelLayout& layout, const SosCoefficients& sos, int pad, const FilteredLog& f,
                      const std::vector<Segment>& segments, const std::vector<std::size_t> train_idx[kJoints],
                      const std::vector<std::size_t>& val_idx, Identification* out) {
  const int cols = layout.columns();
  const Eigen::Index n1 = out->train_rows[0], nr = out->train_rows[0] + out->train_rows[1];
  const auto nv = static_cast<Eigen::Index>(val_idx.size());
  const Eigen::Index offset[kJoints] = {0, n1};
  out->w_train = Eigen::MatrixXd::Zero(nr, cols);
  out->tau_train.resize(nr);
  out->w_validate = Eigen::MatrixXd::Zero(2 * nv, cols);
  out->tau_validate.resize(2 * nv);
  const std::vector<std::size_t>& cal_idx = out->calibrate_samples;
  const auto nc = static_cast<Eigen::Index>(cal_idx.size());
  out->w_calibrate = Eigen::MatrixXd::Zero(2 * nc, cols);
  out->tau_calibrate.resize(2 * nc);
  out->force_calibrate.resize(nc);
  for (int j = 0; j < kJoints; ++j) {
    for (std::size_t k = 0; k < train_idx[j].size(); ++k) out->tau_train[offset[j] + k] = f.tau[j][train_idx[j][k]];
    for (Eigen::Index k = 0; k < nv; ++k) out->tau_validate[j * nv + k] = f.tau[j][val_idx[k]];
    out->external_calibrate[j].resize(nc);
    out->speed_calibrate[j].resize(nc);
    for (Eigen::Index k = 0; k < nc; ++k) {
      out->tau_calibrate[j * nc + k] = f.tau[j][cal_idx[k]];
      out->external_calibrate[j][k] = f.external[j][cal_idx[k]];
      out->speed_calibrate[j][k] = std::abs(f.dq[j][cal_idx[k]]);
      if (j == 0) out->force_calibrate[k] = f.force[cal_idx[k]];
    }
  }
  const auto lowpass = [&](const std::vector<double>& x) { return zeroPhaseFilter(sos, x, pad); };
  std::vector<double> rows[kJoints];
  for (int c = 0; c < cols; ++c) {
    if (layout.heldAtZero(c)) continue;  // a zero column: not identifiable, x = 0
    observationColumn(layout, c, f.q, f.dq, f.ddq, rows);
    for (int j = 0; j < kJoints; ++j) {
      if (std::all_of(rows[j].begin(), rows[j].end(), [](double v) { return v == 0.0; })) continue;
      const std::vector<double> wf = perSegment(segments, rows[j], lowpass);  // parallel filtering
      for (std::size_t k = 0; k < train_idx[j].size(); ++k) out->w_train(offset[j] + k, c) = wf[train_idx[j][k]];
      for (Eigen::Index k = 0; k < nv; ++k) out->w_validate(j * nv + k, c) = wf[val_idx[k]];
      for (Eigen::Index k = 0; k < nc; ++k) out->w_calibrate(j * nc + k, c) = wf[cal_idx[k]];
    }
  }
}

void visitedVelocities(const LogSignals& log, const FilteredLog& f, const std::vector<Segment>& segments,
                       std::size_t edge, Identification* out) {
  for (int j = 0; j < kJoints; ++j) {
    out->velocity_min[j] = std::numeric_limits<double>::infinity();
    out->velocity_max[j] = -std::numeric_limits<double>::infinity();
    for (const Segment& seg : segments) {
      for (std::size_t i = seg.begin + edge; i + edge < seg.end; ++i) {
        if (!log.train[i]) continue;
        out->velocity_min[j] = std::min(out->velocity_min[j], f.dq[j][i]);
        out->velocity_max[j] = std::max(out->velocity_max[j], f.dq[j][i]);
      }
    }
  }
}

}  // namespace

std::vector<Segment> usableSegments(const LogSignals& log, std::size_t edge) {
  std::vector<Segment> out;
  const std::size_t n = log.q[0].size();
  std::size_t begin = 0;
  for (std::size_t i = 1; i <= n; ++i) {
    if (i < n && (log.segment.empty() || log.segment[i] == log.segment[i - 1])) continue;
    const bool used = std::any_of(log.train.begin() + static_cast<std::ptrdiff_t>(begin),
                                  log.train.begin() + static_cast<std::ptrdiff_t>(i), [](bool b) { return b; }) ||
                      std::any_of(log.validate.begin() + static_cast<std::ptrdiff_t>(begin),
                                  log.validate.begin() + static_cast<std::ptrdiff_t>(i), [](bool b) { return b; }) ||
                      (!log.calibrate.empty() &&
                       std::any_of(log.calibrate.begin() + static_cast<std::ptrdiff_t>(begin),
                                   log.calibrate.begin() + static_cast<std::ptrdiff_t>(i), [](bool b) { return b; }));
    if (used && i - begin > 2 * edge) out.push_back(Segment{begin, i});
    begin = i;
  }
  return out;
}

namespace {

// The method at the log's rate, every decimation-th sample.
bool identifyAtRate(const ModelLayout& layout, const LogSignals& log, const IdentifySettings& settings, int decimation,
                    Identification* out, std::string* error) {
  SosCoefficients sos;
  // The controller's own elliptic design (SPEC 6), run forward and backward: 0.02 dB of
  // ripple and 120 dB of stopband attenuation in all.
  if (!designEllipticLowpass(EllipticSpec{5, 0.01, 60.0, settings.cutoff_hz}, log.rate_hz, &sos)) {
    *error = "cut-off " + std::to_string(settings.cutoff_hz) + " Hz: not below half the log rate " +
             std::to_string(log.rate_hz) + " Hz";
    return false;
  }
  // Each segment's ends, where the odd reflection and the elliptic sections' ringing bias
  // the zero-phase output: 3 / cut-off seconds left out at each.
  const int pad = static_cast<int>(std::ceil(3.0 * log.rate_hz / settings.cutoff_hz));
  const auto edge = static_cast<std::size_t>(pad);
  out->decimation = decimation;
  const std::vector<Segment> segments = usableSegments(log, edge);
  out->segments = static_cast<int>(segments.size());
  const FilteredLog f = filterLog(sos, log, segments, pad);
  std::vector<std::size_t> train_idx[kJoints], val_idx;
  if (!selectSamples(log, segments, edge, layout.columns(), train_idx, &val_idx, out, error)) return false;
  buildObservation(layout, sos, pad, f, segments, train_idx, val_idx, out);
  visitedVelocities(log, f, segments, edge, out);
  const Eigen::Index n1 = out->train_rows[0], nr = out->w_train.rows();
  std::vector<int> row_joint(static_cast<std::size_t>(nr));
  for (Eigen::Index r = 0; r < nr; ++r) row_joint[static_cast<std::size_t>(r)] = r < n1 ? 0 : 1;
  out->fixed_by_first_pass.assign(static_cast<std::size_t>(layout.columns()), false);
  bool ok = weightedLeastSquares(out->w_train, out->tau_train, row_joint, &out->wls, error);
  if (ok && (settings.exclude_below_rad_s.array() > 0.0).any()) {
    ok = secondPass(layout, settings, f.dq, train_idx, out->w_train, out->tau_train, out, error);
  }
  return ok;
}

// Catmull-Rom interpolation of x at sample i + m / factor (m < factor), ends held.
double catmullRom(const std::vector<double>& x, std::size_t i, int m, int factor) {
  const std::size_t n = x.size();
  const double p0 = x[i > 0 ? i - 1 : 0], p1 = x[i], p2 = x[std::min(i + 1, n - 1)], p3 = x[std::min(i + 2, n - 1)];
  const double t = static_cast<double>(m) / factor, t2 = t * t, t3 = t2 * t;
  return 0.5 * (2.0 * p1 + (p2 - p0) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3);
}

}  // namespace

LogSignals upsampledLog(const LogSignals& log, int factor) {
  LogSignals fine;
  const std::size_t n = log.q[0].size();
  fine.rate_hz = log.rate_hz * factor;
  const std::size_t m = n == 0 ? 0 : (n - 1) * static_cast<std::size_t>(factor) + 1;
  for (int j = 0; j < kJoints; ++j) {
    fine.q[j].resize(m);
    fine.tau[j].resize(m);
  }
  fine.train.resize(m);
  fine.validate.resize(m);
  const bool cal = !log.calibrate.empty();
  if (cal) {
    fine.calibrate.resize(m);
    fine.force_n.resize(m);
    for (int j = 0; j < kJoints; ++j) fine.external_nm[j].resize(m);
  }
  if (!log.segment.empty()) fine.segment.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = k / static_cast<std::size_t>(factor);
    const int sub = static_cast<int>(k % static_cast<std::size_t>(factor));
    for (int j = 0; j < kJoints; ++j) {
      fine.q[j][k] = sub == 0 ? log.q[j][i] : catmullRom(log.q[j], i, sub, factor);
      fine.tau[j][k] = sub == 0 ? log.tau[j][i] : catmullRom(log.tau[j], i, sub, factor);
    }
    fine.train[k] = log.train[i];
    fine.validate[k] = log.validate[i];
    if (cal) {
      fine.calibrate[k] = log.calibrate[i];
      fine.force_n[k] = sub == 0 ? log.force_n[i] : catmullRom(log.force_n, i, sub, factor);
      for (int j = 0; j < kJoints; ++j)
        fine.external_nm[j][k] = sub == 0 ? log.external_nm[j][i] : catmullRom(log.external_nm[j], i, sub, factor);
    }
    if (!log.segment.empty()) fine.segment[k] = log.segment[i];
  }
  return fine;
}

bool identify(const ModelLayout& layout, const LogSignals& log, const IdentifySettings& settings,
              Identification* out, std::string* error) {
  if (!checkInputs(log, error)) return false;
  if (!(settings.cutoff_hz < 0.5 * log.rate_hz)) {
    *error = "cut-off " + std::to_string(settings.cutoff_hz) + " Hz: not below half the log rate " +
             std::to_string(log.rate_hz) + " Hz";
    return false;
  }
  const int decimation = std::max(1, static_cast<int>(std::floor(log.rate_hz / settings.fit_rate_hz)));
  const int factor = static_cast<int>(std::ceil(kRegressorRateHz / log.rate_hz - 1e-9));
  out->upsampling = std::max(1, factor);
  if (out->upsampling == 1) return identifyAtRate(layout, log, settings, decimation, out, error);
  // Below kRegressorRateHz the regressor (the hinge step, the hats' kinks) is formed on
  // the log interpolated to it, so that W's edges fall where the torque's do; the rows are
  // the log's own samples, every decimation-th.
  const bool ok = identifyAtRate(layout, upsampledLog(log, out->upsampling), settings, decimation * out->upsampling,
                                 out, error);
  out->decimation = decimation;
  for (std::size_t& k : out->validate_samples) k /= static_cast<std::size_t>(out->upsampling);
  for (std::size_t& k : out->calibrate_samples) k /= static_cast<std::size_t>(out->upsampling);
  return ok;
}

}  // namespace armd::identify
