// Files a run writes into its log directory (SPEC 13): control.csv, params.csv, and the
// atomic writes of summary.json, effective_config.yaml and the learned parameters.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "armd/core/rbf_network.hpp"
#include "armd/runtime/records.hpp"

namespace armd {

// Writes `content` to `path` atomically: a temporary file in the same directory, fsync,
// rename. Throws std::runtime_error naming the path on failure.
void writeFileAtomic(const std::string& path, const std::string& content);

// Streams rows to a CSV file with a header (buffered; flush() at the end of a run).
class CsvFile {
 public:
  CsvFile() = default;
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  void open(const std::string& path, const std::string& header);  // throws std::runtime_error
  void writeControl(const ControlRecord& r);
  void writeParams(const ParamsRecord& r, const int node_count[kJoints]);
  void flush();
  std::uint64_t rows() const { return rows_; }
  bool isOpen() const { return file_ != nullptr; }

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  std::uint64_t rows_ = 0;
};

std::string controlCsvHeader();
std::string paramsCsvHeader(const RbfLattice lattice[kJoints]);

}  // namespace armd
