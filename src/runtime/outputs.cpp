#include "armd/runtime/outputs.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace armd {

void writeFileAtomic(const std::string& path, const std::string& content) {
  static int counter = 0;
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(++counter);
  // O_EXCL | O_NOFOLLOW: a file or symlink planted under the temporary name is never written through.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error(path + ": write failed: " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot flush: " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename into place: " + std::strerror(err));
  }
}

CsvFile::~CsvFile() {
  flush();
  if (fd_ >= 0) ::close(fd_);
}

void CsvFile::open(int fd, const std::string& name, const std::string& header) {
  fd_ = fd;
  name_ = name;
  buffer_.reserve(kBufferBytes + 4096);
  append(header.data(), header.size());
  append("\n", 1);
  row_start_ = buffer_.size();
  writeBuffer();  // the header on disk at once
}

std::string CsvFile::errorText() const {
  return error_ == 0 ? std::string() : name_ + ": write failed: " + std::strerror(error_);
}

void CsvFile::append(const char* text, std::size_t size) { buffer_.append(text, size); }

std::size_t formatCsvNumber(double v, int precision, bool fixed, char* out, std::size_t size) {
  if (std::isnan(v) || std::isinf(v)) {
    const char* text = std::isnan(v) ? (std::signbit(v) ? "-nan" : "nan") : (v < 0 ? "-inf" : "inf");
    const std::size_t n = std::strlen(text);
    if (n > size) return 0;
    std::memcpy(out, text, n);
    return n;
  }
  const std::to_chars_result r =
      std::to_chars(out, out + size, v, fixed ? std::chars_format::fixed : std::chars_format::general, precision);
  return r.ec == std::errc() ? static_cast<std::size_t>(r.ptr - out) : 0;
}

void CsvFile::appendNumber(double v, int precision, bool fixed) {
  char cell[64];
  append(cell, formatCsvNumber(v, precision, fixed, cell, sizeof cell));
}

void CsvFile::appendInt(long v) {
  char cell[24];
  const std::to_chars_result r = std::to_chars(cell, cell + sizeof cell, v);
  if (r.ec == std::errc()) append(cell, static_cast<std::size_t>(r.ptr - cell));
}

void CsvFile::appendCells(const double* v, int count, int precision) {
  for (int k = 0; k < count; ++k) {
    append(",", 1);
    appendNumber(v[k], precision);
  }
}

void CsvFile::endRow() {
  if (error_ != 0) {  // logging stopped: count, do not keep
    buffer_.resize(row_start_);
    ++lost_rows_;
    return;
  }
  append("\n", 1);
  row_start_ = buffer_.size();
  ++buffered_rows_;
  if (buffer_.size() >= kBufferBytes) writeBuffer();
}

bool CsvFile::writeBuffer() {
  if (fd_ < 0 || error_ != 0) return error_ == 0;
  std::size_t done = 0;
  while (done < row_start_) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, row_start_ - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error_ = n < 0 ? errno : EIO;
      // Keep the whole rows that made it to disk; cut the partly written one.
      std::size_t keep = 0;
      std::uint64_t kept_rows = 0;
      for (std::size_t i = 0; i < done; ++i) {
        if (buffer_[i] == '\n') {
          keep = i + 1;
          ++kept_rows;
        }
      }
      if (rows_ == 0 && written_bytes_ == 0 && kept_rows > 0) --kept_rows;  // the header line is no row
      written_bytes_ += static_cast<off_t>(keep);
      if (::ftruncate(fd_, written_bytes_) == 0) ::lseek(fd_, written_bytes_, SEEK_SET);
      rows_ += kept_rows;
      buffered_rows_ -= std::min(buffered_rows_, kept_rows);
      lost_rows_ += buffered_rows_;
      buffered_rows_ = 0;
      buffer_.clear();
      row_start_ = 0;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  // Whole rows only: count them once the block is on disk.
  written_bytes_ += static_cast<off_t>(done);
  rows_ += buffered_rows_;
  buffered_rows_ = 0;
  buffer_.erase(0, done);
  row_start_ = buffer_.size();
  return true;
}

bool CsvFile::flush() { return writeBuffer(); }


