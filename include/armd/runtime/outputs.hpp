// Files a run writes into its log directory (SPEC 13): control.csv, params.csv, and the
// atomic writes of summary.json, effective_config.yaml and the learned parameters.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "armd/core/rbf_network.hpp"
#include "armd/runtime/records.hpp"

namespace armd {

// Writes `content` to `path` atomically: a temporary file created with O_EXCL | O_NOFOLLOW
// in the same directory, fsync, rename. Throws std::runtime_error naming the path on failure.
void writeFileAtomic(const std::string& path, const std::string& content);

// Streams rows to a CSV file with a header (issue 11). Rows are formatted into a buffer and
// written with write(2) in whole rows: after a failed or short write the file is cut back
// to its last complete row, logging into it stops, and every row after that is counted as
// lost. Nothing throws; the owner asks failed() / lostRows() / errorText().
// Writes v as printf's "%.<precision>g" (or, with fixed, "%.<precision>f") would, into
// out; returns the length (0 if it does not fit). Through std::to_chars, which the standard
// defines by printf's rules and which is several times faster: the logger formats about
// 66 numbers per control.csv row (the run's largest cost after the cycle; profiled in
// issue 27). NaN and infinities as glibc prints them ("nan", "-nan", "inf", "-inf").
std::size_t formatCsvNumber(double v, int precision, bool fixed, char* out, std::size_t size);

class CsvFile {
 public:
  CsvFile() = default;
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  // Takes `fd` (a new, empty file; closed by the destructor); writes the header. `name`
  // names it in messages.
  void open(int fd, const std::string& name, const std::string& header);
  void writeControl(const ControlRecord& r);
  void writeParams(const ParamsRecord& r, const int node_count[kJoints]);
  bool flush();  // false once a write has failed

  std::uint64_t rows() const { return rows_; }          // complete rows in the file
  std::uint64_t lostRows() const { return lost_rows_; }  // rows not written after a failure
  bool failed() const { return error_ != 0; }
  std::string errorText() const;  // "control.csv: write failed: No space left on device"
  bool isOpen() const { return fd_ >= 0; }

 private:
  void append(const char* text, std::size_t size);
  void appendNumber(double v, int precision, bool fixed = false);  // as "%.<precision>g" / "f"
  void appendInt(long v);
  void appendCells(const double* v, int count, int precision);     // ",v0,v1,..." at "%.<precision>g"
  void endRow();
  bool writeBuffer();

  static constexpr std::size_t kBufferBytes = 1 << 20;
  int fd_ = -1;
  std::string name_;
  std::string buffer_;       // whole rows only, between endRow() calls
  std::size_t row_start_ = 0;  // where the row being formatted begins in buffer_
  std::uint64_t buffered_rows_ = 0;
  off_t written_bytes_ = 0;  // complete rows on disk
  std::uint64_t rows_ = 0, lost_rows_ = 0;
  int error_ = 0;
};

std::string controlCsvHeader();
std::string paramsCsvHeader(const RbfLattice lattice[kJoints]);

}  // namespace armd
