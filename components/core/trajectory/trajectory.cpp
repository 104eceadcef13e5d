#include "trajectory/trajectory.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>

#include "config/config_node.hpp"

namespace pgpc {
namespace {

std::string format(const char* fmt, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, fmt, value);
  return buffer;
}

/// "t = 1.230 s, x = [0.0712, 0.0100, 0.0000]"
std::string time_and_pose(double t, const Eigen::VectorXd& x) {
  std::string out = "t = " + format("%.3f", t) + " s, x = [";
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    out += (i == 0 ? "" : ", ") + format("%.4f", x(i));
  }
  return out + "]";
}

/// Checks one pose against the robot: reachable, then the leg margin, then the actuation
/// margin; records the smallest measures seen.
class PathChecker {
 public:
  PathChecker(const RobotModel& model, const std::string& source)
      : model_(model), source_(source), q1_(model.arm_count()), q2_(model.arm_count()) {}

  void check(double t, const Eigen::VectorXd& x, TrajectorySummary& summary) {
    const RobotDescription& d = model_.description();
    for (int i = 0; i < model_.arm_count(); ++i) {
      const ArmDescription& arm = d.arms[static_cast<std::size_t>(i)];
      const double r = (model_.attachment_point(x, i) - arm.p_WA).norm();
      const double reach_min = std::abs(arm.l1 - arm.l2), reach_max = arm.l1 + arm.l2;
      if (!(r > reach_min && r < reach_max)) {
        fail(t, x,
             "outside the workspace: arm " + std::to_string(i) +
                 " cannot reach its attachment point (distance " + format("%.4f", r) +
                 " m, reach " + format("%.4f", reach_min) + ".." + format("%.4f", reach_max) +
                 " m)");
      }
    }
    if (!model_.inverse_kinematics(x, q1_, q2_)) {
      fail(t, x, "outside the workspace: inverse kinematics has no solution");
    }

    double leg = 1.0;
    int leg_arm = 0;
    for (Eigen::Index i = 0; i < q1_.size(); ++i) {
      const double measure = std::abs(std::sin(q2_(i) - q1_(i)));
      if (measure < leg) {
        leg = measure;
        leg_arm = static_cast<int>(i);
      }
    }
    if (leg < summary.min_leg_singularity) {
      summary.min_leg_singularity = leg;
      summary.min_leg_singularity_time = t;
      summary.min_leg_singularity_arm = leg_arm;
    }
    if (leg < d.leg_singularity_margin) {
      fail(t, x,
           "leg singularity measure " + format("%.3f", leg) + " < margin " +
               format("%.3f", d.leg_singularity_margin) + " (arm " + std::to_string(leg_arm) + ")");
    }

    SingularityMeasure measure;
    if (!model_.singularity_at(x, measure)) {
      fail(t, x, "outside the workspace: inverse kinematics has no solution");
    }
    if (measure.actuation < summary.min_actuation_singularity) {
      summary.min_actuation_singularity = measure.actuation;
      summary.min_actuation_singularity_time = t;
    }
    if (measure.actuation < d.actuation_singularity_margin) {
      fail(t, x,
           "actuation singularity measure " + format("%.3f", measure.actuation) + " < margin " +
               format("%.3f", d.actuation_singularity_margin) +
               " (the drives lose control of a direction of the platform)");
    }
  }

 private:
  [[noreturn]] void fail(double t, const Eigen::VectorXd& x, const std::string& reason) const {
    throw ConfigError(source_ + ": " + time_and_pose(t, x) + ": " + reason + " on robot '" +
                      model_.description().name + "'");
  }

  const RobotModel& model_;
  const std::string& source_;
  Eigen::VectorXd q1_;
  Eigen::VectorXd q2_;
};

