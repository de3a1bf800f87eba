// A run of armd: prepare (everything that can be refused before anything is touched),
// open (backend, log directory), run (virtual or real-time clock), summarise.
#include "armd/app.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <grp.h>
#include <pwd.h>
#include <sched.h>
#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <climits>
#include <cstdio>
#include <cerrno>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>

#include "armd/runtime/config.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "armd/runtime/flight_recorder.hpp"
#include "armd/runtime/learned_params.hpp"
#include "armd/runtime/log_dir.hpp"
#include "armd/runtime/outputs.hpp"
#include "armd/runtime/plan_report.hpp"
#include "backends.hpp"
#include "log_drain.hpp"
#include "run_loops.hpp"
#include "signals.hpp"
#include "summary.hpp"

namespace armd {

namespace {

// What was read and checked before the run.
struct RunContext {
  LoadedConfig loaded;
  std::unique_ptr<Backend> backend;
  PlanReport plan;
  bool has_learned = false;
  LearnedParams learned;
  std::string log_dir;
  bool replace_outputs = false;
};

// The same file, by path (made absolute, the parent resolved) or by inode where both exist.
bool sameFile(const std::string& a, const std::string& b) {
  struct stat sa, sb;
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  const auto normal = [](const std::string& p) {
    const std::string::size_type slash = p.rfind('/');
    const std::string parent = slash == std::string::npos ? "." : slash == 0 ? "/" : p.substr(0, slash);
    char resolved[PATH_MAX];
    const std::string base = slash == std::string::npos ? p : p.substr(slash + 1);
    return ::realpath(parent.c_str(), resolved) ? std::string(resolved) + "/" + base : p;
  };
  return normal(a) == normal(b);
}

// params.save may not name any of the run's inputs or outputs (issue 18): the extra copy of
// the learned parameters would overwrite a log, a config or the model it starts from.
void checkParamsSave(const RunContext& ctx) {
  const Config& cfg = ctx.loaded.config;
  const std::string& save = cfg.params.save;
  if (save.empty()) return;
  std::vector<std::pair<std::string, std::string>> taken;  // path, what it is
  for (const std::string& f : cfg.source_files) taken.emplace_back(f, "configuration file");
  if (!cfg.params.load.empty()) taken.emplace_back(cfg.params.load, "params.load (the model this run starts from)");
  const YAML::Node& eff = ctx.loaded.source.effective;
  if (eff["sim"] && eff["sim"]["external_force"] && eff["sim"]["external_force"]["csv"]) {
    const std::string csv = eff["sim"]["external_force"]["csv"].as<std::string>();
    if (!csv.empty()) taken.emplace_back(csv, "force CSV (sim.external_force.csv)");
  }
  if (eff["mujoco"] && eff["mujoco"]["model"]) taken.emplace_back(eff["mujoco"]["model"].as<std::string>(), "MJCF model");
  for (const char* out : kOutputNames) taken.emplace_back(ctx.log_dir + "/" + out, "output of this run");
  taken.emplace_back(ctx.log_dir + "/" + kManifestName, "log directory's manifest");
  taken.emplace_back(ctx.log_dir + "/" + kPreviousDir + "/learned_params.yaml", "earlier model kept by --replace");
  taken.emplace_back(ctx.log_dir, "log directory");
  // Issue 29: a file under armd's own reserved names (.armd-reserve-*, .armd-tmp-*, the
  // manifests) inside the log directory would block the next --replace.
  const std::string base = save.substr(save.find_last_of('/') == std::string::npos ? 0 : save.find_last_of('/') + 1);
  const std::string save_dir = base.size() == save.size()     ? "."
                               : base.size() + 1 == save.size() ? "/"
                                                                : save.substr(0, save.size() - base.size() - 1);
  if (base.rfind(".armd", 0) == 0 && sameFile(save_dir, ctx.log_dir)) {
    throw ConfigError((ctx.loaded.source.overridden.count("params.save") ? std::string("--set")
                                                                          : ctx.loaded.source.fileOf("params.save")) +
                      " params.save: '" + save + "' has a name armd reserves for itself in the log directory (" +
                      ".armd*: reserves, temporaries, manifests); choose another file");
  }
  for (const auto& [path, what] : taken) {
    if (sameFile(save, path)) {
      const bool by_set = ctx.loaded.source.overridden.count("params.save") > 0;
      throw ConfigError((by_set ? std::string("--set") : ctx.loaded.source.fileOf("params.save")) + " params.save: '" +
                        save + "' is the run's " + what +
                        (path == save ? "" : " '" + path + "'") + "; choose another file");
    }
  }
}

// What the real-time thread and the command socket will need, checked before anything is
// written (issue 18: these failed after the start with exit 3 and partial outputs), and
// after the devices (issue 27: without the DAQ the operator's command names the device, not
// /run/armd, which only tools/armd.service creates): the CPU exists for this process, the
// socket's directory exists and is writable, its group exists, and nothing but a stale
// socket sits at its path.
void checkRealtimeSetup(const RunContext& ctx) {
  const Config& cfg = ctx.loaded.config;
  if (!cfg.realtime_clock) return;
  const RealtimeSettings& rt = cfg.realtime;
  const std::string where = ctx.loaded.source.fileOf("realtime");
  if (rt.cpu >= 0) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (::sched_getaffinity(0, sizeof allowed, &allowed) == 0 && (rt.cpu >= CPU_SETSIZE || !CPU_ISSET(rt.cpu, &allowed))) {
      throw ConfigError(where + ": realtime.cpu: CPU " + std::to_string(rt.cpu) + " is not online or not allowed for "
                        "this process (" + std::to_string(CPU_COUNT(&allowed)) + " allowed); isolcpus and taskset "
                        "must leave it to armd");
    }
  }
  if (rt.socket_path.empty()) return;
  const std::string& path = rt.socket_path;
  const auto slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    const passwd* user = ::getpwuid(::geteuid());
    throw ConfigError(where + ": realtime.socket: directory '" + dir + "' does not exist" +
                      (dir == "/run/armd" ? " (tools/armd.service creates it at start)" : "") +
                      "; create it: sudo install -d -m 0750 -o " + (user ? user->pw_name : "$USER") + " -g armd " +
                      dir + " (the unit's mode and group), or choose another with --set realtime.socket=PATH");
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw ConfigError(where + ": realtime.socket: directory '" + dir + "' is not writable");
  }
  if (::lstat(path.c_str(), &st) == 0 && !S_ISSOCK(st.st_mode)) {
    throw ConfigError(where + ": realtime.socket: '" + path + "' exists and is not a socket");
  }
  if (!rt.socket_group.empty() && ::getgrnam(rt.socket_group.c_str()) == nullptr) {
    throw ConfigError(where + ": realtime.socket_group: no group '" + rt.socket_group + "'");
  }
}

