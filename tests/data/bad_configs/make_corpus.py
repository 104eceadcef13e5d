#!/usr/bin/python3
"""Writes the bad-config corpus (tests/data/bad_configs/<case>/): each case a deploy.yaml of the
small robot's test deployment with one thing wrong in one of its files, and `expect` (the file,
key and reason the refusal must name). Run again after changing it; the files are committed.

    tests/data/bad_configs/make_corpus.py
"""
import os
import shutil

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
UP = "../../../../"  # from a case folder to the repository


def shipped(rel):
    with open(os.path.join(ROOT, rel)) as f:
        return f.read()


ROBOT = shipped("config/robots/planar_4rrr_small.yaml")
TRAJECTORY = shipped("config/trajectories/small_short.yaml")
CONTROLLER = shipped("config/controllers/fig3a.yaml")
PLANT = shipped("config/plants/ideal.yaml")
QOS = shipped("deploy/qos/profiles.xml")


def deploy_text(robot=UP + "config/robots/planar_4rrr_small.yaml",
                trajectory=UP + "config/trajectories/small_short.yaml",
                controller=UP + "config/controllers/fig3a.yaml",
                plant=UP + "config/plants/ideal.yaml", qos=UP + "deploy/qos/profiles.xml",
                extra="", plant_extra=""):
    return ("name: bad\nTs: 0.01\ntiming: lockstep\ncommand_timeout: 0.05\n"
            f"robot: {robot}\n"
            f"dds:\n  domain_id: 42\n  qos_profiles: {qos}\n  transport: shm\n"
            "processes:\n"
            f"  trajectory_planner: {{config: {trajectory}}}\n"
            f"  gpc_controller:     {{config: {controller}}}\n"
            f"  drive_allocator:    {{config: {controller}}}\n"
            f"  plant:              {{component: plant_simulator, config: {plant}{plant_extra}}}\n"
            + extra)


def replace(text, old, new):
    if old not in text:
        raise SystemExit(f"make_corpus: {old!r} not found")
    return text.replace(old, new, 1)


CASES = []  # (name, {file: bytes or text}, deploy kwargs, expected file, key, reason)


def case(name, files, deploy, file, key, reason):
    CASES.append((name, files, deploy, file, key, reason))


# --- the deploy file itself -------------------------------------------------------------------
D = deploy_text()
case("deploy_duplicate_key", {}, replace(D, "Ts: 0.01\n", "Ts: 0.01\nTs: 0.02\n"),
     "deploy.yaml", "Ts", "duplicate key")
case("deploy_duplicate_nested_key", {}, replace(D, "  domain_id: 42\n", "  domain_id: 42\n  domain_id: 43\n"),
     "deploy.yaml", "domain_id", "duplicate key")
case("deploy_ts_nan", {}, replace(D, "Ts: 0.01", "Ts: .nan"), "deploy.yaml", "Ts", "")
case("deploy_ts_inf", {}, replace(D, "Ts: 0.01", "Ts: .inf"), "deploy.yaml", "Ts", "")
case("deploy_ts_negative", {}, replace(D, "Ts: 0.01", "Ts: -0.01"), "deploy.yaml", "Ts", "")
case("deploy_ts_zero", {}, replace(D, "Ts: 0.01", "Ts: 0"), "deploy.yaml", "Ts", "")
case("deploy_timing_unknown", {}, replace(D, "timing: lockstep", "timing: fast"), "deploy.yaml", "timing", "")
case("deploy_domain_too_large", {}, replace(D, "domain_id: 42", "domain_id: 999"), "deploy.yaml", "domain_id", "")
case("deploy_command_timeout_negative", {}, replace(D, "command_timeout: 0.05", "command_timeout: -1"),
     "deploy.yaml", "command_timeout", "")
case("deploy_unknown_key", {}, D + "colour: blue\n", "deploy.yaml", "colour", "")
case("deploy_discovery_server_with_security", {},
     replace(D, "  transport: shm\n", "  transport: udp\n  discovery: {mode: server, server: '127.0.0.1:11811'}\n"),
     "deploy.yaml", "mode", "secure discovery server")
case("deploy_discovery_server_over_shm", {},
     replace(D, "  transport: shm\n", "  transport: shm\n  discovery: {mode: server, server: '127.0.0.1:11811'}\n")
     + "security: {enabled: false}\n", "deploy.yaml", "discovery", "transport: udp")