std::string controlCsvHeader() {
  return "t_s,phase,adapting,q_d1_rad,q_d2_rad,dq_d1_rad_s,dq_d2_rad_s,ddq_d1_rad_s2,ddq_d2_rad_s2,"
         "q1_rad,q2_rad,dq1_rad_s,dq2_rad_s,e1_rad,e2_rad,s1_rad_s,s2_rad_s,tau_cmd1_nm,tau_cmd2_nm,"
         "friction_hat1_nm,friction_hat2_nm,command1_v,command2_v,tau_measured1_nm,tau_measured2_nm,"
         "q_true1_rad,q_true2_rad,ddq_filtered1_rad_s2,ddq_filtered2_rad_s2,tau_residual_raw1_nm,"
         "tau_residual_raw2_nm,tau_residual1_nm,tau_residual2_nm,tau_momentum1_nm,tau_momentum2_nm,tau_main1_nm,"
         "tau_main2_nm,f_main_x_n,f_main_y_n,f_main_z_n,f_shadow_x_n,f_shadow_y_n,f_shadow_z_n,f_ref_x_n,f_ref_y_n,"
         "f_ref_z_n,f_sensor_x_n,f_sensor_y_n,f_sensor_z_n,f_true_x_n,f_true_y_n,f_true_z_n,q_nominal1_rad,"
         "q_nominal2_rad,deflection_x_m,deflection_y_m,deflection_z_m,f_compliance_x_n,f_compliance_y_n,"
         "f_compliance_z_n,tau_detect1_nm,tau_detect2_nm,f_detect_x_n,f_detect_y_n,f_detect_z_n,contact_level";
}

void CsvFile::writeControl(const ControlRecord& r) {
  if (fd_ < 0) return;
  const auto pair = [this](const double v[kJoints]) { appendCells(v, kJoints, 10); };
  appendNumber(r.t_s, 6, true);
  append(",", 1);
  appendInt(r.phase);
  append(",", 1);
  appendInt(r.adapting);
  pair(r.q_d);
  pair(r.dq_d);
  pair(r.ddq_d);
  pair(r.q);
  pair(r.dq);
  pair(r.e);
  pair(r.s);
  pair(r.tau_cmd_nm);
  pair(r.friction_hat_nm);
  pair(r.command_v);
  pair(r.tau_measured_nm);
  pair(r.q_true);
  pair(r.ddq_filtered);
  pair(r.tau_residual_raw_nm);
  pair(r.tau_residual_nm);
  pair(r.tau_momentum_nm);
  pair(r.tau_main_nm);
  for (const double* v : {r.f_main_n, r.f_shadow_n, r.f_reference_n, r.f_sensor_n, r.f_true_n}) appendCells(v, 3, 8);
  pair(r.q_nominal);
  appendCells(r.deflection_m, 3, 8);
  appendCells(r.f_compliance_n, 3, 8);
  pair(r.tau_detect_nm);
  appendCells(r.f_detect_n, 3, 8);
  append(",", 1);
  appendInt(r.contact_level);
  endRow();
}

std::string paramsCsvHeader(const RbfLattice lattice[kJoints]) {
  std::ostringstream h;
  h << "t_s";
  for (int k = 1; k <= kParams; ++k) h << ",a" << k;
  for (int i = 0; i < kJoints; ++i)
    for (int k = lattice[i].k_min; k <= lattice[i].k_max; ++k) h << ",rbf" << i + 1 << "_k" << k << "_nm";
  for (int i = 0; i < kJoints; ++i) h << ",hinge" << i + 1 << "_pos_nm,hinge" << i + 1 << "_neg_nm";
  return h.str();
}

void CsvFile::writeParams(const ParamsRecord& r, const int node_count[kJoints]) {
  if (fd_ < 0) return;
  appendNumber(r.t_s, 6, true);
  appendCells(r.a_hat, kParams, 10);
  for (int i = 0; i < kJoints; ++i) appendCells(r.rbf[i], node_count[i], 10);
  for (int i = 0; i < kJoints; ++i) appendCells(r.hinge[i], 2, 10);
  endRow();
}

}  // namespace armd
