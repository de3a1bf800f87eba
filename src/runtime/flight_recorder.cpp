#include "armd/runtime/flight_recorder.hpp"

#include <cmath>
#include <limits>
#include <cstdio>
#include <string>

#include "armd/runtime/outputs.hpp"

namespace armd {

void FlightRecorder::configure(std::size_t capacity) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  blank_ = FlightRecord{};
  blank_.t_s = blank_.wakeup_latency_us = blank_.compute_us = nan;
  for (int i = 0; i < kJoints; ++i) {
    blank_.sample_time_s[i] = blank_.dt_s[i] = blank_.monitor_v[i] = blank_.q[i] = blank_.dq[i] = nan;
    blank_.q_d[i] = blank_.dq_d[i] = blank_.e[i] = blank_.tau_cmd_nm[i] = blank_.command_v[i] = nan;
    blank_.tau_measured_nm[i] = nan;
  }
  for (int k = 0; k < 3; ++k) blank_.f_main_n[k] = blank_.f_shadow_n[k] = nan;
  blank_.phase = -1;
  ring_.assign(capacity < 1 ? 1 : capacity, blank_);
  clear();
}

namespace {

void appendNumber(std::string* out, double v) {
  char buffer[32];
  if (std::isnan(v)) {
    *out += "nan";
    return;
  }
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  *out += buffer;
}

template <typename T>
void appendInteger(std::string* out, T v) {
  *out += std::to_string(v);
}

}  // namespace

std::string flightRecorderCsv(const FlightRecorder& recorder) {
  std::string csv =
      "cycle,t_s,sample_time1_s,sample_time2_s,dt1_s,dt2_s,counter1_raw,counter2_raw,monitor1_v,monitor2_v,"
      "q1_rad,q2_rad,dq1_rad_s,dq2_rad_s,q_d1_rad,q_d2_rad,dq_d1_rad_s,dq_d2_rad_s,e1_rad,e2_rad,"
      "tau_cmd1_nm,tau_cmd2_nm,command1_v,command2_v,tau_measured1_nm,tau_measured2_nm,"
      "f_main_x_n,f_main_y_n,f_main_z_n,f_shadow_x_n,f_shadow_y_n,f_shadow_z_n,wakeup_latency_us,compute_us,"
      "phase,adapting,test_mode,clamped,output_written,fault_flags\n";
  csv.reserve(csv.size() + recorder.size() * 420);
  for (std::size_t i = 0; i < recorder.size(); ++i) {
    const FlightRecord& r = recorder.at(i);
    appendInteger(&csv, r.cycle);
    const double pairs_before[] = {r.t_s, r.sample_time_s[0], r.sample_time_s[1], r.dt_s[0], r.dt_s[1]};
    for (double v : pairs_before) {
      csv += ',';
      appendNumber(&csv, v);
    }
    for (int j = 0; j < kJoints; ++j) {
      csv += ',';
      appendInteger(&csv, r.counter_raw[j]);
    }
    const double* joint_columns[] = {r.monitor_v, r.q, r.dq, r.q_d, r.dq_d, r.e, r.tau_cmd_nm, r.command_v,
                                     r.tau_measured_nm};
    for (const double* column : joint_columns) {
      for (int j = 0; j < kJoints; ++j) {
        csv += ',';
        appendNumber(&csv, column[j]);
      }
    }
    for (const double* force : {r.f_main_n, r.f_shadow_n}) {
      for (int k = 0; k < 3; ++k) {
        csv += ',';
        appendNumber(&csv, force[k]);
      }
    }
    csv += ',';
    appendNumber(&csv, r.wakeup_latency_us);
    csv += ',';
    appendNumber(&csv, r.compute_us);
    for (std::int32_t v : {r.phase, r.adapting, r.test_mode, r.clamped, r.output_written}) {
      csv += ',';
      appendInteger(&csv, v);
    }
    csv += ',';
    appendInteger(&csv, r.fault_flags);
    csv += '\n';
  }
  return csv;
}

std::string writeFlightRecorderCsv(const std::string& path, const FlightRecorder& recorder) {
  try {
    writeFileAtomic(path, flightRecorderCsv(recorder));
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace armd
