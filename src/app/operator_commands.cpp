#include "operator_commands.hpp"

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>
#include <vector>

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
  j["arm_mode"] = armModeName(static_cast<ArmMode>(s.mode));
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

std::string handleOperatorCommand(const std::string& line, const Config& cfg, const SendCommand& send,
                                  const LiveStatus& live) {
  static const char* kHelp = "commands: status watch hold retrain estimate save-params recover stop";
  if (line.empty() || line.size() > 64 ||
      std::any_of(line.begin(), line.end(), [](char c) { return !std::isprint(static_cast<unsigned char>(c)); })) {
    return std::string("error: malformed request; ") + kHelp;
  }
  if (line == "status") return "ok status " + statusJson(cfg, live);
  OperatorCommand c = OperatorCommand::kNone;
  for (OperatorCommand known : {OperatorCommand::kHold, OperatorCommand::kRetrain, OperatorCommand::kEstimate,
                                OperatorCommand::kSaveParams, OperatorCommand::kStop, OperatorCommand::kRecover}) {
    if (line == operatorCommandName(known)) c = known;
  }
  if (c == OperatorCommand::kNone) return "error: unknown command '" + line + "'; " + kHelp;
  const std::optional<CommandReply> reply = send(c);
  if (!reply)
    return "error: " + line + ": no verdict from the control thread in time (busy, or the run is ending); see status";
  const std::string mode = armModeName(reply->mode);
  if (!reply->admitted) return "error: " + line + ": " + reply->reason + " (mode " + mode + ")";
  return "ok " + line + ": " + reply->reason + " (mode " + mode + ")";
}

}  // namespace armd
