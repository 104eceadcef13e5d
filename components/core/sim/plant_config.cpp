#include "sim/plant_config.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "config/config_node.hpp"

namespace pgpc {
namespace {

[[noreturn]] void reject(const PlantConfig& c, const std::string& key, const std::string& reason) {
  throw ConfigError(c.source + ": " + key + ": " + reason);
}

std::string show(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

void require_non_negative(const PlantConfig& c, const std::string& key, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) reject(c, key, "must be >= 0, got " + show(v));
}

void require_positive(const PlantConfig& c, const std::string& key, double v) {
  if (!(std::isfinite(v) && v > 0.0)) reject(c, key, "must be > 0, got " + show(v));
}

void read_constraint(const ConfigNode& node, ConstraintStabilisation& out) {
  out.baumgarte_rate = node.number("baumgarte_rate", out.baumgarte_rate);
  out.projection = node.boolean("projection", out.projection);
  out.projection_tolerance = node.number("projection_tolerance", out.projection_tolerance);
  out.drift_limit = node.number("drift_limit", out.drift_limit);
  node.finish();
}

void read_drives(const ConfigNode& node, DriveEffects& out) {
  out.rotor_inertia = node.boolean("rotor_inertia", out.rotor_inertia);
  out.viscous_friction = node.number("viscous_friction", out.viscous_friction);
  out.coulomb_friction = node.number("coulomb_friction", out.coulomb_friction);
  out.coulomb_velocity = node.number("coulomb_velocity", out.coulomb_velocity);
  out.gear_stiffness = node.number("gear_stiffness", out.gear_stiffness);
  out.gear_damping = node.number("gear_damping", out.gear_damping);
  out.backlash = node.number("backlash", out.backlash);
  node.finish();
}

void read_encoder(const ConfigNode& node, EncoderModel& out) {
  out.counts_per_revolution = node.integer("counts_per_revolution", out.counts_per_revolution);
  out.angle_noise = node.number("angle_noise", out.angle_noise);
  out.velocity_noise = node.number("velocity_noise", out.velocity_noise);
  const int seed = node.integer("seed", static_cast<int>(out.seed));
  if (seed < 0) node.fail("seed", "must be >= 0, got " + std::to_string(seed));
  out.seed = static_cast<std::uint64_t>(seed);
  if (node.has("freeze")) {
    const ConfigNode f = node.child("freeze");
    out.freeze_drive = f.integer("drive");
    if (out.freeze_drive < 0 || out.freeze_drive >= 8) f.fail("drive", "must be in [0, 7]");
    out.freeze_at = f.non_negative("at", 0.0);
    f.finish();
  }
  node.finish();
}

}  // namespace

const char* to_string(PlantProfile profile) {
  return profile == PlantProfile::kIdeal ? "ideal" : "with_drives";
}

PlantConfig load_plant_config(const std::string& file) {
  const ConfigNode root = ConfigNode::load_file(file);
  PlantConfig c;
  c.source = file;
  const std::string profile = root.choice("profile", {"ideal", "with_drives"}, "ideal");
  c.profile = profile == "ideal" ? PlantProfile::kIdeal : PlantProfile::kWithDrives;
  c.substeps = root.integer("substeps", c.substeps);
  if (root.has("constraint")) read_constraint(root.child("constraint"), c.constraint);
  for (const char* section : {"drives", "encoder"}) {
    if (c.profile == PlantProfile::kIdeal && root.has(section)) {
      root.fail(section, "profile ideal has no drive effects; use profile: with_drives");
    }
  }
  if (root.has("drives")) read_drives(root.child("drives"), c.drives);
  if (root.has("encoder")) read_encoder(root.child("encoder"), c.encoder);
  root.finish();
  validate_plant_config(c);
  return c;
}

void validate_plant_config(const PlantConfig& c) {
  if (c.substeps < 1 || c.substeps > kMaxSubsteps) {
    reject(
        c, "substeps",
        "must be in [1, " + std::to_string(kMaxSubsteps) + "], got " + std::to_string(c.substeps));
  }
  const ConstraintStabilisation& k = c.constraint;
  require_non_negative(c, "constraint.baumgarte_rate", k.baumgarte_rate);
  require_positive(c, "constraint.projection_tolerance", k.projection_tolerance);
  require_positive(c, "constraint.drift_limit", k.drift_limit);

  const DriveEffects& d = c.drives;
  require_non_negative(c, "drives.viscous_friction", d.viscous_friction);
  require_non_negative(c, "drives.coulomb_friction", d.coulomb_friction);
  require_positive(c, "drives.coulomb_velocity", d.coulomb_velocity);
  require_non_negative(c, "drives.gear_stiffness", d.gear_stiffness);
  require_non_negative(c, "drives.gear_damping", d.gear_damping);
  require_non_negative(c, "drives.backlash", d.backlash);
  if (d.backlash > 0.0 && !d.two_mass()) {
    reject(c, "drives.backlash", "needs the two-mass gear model, drives.gear_stiffness > 0");
  }
  if (d.gear_damping > 0.0 && !d.two_mass()) {
    reject(c, "drives.gear_damping", "needs the two-mass gear model, drives.gear_stiffness > 0");
  }
  if (d.two_mass() && !d.rotor_inertia) {
    reject(c, "drives.rotor_inertia", "the two-mass gear model (gear_stiffness > 0) needs it");
  }

  const EncoderModel& e = c.encoder;
  if (e.counts_per_revolution < 0) {
    reject(c, "encoder.counts_per_revolution",
           "must be >= 0 (0: exact), got " + std::to_string(e.counts_per_revolution));
  }
  require_non_negative(c, "encoder.angle_noise", e.angle_noise);
  require_non_negative(c, "encoder.velocity_noise", e.velocity_noise);
}

}  // namespace pgpc