// The configuration itself: composed, validated, the backend's sections read, the plan
// analysed. What armd config --print checks. Throws ConfigError.
void prepareConfiguration(const CliOptions& options, RunContext* ctx) {
  if (options.config_paths.empty()) throw ConfigError("no configuration given: use --config FILE");
  loadConfig(options.config_paths, options.overrides, &ctx->loaded);
  ctx->backend = readBackend(&ctx->loaded);
  const Config& cfg = ctx->loaded.config;
  ctx->plan = analyzePlan(cfg);
  if (!ctx->plan.errors.empty()) {
    throw ConfigError(ctx->loaded.source.fileOf("trajectory.phases") + ": trajectory: " + ctx->plan.errors.front());
  }
  // The virtual clock has nobody to stop a phase that runs until stopped: it would write
  // logs as fast as the CPU allows (1.3 GB in 120 s). run.max_duration_s bounds it.
  const int last = cfg.plan.count - 1;
  if (!cfg.realtime_clock && last >= 0 && cfg.plan.phases[last].duration_s == kUntilStopped &&
      !(cfg.run.max_duration_s > 0.0)) {
    throw ConfigError(ctx->loaded.source.fileOf("trajectory.phases") + ": trajectory.phases." + std::to_string(last) +
                      " (" + cfg.phase_names[last] + "): runs until stopped, which never comes on the virtual clock; "
                      "set run.max_duration_s (or use a real-time clock)");
  }
}

