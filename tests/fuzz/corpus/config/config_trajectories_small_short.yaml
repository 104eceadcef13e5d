# A short trajectory for the SMALL robot (planar_4rrr_small) in the tests whose run time matters
# (realtime, hardware): 2.5 s, out along +x, a quarter circle turning the platform, back home,
# a short rest; within +-0.025 m and +-0.15 rad of home. Format: see default.yaml.
name: small_short
start: [0.0, 0.0, 0.0]
time_law: quintic
segments:
  - {type: line, to: [0.025, 0.0, 0.0], duration: 0.6}
  - {type: arc, center: [0.0, 0.0], sweep: 1.5707963, phi_to: 0.15, duration: 0.9}
  - {type: line, to: [0.0, 0.0, 0.0], duration: 0.7}
  - {type: dwell, duration: 0.3}
