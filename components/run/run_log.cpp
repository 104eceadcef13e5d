#include "run/run_log.hpp"

#include "config/atomic_file.hpp"
#include "config/json_text.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pgpc {

namespace {
double planar_error(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a.head<2>() - b.head<2>()).norm();
}
int sign(double v) { return (v > 0.0) - (v < 0.0); }
}  // namespace

RunSummary RunLog::summarize(double limit_hit_share) const {
  RunSummary s;
  s.limit_hit_share = limit_hit_share;
  s.samples = static_cast<long long>(rows_.size());
  if (rows_.empty()) {
    judge(s);
    return s;
  }
  const Eigen::Index m = rows_.front().torque.size();
  s.sign_changes_per_drive.assign(static_cast<std::size_t>(m), 0);
  s.max_abs_torque_per_drive.assign(static_cast<std::size_t>(m), 0.0);
  s.lost_sign_per_drive.assign(static_cast<std::size_t>(m), 0);
  // The deadband of the sign changes: a change counts where both torques exceed this share of
  // the drive's peak |tau| over the run, so rounding-level flicker around zero is not counted.
  for (const LogRow& row : rows_) {
    for (Eigen::Index i = 0; i < m && i < row.torque.size(); ++i) {
      const auto iu = static_cast<std::size_t>(i);
      if (std::isfinite(row.torque(i))) {
        s.max_abs_torque_per_drive[iu] =
            std::max(s.max_abs_torque_per_drive[iu], std::abs(row.torque(i)));
      }
    }
  }
  double sum_sq = 0.0, est_sum_sq = 0.0;
  long long tracked = 0, estimated = 0;
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    const LogRow& row = rows_[r];
    if (row.estimate.size() >= 2 && row.estimate.head<2>().allFinite()) {
      const double e = planar_error(row.estimate, row.reference);
      s.max_estimated_tracking_error_m = std::max(s.max_estimated_tracking_error_m, e);
      est_sum_sq += e * e;
      ++estimated;
    }
    if (row.true_pose.size() >= 2 && row.true_pose.head<2>().allFinite()) {
      const double e = planar_error(row.true_pose, row.reference);
      s.max_tracking_error_m = std::max(s.max_tracking_error_m, e);
      sum_sq += e * e;
      ++tracked;
      if (row.true_pose.size() == 3) {
        s.max_orientation_error_rad =
            std::max(s.max_orientation_error_rad, std::abs(row.true_pose(2) - row.reference(2)));
      }
      s.max_estimate_error_m =
          std::max(s.max_estimate_error_m, planar_error(row.estimate, row.true_pose));
    }
    for (Eigen::Index i = 0; i < m; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      const double u = row.torque(i);
      if (r > 0) {
        const double prev = rows_[r - 1].torque(i);
        const double band = kSignChangeDeadband * s.max_abs_torque_per_drive[iu];
        s.max_abs_torque_increment_Nm = std::max(s.max_abs_torque_increment_Nm, std::abs(u - prev));
        if (std::abs(u) > band && std::abs(prev) > band && sign(u) != sign(prev)) {
          ++s.sign_changes_per_drive[iu];
          ++s.torque_sign_changes;
        }
      }
    }
    s.max_abs_torque_Nm = std::max(s.max_abs_torque_Nm, row.torque.cwiseAbs().maxCoeff());
    if (std::isfinite(row.sqrt_J)) s.max_sqrt_J = std::max(s.max_sqrt_J, row.sqrt_J);
    // "missing": the recorder never heard this sample's answer (realtime): lost data, counted
    // apart, not a controller's verdict.
    if (row.controller_status == "missing" || row.allocation_status == "missing") {
      ++s.missing_samples;
    } else if (row.controller_status != "ok" && row.controller_status != "pseudo_inverse") {
      ++s.controller_faults;
      if (!s.faulted) {
        s.faulted = true;
        s.first_fault_sample = row.k;
        s.first_fault = row.controller_status;
      }
    }
    if (row.allocation_status != "ok" && row.allocation_status != "missing") ++s.allocation_not_ok;
    if (row.allocation_status == "limit_hit") ++s.limit_hit_samples;
    if (row.allocation_status == "sign_infeasible") ++s.sign_infeasible_samples;
    for (Eigen::Index i = 0; i < m && i < 32; ++i) {
      if (row.lost_sign & (1u << i)) ++s.lost_sign_per_drive[static_cast<std::size_t>(i)];
    }
  }
  s.true_pose_known = tracked > 0;
  s.rms_tracking_error_m = tracked > 0 ? std::sqrt(sum_sq / static_cast<double>(tracked)) : 0.0;
  s.rms_estimated_tracking_error_m =
      estimated > 0 ? std::sqrt(est_sum_sq / static_cast<double>(estimated)) : 0.0;
  judge(s);
  return s;
}

