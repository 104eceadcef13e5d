#include "control/controller_config.hpp"

#include <cmath>

#include "config/config_node.hpp"

namespace pgpc {

const char* to_string(Design design) { return design == Design::kTwoStep ? "two_step" : "direct"; }
const char* to_string(Criterion criterion) {
  return criterion == Criterion::kTracking ? "tracking" : "paper";
}
const char* to_string(Solver solver) {
  switch (solver) {
    case Solver::kClassical:
      return "classical";
    case Solver::kSquareRootDense:
      return "square_root_dense";
    case Solver::kSquareRoot:
      break;
  }
  return "square_root";
}

ControllerConfig load_controller_config(const std::string& file, const RobotModel& model) {
  const ConfigNode root = ConfigNode::load_file(file);
  ControllerConfig c;
  c.source = file;
  c.name = root.text("name");
  const int m = model.arm_count();

  const ConfigNode g = root.child("gpc");
  c.gpc.design = g.choice("design", {"two_step", "direct"}, "two_step") == "two_step"
                     ? Design::kTwoStep
                     : Design::kDirect;
  // square_root: the structured recursion over the stages; square_root_dense: the dense QR of
  // the condensed system; classical: (11). All three minimise the same J (predictive_law.hpp).
  const std::string solver =
      g.choice("solver", {"square_root", "square_root_dense", "classical"}, "square_root");
  c.gpc.law.solver = solver == "classical"           ? Solver::kClassical
                     : solver == "square_root_dense" ? Solver::kSquareRootDense
                                                     : Solver::kSquareRoot;
  c.gpc.law.horizon = g.integer("horizon", 10);
  if (c.gpc.law.horizon < 1 || c.gpc.law.horizon > 64) g.fail("horizon", "must be in [1, 64]");
  c.gpc.law.lambda = g.non_negative("lambda", 1e-12);
  c.gpc.law.smoothing = g.non_negative("smoothing", 0.0);
  c.gpc.law.pinv_tolerance = g.positive("pinv_tolerance", c.gpc.law.pinv_tolerance);
  c.gpc.fd_step = g.positive("linearization_step", c.gpc.fd_step);
  c.gpc.estimate_tolerance = g.positive("estimate_tolerance", c.gpc.estimate_tolerance);
  // The criterion (path_controller.hpp): tracking by default, paper for the reproduction.
  const bool tracking = g.choice("criterion", {"tracking", "paper"}, "tracking") == "tracking";
  c.gpc.criterion = tracking ? Criterion::kTracking : Criterion::kPaper;
  if (tracking) {
    c.gpc.velocity_samples = g.positive("velocity_samples", c.gpc.velocity_samples);
    if (c.gpc.velocity_samples > 100.0) g.fail("velocity_samples", "must be at most 100 samples");
  } else if (g.has("velocity_samples")) {
    g.fail("velocity_samples", "only used with criterion: tracking");
  }
  // The disturbance observer: on under tracking, off under paper, unless the file says.
  c.gpc.observer.enabled = tracking;
  if (g.has("observer")) {
    const ConfigNode o = g.child("observer");
    c.gpc.observer.enabled = o.boolean("enabled", c.gpc.observer.enabled);
    c.gpc.observer.gain = o.positive("gain", c.gpc.observer.gain);
    if (c.gpc.observer.gain > 1.0) o.fail("gain", "must be in (0, 1]");
    c.gpc.observer.velocity_weight =
        o.non_negative("velocity_weight", c.gpc.observer.velocity_weight);
    c.gpc.observer.max_disturbance =
        o.non_negative("max_disturbance", c.gpc.observer.max_disturbance);
    c.gpc.observer.velocity_gain = o.positive("velocity_gain", c.gpc.observer.velocity_gain);
    if (c.gpc.observer.velocity_gain > 1.0) o.fail("velocity_gain", "must be in (0, 1]");
    c.gpc.observer.acceleration_trend =
        o.boolean("acceleration_trend", c.gpc.observer.acceleration_trend);
    if (c.gpc.observer.acceleration_trend) {
      if (!tracking)
        o.fail("acceleration_trend", "needs criterion: tracking (the planned velocities)");
      c.gpc.observer.trend_memory = o.positive("trend_memory", c.gpc.observer.trend_memory);
      c.gpc.observer.trend_regularisation =
          o.positive("trend_regularisation", c.gpc.observer.trend_regularisation);
    } else if (o.has("trend_regularisation")) {
      o.fail("trend_regularisation", "only used with acceleration_trend: true");
    }
    // The force trend (disturbance_observer.hpp): one trend or the other.
    c.gpc.observer.force_trend = o.boolean("force_trend", c.gpc.observer.force_trend);
    if (c.gpc.observer.force_trend) {
      if (c.gpc.observer.acceleration_trend) {
        o.fail("force_trend", "not with acceleration_trend: true (one trend or the other)");
      }
      c.gpc.observer.trend_memory = o.positive("trend_memory", c.gpc.observer.trend_memory);
      c.gpc.observer.force_trend_regularisation =
          o.positive("force_trend_regularisation", c.gpc.observer.force_trend_regularisation);
    } else if (o.has("force_trend_regularisation")) {
      o.fail("force_trend_regularisation", "only used with force_trend: true");
    }
    if (!c.gpc.observer.acceleration_trend && !c.gpc.observer.force_trend &&
        o.has("trend_memory")) {
      o.fail("trend_memory", "only used with acceleration_trend or force_trend: true");
    }
    // The Kalman form (disturbance_observer.hpp): the encoders' velocity noise at the joint
    // (their datasheet) and how fast the disturbance may change.
    c.gpc.observer.velocity_noise = o.non_negative("velocity_noise", 0.0);
    c.gpc.observer.disturbance_noise = o.non_negative("disturbance_noise", 0.0);
    if (c.gpc.observer.velocity_noise > 0.0 || c.gpc.observer.disturbance_noise > 0.0) {
      if (!(c.gpc.observer.velocity_noise > 0.0)) {
        o.fail("velocity_noise", "must be > 0 with disturbance_noise (the Kalman form)");
      }
      if (!(c.gpc.observer.disturbance_noise > 0.0)) {
        o.fail("disturbance_noise", "must be > 0 with velocity_noise (the Kalman form)");
      }
      for (const char* key : {"gain", "velocity_gain"}) {
        if (o.has(key)) o.fail(key, "not used with a declared sensor noise (the Kalman form)");
      }
      // The trend reads the estimate's changes as the plant's; the filtered estimate lags them
      // (measured: 406 um against 28 um without the trend, with_drives without backlash).
      if (c.gpc.observer.acceleration_trend) {
        o.fail("acceleration_trend", "not with the Kalman form (velocity_noise)");
      }
      if (c.gpc.observer.force_trend) {
        o.fail("force_trend", "not with the Kalman form (velocity_noise)");
      }
    }
    o.finish();
  }
  g.finish();

  // The controller's drive model (path_controller.hpp: gear twist, drive friction): what the
  // controller assumes of its own drives, declared here (their datasheet, an identification),
  // never read from the plant.
  if (root.has("drive_model")) {
    const ConfigNode dm = root.child("drive_model");
    c.gpc.gear_stiffness = dm.non_negative("gear_stiffness", 0.0);
    if (!std::isfinite(c.gpc.gear_stiffness)) dm.fail("gear_stiffness", "must be finite");
    c.gpc.viscous_friction = dm.non_negative("viscous_friction", 0.0);
    c.gpc.coulomb_friction = dm.non_negative("coulomb_friction", 0.0);
    if (!std::isfinite(c.gpc.viscous_friction)) dm.fail("viscous_friction", "must be finite");
    if (!std::isfinite(c.gpc.coulomb_friction)) dm.fail("coulomb_friction", "must be finite");
    if (c.gpc.coulomb_friction > 0.0) {
      c.gpc.coulomb_velocity = dm.positive("coulomb_velocity");
      if (!std::isfinite(c.gpc.coulomb_velocity)) dm.fail("coulomb_velocity", "must be finite");
    } else if (dm.has("coulomb_velocity")) {
      dm.fail("coulomb_velocity", "only used with coulomb_friction > 0");
    }
    if (c.gpc.models_friction() && !(tracking && c.gpc.observer.enabled)) {
      dm.fail(c.gpc.coulomb_friction > 0.0 ? "coulomb_friction" : "viscous_friction",
              "needs criterion: tracking and the observer (it corrects d^)");
    }
    dm.finish();
  }

  const ConfigNode a = root.child("allocation");
  c.allocation.weighted = a.choice("method", {"min_norm", "weighted"}, "min_norm") == "weighted";
  if (c.allocation.weighted) {
    c.allocation.weights = a.vector("weights", m);
    for (int i = 0; i < m; ++i) {
      if (!(c.allocation.weights(i) > 0.0)) a.fail("weights", "every weight must be > 0");
    }
  } else if (a.has("weights")) {
    a.fail("weights", "only used with method: weighted");
  }
  c.allocation.antibacklash = a.boolean("antibacklash", false);
  c.allocation.prefer_previous = a.choice("preference", {"zero", "previous"}, "zero") == "previous";
  if (c.allocation.prefer_previous) {
    c.allocation.preload_relaxation =
        a.positive("preload_relaxation", c.allocation.preload_relaxation);
    if (c.allocation.preload_relaxation > 1e3)
      a.fail("preload_relaxation", "must be at most 1000 s");
  } else if (a.has("preload_relaxation")) {
    a.fail("preload_relaxation", "only used with preference: previous");
  }
  if (c.allocation.antibacklash) {
    c.allocation.signs = a.vector("signs", m);
    for (int i = 0; i < m; ++i) {
      if (c.allocation.signs(i) != 1.0 && c.allocation.signs(i) != -1.0) {
        a.fail("signs", "each entry must be +1 or -1");
      }
    }
    c.allocation.tau_min = a.positive("tau_min");
    // Default: twice the margin per sample (a ramp of tau_min takes half a sample); 0: unbounded.
    c.allocation.max_preload_step = a.non_negative("max_preload_step", 2.0 * c.allocation.tau_min);
    c.allocation.rate_before_margins = a.boolean("rate_before_margins", false);
    for (const auto& arm : model.description().arms) {
      if (!(c.allocation.tau_min < arm.torque_limit)) {
        a.fail("tau_min", "must be below every drive's torque_limit");
      }
    }
  } else {
    for (const char* key : {"signs", "tau_min", "max_preload_step", "rate_before_margins"}) {
      if (a.has(key)) a.fail(key, "only used with antibacklash: true");
    }
  }
  a.finish();
  root.finish();
  return c;
}

}  // namespace pgpc
