// Live telemetry for PlotJuggler (issue 21, docs/telemetry.md): one JSON object per UDP
// datagram, formatted and sent by the logger thread from the control records it drains.
// The control cycle never sends; a send that fails is counted, never retried or waited for.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "armd/runtime/config.hpp"
#include "armd/runtime/records.hpp"

namespace armd {

// PlotJuggler's UDP server reads each datagram into a 2048-byte buffer: a longer one is cut
// and fails to parse, which stops its server. Every datagram is shorter than this.
constexpr std::size_t kTelemetryMaxDatagramBytes = 2048;

// What a datagram carries besides the fields every run has.
struct TelemetryContent {
  bool compliance = false;  // deflection_m (compliance.enabled)
};

// Formats one control record as a JSON object (no newline) into out[0, size): the length,
// or 0 if it does not fit. Groups with a non-finite member (the truth on the rig, the
// estimator off) are left out: JSON has no NaN. No allocation.
std::size_t formatTelemetryDatagram(const ControlRecord& rec, const TelemetryContent& content, char* out,
                                    std::size_t size) noexcept;

// Picks which records go out: the first whose run time t_s reaches each multiple of
// 1/rate_hz (half a record period early counts: t_s is a sum of cycle periods). Records
// arrive every 1/record_rate_hz >= 1/rate_hz, so the mean rate is rate_hz exactly and the
// spacing a whole number of record periods. After a gap (dropped records) it starts afresh
// rather than burst to catch up.
class TelemetryPacer {
 public:
  void configure(double rate_hz, double record_rate_hz) noexcept;
  bool due(double t_s) noexcept;

 private:
  double period_s_ = 0.01;
  double slack_s_ = 0.005;
  double next_s_ = 0.0;
  bool started_ = false;
};

// The UDP sender. open() makes a non-blocking datagram socket (not connected: an absent
// listener costs nothing and reports nothing); offer() paces, formats and sends.
class UdpTelemetry {
 public:
  UdpTelemetry() = default;
  ~UdpTelemetry();
  UdpTelemetry(const UdpTelemetry&) = delete;
  UdpTelemetry& operator=(const UdpTelemetry&) = delete;

  // false with a message if the socket cannot be made; `record_rate_hz` is
  // run.control_log_rate_hz (config validation keeps settings.rate_hz at or below it).
  bool open(const TelemetrySettings& settings, double record_rate_hz, const TelemetryContent& content,
            std::string* error);
  bool isOpen() const { return fd_ >= 0; }
  void offer(const ControlRecord& rec) noexcept;

  std::uint64_t sent() const { return sent_; }            // handed to the kernel
  std::uint64_t dropped() const { return dropped_; }      // sendto failed (EAGAIN, ENOBUFS, ...)
  std::uint64_t oversized() const { return oversized_; }  // would not fit kTelemetryMaxDatagramBytes (never seen)
  std::size_t maxBytes() const { return max_bytes_; }     // the longest datagram sent
  int firstErrno() const { return first_errno_; }         // of the first drop (0: none)

 private:
  int fd_ = -1;
  sockaddr_in destination_{};
  TelemetryPacer pacer_;
  TelemetryContent content_;
  char buffer_[kTelemetryMaxDatagramBytes];
  std::uint64_t sent_ = 0, dropped_ = 0, oversized_ = 0;
  std::size_t max_bytes_ = 0;
  int first_errno_ = 0;
};

}  // namespace armd