/// Checks what the loader checks, for configs built in code, and the robot/config match.
void check_config(const TrajectoryConfig& config, const RobotModel& model, double Ts) {
  const std::string& file = config.source;
  const auto fail = [&](const std::string& key, const std::string& reason) {
    throw ConfigError(file + ": " + (key.empty() ? "" : key + ": ") + reason);
  };
  const int n = model.dof();
  if (config.dof != n || config.start.size() != n) {
    fail("", "the trajectory is for a " + std::to_string(config.start.size()) +
                 "-DOF platform, robot '" + model.description().name + "' has " +
                 std::to_string(n) + " DOF");
  }
  if (!config.start.allFinite()) fail("start", "must be finite");
  if (!(Ts > 0.0 && std::isfinite(Ts))) {
    fail("", "sample period Ts must be > 0, got " + format("%g", Ts));
  }
  if (config.segments.empty()) fail("segments", "needs at least one segment");
  for (std::size_t i = 0; i < config.segments.size(); ++i) {
    const SegmentConfig& seg = config.segments[i];
    const std::string key = "segments[" + std::to_string(i) + "]";
    if (!(seg.duration > 0.0 && std::isfinite(seg.duration))) {
      fail(key + ".duration", "must be > 0, got " + format("%g", seg.duration));
    }
    if (seg.kind == SegmentKind::kLine && (seg.to.size() != n || !seg.to.allFinite())) {
      fail(key + ".to", "expected " + std::to_string(n) + " finite numbers");
    }
    if (seg.kind == SegmentKind::kArc &&
        !(std::isfinite(seg.sweep) && seg.sweep != 0.0 && seg.center.allFinite())) {
      fail(key, "an arc needs a finite centre and a finite, non-zero sweep");
    }
    if (seg.kind == SegmentKind::kWaypoints) {
      if (seg.points.empty()) fail(key + ".points", "needs at least one point");
      for (std::size_t j = 0; j < seg.points.size(); ++j) {
        if (seg.points[j].size() != n || !seg.points[j].allFinite()) {
          fail(key + ".points[" + std::to_string(j) + "]",
               "expected " + std::to_string(n) + " finite numbers");
        }
      }
    }
  }
  const double total = config.total_duration();
  if (!(total <= kMaxTrajectoryDuration)) {
    fail("segments", "total duration " + format("%g", total) + " s exceeds the limit of " +
                         format("%g", kMaxTrajectoryDuration) + " s");
  }
  if (!(total / Ts < kMaxTrajectorySamples - 1)) {
    fail("", "Ts = " + format("%g", Ts) + " s over " + format("%g", total) + " s gives more than " +
                 std::to_string(kMaxTrajectorySamples) + " samples");
  }
}

}  // namespace

