// The simulated "hand": scripted pushes and/or a CSV force profile, world frame [N],
// applied at the end effector (SPEC 12).
//
// A push rises with a raised cosine over rise_s to peak_n along `direction`, holds for
// hold_s, and falls the same way. A CSV file has lines "t,fx,fy,fz" (s, N; an optional
// header line "t,fx,fy,fz"), times strictly increasing; linear in between, zero outside.
//
// Cost (issue 11): at(t) is O(1) per call for a time that moves forward (a cursor into the
// precomputed push intervals and the profile; a backward jump costs one binary search) and
// O(pushes acting at t), which is at most kMaxOverlappingPushes.
#pragma once

#include <string>
#include <vector>

#include "armd/core/types.hpp"

namespace armd::sim {

struct Push {
  double start_s = 0.0;
  Vec3 direction = Vec3(0.0, 0.0, 1.0);  // normalised when read
  double peak_n = 10.0;
  double rise_s = 0.3;
  double hold_s = 2.0;
  double endS() const { return start_s + 2.0 * rise_s + hold_s; }
};

struct ForceSample {
  double t_s;
  Vec3 f_n;
};

inline constexpr int kMaxOverlappingPushes = 16;
inline constexpr double kMaxExternalForceN = 1e4;  // per component, pushes and CSV alike

// The largest number of pushes acting at one time (for validation at load).
int maxOverlappingPushes(const std::vector<Push>& pushes);

class ExternalForceScript {
 public:
  // Sorts the pushes by start and precomputes which act in each interval between their
  // starts and ends (non-real-time).
  void setPushes(std::vector<Push> pushes);
  void setProfile(std::vector<ForceSample> profile) {
    profile_ = std::move(profile);
    profile_cursor_ = 0;
  }

  // Force at time t [N]; no allocation.
  Vec3 at(double t_s) noexcept;

  bool empty() const { return pushes_.empty() && profile_.empty(); }
  const std::vector<Push>& pushes() const { return pushes_; }

 private:
  std::vector<Push> pushes_;            // by start time
  std::vector<double> breaks_s_;        // sorted starts and ends of all pushes
  std::vector<std::size_t> active_begin_;  // interval k = [breaks_s_[k], breaks_s_[k+1]):
  std::vector<int> active_;             // pushes active_[active_begin_[k] .. active_begin_[k+1])
  std::size_t interval_cursor_ = 0;
  std::vector<ForceSample> profile_;
  std::size_t profile_cursor_ = 0;
};

// Reads a CSV force profile (a regular file of at most kMaxForceCsvBytes, lines of at most
// 256 bytes, each component within kMaxExternalForceN). Throws ConfigError naming the file
// and line.
std::vector<ForceSample> readForceCsv(const std::string& path);
// The same from text already read; `path` only names it in messages (fuzzed).
std::vector<ForceSample> parseForceCsv(const std::string& text, const std::string& path);

}  // namespace armd::sim
