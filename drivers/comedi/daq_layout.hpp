// Checking the configured signals against what the Comedi device reports, shared by the
// backend (before it configures anything) and by --check (which configures nothing).
// Only comedilib's information calls: no instruction reaches the board.
#pragma once

#include <comedilib.h>

#include <string>

#include "comedi/comedi_settings.hpp"

namespace armd::comedi {

struct ResolvedAnalog {
  unsigned subdevice = 0;
  unsigned channel = 0;
  unsigned range_index = 0;
  const comedi_range* range = nullptr;  // owned by comedilib until comedi_close
  lsampl_t maxdata = 0;
  unsigned aref = 0;
  unsigned chanspec = 0;
};

struct ResolvedCounter {
  unsigned subdevice = 0;
  lsampl_t maxdata = 0;
  unsigned chanspec = 0;  // channel 0: the count register
};

struct ResolvedDaq {
  ResolvedCounter counter[kJoints];
  ResolvedAnalog monitor[kJoints];
  ResolvedAnalog command[kJoints];
};

const char* jointName(int joint);  // "joint 1 (pitch)", "joint 2 (roll)" for messages
const char* subdeviceTypeName(int type);
std::string rangeText(const comedi_range& range);                             // "[-5, 5] V"
std::string rangesText(comedi_t* dev, unsigned subdevice, unsigned channel);  // every range of a channel

// The message for a failed comedi_open, naming the path and what to check.
std::string comediOpenErrorText(const std::string& path, int err);

// The device is the board the configuration names: comedi_get_driver_name and
// comedi_get_board_name against hal.comedi.driver / board (comedi minors follow attach
// order, so /dev/comedi0 may be the JR3). False with a message naming what was found and
// what was expected.
bool checkDaqIdentity(comedi_t* dev, const DaqSettings& settings, std::string* error);

// The board's identity (checkDaqIdentity), then subdevice types, channel counts, each
// counter's clock_pfi against the board's PFI lines, counter width against arm.counter_bits, analogue
// ranges (comedi_find_range) and reference support. False with a message naming the
// device, the signal and the key to change.
bool resolveDaq(comedi_t* dev, const DaqSettings& settings, ResolvedDaq* out, std::string* error);

}  // namespace armd::comedi
