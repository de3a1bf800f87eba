// libFuzzer target: the command socket's line framing (issue 11). The input is cut into
// chunks as the network might deliver it (the first byte of each chunk gives its length);
// the lines handed out must be exactly the complete lines of the stream, none longer than
// kMaxCommandLine and none without its newline, and an over-long line must be reported.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "armd/runtime/command_server.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armd::LineFramer framer;
  std::string stream, got;
  bool too_long = false;
  std::size_t pos = 0;
  while (pos < size && !too_long) {
    const std::size_t chunk = std::min<std::size_t>(1 + data[pos] % 64, size - pos - 1);
    ++pos;
    framer.feed(reinterpret_cast<const char*>(data + pos), chunk);
    stream.append(reinterpret_cast<const char*>(data + pos), chunk);
    pos += chunk;
    for (std::string line;;) {
      const armd::LineFramer::Status s = framer.nextLine(&line);
      if (s == armd::LineFramer::Status::kNeedMore) break;
      if (s == armd::LineFramer::Status::kTooLong) {
        too_long = true;
        break;
      }
      if (line.size() > armd::kMaxCommandLine || line.find('\n') != std::string::npos) std::abort();
      got += line;
      got += '\n';
    }
  }
  // Expected: the stream's complete lines ('\r' before '\n' dropped), up to the first over-long one.
  std::string want;
  std::size_t start = 0;
  bool want_too_long = false;
  for (;;) {
    const std::size_t nl = stream.find('\n', start);
    const std::size_t len = (nl == std::string::npos ? stream.size() : nl) - start;
    if (len > armd::kMaxCommandLine) {
      want_too_long = true;
      break;
    }
    if (nl == std::string::npos) break;
    std::string line = stream.substr(start, len);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    want += line + '\n';
    start = nl + 1;
  }
  if (too_long != want_too_long || (!too_long && got != want) || (too_long && want.rfind(got, 0) != 0)) std::abort();
  return 0;
}