case("deploy_discovery_peer_not_ipv4", {},
     replace(D, "  transport: shm\n", "  transport: udp\n  discovery: {mode: peers, peers: [robot-pc]}\n"),
     "deploy.yaml", "peers", "IPv4")
case("deploy_discovery_server_port_zero", {},
     replace(D, "  transport: shm\n", "  transport: udp\n  discovery: {mode: server, server: '127.0.0.1:0'}\n")
     + "security: {enabled: false}\n", "deploy.yaml", "server", "port")
case("deploy_realtime_cpu_not_a_number", {}, D + "realtime: {cpus: [one]}\n",
     "deploy.yaml", "cpus", "not a CPU number")
case("deploy_realtime_priority_above_98", {}, D + "realtime: {priority: 99}\n",
     "deploy.yaml", "priority", "[1, 98]")
case("deploy_lockstep_priority_negative", {}, D + "lockstep: {priority: -1}\n",
     "deploy.yaml", "priority", "[1, 98]")
case("deploy_lockstep_priority_in_realtime", {},
     replace(D, "timing: lockstep", "timing: realtime") + "lockstep: {priority: 40}\n",
     "deploy.yaml", "priority", "timing: lockstep only")
case("deploy_lockstep_unknown_key", {}, D + "lockstep: {nice: 5}\n",
     "deploy.yaml", "nice", "unknown")
case("deploy_process_cpus_listed_twice", {},
     replace(D, "component: plant_simulator,", "component: plant_simulator, cpus: [0, 0],"),
     "deploy.yaml", "cpus", "listed twice")
case("deploy_two_documents", {}, D + "---\nname: second\n", "deploy.yaml", "", "document")
case("deploy_plant_component_unknown", {}, replace(D, "component: plant_simulator", "component: teleporter"),
     "deploy.yaml", "component", "")
case("deploy_following_error_negative", {}, D + "following_error: {position: -1}\n",
     "deploy.yaml", "position", "")
case("deploy_limit_hit_share_above_one", {}, D + "limit_hit_share: 2\n", "deploy.yaml", "limit_hit_share", "")
case("deploy_model_error_huge_scale", {}, deploy_text(plant_extra=", model_error: {link_mass_scale: 1000}"),
     "deploy.yaml", "link_mass_scale", "")
case("deploy_robot_missing_file", {}, deploy_text(robot="no_such_robot.yaml"), "no_such_robot.yaml", "", "")
case("deploy_plant_config_is_a_directory", {"plant_dir/.keep": ""}, deploy_text(plant="plant_dir"),
     "plant_dir", "", "directory")
case("deploy_robot_empty_file", {"robot.yaml": ""}, deploy_text(robot="robot.yaml"), "robot.yaml", "", "empty")
case("deploy_robot_binary_junk", {"robot.yaml": bytes(range(256)) * 4}, deploy_text(robot="robot.yaml"),
     "robot.yaml", "", "")