// Everything that can be rejected before anything is written or moved. Throws ConfigError.
void prepare(const CliOptions& options, RunContext* ctx) {
  prepareConfiguration(options, ctx);
  const Config& cfg = ctx->loaded.config;
  if (!cfg.params.load.empty()) {
    ctx->learned = loadLearnedParams(cfg.params.load);
    AdaptiveController probe;
    if (!probe.configure(cfg.controller)) throw ConfigError(cfg.source_file + ": controller settings rejected");
    applyLearnedParams(ctx->learned, cfg.params.load, &probe);
    // The same drive-limit check as controller.initial_a_hat (issue 18).
    const std::string beyond = modelBeyondTheDrives(cfg.arm, probe.aHat());
    if (!beyond.empty()) throw ConfigError(cfg.params.load + ": a_hat: " + beyond);
    const std::string indefinite = modelInertiaNotPositive(cfg.arm, probe.aHat());  // issue 29: a1 = a3 = -50
    if (!indefinite.empty()) throw ConfigError(cfg.params.load + ": a_hat: " + indefinite);
    ctx->has_learned = true;
    // The model's JR3 calibration (issue 28 item 6) unless the configuration sets its own.
    EstimatorSettings& est = ctx->loaded.config.estimator;
    if (ctx->learned.torque_scale_calibrated && !est.torque_scale_calibrated) {
      est.torque_scale_calibrated = true;
      est.torque_scale = ctx->learned.torque_scale;
      est.torque_scale_source = cfg.params.load;
    }
  }
  ctx->log_dir = options.log_dir.empty() ? cfg.run.log_dir : options.log_dir;
  const std::string unsafe = unsafeTextReason(ctx->log_dir);
  if (!unsafe.empty()) {
    throw ConfigError("--log-dir: " + unsafe + " in '" + printableText(ctx->log_dir) + "'; only printable text is accepted");
  }
  ctx->replace_outputs = options.replace_outputs;
  ctx->loaded.source.effective["run"]["log_dir"] = ctx->log_dir;
  checkParamsSave(*ctx);
}

// What the CSV files of this run will take on disk, for the free-space check before motion:
// the planned duration (or run.max_duration_s; 10 minutes for a run until stopped, after
// its planned phases) at the logging rates, with generous bytes per row. Computed in double
// and saturated at UINT64_MAX, so that no plan length (a phase or hold of 1e9 s, 1e299 s)
// wraps around to a small number (issue 29 item 2).
std::uint64_t expectedLogBytes(const Config& cfg, const PlanReport& plan) {
  double duration_s = plan.planned_duration_s;
  const bool until_stopped = cfg.plan.count > 0 && cfg.plan.phases[cfg.plan.count - 1].duration_s >= kUntilStopped;
  if (until_stopped) {
    PhasePlan planned = cfg.plan;
    planned.count -= 1;  // the phases before the open-ended hold
    duration_s = plannedDuration(planned, cfg.arm.home_position_rad) + 600.0;
  }
  if (cfg.run.max_duration_s > 0.0) duration_s = std::min(duration_s, cfg.run.max_duration_s);
  constexpr double kControlRowBytes = 1000.0;  // 61 columns, measured ~700
  const double params_row_bytes =
      18.0 * (1 + kParams + cfg.controller.rbf[0].nodeCount() + cfg.controller.rbf[1].nodeCount() + 4);
  const double bytes = duration_s * cfg.run.control_log_rate_hz * kControlRowBytes +
                       (duration_s / cfg.run.params_log_period_s + 2.0) * params_row_bytes;
  constexpr double kMaxBytes = 1.8e19;  // below 2^64 = 1.8447e19: the cast is defined
  if (!(bytes < kMaxBytes)) return std::numeric_limits<std::uint64_t>::max();
  return static_cast<std::uint64_t>(bytes);
}

