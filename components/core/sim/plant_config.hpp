#pragma once
// Plant profile: which drive and gear effects the plant simulator adds to the rigid-body DAE (1),
// and how it integrates. Read from config/plants/*.yaml (strict: unknown keys are errors) or
// built in code; validate_plant_config() is the one place the values are checked.
//
// Units: SI; every drive quantity is expressed at the JOINT (output side of the gear), as the
// drive torques of (1) are, unless its name says motor side.

#include <cstdint>
#include <string>

namespace pgpc {

enum class PlantProfile {
  kIdeal,       ///< the rigid-body DAE (1) alone; exact measurements
  kWithDrives,  ///< plus the effects of DriveEffects and EncoderModel
};

/// Constraint stabilisation of the index-1 form of (1).
struct ConstraintStabilisation {
  /// Baumgarte rate a [1/s] in Phi_s s'' = -(dPhi_s/dt) s' - 2 a Phi_s s' - a^2 f(s); 0 = off.
  /// Meant for projection = false: with projection its forces at the RK4 stages (off f = 0)
  /// cost energy accuracy while the velocity projection cancels its feedback.
  double baumgarte_rate = 0.0;
  /// After every sub-step: Gauss-Newton minimum-norm projection of s onto f(s) = 0, then of s'
  /// onto Phi_s s' = 0.
  bool projection = true;
  /// |f(s)|_inf [m] below which the position projection stops.
  double projection_tolerance = 1e-12;
  /// |f(s)|_2 [m] beyond which step() reports PlantStatus::kConstraintDrift.
  double drift_limit = 1e-9;
};

/// Drive and gear effects (profile with_drives only).
struct DriveEffects {
  /// Adds each arm's rotor inertia J (robot description, motor side) reflected to the joint,
  /// J ratio^2: into M(q1, q1) with a rigid gear, or as the motor mass of the two-mass model.
  bool rotor_inertia = true;
  /// Friction tau_f(v) = b v + c tanh(v / v_eps) acts on the motor velocity: theta' in the
  /// two-mass model, q1' with a rigid gear.
  double viscous_friction = 0.0;   ///< b [N m s/rad]: tau_f = b v
  double coulomb_friction = 0.0;   ///< c [N m]: tau_f = c tanh(v / v_eps), smooth Coulomb
  double coulomb_velocity = 1e-2;  ///< v_eps [rad/s]: width of the tanh
  /// Gear stiffness k [N m/rad]. 0: rigid gear (motor and joint one body). > 0: two-mass model,
  /// the motor angle theta (at the joint, motor angle / ratio) is an extra state and
  ///   J ratio^2 theta'' = tau - tau_f(theta') - tau_gear,
  ///   tau_gear = k dz(theta - q1) + d (theta' - q1') while the teeth are in contact,
  ///   dz(e) = e - sign(e) backlash/2 for |e| > backlash/2, else 0 (no contact, tau_gear = 0),
  /// and tau_gear (not tau) drives q1 in (1).
  double gear_stiffness = 0.0;
  double gear_damping = 0.0;  ///< d [N m s/rad]
  double backlash = 0.0;      ///< total angular play [rad]; needs gear_stiffness > 0
  bool two_mass() const { return gear_stiffness > 0.0; }
};

/// Drive encoders (profile with_drives only). They read the motor (theta, at the joint) in the
/// two-mass model and q1 otherwise.
struct EncoderModel {
  /// Counts per motor revolution; the joint resolution is 2 pi / (counts ratio). 0 = exact.
  int counts_per_revolution = 0;
  double angle_noise = 0.0;     ///< standard deviation at the joint [rad]
  double velocity_noise = 0.0;  ///< standard deviation at the joint [rad/s]
  std::uint64_t seed = 1;       ///< of the std::mt19937_64 the noise is drawn from
  /// Fault injection (tests of the supervision): from plant time freeze_at [s] on, drive
  /// freeze_drive's encoder reads the angle it read last (and velocity 0), as a stuck counter
  /// does. freeze_drive < 0: off.
  int freeze_drive = -1;
  double freeze_at = 0.0;
};

/// Most RK4 sub-steps per sample accepted: a bound on one step's cost (the stiffest shipped
/// profile needs 37).
inline constexpr int kMaxSubsteps = 1000;

struct PlantConfig {
  std::string source = "<in-code plant config>";  ///< file it came from, for messages
  /// kIdeal ignores `drives` and `encoder` (and a file of profile ideal may not have them).
  PlantProfile profile = PlantProfile::kIdeal;
  /// RK4 sub-steps per sample Ts. The two-mass gear is stiff: see PlantSimulator::configure().
  int substeps = 10;
  ConstraintStabilisation constraint;
  DriveEffects drives;
  EncoderModel encoder;
};

/// Reads and validates a plant file; throws ConfigError "file: key: reason".
PlantConfig load_plant_config(const std::string& file);

/// Checks every value of a config (however it was built); throws ConfigError naming
/// config.source, the key and the reason.
void validate_plant_config(const PlantConfig& config);

const char* to_string(PlantProfile profile);

}  // namespace pgpc
