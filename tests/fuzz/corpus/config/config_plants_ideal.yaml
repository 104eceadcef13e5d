# Plant profile "ideal": the rigid-body DAE (1) of the robot description and nothing else.
# No rotor inertia, no friction, no gear play, exact encoders (measure() returns the true q1,
# q1'). This is the plant the controller's model (2) describes exactly; use it to check the
# method, and config/plants/with_drives.yaml to see what drives and gears do to it.
# A `drives:` or `encoder:` section here is an error. Units: SI.
profile: ideal
# RK4 sub-steps per sample Ts (the drive torque is held over the sample). The rigid links have
# no stiff mode: at Ts = 0.01 s, 10 sub-steps (h = 1 ms) keep the energy of a free motion of
# the horizontal robots to 1e-14 relative over 10 s (0.14 ms per sample on planar_4rrr). A
# vertical robot falling freely through its leg singularities needs about 40 for 1e-7.
substeps: 10
constraint:
  # Baumgarte rate a [1/s]: Phi_s s'' = -(dPhi_s/dt) s' - 2 a Phi_s s' - a^2 f(s). Off (0)
  # while projecting: the velocity projection cancels its feedback, and its forces at the RK4
  # stages (which lie off f(s) = 0) then cost energy accuracy (1e-7 instead of 1e-14 relative
  # over 10 s, measured on planar_4rrr at a = 20). Use it (a h <= 2) only with projection: false.
  baumgarte_rate: 0.0
  # Gauss-Newton minimum-norm projection of s onto f(s) = 0 and of s' onto Phi_s s' = 0 after
  # every sub-step.
  projection: true
  # |f(s)|_inf [m] below which the position projection stops iterating.
  projection_tolerance: 1.0e-12
  # |f(s)| [m] beyond which step() reports constraint_drift (a micrometre is the paper's
  # tracking accuracy; the plant's own drift must stay far below it).
  drift_limit: 1.0e-9
