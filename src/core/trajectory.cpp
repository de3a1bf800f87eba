#include "armd/core/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace armd {

namespace {
constexpr double kTwoPi = 6.283185307179586;
}

DesiredState sampleSinusoids(const PhaseSpec& phase, double t) {
  DesiredState d;
  for (int i = 0; i < kJoints; ++i) {
    double q = phase.origin_rad[i];
    double dq = 0.0;
    double ddq = 0.0;
    for (int k = 0; k < phase.term_count[i]; ++k) {
      const SinusoidTerm& term = phase.terms[i][k];
      const double w = kTwoPi * term.frequency_hz;
      const double c = std::cos(w * t);
      q += term.amplitude_rad * (1.0 - c);                 // (4-1), (4-4), (4-9)
      dq += term.amplitude_rad * w * std::sin(w * t);      // (4-2), (4-5)
      ddq += term.amplitude_rad * w * w * c;               // (4-3), (4-6)
    }
    d.q[i] = q;
    d.dq[i] = dq;
    d.ddq[i] = ddq;
  }
  return d;
}

namespace {

// Time to move a distance d with +a then -a [s].
double bangBangTime(double distance, double accel) { return 2.0 * std::sqrt(std::abs(distance) / accel); }

// One joint's bang-bang profile at time t from `from` to `to`.
void bangBang(double from, double to, double accel, double t, double* q, double* dq, double* ddq) {
  const double d = to - from;
  const double sign = d >= 0.0 ? 1.0 : -1.0;
  const double total = bangBangTime(d, accel);
  const double half = 0.5 * total;
  if (t <= 0.0) {
    *q = from; *dq = 0.0; *ddq = 0.0;
  } else if (t < half) {
    *q = from + sign * 0.5 * accel * t * t;
    *dq = sign * accel * t;
    *ddq = sign * accel;
  } else if (t < total) {
    const double r = total - t;
    *q = to - sign * 0.5 * accel * r * r;
    *dq = sign * accel * r;
    *ddq = -sign * accel;
  } else {
    *q = to; *dq = 0.0; *ddq = 0.0;
  }
}

}  // namespace

double moveToDuration(const PhaseSpec& phase, const Vec2& start) {
  double total = phase.settle_s;
  for (int i = 0; i < kJoints; ++i) total += bangBangTime(phase.target_rad[i] - start[i], phase.accel_rad_s2);
  return total;
}

DesiredState sampleMoveTo(const PhaseSpec& phase, const Vec2& start, double t) {
  // Joint 1 first, then joint 2 (SPEC 9: per joint in turn).
  DesiredState d;
  const double t1 = bangBangTime(phase.target_rad[0] - start[0], phase.accel_rad_s2);
  bangBang(start[0], phase.target_rad[0], phase.accel_rad_s2, t, &d.q[0], &d.dq[0], &d.ddq[0]);
  bangBang(start[1], phase.target_rad[1], phase.accel_rad_s2, t - t1, &d.q[1], &d.dq[1], &d.ddq[1]);
  return d;
}

double plannedDuration(const PhasePlan& plan, const Vec2& start) {
  double total = 0.0;
  Vec2 from = start;
  for (int i = 0; i < plan.count; ++i) {
    const PhaseSpec& p = plan.phases[i];
    if (p.type == PhaseType::kMoveTo) {
      total += moveToDuration(p, from);
      from = p.target_rad;
    } else {
      total += p.duration_s;
      if (p.type == PhaseType::kSinusoids) {
        PhaseSpec shifted = p;
        if (!p.has_origin) shifted.origin_rad = from;
        from = sampleSinusoids(shifted, std::min(p.duration_s, 1e9)).q;
      } else if (p.has_target) {
        from = p.target_rad;
      }
    }
  }
  return total;
}

double lineDuration(const PhaseSpec& phase, const Vec2& start) {
  return bangBangTime((phase.target_rad - start).norm(), phase.accel_rad_s2) + phase.settle_s;
}

DesiredState sampleLine(const PhaseSpec& phase, const Vec2& start, double t) {
  DesiredState d;
  const Vec2 delta = phase.target_rad - start;
  const double length = delta.norm();
  if (length <= 0.0) {
    d.q = start;
    return d;
  }
  double s = 0.0, ds = 0.0, dds = 0.0;  // path length travelled, bang-bang
  bangBang(0.0, length, phase.accel_rad_s2, t, &s, &ds, &dds);
  const Vec2 unit = delta / length;
  d.q = start + s * unit;
  d.dq = ds * unit;
  d.ddq = dds * unit;
  return d;
}

void TrajectoryGenerator::start(double t0_s, const Vec2& measured_q) noexcept {
  override_active_ = false;
  last_ = DesiredState{};
  last_.q = measured_q;
  if (plan_.count == 0) {
    phase_ = -1;
    return;
  }
  enterPhase(0, t0_s, measured_q);
}