void RunLog::judge(RunSummary& s) {
  char text[256];
  const double share =
      s.samples > 0 ? static_cast<double>(s.limit_hit_samples) / static_cast<double>(s.samples)
                    : 0.0;
  s.passed = true;
  s.verdict = "ok";
  if (s.faulted) {
    s.passed = false;
    if (s.first_fault_sample >= 0) {
      std::snprintf(text, sizeof text, "faulted: controller status %s from sample %lld",
                    s.first_fault.c_str(), s.first_fault_sample);
    } else {
      std::snprintf(text, sizeof text, "faulted: %s", s.first_fault.c_str());
    }
    s.verdict = text;
  } else if (share > s.limit_hit_share) {
    s.passed = false;
    std::snprintf(text, sizeof text,
                  "torque limits hit in %lld of %lld samples (%.1f %% > limit_hit_share %.1f %%)",
                  s.limit_hit_samples, s.samples, 100.0 * share, 100.0 * s.limit_hit_share);
    s.verdict = text;
  }
}

namespace {
void header(std::string& out, const char* name, Eigen::Index count) {
  for (Eigen::Index i = 0; i < count; ++i) out += ',' + std::string(name) + std::to_string(i);
}
void number(std::string& out, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out += buf;
}
void values(std::string& out, const Eigen::VectorXd& v, Eigen::Index count) {
  for (Eigen::Index i = 0; i < count; ++i) {
    out += ',';
    if (i < v.size()) number(out, v(i));
  }
}

}  // namespace

std::string RunLog::csv_header(Eigen::Index n, Eigen::Index m) {
  std::string out = "k,t";
  header(out, "ref_", n);
  header(out, "true_", n);
  header(out, "est_", n);
  header(out, "fm_", n);
  header(out, "tau_", m);
  out += ",sqrt_j,controller_status,allocation_status,lost_sign\n";
  return out;
}

void RunLog::append_csv_row(std::string& out, const LogRow& r, Eigen::Index n, Eigen::Index m) {
  out += std::to_string(r.k);
  out += ',';
  number(out, r.t);
  values(out, r.reference, n);
  values(out, r.true_pose, n);
  values(out, r.estimate, n);
  values(out, r.FM, n);
  values(out, r.torque, m);
  out += ',';
  number(out, r.sqrt_J);
  out += ',' + r.controller_status + ',' + r.allocation_status + ',' + lost_sign_text(r.lost_sign) +
         '\n';
}

CsvStream::~CsvStream() {
  if (fd_ >= 0) ::close(fd_);
}

void CsvStream::open(const std::string& path, Eigen::Index n, Eigen::Index m) {
  path_ = path;
  n_ = n;
  m_ = m;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  buffer_ = RunLog::csv_header(n, m);
  flush();
}

void CsvStream::add(const LogRow& row) {
  RunLog::append_csv_row(buffer_, row, n_, m_);
  ++rows_;
}

void CsvStream::flush() {
  if (fd_ < 0 || buffer_.empty()) return;
  // One write of whole lines: a process killed after it leaves whole rows only.
  if (!write_all(fd_, buffer_.data(), buffer_.size())) {
    throw std::runtime_error(path_ + ": write failed (" + std::strerror(errno) + ")");
  }
  buffer_.clear();
}

void CsvStream::close() {
  flush();
  if (fd_ >= 0) {
    ::fsync(fd_);
    ::close(fd_);
    fd_ = -1;
  }
}

std::string lost_sign_text(std::uint32_t mask) {
  std::string out;
  for (int i = 0; i < 32; ++i) {
    if (mask & (1u << i)) out += (out.empty() ? "" : "+") + std::to_string(i);
  }
  return out;
}

std::uint32_t parse_lost_sign(const std::string& text) {
  std::uint32_t mask = 0;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, '+')) {
    if (!item.empty()) mask |= 1u << std::stoi(item);
  }
  return mask;
}

void RunLog::write_csv(const std::string& path) const {
  const Eigen::Index n = rows_.empty() ? 0 : rows_.front().reference.size();
  const Eigen::Index m = rows_.empty() ? 0 : rows_.front().torque.size();
  std::string text = csv_header(n, m);
  for (const LogRow& r : rows_) append_csv_row(text, r, n, m);
  write_file_atomically(path, text);
}

namespace {
template <typename T>
std::string json_array(const std::vector<T>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    out += (i ? ", " : "") + json_number(static_cast<double>(v[i]));
  }
  return out + "]";
}
}  // namespace