case("deploy_qos_broken_xml", {"profiles.xml": QOS[: len(QOS) // 2]}, deploy_text(qos="profiles.xml"),
     "profiles.xml", "", "")
case("deploy_qos_not_xml", {"profiles.xml": "this is not xml <<<\n"}, deploy_text(qos="profiles.xml"),
     "profiles.xml", "", "")

# --- the robot file ---------------------------------------------------------------------------
R = lambda text: ({"robot.yaml": text}, deploy_text(robot="robot.yaml"))
case("robot_duplicate_key", *R(replace(ROBOT, "  m1: 0.3 ", "  m1: 0.3\n  m1: 3.0 ")), "robot.yaml", "m1", "duplicate key")
case("robot_mass_nan", *R(replace(ROBOT, "  m1: 0.3 ", "  m1: .nan ")), "robot.yaml", "m1", "")
case("robot_torque_limit_inf", *R(replace(ROBOT, "torque_limit: 2.0", "torque_limit: .inf")), "robot.yaml",
     "torque_limit", "")
case("robot_gear_ratio_zero", *R(replace(ROBOT, "gear_ratio: 20.0", "gear_ratio: 0")), "robot.yaml", "gear_ratio", "")
case("robot_no_arms", *R(ROBOT[: ROBOT.index("arms:\n")] + "arms: []\n"), "robot.yaml", "arms", "")
case("robot_home_unreachable", *R(replace(ROBOT, "home: [0.0, 0.0, 0.0]", "home: [5.0, 0.0, 0.0]")),
     "robot.yaml", "home", "")
case("robot_unknown_platform_kind", *R(replace(ROBOT, "kind: rigid", "kind: jelly")), "robot.yaml", "kind", "")

# --- the controller file ----------------------------------------------------------------------
C = lambda text: ({"controller.yaml": text}, deploy_text(controller="controller.yaml"))
case("controller_duplicate_key", *C(replace(CONTROLLER, "  lambda: 1.0e-12", "  lambda: 1.0e-12\n  lambda: 1.0")),
     "controller.yaml", "lambda", "duplicate key")
case("controller_horizon_huge", *C(replace(CONTROLLER, "horizon: 10", "horizon: 100000")), "controller.yaml",
     "horizon", "")
case("controller_horizon_zero", *C(replace(CONTROLLER, "horizon: 10", "horizon: 0")), "controller.yaml", "horizon", "")
case("controller_lambda_nan", *C(replace(CONTROLLER, "lambda: 1.0e-12", "lambda: .nan")), "controller.yaml",
     "lambda", "")
case("controller_solver_unknown", *C(replace(CONTROLLER, "solver: square_root", "solver: magic")),
     "controller.yaml", "solver", "")
case("controller_criterion_unknown", *C(replace(CONTROLLER, "criterion: paper", "criterion: best")),
     "controller.yaml", "criterion", "")
case("controller_antibacklash_without_tau_min",
     *C(replace(CONTROLLER, "antibacklash: false", "antibacklash: true\n  signs: [1, -1, 1, -1]")),
     "controller.yaml", "tau_min", "")
case("controller_signs_wrong_size",
     *C(replace(CONTROLLER, "antibacklash: false", "antibacklash: true\n  signs: [1, -1]\n  tau_min: 0.1")),
     "controller.yaml", "signs", "")
case("controller_velocity_samples_under_paper",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: paper\n  velocity_samples: 0.2")),
     "controller.yaml", "velocity_samples", "")
case("controller_observer_gain_above_one",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {gain: 2.0}")),
     "controller.yaml", "gain", "")
case("controller_observer_velocity_noise_negative",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {"
                "velocity_noise: -1.0e-3, disturbance_noise: 1.0}")),
     "controller.yaml", "velocity_noise", "")
case("controller_observer_noise_without_disturbance_noise",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {"
                "velocity_noise: 1.0e-3}")),
     "controller.yaml", "disturbance_noise", "")
case("controller_observer_velocity_gain_with_noise",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {"
                "velocity_noise: 1.0e-3, disturbance_noise: 1.0, velocity_gain: 0.5}")),
     "controller.yaml", "velocity_gain", "")
case("controller_observer_trend_with_kalman_form",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {acceleration_trend: true, "
                "velocity_noise: 1.0e-3, disturbance_noise: 0.05}")),
     "controller.yaml", "acceleration_trend", "")
case("controller_observer_trend_memory_without_trend",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {trend_memory: 2.0}")),
     "controller.yaml", "trend_memory", "")
case("controller_observer_force_trend_with_acceleration_trend",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {acceleration_trend: true, "
                "force_trend: true}")),
     "controller.yaml", "force_trend", "not with acceleration_trend")
case("controller_observer_force_trend_with_kalman_form",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {force_trend: true, "
                "velocity_noise: 1.0e-3, disturbance_noise: 0.05}")),
     "controller.yaml", "force_trend", "not with the Kalman form")
case("controller_observer_force_trend_regularisation_without_trend",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {force_trend_regularisation: 1.0}")),
     "controller.yaml", "force_trend_regularisation", "only used with force_trend")
case("controller_observer_force_trend_regularisation_zero",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking\n  observer: {force_trend: true, "
                "force_trend_regularisation: 0.0}")),
     "controller.yaml", "force_trend_regularisation", "")
case("controller_drive_model_negative_gear_stiffness",
     *C(CONTROLLER + "drive_model: {gear_stiffness: -3.0e5}\n"),
     "controller.yaml", "gear_stiffness", "must be >= 0")
