#include "armd/runtime/outputs.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace armd {

void writeFileAtomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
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
  if (file_) std::fclose(file_);
}

void CsvFile::open(const std::string& path, const std::string& header) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
  path_ = path;
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  std::fputs(header.c_str(), file_);
  std::fputc('\n', file_);
}

void CsvFile::flush() {
  if (file_ && std::fflush(file_) != 0) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
}

namespace {
void pair(std::FILE* f, const double v[kJoints]) { std::fprintf(f, ",%.10g,%.10g", v[0], v[1]); }
}  // namespace

std::string controlCsvHeader() {
  return "t_s,phase,adapting,q_d1_rad,q_d2_rad,dq_d1_rad_s,dq_d2_rad_s,ddq_d1_rad_s2,ddq_d2_rad_s2,"
         "q1_rad,q2_rad,dq1_rad_s,dq2_rad_s,e1_rad,e2_rad,s1_rad_s,s2_rad_s,tau_cmd1_nm,tau_cmd2_nm,"
         "friction_hat1_nm,friction_hat2_nm,command1_v,command2_v,tau_measured1_nm,tau_measured2_nm,"
         "q_true1_rad,q_true2_rad,ddq_filtered1_rad_s2,ddq_filtered2_rad_s2,tau_residual_raw1_nm,"
         "tau_residual_raw2_nm,tau_residual1_nm,tau_residual2_nm,tau_momentum1_nm,tau_momentum2_nm,tau_main1_nm,"
         "tau_main2_nm,f_main_x_n,f_main_y_n,f_main_z_n,f_shadow_x_n,f_shadow_y_n,f_shadow_z_n,f_ref_x_n,f_ref_y_n,"
         "f_ref_z_n,f_sensor_x_n,f_sensor_y_n,f_sensor_z_n,f_true_x_n,f_true_y_n,f_true_z_n,q_nominal1_rad,"
         "q_nominal2_rad,deflection_x_m,deflection_y_m,deflection_z_m,f_compliance_x_n,f_compliance_y_n,"
         "f_compliance_z_n";
}

void CsvFile::writeControl(const ControlRecord& r) {
  std::fprintf(file_, "%.6f,%d,%d", r.t_s, r.phase, r.adapting);
  pair(file_, r.q_d);
  pair(file_, r.dq_d);
  pair(file_, r.ddq_d);
  pair(file_, r.q);
  pair(file_, r.dq);
  pair(file_, r.e);
  pair(file_, r.s);
  pair(file_, r.tau_cmd_nm);
  pair(file_, r.friction_hat_nm);
  pair(file_, r.command_v);
  pair(file_, r.tau_measured_nm);
  pair(file_, r.q_true);
  pair(file_, r.ddq_filtered);
  pair(file_, r.tau_residual_raw_nm);
  pair(file_, r.tau_residual_nm);
  pair(file_, r.tau_momentum_nm);
  pair(file_, r.tau_main_nm);
  for (const double* v : {r.f_main_n, r.f_shadow_n, r.f_reference_n, r.f_sensor_n, r.f_true_n}) {
    std::fprintf(file_, ",%.8g,%.8g,%.8g", v[0], v[1], v[2]);
  }
  pair(file_, r.q_nominal);
  std::fprintf(file_, ",%.8g,%.8g,%.8g,%.8g,%.8g,%.8g", r.deflection_m[0], r.deflection_m[1], r.deflection_m[2],
               r.f_compliance_n[0], r.f_compliance_n[1], r.f_compliance_n[2]);
  std::fputc('\n', file_);
  ++rows_;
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
  std::fprintf(file_, "%.6f", r.t_s);
  for (double a : r.a_hat) std::fprintf(file_, ",%.10g", a);
  for (int i = 0; i < kJoints; ++i)
    for (int n = 0; n < node_count[i]; ++n) std::fprintf(file_, ",%.10g", r.rbf[i][n]);
  for (int i = 0; i < kJoints; ++i) std::fprintf(file_, ",%.10g,%.10g", r.hinge[i][0], r.hinge[i][1]);
  std::fputc('\n', file_);
  ++rows_;
}

}  // namespace armd