// effective_config.yaml's text: every file composed, in order (extends included), then
// every value the run uses.
std::string effectiveConfigText(const RunContext& ctx) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  std::string files;
  for (std::size_t i = 0; i < ctx.loaded.config.source_files.size(); ++i) {
    files += "\n  " + std::to_string(i + 1) + ". " + ctx.loaded.config.source_files[i];
  }
  std::string inputs;
  for (const InputRecord& r : inputsRead()) {
    inputs += "\n  " + r.sha256 + "  " + r.path + " (" + r.what + ", " + std::to_string(r.bytes) + " bytes)";
  }
  e << YAML::Comment("effective configuration of this run, composed of these files in order (each file after the "
                     "files it extends; each later one overrides the earlier ones key by key), with defaults and "
                     "--set applied:" + files +
                     // Issue 29 item 4: each input as read, so that a run can be reproduced or shown not to be.
                     "\ninputs read (SHA-256, path, kind, size):" + inputs);
  e << ctx.loaded.source.effective;
  return std::string(e.c_str()) + "\n";
}

// Throws ConfigError (before motion: exit 2).
void writeEffectiveConfig(const RunContext& ctx, LogDirectory& dir) {
  std::string error;
  if (!dir.writeAtomic("effective_config.yaml", effectiveConfigText(ctx), &error)) throw ConfigError(error);
}

// Real-time privileges and the command socket, checked before anything is written.
// Returns 0 or the exit code.
int checkRealtimeReadiness(const Config& cfg, CommandServer* server) {
  if (!cfg.realtime_clock) return kExitCompleted;
  const std::string lock = probeMemoryLock(), sched = probeRealtimeScheduling(cfg.realtime.priority);
  for (const std::string& problem : {lock, sched}) {
    if (problem.empty()) continue;
    if (cfg.realtime.enforce) {
      spdlog::error("{}; realtime.policy is enforce; nothing was started or written (exit {})", problem,
                    static_cast<int>(kExitHardware));
      return kExitHardware;
    }
    spdlog::warn("{}; continuing (realtime.policy warn)", problem);
  }
  std::string error;
  if (!cfg.realtime.socket_path.empty() &&
      !server->open(cfg.realtime.socket_path, cfg.realtime.socket_mode, cfg.realtime.socket_group, &error)) {
    spdlog::error("command socket: {}; nothing was started or written (exit {})", error,
                  static_cast<int>(kExitHardware));
    return kExitHardware;
  }
  return kExitCompleted;
}

struct ExitVerdict {
  int exit_code = kExitCompleted;
  std::string reason;
};

ExitVerdict judge(const RunOutcome& outcome, const ControlCycle& cycle) {
  ExitVerdict v;
  v.reason = cycle.stopRequested() ? "operator_stop" : statusReason(outcome.status);
  if (outcome.signal_number != 0) {
    v.exit_code = signalExitCode(outcome.signal_number);
    v.reason = signalReason(outcome.signal_number);
    spdlog::warn("stopped by signal {}: outputs at zero volts", outcome.signal_number);
  } else if (outcome.status == CycleStatus::kSafetyStop) {
    v.exit_code = kExitSafety;
    if (outcome.deadline_stop) v.reason = "deadline";
    spdlog::error("safety stop at t = {:.3f} s: {}; outputs at zero volts", cycle.timeS(),
                  outcome.stop_detail.empty() ? faultText(cycle.stats()) : outcome.stop_detail);
  } else if (outcome.status == CycleStatus::kHardwareFault) {
    v.exit_code = kExitHardware;
    spdlog::error("hardware fault at t = {:.3f} s: {}; outputs at zero volts", cycle.timeS(), faultText(cycle.stats()));
  }
  return v;
}

