// The command socket (issue 11): several clients at once, deadlines, bounded and pipelined
// lines, a partial line never executed, and a client that times out.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <sys/resource.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include "armd/runtime/command_server.hpp"
#include "../support/test_util.hpp"

namespace armd {
namespace {

using namespace std::chrono_literals;
using test::TempDir;

// A server on its own thread; records every line the handler saw.
class ServerRig {
 public:
  explicit ServerRig(const std::string& path) {
    std::string error;
    if (!server_.open(path, 0600, "", &error)) throw std::runtime_error(error);
    thread_ = std::thread([this] {
      while (!stop_) {
        server_.serveOnce(20, [this](const std::string& line) {
          std::lock_guard<std::mutex> g(mutex_);
          lines_.push_back(line);
          return "ok " + line;
        });
      }
    });
  }
  ~ServerRig() {
    stop_ = true;
    thread_.join();
  }
  std::vector<std::string> lines() {
    std::lock_guard<std::mutex> g(mutex_);
    return lines_;
  }

 private:
  CommandServer server_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::string> lines_;
  std::thread thread_;
};

int connectTo(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void sendText(int fd, const std::string& text) { ASSERT_EQ(::send(fd, text.data(), text.size(), MSG_NOSIGNAL), static_cast<ssize_t>(text.size())); }

// Everything the server sends until it closes (or timeout_ms passes).
std::string readAll(int fd, int timeout_ms) {
  std::string out;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
    if (left <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
    char buf[512];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out;
}

double secondsOf(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(LineFramer, SplitsPipelinedLinesAndKeepsThePartialOne) {
  LineFramer f;
  const std::string text = "status\r\nhold\nsto";
  f.feed(text.data(), text.size());
  std::string line;
  ASSERT_EQ(f.nextLine(&line), LineFramer::Status::kLine);
  EXPECT_EQ(line, "status");
  ASSERT_EQ(f.nextLine(&line), LineFramer::Status::kLine);
  EXPECT_EQ(line, "hold");
  EXPECT_EQ(f.nextLine(&line), LineFramer::Status::kNeedMore);
  EXPECT_TRUE(f.hasPartialLine());
  f.feed("p\n", 2);
  ASSERT_EQ(f.nextLine(&line), LineFramer::Status::kLine);
  EXPECT_EQ(line, "stop");
  EXPECT_FALSE(f.hasPartialLine());
}

TEST(LineFramer, BoundsTheLineLength) {
  LineFramer f;
  const std::string exact(kMaxCommandLine, 'a');
  f.feed((exact + "\n").data(), exact.size() + 1);
  std::string line;
  EXPECT_EQ(f.nextLine(&line), LineFramer::Status::kLine);
  EXPECT_EQ(line.size(), kMaxCommandLine);
  LineFramer g;
  const std::string longer(kMaxCommandLine + 1, 'b');
  g.feed(longer.data(), longer.size());  // no newline yet: already too long
  EXPECT_EQ(g.nextLine(&line), LineFramer::Status::kTooLong);
}

TEST(CommandServer, ABacklogOfIdleConnectionsDoesNotLockTheOperatorOut) {
  TempDir dir;
  const std::string sock = dir / "s.sock";
  ServerRig rig(sock);
  std::vector<int> idle;
  for (int i = 0; i < 3 * kMaxClients; ++i) {
    const int fd = connectTo(sock);
    ASSERT_GE(fd, 0);
    idle.push_back(fd);
  }
  std::this_thread::sleep_for(100ms);
  for (int attempt = 0; attempt < 4; ++attempt) {
    std::string reply, error;
    const double s = secondsOf([&] { ASSERT_TRUE(sendCommand(sock, "status", &reply, &error, 2000)) << error; });
    EXPECT_EQ(reply, "ok status");
    EXPECT_LT(s, 0.5);
  }
  for (int fd : idle) ::close(fd);
}

TEST(CommandServer, ASlowClientNeitherBlocksOthersNorGetsItsPartialLineExecuted) {
  TempDir dir;
  const std::string sock = dir / "s.sock";
  ServerRig rig(sock);
  const int slow = connectTo(sock);
  ASSERT_GE(slow, 0);
  std::thread dribble([&] {
    for (char c : std::string("stop")) {  // a byte every 0.9 s, never a newline
      if (::send(slow, &c, 1, MSG_NOSIGNAL) != 1) return;
      std::this_thread::sleep_for(900ms);
    }
  });
  std::this_thread::sleep_for(200ms);
  std::string reply, error;
  const double s = secondsOf([&] { ASSERT_TRUE(sendCommand(sock, "status", &reply, &error, 2000)) << error; });
  EXPECT_EQ(reply, "ok status");
  EXPECT_LT(s, 0.5);
  const std::string answer = readAll(slow, 4000);  // the server gives up on it after kLineDeadlineMs
  dribble.join();
  EXPECT_NE(answer.find("not completed within"), std::string::npos) << answer;
  ::close(slow);
  const auto lines = rig.lines();
  EXPECT_EQ(lines, std::vector<std::string>{"status"});  // "stop" was never executed
}

TEST(CommandServer, PipelinedLinesAreAllAnsweredAndAPartialLineIsNot) {
  TempDir dir;
  const std::string sock = dir / "s.sock";
  ServerRig rig(sock);
  const int fd = connectTo(sock);
  ASSERT_GE(fd, 0);
  sendText(fd, "status\nhold\r\nestimate\nstop");
  ::shutdown(fd, SHUT_WR);
  const std::string answer = readAll(fd, 3000);
  ::close(fd);
  EXPECT_EQ(answer, "ok status\nok hold\nok estimate\nerror: incomplete request (no newline); not executed\n");
  EXPECT_EQ(rig.lines(), (std::vector<std::string>{"status", "hold", "estimate"}));
}

TEST(CommandServer, AnOverlongLineIsRefusedAndTheConnectionClosed) {
  TempDir dir;
  const std::string sock = dir / "s.sock";
  ServerRig rig(sock);
  const int fd = connectTo(sock);
  ASSERT_GE(fd, 0);
  sendText(fd, std::string(1000, 'x') + "\nstop\n");
  const std::string answer = readAll(fd, 3000);
  ::close(fd);
  EXPECT_EQ(answer, "error: request longer than 256 bytes; not executed\n");
  EXPECT_TRUE(rig.lines().empty());
}

// Issue 18: out of descriptors (ulimit -n low, 40 clients), accept fails with EMFILE while
// the connections stay queued; the server backs off instead of spinning, and answers a
// status within 1 s once a slot frees (before: a busy loop at 100 % CPU, no reply).
TEST(CommandServer, OutOfDescriptorsBacksOffAndAnswersOnceASlotFrees) {
  TempDir dir;
  const std::string sock = dir / "s.sock";
  int report[2];
  ASSERT_EQ(::pipe(report), 0);
  const pid_t child = fork();
  if (child == 0) {
    ::close(report[0]);
    CommandServer server;
    std::string error;
    if (!server.open(sock, 0600, "", &error)) _exit(10);
    const int highest = ::dup(0);  // the lowest free descriptor now
    ::close(highest);
    const rlimit few{static_cast<rlim_t>(highest + 4), static_cast<rlim_t>(highest + 4)};
    if (::setrlimit(RLIMIT_NOFILE, &few) != 0) _exit(11);
    const auto cpu = [] {
      rusage u{};
      ::getrusage(RUSAGE_SELF, &u);
      return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
    };
    const auto start = std::chrono::steady_clock::now();
    double cpu_at_1s = -1.0, cpu_at_2s = -1.0;
    while (std::chrono::steady_clock::now() - start < 4s) {
      server.serveOnce(20, [](const std::string& line) { return "ok " + line; });
      const auto t = std::chrono::steady_clock::now() - start;
      if (cpu_at_1s < 0.0 && t >= 1s) cpu_at_1s = cpu();
      if (cpu_at_2s < 0.0 && t >= 2s) cpu_at_2s = cpu();
    }
    const double busy[2] = {cpu_at_2s - cpu_at_1s, static_cast<double>(server.acceptBackoffs())};
    if (::write(report[1], busy, sizeof busy) != sizeof busy) _exit(12);
    _exit(0);
  }
  ::close(report[1]);
  std::this_thread::sleep_for(200ms);
  std::vector<int> clients;
  for (int i = 0; i < 40; ++i) clients.push_back(connectTo(sock));  // idle: they never send
  std::this_thread::sleep_for(1500ms);  // 1 s .. 2 s of the child: the starved server
  for (int fd : clients) {
    if (fd >= 0) ::close(fd);  // the slots free
  }
  const auto asked = std::chrono::steady_clock::now();
  std::string reply, error;
  bool answered = false;
  while (!answered && std::chrono::steady_clock::now() - asked < 1s) {
    answered = sendCommand(sock, "status", &reply, &error, 500) && reply == "ok status";
  }
  const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count();
  double busy[2] = {-1.0, -1.0};
  EXPECT_EQ(::read(report[0], busy, sizeof busy), static_cast<ssize_t>(sizeof busy));
  ::close(report[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  EXPECT_TRUE(answered) << error;
  EXPECT_LT(waited_s, 1.0);
  EXPECT_GT(busy[1], 0.0) << "the server never ran out of descriptors: the test proves nothing";
  EXPECT_LT(busy[0], 0.2) << "CPU seconds in one second of starvation";
  std::printf("out of descriptors: %.3f CPU s in 1 s, %.0f back-offs; status answered %.0f ms after a slot freed\n",
              busy[0], busy[1], 1000.0 * waited_s);
}

TEST(CommandServer, TwoHundredConcurrentRequestsAreEachAnswered) {
  TempDir dir;
  const std::string sock = dir / "s.sock";
  ServerRig rig(sock);
  std::atomic<int> ok{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < 8; ++t) {
    clients.emplace_back([&] {
      for (int i = 0; i < 25; ++i) {
        std::string reply, error;
        if (sendCommand(sock, "save-params", &reply, &error, 3000) && reply == "ok save-params") ++ok;
      }
    });
  }
  for (auto& c : clients) c.join();
  EXPECT_EQ(ok.load(), 200);
  EXPECT_EQ(rig.lines().size(), 200u);
}

TEST(CommandServer, TheClientTimesOutOnADaemonThatDoesNotAnswer) {
  TempDir dir;
  const std::string sock = dir / "s.sock";
  CommandServer server;  // listening, but nobody serves it
  std::string error;
  ASSERT_TRUE(server.open(sock, 0600, "", &error)) << error;
  std::string reply;
  bool sent = true;
  const double s = secondsOf([&] { sent = sendCommand(sock, "status", &reply, &error, 300); });
  EXPECT_FALSE(sent);
  EXPECT_NE(error.find("no reply within 300 ms"), std::string::npos) << error;
  EXPECT_GT(s, 0.25);
  EXPECT_LT(s, 1.0);
}


// The status stream (issue 21): `watch` subscribes; every published line reaches each
// subscriber in order, a subscriber that reads is never closed as idle (an idle
// connection beside it is), and other clients are served as before.
TEST(CommandServer, WatchSubscribersGetEveryPublishedLineAndOutliveTheIdleTimeout) {
  TempDir dir;
  const std::string sock = dir / "w.sock";
  CommandServer server;
  std::string error;
  ASSERT_TRUE(server.open(sock, 0600, "", &error)) << error;
  std::atomic<bool> stop{false};
  std::atomic<int> published{0};
  std::thread supervisor([&] {
    auto next = std::chrono::steady_clock::now();
    while (!stop) {
      server.serveOnce(10, [](const std::string& line) { return "ok " + line; });
      if (std::chrono::steady_clock::now() >= next) {
        next += 50ms;  // 20 Hz
        server.publish("status {\"n\":" + std::to_string(published.load()) + "}");
        ++published;
      }
    }
  });
  const int watcher = connectTo(sock);
  const int idle = connectTo(sock);
  ASSERT_GE(watcher, 0);
  ASSERT_GE(idle, 0);
  sendText(watcher, "watch\n");
  const double seconds = (kIdleTimeoutMs + 1500) / 1000.0;
  const std::string stream = readAll(watcher, kIdleTimeoutMs + 1500);
  // The idle connection was closed by now: reading it gives end of file at once.
  char byte;
  EXPECT_EQ(::read(idle, &byte, 1), 0);
  // The watcher is still served: a command on the same connection is answered.
  sendText(watcher, "hold\n");
  const std::string after = readAll(watcher, 300);
  stop = true;
  supervisor.join();
  ::close(watcher);
  ::close(idle);
  ASSERT_EQ(stream.rfind("ok watch\n", 0), 0u) << stream.substr(0, 80);
  int lines = 0, previous = -1;
  bool in_order = true;
  for (std::size_t pos = 9; pos < stream.size();) {
    const std::size_t nl = stream.find('\n', pos);
    if (nl == std::string::npos) break;
    const std::string line = stream.substr(pos, nl - pos);
    const int n = std::stoi(line.substr(line.find(':') + 1));
    in_order = in_order && (previous < 0 || n == previous + 1) && line.rfind("status {\"n\":", 0) == 0;
    previous = n;
    ++lines;
    pos = nl + 1;
  }
  EXPECT_TRUE(in_order);
  EXPECT_GT(lines, 0.8 * 20 * seconds);  // 20 Hz for the whole read, none lost
  EXPECT_NE(after.find("ok hold"), std::string::npos) << after;
}

}  // namespace
}  // namespace armd
