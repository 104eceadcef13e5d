#include "trajectory/path_segment.hpp"

#include <algorithm>
#include <cmath>

namespace pgpc {

PathSegment PathSegment::line(const Eigen::VectorXd& start, const Eigen::VectorXd& to) {
  PathSegment seg(Kind::kLine, start);
  seg.end_ = to;
  return seg;
}

PathSegment PathSegment::arc(const Eigen::VectorXd& start, const Eigen::Vector2d& center,
                             double sweep, double phi_to) {
  PathSegment seg(Kind::kArc, start);
  const Eigen::Vector2d p_CS = start.head<2>() - center;  // from the centre to the start
  seg.center_ = center;
  seg.radius_ = p_CS.norm();
  if (!(seg.radius_ > 1e-9)) {
    throw SegmentGeometryError("center",
                               "the arc starts at its centre (radius 0); its start is the "
                               "previous segment's end");
  }
  seg.angle0_ = std::atan2(p_CS.y(), p_CS.x());
  seg.sweep_ = sweep;
  seg.end_ = start;
  const double th1 = seg.angle0_ + sweep;
  seg.end_.head<2>() = center + seg.radius_ * Eigen::Vector2d(std::cos(th1), std::sin(th1));
  if (seg.dof() == 3) seg.end_(2) = phi_to;
  return seg;
}

PathSegment PathSegment::waypoints(const Eigen::VectorXd& start,
                                   const std::vector<Eigen::VectorXd>& points,
                                   double rotation_length) {
  PathSegment seg(Kind::kSpline, start);
  const int n = static_cast<int>(points.size());  // intervals
  const Eigen::Index dof = start.size();
  seg.values_.resize(dof, n + 1);
  seg.values_.col(0) = start;
  for (int j = 0; j < n; ++j) seg.values_.col(j + 1) = points[static_cast<std::size_t>(j)];
  seg.end_ = seg.values_.col(n);

  // Chord lengths: phi weighed by rotation_length so that metres and radians add up.
  std::vector<double> chord(static_cast<std::size_t>(n));
  double total = 0.0;
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd d = seg.values_.col(j + 1) - seg.values_.col(j);
    if (dof == 3) d(2) *= rotation_length;
    chord[static_cast<std::size_t>(j)] = d.norm();
    if (!(d.norm() > 1e-9)) {
      throw SegmentGeometryError("points[" + std::to_string(j) + "]",
                                 j == 0 ? "repeats the segment's start (the previous segment's end)"
                                        : "repeats the previous point");
    }
    total += d.norm();
  }
  seg.knots_.resize(static_cast<std::size_t>(n + 1));
  seg.knots_[0] = 0.0;
  double acc = 0.0;
  for (int j = 0; j < n; ++j) {
    acc += chord[static_cast<std::size_t>(j)];
    seg.knots_[static_cast<std::size_t>(j + 1)] = acc / total;
  }
  seg.knots_[static_cast<std::size_t>(n)] = 1.0;

  // Natural spline: M_0 = M_n = 0 and, for the interior knots j = 1..n-1,
  //   h_{j-1} M_{j-1} + 2 (h_{j-1} + h_j) M_j + h_j M_{j+1}
  //       = 6 ((Y_{j+1} - Y_j) / h_j - (Y_j - Y_{j-1}) / h_{j-1}),
  // a diagonally dominant tridiagonal system, solved by the Thomas algorithm for all
  // coordinates at once.
  seg.second_derivatives_ = Eigen::MatrixXd::Zero(dof, n + 1);
  if (n >= 2) {
    const auto h = [&](int j) {
      return seg.knots_[static_cast<std::size_t>(j + 1)] - seg.knots_[static_cast<std::size_t>(j)];
    };
    const auto slope = [&](int j) -> Eigen::VectorXd {
      return (seg.values_.col(j + 1) - seg.values_.col(j)) / h(j);
    };
    std::vector<double> c_prime(static_cast<std::size_t>(n + 1), 0.0);
    Eigen::MatrixXd d_prime = Eigen::MatrixXd::Zero(dof, n + 1);
    for (int j = 1; j < n; ++j) {
      const double lower = j > 1 ? h(j - 1) : 0.0;
      const double upper = j < n - 1 ? h(j) : 0.0;
      const double pivot =
          2.0 * (h(j - 1) + h(j)) - lower * c_prime[static_cast<std::size_t>(j - 1)];
      c_prime[static_cast<std::size_t>(j)] = upper / pivot;
      d_prime.col(j) = (6.0 * (slope(j) - slope(j - 1)) - lower * d_prime.col(j - 1)) / pivot;
    }
    seg.second_derivatives_.col(n - 1) = d_prime.col(n - 1);
    for (int j = n - 2; j >= 1; --j) {
      seg.second_derivatives_.col(j) = d_prime.col(j) - c_prime[static_cast<std::size_t>(j)] *
                                                            seg.second_derivatives_.col(j + 1);
    }
  }
  return seg;
}

PathSegment PathSegment::dwell(const Eigen::VectorXd& start) {
  PathSegment seg(Kind::kDwell, start);
  seg.end_ = start;
  return seg;
}

void PathSegment::evaluate(double sigma, Eigen::Ref<Eigen::VectorXd> p,
                           Eigen::Ref<Eigen::VectorXd> dp,
                           Eigen::Ref<Eigen::VectorXd> ddp) const noexcept {
  const double s = std::clamp(sigma, 0.0, 1.0);
  switch (kind_) {
    case Kind::kLine:
      p = start_ + s * (end_ - start_);
      dp = end_ - start_;
      ddp.setZero();
      return;
    case Kind::kArc: {
      const double th = angle0_ + s * sweep_;
      const Eigen::Vector2d radial(std::cos(th), std::sin(th));
      const Eigen::Vector2d tangent(-radial.y(), radial.x());
      p.head<2>() = center_ + radius_ * radial;
      dp.head<2>() = radius_ * sweep_ * tangent;
      ddp.head<2>() = -radius_ * sweep_ * sweep_ * radial;
      if (p.size() == 3) {
        p(2) = start_(2) + s * (end_(2) - start_(2));
        dp(2) = end_(2) - start_(2);
        ddp(2) = 0.0;
      }
      return;
    }
    case Kind::kSpline: {
      // Interval j with u_j <= s <= u_{j+1}; a, b are the barycentric weights of its ends.
      const auto upper = std::upper_bound(knots_.begin() + 1, knots_.end() - 1, s);
      const Eigen::Index j = static_cast<Eigen::Index>(upper - knots_.begin()) - 1;
      const double h =
          knots_[static_cast<std::size_t>(j + 1)] - knots_[static_cast<std::size_t>(j)];
      const double b = (s - knots_[static_cast<std::size_t>(j)]) / h;
      const double a = 1.0 - b;
      const auto Y0 = values_.col(j), Y1 = values_.col(j + 1);
      const auto M0 = second_derivatives_.col(j), M1 = second_derivatives_.col(j + 1);
      p = a * Y0 + b * Y1 + (h * h / 6.0) * ((a * a * a - a) * M0 + (b * b * b - b) * M1);
      dp = (Y1 - Y0) / h + (h / 6.0) * ((1.0 - 3.0 * a * a) * M0 + (3.0 * b * b - 1.0) * M1);
      ddp = a * M0 + b * M1;
      return;
    }
    case Kind::kDwell:
      p = start_;
      dp.setZero();
      ddp.setZero();
      return;
  }
}

}  // namespace pgpc