// After a clean stop the learned parameters go to the log dir and params.save; after a
// fault the adaptation may have run on bad data: kept for diagnosis only, never over a
// parameter file someone relies on. Written into the space reserved at open, so that a full
// disk does not lose a training. Returns "" or what could not be written.
std::string saveLearned(const RunContext& ctx, const ControlCycle& cycle, const ExitVerdict& verdict,
                        int signal_number, LogDirectory& dir) {
  const Config& cfg = ctx.loaded.config;
  const double trained_s = static_cast<double>(cycle.stats().adapting_cycles) / cfg.run.rate_hz;
  LearnedParams learned = captureLearnedParams(cycle.controller(), cfg.source_file,
                                               trained_s + (ctx.has_learned ? ctx.learned.trained_s : 0.0));
  learned.torque_scale_calibrated = cfg.estimator.torque_scale_calibrated;  // beside the friction parameters
  learned.torque_scale = cfg.estimator.torque_scale;
  const bool clean_stop = verdict.exit_code == kExitCompleted || (signal_number != 0 && cfg.params.save_on_stop);
  const std::string name = clean_stop ? "learned_params.yaml" : "learned_params_at_fault.yaml";
  std::string error;
  if (!dir.writeReserved(ReserveSlot::kLearnedParams, name, learnedParamsToYaml(learned), &error)) {
    spdlog::error("{}", error);
    return error;
  }
  if (!clean_stop) {
    spdlog::warn("learned parameters at the fault written to {}/learned_params_at_fault.yaml only", dir.path());
  } else if (!cfg.params.save.empty()) {
    try {
      saveLearnedParams(cfg.params.save, learned);
    } catch (const std::exception& e) {
      spdlog::error("params.save: {} (the learned parameters are in {}/learned_params.yaml)", e.what(), dir.path());
      return e.what();
    }
  }
  return "";
}

