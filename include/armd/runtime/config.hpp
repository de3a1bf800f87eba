// armd's configuration: one schema for the rig and the simulation (docs/config.md).
// Plain structs of core settings, filled from YAML here; core never sees YAML.
#pragma once

#include <string>
#include <vector>

#include "armd/core/adaptive_controller.hpp"
#include "armd/core/admittance.hpp"
#include "armd/core/collision_detector.hpp"
#include "armd/core/drive_conversion.hpp"
#include "armd/core/force_estimation.hpp"
#include "armd/core/fts_processing.hpp"
#include "armd/core/joint_state_estimator.hpp"
#include "armd/core/kinematics.hpp"
#include "armd/core/trajectory.hpp"
#include "armd/runtime/deadline_policy.hpp"
#include "armd/runtime/saturation_monitor.hpp"
#include "armd/runtime/yaml_reader.hpp"

namespace armd {

constexpr int kConfigSchemaVersion = 1;
// Nothing planned (home, targets, trajectory extremes) may come closer to a soft limit than
// this: noise or the first cycles' tracking error would stop the arm at once (issue 18).
constexpr double kSoftLimitMarginRad = 0.01;

// run.control_log_decimation: how control.csv comes below the cycle rate (ControlDecimator).
enum class ControlLogDecimation { kFiltered, kSample };

struct RunSettings {
  std::string name = "armd";
  double rate_hz = 3000.0;
  DofMode dof = DofMode::kTwoDof;
  std::string log_dir = "logs";
  bool replace_outputs = false;  // an earlier run's outputs in log_dir: removed (true) or refused (false)
  double control_log_rate_hz = 100.0;
  ControlLogDecimation control_log_decimation = ControlLogDecimation::kFiltered;
  double params_log_period_s = 20.0;
  double max_duration_s = 0.0;  // end the run after this much time (0 = when the plan ends)
};

// The real-time thread (issue 5); used on the rig and by the simulation with clock realtime.
struct RealtimeSettings {
  bool enforce = true;                 // policy: enforce (exit 3 without SCHED_FIFO/mlockall) or warn
  int priority = 80;                   // SCHED_FIFO priority of the control thread
  int cpu = -1;                        // CPU affinity of the control thread (-1 = any)
  double deadline_tolerance_us = 50.0; // a wake-up later than this is a miss
  int max_consecutive_misses = 10;     // this many misses in a row -> safety stop
  double hard_limit_us = 1000.0;       // one wake-up later than this -> safety stop
  double logger_period_ms = 10.0;      // the logger thread sleeps this long between drains
  double status_period_s = 1.0;        // supervisor status line
  std::string socket_path;             // operator command socket ("" = none)
  int socket_mode = 0660;
  std::string socket_group;            // group owning the socket ("" = the process's)
  int stack_prefault_kib = 64;          // stack touched before the loop (at most 64 KiB)
  int cpu_dma_latency_us = 0;           // held in /dev/cpu_dma_latency during the run (-1 = leave alone)
};

struct ArmSettings {
  LinkLengths links;
  DriveConstants drive[kJoints];
  Vec2 home_position_rad = Vec2(-1.1, -3.141592653589793);  // pose at the first counter read
  Vec2 soft_limit_rad = Vec2(1.3089969389957472, 15.707963267948966);  // |q| >= -> stop (75 deg, 5 pi)
  int counter_bits = 24;
};

struct ExcitationSettings {
  std::vector<int> significant{0, 2, 7, 8};  // zero-based: a1, a3, a8, a9
  double min_eigenvalue = 1e-3;              // warn below
  double max_condition = 1e4;                // warn above
  double step_s = 0.01;
  double horizon_s = 1200.0;                 // analyse at most this much of a phase
};

struct ParamsSettings {
  std::string load;          // learned-parameter file to start from ("" = start from zero)
  std::string save;          // extra copy written at the end ("" = only the log directory)
  bool save_on_stop = true;  // also after a safety stop or a signal
};

struct SafetySettings {
  double max_tracking_error_rad = 0.5;  // |q - q_d| beyond this -> safety stop
  // Output at its limit (or at the dither's cap) for max_saturated_s without a break, or at
  // the same limit (+ or -) in max_saturated_fraction of the cycles of the last
  // saturation_window_s (an output that clips on the peaks of an oscillation pushed to one
  // side, such as a dither on a blocked joint) -> safety stop (stuck encoder, blocked joint).
  // The rig-like dynamic test's chatter reaches 29 % on one side (docs/config.md).
  double max_saturated_s = 0.05;
  double saturation_window_s = 0.2;
  double max_saturated_fraction = 0.5;
  double brake_decel_rad_s2 = 2.0;      // operator hold/retrain/recover: deceleration to rest from the current motion
  double max_speed_rad_s = 3.0;         // no planned phase may ask more of a joint
  double max_accel_rad_s2 = 20.0;      // nor more acceleration; a collision reflex brakes this hard
};

enum class EstimatorKind { kNone, kResidual, kMomentum };
enum class ForceReference { kSimTruth, kSensor, kNone };

// estimator.torque_scale's range: a torque constant off its data sheet by more than this
// is a wiring or configuration error, not a calibration.
constexpr double kMinTorqueScale = 0.5;
constexpr double kMaxTorqueScale = 2.0;

struct EstimatorSettings {
  bool enabled = false;
  EstimatorKind main = EstimatorKind::kResidual;     // feeds the controller (issue 4)
  EstimatorKind shadow = EstimatorKind::kMomentum;   // computed, logged and scored beside it
  EllipticSpec filter;                               // SPEC 6 step 2, designed for run.rate_hz
  MomentumObserverSettings momentum;
  ReversalHoldSettings reversal_hold;                // residual estimator only
  PostprocessSettings post;
  ForceReference reference = ForceReference::kSimTruth;  // what the estimate is scored against
  double score_rate_hz = 1000.0;
  double zero_force_below_n = 0.5;                   // reference norm below this counts as "no force"
  // Per joint, true Km / the controller's Km, calibrated against the JR3 by armd identify
  // (issue 28 item 6, core/torque_scale.hpp): both estimators' torque (and the detection
  // observer's) is multiplied by it before the pseudo-inverse. Absent: uncalibrated, 1.
  bool torque_scale_calibrated = false;
  Vec2 torque_scale = Vec2::Ones();
  std::string torque_scale_source;  // the file it came from: a config file, or params.load's model
};

struct FtsConfig {
  bool enabled = false;
  FtsSettings processing;
};

enum class ComplianceSource { kSensor, kEstimate };

struct ComplianceSettings {
  bool enabled = false;
  ComplianceSource source = ComplianceSource::kSensor;
  bool allow_estimator_reversal_hold = false;  // on hardware, with source estimate and estimator.reversal_hold
  AdmittanceSettings admittance;  // links, soft limits and pinv guard filled from arm/estimator
};

// Collision reflexes (issue 19, docs/config.md "Collisions").
//   reaction none     contact is this run's job: every detection is reported as a contact,
//                     nothing latches, nothing reacts
//   reaction stop     brake from the measured motion to rest at safety.max_accel_rad_s2, hold
//   reaction comply   position gains to zero: the learned model's gravity, Coriolis and
//                     friction at the measured state, less comply_damping x dq; bounded:
//                     beyond comply_max_drift_rad (any joint) from where it began, or after
//                     comply_max_time_s, the measured motion is braked to rest at
//                     safety.brake_decel_rad_s2 and held, latched as after a stop
//   reaction retreat  brake, then a straight line back to the nominal path's point
//                     retreat_distance_rad (joint space) behind the arm, then hold
// Adaptation is frozen while a contact is detected (or the JR3 reads more than gate_sensor_n
// with gate sensor) and for gate_holdoff_s after.
enum class CollisionReaction { kNone, kStop, kComply, kRetreat };
enum class ContactGate { kOff, kEstimate, kSensor };

// "none", "stop", "comply", "retreat"; "off", "estimate", "sensor" (as the YAML spells them).
const char* collisionReactionName(CollisionReaction reaction);
const char* contactGateName(ContactGate gate);

struct CollisionConfig {
  CollisionSettings detection;
  double observer_gain_per_s = 1000.0;  // the detection observer's K_O (no reversal hold)
  double observer_velocity_cutoff_hz = 100.0;  // and its velocity low-pass (faster than the estimator's)
  CollisionReaction reaction = CollisionReaction::kStop;
  double retreat_distance_rad = 0.05;
  double retreat_accel_rad_s2 = 0.5;
  double comply_damping_nm_s_rad = 1.0;
  double comply_max_drift_rad = 0.3;
  double comply_max_time_s = 60.0;
  ContactGate gate = ContactGate::kEstimate;
  double gate_holdoff_s = 1.0;
  double gate_sensor_n = 3.0;
};

// Live telemetry for PlotJuggler (issue 21, docs/telemetry.md): one JSON object per UDP
// datagram, sent by the logger thread from the control records (run.control_log_rate_hz),
// paced by the records' run time t_s.
struct TelemetrySettings {
  bool enabled = false;
  std::string host = "127.0.0.1";   // numeric IPv4 (or "localhost"): no name lookup
  int port = 9870;                  // PlotJuggler's UDP server default
  double rate_hz = 100.0;           // datagrams per second of run time; <= run.control_log_rate_hz
  int multicast_ttl = 0;            // hops of a multicast host (224.0.0.0/4): required there, 1..255
};

struct Config {
  std::string source_file;                 // the files given (--config), "a.yaml + b.yaml"
  std::vector<std::string> source_files;   // every file composed, in order: the given ones and those they extend
  RunSettings run;
  ArmSettings arm;
  JointStateSettings state;
  ControllerSettings controller;
  Vec9 initial_a_hat = Vec9::Zero();
  bool dither_on_hardware = false;      // controller.dither.allow_on_hardware
  PhasePlan plan;
  std::vector<std::string> phase_names;
  ExcitationSettings excitation;
  ParamsSettings params;
  SafetySettings safety;
  EstimatorSettings estimator;
  FtsConfig fts;
  ComplianceSettings compliance;
  CollisionConfig collision;
  bool realtime_clock = false;         // sim.clock realtime, or a hardware backend
  RealtimeSettings realtime;
  TelemetrySettings telemetry;         // telemetry.udp
  std::string backend = "sim";
};

// The parsed file plus what backends need to read their own sections from it.
struct LoadedConfig {
  Config config;
  ConfigSource source;
  YAML::Node root;
  YAML::Node sim_node;     // the `sim` section, parsed by the simulated backend
  YAML::Node comedi_node;  // `hal.comedi`, parsed by the Comedi backend
  YAML::Node jr3_node;     // `hal.jr3`, parsed by the JR3 backend
  YAML::Node mujoco_node;  // `mujoco`, parsed by the MuJoCo backend
};

// Reads the files, each preceded by the files it extends (config_extends.hpp), each later
// one overriding the earlier ones key by key (maps merge, lists
// and scalars replace), applies the --set overrides, validates everything but the backend
// sections (`sim`), which backendSection() hands to the backend's own parser.
// Throws ConfigError naming file, line and key.
void loadConfig(const std::vector<std::string>& paths, const std::vector<std::string>& overrides, LoadedConfig* out);
// Only the composition: the files merged and --set applied, nothing validated; comedi_node
// set (armd zero reads hal.comedi alone, so that an unrelated error cannot keep it from
// zeroing the outputs).
void composeConfigTree(const std::vector<std::string>& paths, const std::vector<std::string>& overrides,
                       LoadedConfig* out);
void loadConfig(const std::string& path, const std::vector<std::string>& overrides, LoadedConfig* out);

YamlSection simSection(LoadedConfig& loaded);
YamlSection comediSection(LoadedConfig& loaded);  // "hal.comedi"
YamlSection mujocoSection(LoadedConfig& loaded);  // "mujoco"
YamlSection jr3Section(LoadedConfig& loaded);     // "hal.jr3"

// The deadline policy's limits from the realtime section (both clocks use them).
DeadlineLimits deadlineLimits(const RealtimeSettings& realtime);

// "" or why a model with these parameters asks more of a drive than it gives (its gravity
// torque at the worst pose beyond arm.output_limit_v): for initial_a_hat and learned files.
std::string modelBeyondTheDrives(const ArmSettings& arm, const Vec9& a_hat);
// "" or where a model's inertia matrix H(q) is not positive definite inside the
// soft-limit box (H depends on q2 only: 1441 angles over [-min(limit, pi), min(limit, pi)]):
// a negative inertia the controller would divide by (issue 29 item 5).
std::string modelInertiaNotPositive(const ArmSettings& arm, const Vec9& a_hat);

std::string dofName(DofMode mode);
std::string referenceName(ForceReference reference);
std::string estimatorName(EstimatorKind kind);
std::string phaseTypeName(PhaseType type);

}  // namespace armd