case("controller_drive_model_infinite_gear_stiffness",
     *C(CONTROLLER + "drive_model: {gear_stiffness: .inf}\n"),
     "controller.yaml", "gear_stiffness", "finite")
case("controller_drive_model_unknown_key",
     *C(CONTROLLER + "drive_model: {gear_stiffness: 3.0e5, stiffness: 1.0}\n"),
     "controller.yaml", "stiffness", "")
case("controller_drive_model_coulomb_without_velocity",
     *C(replace(CONTROLLER, "criterion: paper", "criterion: tracking")
        + "drive_model: {coulomb_friction: 0.3}\n"),
     "controller.yaml", "coulomb_velocity", "")
case("controller_drive_model_friction_without_observer",
     *C(CONTROLLER + "drive_model: {viscous_friction: 0.02}\n"),
     "controller.yaml", "viscous_friction", "observer")

# --- the trajectory file ----------------------------------------------------------------------
T = lambda text: ({"trajectory.yaml": text}, deploy_text(trajectory="trajectory.yaml"))
first_segment = TRAJECTORY[TRAJECTORY.index("segments:\n") + len("segments:\n"):]
case("trajectory_duplicate_key", *T(replace(TRAJECTORY, "name: ", "time_law: quintic\ntime_law: septic\nname: ")),
     "trajectory.yaml", "time_law", "duplicate key")
case("trajectory_negative_duration", *T(TRAJECTORY + "  - {type: dwell, duration: -1}\n"), "trajectory.yaml",
     "duration", "")
case("trajectory_infinite_duration", *T(TRAJECTORY + "  - {type: dwell, duration: .inf}\n"), "trajectory.yaml",
     "duration", "")
case("trajectory_too_many_segments", *T(TRAJECTORY + "  - {type: dwell, duration: 0.001}\n" * 1200),
     "trajectory.yaml", "segments", "")
case("trajectory_too_many_waypoints",
     *T(TRAJECTORY + "  - {type: waypoints, duration: 1.0, points: [" +
        ", ".join("[0.0, 0.0, 0.0]" for _ in range(1200)) + "]}\n"), "trajectory.yaml", "points", "")
case("trajectory_unreachable", *T(TRAJECTORY + "  - {type: line, to: [3.0, 0.0, 0.0], duration: 1.0}\n"),
     "trajectory.yaml", "segments[4] (line)", "outside the workspace")
case("trajectory_unknown_segment_type", *T(TRAJECTORY + "  - {type: teleport, duration: 1.0}\n"),
     "trajectory.yaml", "type", "")

# --- the plant file ---------------------------------------------------------------------------
P = lambda text: ({"plant.yaml": text}, deploy_text(plant="plant.yaml"))
case("plant_substeps_huge", *P(replace(PLANT, "substeps: 10", "substeps: 1000000000")), "plant.yaml", "substeps", "")
case("plant_substeps_zero", *P(replace(PLANT, "substeps: 10", "substeps: 0")), "plant.yaml", "substeps", "")
case("plant_duplicate_key", *P(replace(PLANT, "substeps: 10", "substeps: 10\nsubsteps: 20")), "plant.yaml",
     "substeps", "duplicate key")
case("plant_unknown_profile", *P(replace(PLANT, "profile: ideal", "profile: magic")), "plant.yaml", "profile", "")
case("plant_negative_backlash",
     *P(replace(PLANT, "profile: ideal", "profile: with_drives\ndrives: {backlash: -1.0}")), "plant.yaml",
     "backlash", "")


def main():
    for entry in os.listdir(HERE):
        path = os.path.join(HERE, entry)
        if os.path.isdir(path):
            shutil.rmtree(path)
    for name, files, deploy, file, key, reason in CASES:
        d = os.path.join(HERE, name)
        os.makedirs(d)
        for rel, content in files.items():
            p = os.path.join(d, rel)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "wb") as f:
                f.write(content if isinstance(content, bytes) else content.encode())
        with open(os.path.join(d, "deploy.yaml"), "w") as f:
            f.write(deploy)
        with open(os.path.join(d, "expect"), "w") as f:
            f.write(f"file: {file}\nkey: {key}\nreason: {reason}\n")
    print(f"make_corpus: {len(CASES)} cases in {HERE}")


if __name__ == "__main__":
    main()
