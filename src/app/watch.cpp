#include "watch.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

#include "armd/app.hpp"
#include "armd/runtime/command_server.hpp"

namespace armd {

namespace {

using Json = nlohmann::json;

// A number as text, "-" for null/missing (a NaN the daemon sent as null).
std::string num(const Json& j, const char* format) {
  if (!j.is_number()) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, format, j.get<double>());
  return buf;
}

std::string at(const Json& j, const char* key, const char* format) {
  return j.contains(key) ? num(j[key], format) : "-";
}

std::string vectorRow(const Json& v, const char* format, int width) {
  std::string row;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string cell = v.is_array() && k < v.size() ? num(v[k], format) : "-";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%*s", width, cell.c_str());
    row += buf;
  }
  return row;
}

}  // namespace

std::string renderWatchScreen(const std::string& status_json, const std::string& socket_path) {
  const Json s = Json::parse(status_json, nullptr, false);
  if (s.is_discarded() || !s.is_object()) return "armd ctl watch: unreadable status line\n";
  if (s.contains("t_s") && s["t_s"].is_null()) return "armd ctl watch: " + socket_path + ": not running yet\n";
  std::string out;
  char line[256];
  const std::string phase_name = s.value("phase_name", std::string());
  std::snprintf(line, sizeof line, "armd  %s    t %s s    phase %s %s  (%s%s%s)\n", socket_path.c_str(),
                at(s, "t_s", "%.2f").c_str(), at(s, "phase", "%.0f").c_str(), phase_name.c_str(),
                s.value("mode", std::string("?")).c_str(), s.value("adapting", false) ? ", adapting" : "",
                s.value("override", false) ? ", operator" : "");
  out += line;
  out += "\n";
  const Json e = s.value("e_rad", Json::array());
  const Json q = s.value("q_rad", Json::array());
  std::snprintf(line, sizeof line, "tracking error e   %12s %12s rad\nposition q         %12s %12s rad\n",
                e.size() > 0 ? num(e[0], "%.3e").c_str() : "-", e.size() > 1 ? num(e[1], "%.3e").c_str() : "-",
                q.size() > 0 ? num(q[0], "%.5f").c_str() : "-", q.size() > 1 ? num(q[1], "%.5f").c_str() : "-");
  out += line;
  out += "\nparameter estimate a_hat (A-17)\n";
  const Json a = s.value("a_hat", Json::array());
  for (std::size_t row = 0; row < 3; ++row) {
    std::string text = " ";
    for (std::size_t k = row * 3; k < row * 3 + 3; ++k) {
      std::snprintf(line, sizeof line, "  a%zu %10s", k + 1, k < a.size() ? num(a[k], "%.4f").c_str() : "-");
      text += line;
    }
    out += text + "\n";
  }
  out += "\nforce [N]                   x         y         z\n";
  const struct {
    const char* label;
    const char* key;
  } forces[] = {{"estimate (main)   ", "f_main_n"},
                {"estimate (shadow) ", "f_shadow_n"},
                {"sensor (JR3)      ", "f_sensor_n"},
                {"truth (simulated) ", "f_true_n"}};
  for (const auto& f : forces) {
    out += std::string("  ") + f.label + vectorRow(s.value(f.key, Json()), "%.3f", 10) + "\n";
  }
  const Json c = s.value("collision", Json::object());
  std::snprintf(line, sizeof line, "\ncollision  %s, level %s, reaction %s%s; collisions %s, contacts %s\n",
                c.value("armed", false) ? "armed" : "not armed", c.value("level", std::string("-")).c_str(),
                c.value("reaction", std::string("-")).c_str(),
                c.value("adaptation_gated", false) ? ", adaptation gated" : "", at(c, "collisions", "%.0f").c_str(),
                at(c, "contacts", "%.0f").c_str());
  out += line;
  const Json w = s.value("wakeup_us", Json::object());
  std::snprintf(line, sizeof line,
                "\ndeadlines  wake-up p50 %s us, p99 %s us, max %s us (last %s us) over %s cycles\n"
                "           misses %s, overruns %s; last compute %s us\n",
                at(w, "p50", "%.0f").c_str(), at(w, "p99", "%.0f").c_str(), at(w, "max", "%.1f").c_str(),
                at(w, "last", "%.1f").c_str(), at(w, "count", "%.0f").c_str(), at(s, "deadline_misses", "%.0f").c_str(),
                at(s, "overruns", "%.0f").c_str(), at(s, "last_compute_us", "%.1f").c_str());
  out += line;
  return out;
}

int runWatch(const std::string& socket_path, int frames, int timeout_ms) {
  std::string error;
  const int fd = connectCommandSocket(socket_path, timeout_ms, &error);
  if (fd < 0) {
    std::fprintf(stderr, "armd ctl watch: %s\n", error.c_str());
    return kExitHardware;
  }
  const char request[] = "watch\n";
  if (::send(fd, request, sizeof request - 1, MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof request - 1)) {
    std::fprintf(stderr, "armd ctl watch: %s: write failed: %s\n", socket_path.c_str(), std::strerror(errno));
    ::close(fd);
    return kExitHardware;
  }
  const bool terminal = ::isatty(STDOUT_FILENO) != 0;
  std::string pending;
  int drawn = 0;
  bool subscribed = false;
  int code = kExitCompleted;
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, timeout_ms);
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) {
      std::fprintf(stderr, "armd ctl watch: %s: no status within %d ms\n", socket_path.c_str(), timeout_ms);
      code = kExitHardware;
      break;
    }
    char buf[4096];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) {
      std::fprintf(stderr, "armd ctl watch: %s: the daemon closed the stream (the run ended)\n", socket_path.c_str());
      code = subscribed ? kExitCompleted : kExitHardware;
      break;
    }
    pending.append(buf, static_cast<std::size_t>(n));
    std::size_t nl;
    bool done = false;
    while ((nl = pending.find('\n')) != std::string::npos) {
      const std::string line = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      if (line == "ok watch") {
        subscribed = true;
        continue;
      }
      if (line.rfind("status ", 0) != 0) {
        std::fprintf(stderr, "armd ctl watch: %s: %s\n", socket_path.c_str(), line.c_str());
        code = kExitConfig;
        done = true;
        break;
      }
      const std::string screen = renderWatchScreen(line.substr(7), socket_path);
      // A terminal is redrawn in place; a pipe gets the screens one after another.
      std::fputs(terminal ? "\x1b[H\x1b[2J" : "\n", stdout);
      std::fputs(screen.c_str(), stdout);
      std::fflush(stdout);
      if (frames > 0 && ++drawn >= frames) {
        done = true;
        break;
      }
    }
    if (done) break;
  }
  ::close(fd);
  return code;
}

}  // namespace armd
