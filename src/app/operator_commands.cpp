#include "operator_commands.hpp"

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>
#include <vector>

#include "armd/core/trajectory.hpp"

namespace armd {

namespace {

std::vector<double> triple(const double v[3]) { return {v[0], v[1], v[2]}; }

}  // namespace

std::string statusJson(const Config& cfg, const LiveStatus& live) {
  if (!live.have_status) return "{\"t_s\":null}";
  const StatusRecord& s = live.latest;
  nlohmann::ordered_json j;
  j["t_s"] = s.t_s;
  j["phase"] = s.phase;
  const bool named = s.phase >= 0 && s.phase < static_cast<int>(cfg.phase_names.size());
  j["phase_name"] = named ? cfg.phase_names[static_cast<std::size_t>(s.phase)] : std::string();
  j["override"] = s.override_active != 0;
  j["mode"] = s.test_mode ? "test" : "train";
  j["adapting"] = s.adapting != 0;
  j["q_rad"] = {s.q[0], s.q[1]};
  j["e_rad"] = {s.e[0], s.e[1]};
  j["a_hat"] = std::vector<double>(s.a_hat, s.a_hat + kParams);
  j["f_main_n"] = triple(s.f_main_n);      // NaN (no sensor, no truth) is written as null
  j["f_shadow_n"] = triple(s.f_shadow_n);
  j["f_sensor_n"] = triple(s.f_sensor_n);
  j["f_true_n"] = triple(s.f_true_n);
  j["cycles"] = s.cycles;
  j["deadline_misses"] = s.deadline_misses;
  j["overruns"] = s.overruns;
  j["wakeup_us"] = {{"p50", live.wakeup.percentileUs(50.0)},
                    {"p99", live.wakeup.percentileUs(99.0)},
                    {"max", live.wakeup.maxUs()},
                    {"count", live.wakeup.count()},
                    {"last", s.last_wakeup_latency_us}};
  j["last_compute_us"] = s.last_compute_us;
  j["collision"] = {{"armed", s.collision_armed != 0},
                    {"level", contactLevelName(static_cast<ContactLevel>(s.contact_level))},
                    {"reaction", collisionReactionName(static_cast<CollisionReaction>(s.reaction))},
                    {"adaptation_gated", s.adaptation_gated != 0},
                    {"collisions", s.collisions},
                    {"contacts", s.contacts}};
  const SaveReport& save = live.save;
  if (save.any) {
    j["last_save"] = {{"ok", save.ok}, {"t_s", save.t_s}, {"age_s", save.age_s}, {"error", save.error}};
  } else {
    j["last_save"] = nullptr;
  }
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}


std::string handleOperatorCommand(const std::string& line, const Config& cfg, const ControlCycle& cycle,
                                  SpscQueue<OperatorCommand>& commands, const LiveStatus& live) {
  static const char* kHelp = "commands: status watch hold retrain estimate save-params recover stop";
  if (line.empty() || line.size() > 64 ||
      std::any_of(line.begin(), line.end(), [](char c) { return !std::isprint(static_cast<unsigned char>(c)); })) {
    return std::string("error: malformed request; ") + kHelp;
  }
  if (line == "status") return "ok status " + statusJson(cfg, live);
  const StatusRecord& status = live.latest;
  const bool have_status = live.have_status;
  OperatorCommand c = OperatorCommand::kNone;
  if (line == "hold") c = OperatorCommand::kHold;
  else if (line == "retrain") c = OperatorCommand::kRetrain;
  else if (line == "estimate") c = OperatorCommand::kEstimate;
  else if (line == "save-params") c = OperatorCommand::kSaveParams;
  else if (line == "stop") c = OperatorCommand::kStop;
  else if (line == "recover") c = OperatorCommand::kRecover;
  else return "error: unknown command '" + line + "'; " + kHelp;
  if (c != OperatorCommand::kStop && !have_status) return "error: not running yet, try again";
  const bool latched = status.contact_level == static_cast<std::int32_t>(ContactLevel::kCollision) ||
                       status.reaction != 0;
  if (c == OperatorCommand::kRecover && !latched) return "error: recover: no collision to recover from";
  if ((c == OperatorCommand::kRetrain || c == OperatorCommand::kHold) && latched) {
    return "error: " + line + ": a collision is latched; recover first (armd ctl recover)";
  }
  if (c == OperatorCommand::kRetrain) {
    bool has_training = false;
    for (int i = 0; i < cfg.plan.count; ++i)
      has_training = has_training || (cfg.plan.phases[i].adapts() && cfg.plan.phases[i].type == PhaseType::kSinusoids);
    if (!has_training) return "error: retrain: the configuration has no training phase";
    const Vec2 rest = brakeEndPosition(Vec2(status.q_nominal[0], status.q_nominal[1]),
                                       Vec2(status.dq_nominal[0], status.dq_nominal[1]), cfg.safety.brake_decel_rad_s2);
    if (!cycle.retrainFits(rest)) {
      return "error: retrain: the training trajectory from the current pose would cross a soft limit; move first";
    }
  }
  if (!commands.tryPush(c)) return "error: busy, try again";
  return "ok " + line;
}

}  // namespace armd
