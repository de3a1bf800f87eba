#include "operator_commands.hpp"

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>
#include <vector>

#include "armd/core/trajectory.hpp"

namespace armd {

namespace {

std::string statusReply(const StatusRecord& s, const SaveReport* save) {
  nlohmann::ordered_json j;
  j["t_s"] = s.t_s;
  j["phase"] = s.phase;
  j["override"] = s.override_active != 0;
  j["mode"] = s.test_mode ? "test" : "train";
  j["adapting"] = s.adapting != 0;
  j["q_rad"] = {s.q[0], s.q[1]};
  j["e_rad"] = {s.e[0], s.e[1]};
  j["a_hat"] = std::vector<double>(s.a_hat, s.a_hat + kParams);
  j["f_main_n"] = std::vector<double>(s.f_main_n, s.f_main_n + 3);
  j["cycles"] = s.cycles;
  j["deadline_misses"] = s.deadline_misses;
  j["overruns"] = s.overruns;
  j["collision"] = {{"armed", s.collision_armed != 0},
                    {"level", contactLevelName(static_cast<ContactLevel>(s.contact_level))},
                    {"reaction", collisionReactionName(static_cast<CollisionReaction>(s.reaction))},
                    {"adaptation_gated", s.adaptation_gated != 0},
                    {"collisions", s.collisions},
                    {"contacts", s.contacts}};
  if (save != nullptr && save->any) {
    j["last_save"] = {{"ok", save->ok}, {"t_s", save->t_s}, {"age_s", save->age_s}, {"error", save->error}};
  } else {
    j["last_save"] = nullptr;
  }
  return "ok status " + j.dump();
}

}  // namespace

std::string handleOperatorCommand(const std::string& line, const Config& cfg, const ControlCycle& cycle,
                                  SpscQueue<OperatorCommand>& commands, const StatusRecord& status,
                                  bool have_status, const SaveReport* last_save) {
  static const char* kHelp = "commands: status hold retrain estimate save-params recover stop";
  if (line.empty() || line.size() > 64 ||
      std::any_of(line.begin(), line.end(), [](char c) { return !std::isprint(static_cast<unsigned char>(c)); })) {
    return std::string("error: malformed request; ") + kHelp;
  }
  if (line == "status") return have_status ? statusReply(status, last_save) : "ok status {\"t_s\":null}";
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
