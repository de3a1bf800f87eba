#include "sim/external_force.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "armd/runtime/input_file.hpp"
#include "armd/runtime/yaml_reader.hpp"

namespace armd::sim {

namespace {
// 0 -> 1 over [0, 1] with zero slope at both ends.
double raisedCosine(double x) { return x <= 0.0 ? 0.0 : x >= 1.0 ? 1.0 : 0.5 - 0.5 * std::cos(M_PI * x); }

Vec3 pushForce(const Push& p, double t) {
  const double u = t - p.start_s;
  if (u <= 0.0 || t >= p.endS()) return Vec3::Zero();
  double level = 1.0;
  if (u < p.rise_s) level = raisedCosine(u / p.rise_s);
  else if (u > p.rise_s + p.hold_s) level = 1.0 - raisedCosine((u - p.rise_s - p.hold_s) / p.rise_s);
  return p.peak_n * level * p.direction;
}

constexpr std::size_t kMaxCsvLine = 256;
}  // namespace

int maxOverlappingPushes(const std::vector<Push>& pushes) {
  std::vector<std::pair<double, int>> events;  // (time, +1 start / -1 end); ends sort first
  events.reserve(2 * pushes.size());
  for (const Push& p : pushes) {
    events.emplace_back(p.start_s, +1);
    events.emplace_back(p.endS(), -1);
  }
  std::sort(events.begin(), events.end());
  int now = 0, most = 0;
  for (const auto& e : events) most = std::max(most, now += e.second);
  return most;
}

void ExternalForceScript::setPushes(std::vector<Push> pushes) {
  pushes_ = std::move(pushes);
  std::stable_sort(pushes_.begin(), pushes_.end(), [](const Push& a, const Push& b) { return a.start_s < b.start_s; });
  breaks_s_.clear();
  active_begin_.clear();
  active_.clear();
  interval_cursor_ = 0;
  for (const Push& p : pushes_) {
    breaks_s_.push_back(p.start_s);
    breaks_s_.push_back(p.endS());
  }
  std::sort(breaks_s_.begin(), breaks_s_.end());
  breaks_s_.erase(std::unique(breaks_s_.begin(), breaks_s_.end()), breaks_s_.end());
  // Sweep: a push acts in interval k when start <= breaks[k] and end >= breaks[k+1].
  std::vector<int> live;
  std::size_t next = 0;
  for (std::size_t k = 0; k + 1 < breaks_s_.size(); ++k) {
    while (next < pushes_.size() && pushes_[next].start_s <= breaks_s_[k]) live.push_back(static_cast<int>(next++));
    live.erase(std::remove_if(live.begin(), live.end(), [&](int i) { return pushes_[i].endS() < breaks_s_[k + 1]; }),
               live.end());
    active_begin_.push_back(active_.size());
    active_.insert(active_.end(), live.begin(), live.end());
  }
  active_begin_.push_back(active_.size());
}

Vec3 ExternalForceScript::at(double t) noexcept {
  Vec3 f = Vec3::Zero();
  if (breaks_s_.size() >= 2 && t > breaks_s_.front() && t < breaks_s_.back()) {
    const std::size_t intervals = breaks_s_.size() - 1;
    std::size_t& k = interval_cursor_;
    if (k >= intervals || breaks_s_[k] > t) {  // moved backwards: search
      k = static_cast<std::size_t>(std::upper_bound(breaks_s_.begin(), breaks_s_.end(), t) - breaks_s_.begin()) - 1;
    }
    while (k + 1 < intervals && breaks_s_[k + 1] <= t) ++k;
    for (std::size_t j = active_begin_[k]; j < active_begin_[k + 1]; ++j) f += pushForce(pushes_[active_[j]], t);
  }
  if (!profile_.empty() && t >= profile_.front().t_s && t <= profile_.back().t_s) {
    std::size_t& c = profile_cursor_;
    if (c >= profile_.size() || profile_[c].t_s > t) {  // moved backwards: search
      c = static_cast<std::size_t>(
          std::upper_bound(profile_.begin(), profile_.end(), t, [](double x, const ForceSample& s) { return x < s.t_s; }) -
          profile_.begin());
      c = c == 0 ? 0 : c - 1;
    }
    while (c + 1 < profile_.size() && profile_[c + 1].t_s < t) ++c;
    const ForceSample& a = profile_[c];
    const ForceSample& b = profile_[std::min(c + 1, profile_.size() - 1)];
    const double span = b.t_s - a.t_s;
    const double x = span > 0.0 ? (t - a.t_s) / span : 0.0;
    f += a.f_n + x * (b.f_n - a.f_n);
  }
  return f;
}

std::vector<ForceSample> parseForceCsv(const std::string& text, const std::string& path) {
  std::vector<ForceSample> out;
  int number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string::npos ? text.size() : nl;
    const std::size_t length = end - pos;
    std::string line = text.substr(pos, std::min(length, kMaxCsvLine + 1));
    pos = end + 1;
    ++number;
    const std::string at = path + ":" + std::to_string(number) + ": ";
    if (length > kMaxCsvLine) {
      throw ConfigError(at + "line longer than " + std::to_string(kMaxCsvLine) + " bytes");
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (number == 1 && (line == "t,fx,fy,fz" || line == "t_s,fx_n,fy_n,fz_n")) continue;  // header
    if (line.find('\0') != std::string::npos) throw ConfigError(at + "NUL byte: not a text file");
    double v[4];
    int count = 0;
    std::size_t cell_start = 0;
    for (;;) {
      const std::size_t comma = line.find(',', cell_start);
      const std::string cell = line.substr(cell_start, comma == std::string::npos ? std::string::npos : comma - cell_start);
      // Plain decimal only (issue 18: strtod also takes 0x10, inf, nan).
      std::size_t first = cell.find_first_not_of(" \t"), last = cell.find_last_not_of(" \t");
      const std::string number = first == std::string::npos ? "" : cell.substr(first, last - first + 1);
      char* cell_end = nullptr;
      const double x = isDecimalNumber(number) ? std::strtod(number.c_str(), &cell_end) : 0.0;
      if (number.empty() || !isDecimalNumber(number) || *cell_end != '\0' || !std::isfinite(x) || count >= 4) {
        // (also catches a fifth column and a trailing comma)
        throw ConfigError(at + "expected 4 finite numbers t,fx,fy,fz, got '" + printableText(line) + "'");
      }
      v[count++] = x;
      if (comma == std::string::npos) break;
      cell_start = comma + 1;
    }
    if (count != 4) throw ConfigError(at + "expected 4 numbers t,fx,fy,fz, got '" + printableText(line) + "'");
    if (v[0] < 0.0) throw ConfigError(at + "time " + std::to_string(v[0]) + " s is negative");
    if (!out.empty() && !(v[0] > out.back().t_s)) {
      throw ConfigError(at + "time " + std::to_string(v[0]) + " does not increase");
    }
    for (int k = 1; k < 4; ++k) {
      if (!(std::abs(v[k]) <= kMaxExternalForceN)) {
        char msg[96];
        std::snprintf(msg, sizeof msg, "force %.6g N is beyond the simulated hand's range of +-%.0f N", v[k],
                      kMaxExternalForceN);
        throw ConfigError(at + msg);
      }
    }
    out.push_back({v[0], Vec3(v[1], v[2], v[3])});
  }
  if (out.empty()) throw ConfigError(path + ": no force samples");
  return out;
}

std::vector<ForceSample> readForceCsv(const std::string& path) {
  return parseForceCsv(readInputFile(path, kMaxForceCsvBytes, "force CSV"), path);
}

}  // namespace armd::sim