void RunLog::write_summary_json(const std::string& path, const RunInfo& info, const RunSummary& s) {
  std::ostringstream out;
  const auto known = [&](double v) {
    return s.true_pose_known ? json_number(v) : std::string("null");
  };
  out << "{\n"
      << "  \"robot\": " << json_string(info.robot) << ",\n"
      << "  \"trajectory\": " << json_string(info.trajectory) << ",\n"
      << "  \"controller\": " << json_string(info.controller) << ",\n"
      << "  \"plant\": " << json_string(info.plant) << ",\n"
      << "  \"solver\": " << json_string(info.solver) << ",\n"
      << "  \"criterion\": " << json_string(info.criterion) << ",\n"
      << "  \"observer\": " << (info.observer ? "true" : "false") << ",\n"
      << "  \"design\": " << json_string(info.design) << ",\n"
      << "  \"timing\": " << json_string(info.timing) << ",\n"
      << "  \"horizon\": " << info.horizon << ",\n"
      << "  \"lambda\": " << json_number(info.lambda) << ",\n"
      << "  \"smoothing\": " << json_number(info.smoothing) << ",\n"
      << "  \"Ts\": " << json_number(info.Ts) << ",\n"
      << "  \"antibacklash\": " << (info.antibacklash ? "true" : "false") << ",\n"
      << "  \"samples\": " << s.samples << ",\n"
      << "  \"max_tracking_error_m\": " << known(s.max_tracking_error_m) << ",\n"
      << "  \"rms_tracking_error_m\": " << known(s.rms_tracking_error_m) << ",\n"
      << "  \"max_orientation_error_rad\": " << known(s.max_orientation_error_rad) << ",\n"
      << "  \"max_estimate_error_m\": " << known(s.max_estimate_error_m) << ",\n"
      << "  \"max_estimated_tracking_error_m\": " << json_number(s.max_estimated_tracking_error_m)
      << ",\n"
      << "  \"rms_estimated_tracking_error_m\": " << json_number(s.rms_estimated_tracking_error_m)
      << ",\n"
      << "  \"max_abs_torque_Nm\": " << json_number(s.max_abs_torque_Nm) << ",\n"
      << "  \"max_abs_torque_per_drive_Nm\": " << json_array(s.max_abs_torque_per_drive) << ",\n"
      << "  \"max_abs_torque_increment_Nm\": " << json_number(s.max_abs_torque_increment_Nm)
      << ",\n"
      << "  \"torque_sign_changes\": " << s.torque_sign_changes << ",\n"
      << "  \"torque_sign_changes_per_drive\": " << json_array(s.sign_changes_per_drive) << ",\n"
      << "  \"max_sqrt_J\": " << json_number(s.max_sqrt_J) << ",\n"
      << "  \"controller_faults\": " << s.controller_faults << ",\n"
      << "  \"allocation_not_ok\": " << s.allocation_not_ok << ",\n"
      << "  \"missing_samples\": " << s.missing_samples << ",\n"
      << "  \"limit_hit_samples\": " << s.limit_hit_samples << ",\n"
      << "  \"sign_infeasible_samples\": " << s.sign_infeasible_samples << ",\n"
      << "  \"lost_sign_samples_per_drive\": " << json_array(s.lost_sign_per_drive) << ",\n"
      << "  \"faulted\": " << (s.faulted ? "true" : "false") << ",\n"
      << "  \"first_fault_sample\": "
      << (s.first_fault_sample >= 0 ? std::to_string(s.first_fault_sample) : std::string("null"))
      << ",\n"
      << "  \"first_fault\": " << (s.faulted ? json_string(s.first_fault) : std::string("null"))
      << ",\n"
      << "  \"limit_hit_share\": " << json_number(s.limit_hit_share) << ",\n"
      << "  \"passed\": " << (s.passed ? "true" : "false") << ",\n"
      << "  \"verdict\": " << json_string(s.verdict) << "\n"
      << "}\n";
  write_file_atomically(path, out.str());
}

std::vector<LogRow> read_log_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) names.push_back(cell);
  }
  const auto count = [&](const std::string& prefix) {
    Eigen::Index c = 0;
    for (const auto& nm : names) c += nm.rfind(prefix, 0) == 0 ? 1 : 0;
    return c;
  };
  const Eigen::Index n = count("ref_"), m = count("tau_");
  std::vector<LogRow> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() + 1 < names.size()) throw std::runtime_error(path + ": short row: " + line);
    cells.resize(names.size());
    LogRow r;
    std::size_t c = 0;
    r.k = std::stoll(cells[c++]);
    r.t = std::stod(cells[c++]);
    const auto vec = [&](Eigen::Index size) {
      Eigen::VectorXd v(size);
      for (Eigen::Index i = 0; i < size; ++i, ++c) {
        v(i) = cells[c].empty() ? std::nan("") : std::stod(cells[c]);
      }
      return v;
    };
    r.reference = vec(n);
    r.true_pose = vec(n);
    r.estimate = vec(n);
    r.FM = vec(n);
    r.torque = vec(m);
    r.sqrt_J = std::stod(cells[c++]);
    r.controller_status = cells[c++];
    r.allocation_status = cells[c++];
    if (c < cells.size()) r.lost_sign = parse_lost_sign(cells[c++]);
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace pgpc
