#pragma once
// Robot description: the validated physical parameters of a planar parallel robot of m RR arms.
//
// Frames and units: everything is in the base frame W (x right, y up, z out of the plane),
// SI units (m, kg, kg m^2, rad, N m). The platform pose is x = [p_WP_x, p_WP_y, phi] for a
// rigid platform (3 DOF) or x = [p_WP_x, p_WP_y] for a point platform (2 DOF); P is the
// platform's centre of mass, phi its rotation about z.
//
// Arm i: drive at base point A_i, absolute drive angle q1_i; proximal link of length l1 to the
// elbow B_i; distal link of length l2 and absolute angle q2_i to the attachment point C_i on
// the platform (p_PC_i given in the platform frame).

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace pgpc {

/// Largest sizes any component supports; the IDL sequence bounds use the same numbers.
inline constexpr int kMaxDof = 3;
inline constexpr int kMaxArms = 8;

enum class PlatformKind { kPoint, kRigid };

struct ArmDescription {
  Eigen::Vector2d p_WA = Eigen::Vector2d::Zero();  ///< base joint position [m]
  double l1 = 0.0;                                 ///< proximal link length A->B [m]
  double l2 = 0.0;                                 ///< distal link length B->C [m]
  double m1 = 0.0;                                 ///< proximal link mass [kg]
  double m2 = 0.0;                                 ///< distal link mass [kg]
  double r1 = 0.0;             ///< proximal centre of mass, distance from A along the link [m]
  double r2 = 0.0;             ///< distal centre of mass, distance from B along the link [m]
  double I1 = 0.0;             ///< proximal inertia about its centre of mass [kg m^2]
  double I2 = 0.0;             ///< distal inertia about its centre of mass [kg m^2]
  int elbow = 1;               ///< inverse-kinematics branch, +1 or -1
  double rotor_inertia = 0.0;  ///< motor rotor inertia, motor side [kg m^2]
  double gear_ratio = 1.0;     ///< motor angle / joint angle [-]
  double torque_limit = 0.0;   ///< |drive torque| bound at the joint (output side) [N m]
  /// Encoder counts per motor revolution (0: not known); the joint-side step is
  /// 2 pi / (counts gear_ratio). The supervision's frozen-encoder check needs it.
  int encoder_counts = 0;
  Eigen::Vector2d p_PC = Eigen::Vector2d::Zero();  ///< attachment point in the platform frame [m]
};

struct PlatformDescription {
  PlatformKind kind = PlatformKind::kRigid;
  double mass = 0.0;     ///< [kg]
  double inertia = 0.0;  ///< about its centre of mass, z axis [kg m^2] (rigid only)
};

struct RobotDescription {
  std::string name;
  std::string source;  ///< file it was read from, for messages
  PlatformDescription platform;
  std::vector<ArmDescription> arms;
  Eigen::Vector2d gravity = Eigen::Vector2d::Zero();  ///< [m/s^2], zero for a horizontal robot
  /// Safety margins used to validate trajectories (see RobotModel::singularity()).
  double leg_singularity_margin = 0.05;        ///< min |sin(q2_i - q1_i)| [-]
  double actuation_singularity_margin = 0.02;  ///< min inverse condition number of R_q1 [-]
  /// Length that makes the rotation column of R_q1 commensurate with the translation columns.
  double characteristic_length = 0.1;  ///< [m]
  /// Home pose: the pose the robot rests at before a run and the initial FK guess.
  Eigen::Vector3d home = Eigen::Vector3d::Zero();

  int dof() const { return platform.kind == PlatformKind::kRigid ? 3 : 2; }
  int arm_count() const { return static_cast<int>(arms.size()); }
};

}  // namespace pgpc