// Open -> run -> summarise.
int execute(RunContext& ctx) {
  const Config& cfg = ctx.loaded.config;

  // Open: privileges, socket and hardware before anything is written (a missing device
  // leaves no trace), then the log directory.
  CommandServer server;
  if (const int code = checkRealtimeReadiness(cfg, &server); code != kExitCompleted) return code;
  std::string error;
  const std::unique_ptr<Hal> hal = ctx.backend->open(&error);
  if (!hal) {
    spdlog::error("{}; nothing was started or written (exit {})", error, static_cast<int>(kExitHardware));
    return kExitHardware;
  }
  setEmergencyHal(hal.get());
  struct ClearEmergency {
    ~ClearEmergency() { setEmergencyHal(nullptr); }
  } clear_emergency;
  // The cycle is configured before the log directory is touched: a refusal writes nothing.
  LogQueues queues;
  ControlCycle cycle(cfg, *hal, queues.control, queues.params);
  cycle.setEstimateLog(&queues.estimates);
  cycle.setComplianceLog(&queues.compliance);
  cycle.setCollisionLog(&queues.collisions);
  cycle.setScoreLog(&queues.scores, &queues.score_models);
  if (!cycle.configure(&error)) throw ConfigError(cfg.source_file + ": " + error);
  if (ctx.has_learned) {
    applyLearnedParams(ctx.learned, cfg.params.load, &cycle.controller());
    if (ctx.learned.desired_path_feedforward != cfg.controller.hinge.desired_path_feedforward) {
      spdlog::info("{}: hinge feedforward {} (the model's)", cfg.params.load,
                   ctx.learned.desired_path_feedforward ? "desired" : "measured");
    }
    for (int i = 0; i < kJoints; ++i) {
      if (ctx.learned.presliding_rad[i] != cfg.controller.hinge.presliding_rad[i]) {
        spdlog::info("{}: joint{} presliding_rad {} (the model's; controller.hinge.presliding_rad is {})",
                     cfg.params.load, i + 1, ctx.learned.presliding_rad[i], cfg.controller.hinge.presliding_rad[i]);
      }
    }
  }
  LogDirectory dir;
  dir.protectInputs(inputsRead());  // --replace never removes or overwrites what this run read
  if (!dir.open(ctx.log_dir, cfg.run.replace_outputs || ctx.replace_outputs, expectedLogBytes(cfg, ctx.plan), &error)) {
    throw ConfigError(error);
  }
  for (const std::string& what : dir.replaced()) spdlog::info("--replace: {} in {}", what, ctx.log_dir);
  writeEffectiveConfig(ctx, dir);
  LogDrain logs(dir, cfg, queues);

  // Run.
  cycle.start();
  const double wall_start = monotonicS();
  VirtualClockRun virtual_run(cfg, cycle, logs);
  std::unique_ptr<RealtimeRun> realtime_run;
  RunOutcome outcome;
  if (cfg.realtime_clock) {
    realtime_run = std::make_unique<RealtimeRun>(cfg, cycle, logs, server);
    outcome = realtime_run->run(ctx.log_dir);
    if (outcome.failed_to_start != 0) return outcome.failed_to_start;
  } else {
    outcome = virtual_run.run(ctx.backend->name(), ctx.log_dir);
  }
  cycle.safeStop();
  const double wall_s = monotonicS() - wall_start;
  cycle.recordParams();
  logs.drainOnce();

  // Summarise: the learned parameters first, so that a full disk cannot lose a training.
  ExitVerdict verdict = judge(outcome, cycle);
  const std::string learned_error = saveLearned(ctx, cycle, verdict, outcome.signal_number, dir);
  if (verdict.exit_code == kExitHardware || verdict.exit_code == kExitSafety) {
    // The flight recorder: the last cycles before the fault, every one of them.
    std::string ring_error;
    if (dir.writeReserved(ReserveSlot::kFaultRing, "fault_ring.csv", flightRecorderCsv(cycle.flightRecorder()),
                          &ring_error)) {
      spdlog::warn("the last {} cycles before the stop written to {}/fault_ring.csv", cycle.flightRecorder().size(),
                   dir.path());
    } else {
      spdlog::error("flight recorder: {}", ring_error);
    }
  }
  logs.flush();
  // Outputs lost after motion began: the run's own end stands in summary.json; the exit code
  // says 5 when it would otherwise have said 0.
  std::string output_failures = logs.writeFailures();
  if (!learned_error.empty()) output_failures += (output_failures.empty() ? "" : "; ") + learned_error;
  if (!output_failures.empty() && verdict.exit_code == kExitCompleted) verdict.exit_code = kExitOutput;
  const RunSummaryInputs summary{cfg,        ctx.plan,   ctx.backend->truth(), ctx.backend->name(),
                                 cycle,      logs,       queues.dropped(),     outcome,
                                 verdict.exit_code,      verdict.reason,       wall_s,
                                 realtime_run ? nullptr : &virtual_run,        realtime_run.get(),
                                 output_failures};
  std::string summary_error;
  if (!dir.writeReserved(ReserveSlot::kSummary, "summary.json", summaryJson(summary), &summary_error)) {
    spdlog::error("{}", summary_error);
    if (verdict.exit_code == kExitCompleted) verdict.exit_code = kExitOutput;
  }
  logRunResult(summary);
  if (verdict.exit_code == kExitOutput) {
    spdlog::error("run {} but outputs were lost: {} (exit {})", verdict.reason,
                  output_failures.empty() ? summary_error : output_failures, static_cast<int>(kExitOutput));
  }
  return verdict.exit_code;
}

void logPlan(const PlanReport& plan) {
  for (const std::string& line : plan.lines) spdlog::info("{}", line);
  for (const std::string& w : plan.warnings) spdlog::warn("{}", w);
}

}  // namespace

