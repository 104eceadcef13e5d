#pragma once
// Geometric path of one segment: the pose p(sigma) for sigma in [0, 1] (no timing), with
// its first two derivatives with respect to sigma. The time law turns it into a motion:
//   x = p(sigma(t)),  x' = p_s sigma',  x'' = p_ss sigma'^2 + p_s sigma''.
//
// Kinds (poses in W: [x, y] or [x, y, phi]):
//   line       p = p0 + sigma (p1 - p0)                       (phi along with x, y)
//   arc        p_xy = c + r [cos th, sin th], th = th0 + sigma sweep, r = |p0_xy - c|;
//              phi = phi0 + sigma (phi1 - phi0)
//   waypoints  natural cubic spline through p0 and the points (second derivative 0 at both
//              ends), knots at the normalised cumulative chord length
//   dwell      p = p0

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace pgpc {

/// Bad segment geometry; what() is the reason, key() the offending key ("center", "points[1]").
class SegmentGeometryError : public std::invalid_argument {
 public:
  SegmentGeometryError(std::string key, const std::string& reason)
      : std::invalid_argument(reason), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

class PathSegment {
 public:
  static PathSegment line(const Eigen::VectorXd& start, const Eigen::VectorXd& to);
  /// phi_to is ignored for a 2-DOF pose. Throws SegmentGeometryError when the start lies on
  /// the centre (radius 0).
  static PathSegment arc(const Eigen::VectorXd& start, const Eigen::Vector2d& center, double sweep,
                         double phi_to);
  /// rotation_length [m] weighs phi in the chord length (3 DOF). Throws SegmentGeometryError
  /// when two consecutive points coincide.
  static PathSegment waypoints(const Eigen::VectorXd& start,
                               const std::vector<Eigen::VectorXd>& points, double rotation_length);
  static PathSegment dwell(const Eigen::VectorXd& start);

  int dof() const { return static_cast<int>(start_.size()); }
  const Eigen::VectorXd& start() const { return start_; }
  const Eigen::VectorXd& end() const { return end_; }

  /// p(sigma), dp/dsigma, d^2p/dsigma^2 (each dof); sigma clamped to [0, 1]. Allocation-free.
  void evaluate(double sigma, Eigen::Ref<Eigen::VectorXd> p, Eigen::Ref<Eigen::VectorXd> dp,
                Eigen::Ref<Eigen::VectorXd> ddp) const noexcept;

 private:
  enum class Kind { kLine, kArc, kSpline, kDwell };
  PathSegment(Kind kind, Eigen::VectorXd start) : kind_(kind), start_(std::move(start)) {}

  Kind kind_;
  Eigen::VectorXd start_;
  Eigen::VectorXd end_;
  // line: end_ - start_ is the direction. arc:
  Eigen::Vector2d center_ = Eigen::Vector2d::Zero();
  double radius_ = 0.0;
  double angle0_ = 0.0;  ///< th0 [rad]
  double sweep_ = 0.0;   ///< [rad]
  // spline: knots u_j (0 = u_0 < ... < u_n = 1), values Y(:, j), second derivatives M(:, j).
  std::vector<double> knots_;
  Eigen::MatrixXd values_;
  Eigen::MatrixXd second_derivatives_;
};

}  // namespace pgpc