void TrajectoryGenerator::enterPhase(int index, double t_s, const Vec2& from_q) noexcept {
  phase_ = index;
  phase_start_s_ = t_s;
  phase_from_q_ = from_q;
  const PhaseSpec& p = plan_.phases[index];
  current_duration_s_ = p.type == PhaseType::kMoveTo ? moveToDuration(p, from_q) : p.duration_s;
}

DesiredState TrajectoryGenerator::evaluate(const PhaseSpec& p, double t) const noexcept {
  switch (p.type) {
    case PhaseType::kMoveTo: return sampleMoveTo(p, phase_from_q_, t);
    case PhaseType::kLine: return sampleLine(p, phase_from_q_, t);
    case PhaseType::kSinusoids: {
      if (p.has_origin) return sampleSinusoids(p, t);
      PhaseSpec shifted = p;
      shifted.origin_rad = phase_from_q_;
      return sampleSinusoids(shifted, t);
    }
    case PhaseType::kBrake: {
      DesiredState d;
      for (int i = 0; i < kJoints; ++i) {  // constant deceleration to rest
        const double v0 = p.brake_velocity[i];
        const double sign = v0 > 0.0 ? 1.0 : (v0 < 0.0 ? -1.0 : 0.0);
        const double t_stop = std::abs(v0) / p.accel_rad_s2;
        const double tt = std::min(t, t_stop);
        d.q[i] = phase_from_q_[i] + v0 * tt - 0.5 * sign * p.accel_rad_s2 * tt * tt;
        d.dq[i] = t < t_stop ? v0 - sign * p.accel_rad_s2 * t : 0.0;
        d.ddq[i] = t < t_stop ? -sign * p.accel_rad_s2 : 0.0;
      }
      return d;
    }
    case PhaseType::kHold: break;
  }
  DesiredState d;
  d.q = p.has_target ? p.target_rad : phase_from_q_;
  return d;
}

Vec2 brakeEndPosition(const Vec2& q, const Vec2& dq, double decel) {
  return q + dq.cwiseProduct(dq.cwiseAbs()) / (2.0 * decel);
}

void TrajectoryGenerator::enterOverride(const PhaseSpec& phase, double t_s, const Vec2& from_q) noexcept {
  override_ = phase;
  override_active_ = true;
  phase_ = kOverridePhase;
  phase_start_s_ = t_s;
  phase_from_q_ = from_q;
  current_duration_s_ = phase.type == PhaseType::kMoveTo ? moveToDuration(phase, from_q)
                        : phase.type == PhaseType::kLine ? lineDuration(phase, from_q)
                                                         : phase.duration_s;
}

void TrajectoryGenerator::startOverride(double t_s, const DesiredState& from, double decel,
                                        const PhaseSpec* then) noexcept {
  PhaseSpec brake;
  brake.type = PhaseType::kBrake;
  brake.mode = ControlMode::kTest;
  brake.accel_rad_s2 = decel;
  brake.brake_velocity = from.dq;
  brake.duration_s = from.dq.cwiseAbs().maxCoeff() / decel + 0.2;  // then settle briefly
  has_override_next_ = then != nullptr;
  if (then) override_next_ = *then;
  enterOverride(brake, t_s, from.q);
}

TrajectorySample TrajectoryGenerator::sample(double t_s) noexcept {
  TrajectorySample out;
  if (override_active_) {
    if (override_.type != PhaseType::kHold && t_s - phase_start_s_ >= current_duration_s_) {
      const Vec2 end_q = evaluate(override_, current_duration_s_).q;
      const double end_s = phase_start_s_ + current_duration_s_;
      if (has_override_next_) {  // e.g. retrain after the brake
        has_override_next_ = false;
        enterOverride(override_next_, end_s, end_q);
      } else {  // over: hold where it ended, frozen, test gains
        PhaseSpec hold;
        hold.type = PhaseType::kHold;
        hold.mode = ControlMode::kTest;
        hold.has_target = true;
        hold.target_rad = end_q;
        hold.duration_s = kUntilStopped;
        enterOverride(hold, end_s, end_q);
      }
      out.phase_started = true;
    }
    out.phase = kOverridePhase;
    out.spec = &override_;
    out.desired = evaluate(override_, t_s - phase_start_s_);
    return out;
  }
  // Advance past finished phases; each next phase starts where the previous one ended.
  while (phase_ >= 0 && t_s - phase_start_s_ >= current_duration_s_) {
    const double end_s = phase_start_s_ + current_duration_s_;
    const Vec2 end_q = evaluate(plan_.phases[phase_], current_duration_s_).q;
    if (phase_ + 1 >= plan_.count) {
      phase_ = -1;
      last_ = DesiredState{};
      last_.q = end_q;
      break;
    }
    enterPhase(phase_ + 1, end_s, end_q);
    out.phase_started = true;
  }
  if (phase_ < 0) {
    out.desired = last_;
    return out;
  }
  out.phase = phase_;
  out.spec = &plan_.phases[phase_];
  out.desired = evaluate(plan_.phases[phase_], t_s - phase_start_s_);
  return out;
}

}  // namespace armd
