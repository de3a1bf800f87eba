// `armd ctl watch` (issue 21): a terminal view of a running daemon, redrawn on every line
// of the supervisor's status stream (10 Hz). It subscribes with the command socket's
// `watch` line and only reads; the control thread is never asked for anything.
#pragma once

#include <string>

namespace armd {

// One screen of the view from one status object (the JSON of `status`); pure, no I/O.
// Unparseable input gives a one-line message instead of a screen.
std::string renderWatchScreen(const std::string& status_json, const std::string& socket_path);

// Connects, subscribes and redraws until the daemon closes the stream, `frames` screens
// have been drawn (0: no limit) or no status arrives within timeout_ms. The exit code.
int runWatch(const std::string& socket_path, int frames, int timeout_ms);

}  // namespace armd