Trajectory Trajectory::plan(const TrajectoryConfig& config, const RobotModel& model, double Ts) {
  check_config(config, model, Ts);

  Trajectory traj;
  traj.name_ = config.name;
  traj.source_ = config.source;
  traj.dof_ = model.dof();
  traj.Ts_ = Ts;
  traj.time_law_ = config.time_law;

  // Each segment starts where the previous one ended.
  Eigen::VectorXd start = config.start;
  double t_end = 0.0;
  for (std::size_t i = 0; i < config.segments.size(); ++i) {
    const SegmentConfig& seg = config.segments[i];
    try {
      switch (seg.kind) {
        case SegmentKind::kLine:
          traj.segments_.push_back(PathSegment::line(start, seg.to));
          break;
        case SegmentKind::kArc:
          traj.segments_.push_back(PathSegment::arc(
              start, seg.center, seg.sweep, traj.dof_ == 3 ? seg.phi_to.value_or(start(2)) : 0.0));
          break;
        case SegmentKind::kWaypoints:
          traj.segments_.push_back(
              PathSegment::waypoints(start, seg.points, model.description().characteristic_length));
          break;
        case SegmentKind::kDwell:
          traj.segments_.push_back(PathSegment::dwell(start));
          break;
      }
    } catch (const SegmentGeometryError& e) {
      throw ConfigError(config.source + ": segments[" + std::to_string(i) + "]." + e.key() + ": " +
                        e.what());
    }
    start = traj.segments_.back().end();
    t_end += seg.duration;
    traj.segment_end_.push_back(t_end);
  }
  traj.duration_ = t_end;

  // At least the start and the end, even for a duration under Ts / 2.
  const int K = std::max(2, static_cast<int>(std::lround(traj.duration_ / Ts)) + 1);
  traj.pose_.assign(static_cast<std::size_t>(K), Eigen::VectorXd::Zero(traj.dof_));
  traj.velocity_ = traj.pose_;
  traj.acceleration_ = traj.pose_;
  const auto sample_time = [&](int k) { return k == K - 1 ? traj.duration_ : k * Ts; };

  // Before anything moves: the whole path, samples and the points between them.
  PathChecker checker(model, config.source);
  Eigen::VectorXd x(traj.dof_), dx(traj.dof_), ddx(traj.dof_);
  for (int k = 0; k < K; ++k) {
    const double t0 = sample_time(k);
    const int between = k == K - 1 ? 0 : kValidationSubsamples;
    for (int j = 0; j <= between; ++j) {
      const double t = j == 0 ? t0 : t0 + (sample_time(k + 1) - t0) * j / (between + 1);
      traj.state_at(t, x, dx, ddx);
      checker.check(t, x, traj.summary_);
    }
  }

  for (int k = 0; k < K; ++k) {
    const auto i = static_cast<std::size_t>(k);
    traj.state_at(sample_time(k), traj.pose_[i], traj.velocity_[i], traj.acceleration_[i]);
    TrajectorySummary& s = traj.summary_;
    s.peak_speed = std::max(s.peak_speed, traj.velocity_[i].head<2>().norm());
    s.peak_acceleration = std::max(s.peak_acceleration, traj.acceleration_[i].head<2>().norm());
    if (traj.dof_ == 3) {
      s.peak_angular_speed = std::max(s.peak_angular_speed, std::abs(traj.velocity_[i](2)));
    }
  }
  // Rest at the end point exactly (the time laws give exact zeros; the pose may differ from
  // the segment's end in the last bit).
  traj.pose_.back() = traj.segments_.back().end();
  return traj;
}

std::size_t Trajectory::clamp_index(int k) const noexcept {
  const int last = static_cast<int>(pose_.size()) - 1;
  return static_cast<std::size_t>(std::clamp(k, 0, last));
}

double Trajectory::time(int k) const noexcept {
  const std::size_t i = clamp_index(k);
  return i + 1 == pose_.size() ? duration_ : static_cast<double>(i) * Ts_;
}

void Trajectory::state_at(double t, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> dx,
                          Eigen::Ref<Eigen::VectorXd> ddx) const noexcept {
  const double tc = std::clamp(t, 0.0, duration_);
  const auto it = std::lower_bound(segment_end_.begin(), segment_end_.end() - 1, tc);
  const auto i = static_cast<std::size_t>(it - segment_end_.begin());
  const double t0 = i == 0 ? 0.0 : segment_end_[i - 1];
  const double T = segment_end_[i] - t0;
  const TimeLawSample law = evaluate_time_law(time_law_, (tc - t0) / T);
  const double sigma_t = law.dsigma / T, sigma_tt = law.ddsigma / (T * T);
  segments_[i].evaluate(law.sigma, x, dx, ddx);  // dx, ddx: dp/dsigma, d^2p/dsigma^2 here
  ddx = ddx * (sigma_t * sigma_t) + dx * sigma_tt;
  dx *= sigma_t;
}

void Trajectory::preview_window(int k, int N, Eigen::Ref<Eigen::VectorXd> w) const noexcept {
  assert(w.size() == static_cast<Eigen::Index>(N) * dof_);
  // Index arithmetic in 64 bits: k + N may exceed int near the end of a long run.
  const long long last = static_cast<long long>(pose_.size()) - 1;
  for (int j = 0; j < N; ++j) {
    const long long index = std::clamp(static_cast<long long>(k) + 1 + j, 0LL, last);
    w.segment(static_cast<Eigen::Index>(j) * dof_, dof_) = pose_[static_cast<std::size_t>(index)];
  }
}

}  // namespace pgpc