int runConfigPrint(const CliOptions& options) {
  // stdout holds the YAML only: messages go to stderr while this runs.
  struct StderrLogger {
    std::shared_ptr<spdlog::logger> previous = spdlog::default_logger();
    StderrLogger() {
      auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
      spdlog::set_default_logger(std::make_shared<spdlog::logger>("armd-config", sink));
      spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e [%^%l%$] %v");
    }
    ~StderrLogger() { spdlog::set_default_logger(previous); }
  } stderr_logger;
  RunContext ctx;
  try {
    prepareConfiguration(options, &ctx);
  } catch (const ConfigError& e) {
    spdlog::error("{}", e.what());
    return kExitConfig;
  } catch (const std::exception& e) {
    spdlog::error("internal error while reading the configuration: {}", e.what());
    return kExitInternal;
  }
  std::fputs(effectiveConfigText(ctx).c_str(), stdout);
  return std::fflush(stdout) == 0 ? kExitCompleted : kExitOutput;
}

int runArmd(const CliOptions& options) {
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e [%^%l%$] %v");
  // Installed first, so that a signal at any point ends in a defined state.
  installSignalHandlers();
  RunContext ctx;
  try {
    prepare(options, &ctx);
  } catch (const ConfigError& e) {
    spdlog::error("{}", e.what());
    spdlog::error("nothing was started or written (exit {})", static_cast<int>(kExitConfig));
    return kExitConfig;
  } catch (const std::exception& e) {
    spdlog::error("internal error while reading the configuration: {}", e.what());
    return kExitInternal;
  }
  logPlan(ctx.plan);
  const EstimatorSettings& est = ctx.loaded.config.estimator;
  if (est.enabled && !est.torque_scale_calibrated) {
    std::fprintf(stderr,
                 "armd: estimator.torque_scale: uncalibrated: the force estimates carry the motors' torque-constant "
                 "error as a scale (no JR3 calibration in the configuration or in params.load; docs/rig.md 3a)\n");
  } else if (est.enabled) {
    spdlog::info("estimator.torque_scale {} / {} (JR3 calibration, {})", est.torque_scale[0], est.torque_scale[1],
                 est.torque_scale_source);
  }
  if (pendingSignal() != 0) {
    spdlog::warn("stopped by signal {} before the run started; nothing was moved or written", pendingSignal());
    return signalExitCode(pendingSignal());
  }
  std::vector<std::string> found;  // the devices, opened read-only; nothing moves
  const bool usable = ctx.backend->describe(&found);
  for (const std::string& line : found) {
    if (line.find("ERROR") != std::string::npos) spdlog::error("{}", line);
    else spdlog::info("{}", line);
  }
  if (!usable) {
    spdlog::error("configuration {} is valid, but the devices are not usable (exit {})", ctx.loaded.config.source_file,
                  static_cast<int>(kExitHardware));
    return kExitHardware;
  }
  try {
    checkRealtimeSetup(ctx);
    std::string log_dir_error;  // --check is the run: the log directory's place too (issue 29)
    if (!LogDirectory::checkFileSystem(ctx.log_dir, &log_dir_error)) throw ConfigError(log_dir_error);
  } catch (const ConfigError& e) {
    spdlog::error("{}", e.what());
    spdlog::error("nothing was started or written (exit {})", static_cast<int>(kExitConfig));
    return kExitConfig;
  }
  if (options.check_only) {
    spdlog::info("configuration {} is valid{}", ctx.loaded.config.source_file,
                 ctx.has_learned ? " (learned parameters " + ctx.loaded.config.params.load + " match)" : "");
    return kExitCompleted;
  }
  try {
    return execute(ctx);
  } catch (const ConfigError& e) {  // before motion
    spdlog::error("{}", e.what());
    spdlog::error("the arm was not moved (exit {})", static_cast<int>(kExitConfig));
    return kExitConfig;
  } catch (const std::exception& e) {
    spdlog::error("internal error: {}", e.what());
    return kExitInternal;
  }
}

}  // namespace armd
