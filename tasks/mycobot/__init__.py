"""The real myCobot 280 (tasks/mycobot/README.md): `config` (the lab's config file), `arm` (`SafeArm`,
the only code that talks to the arm, and the safety rules), `camera` (the wrist camera), `env`
(the gymnasium adapter), `logic` (per-task stages, detector, waypoints), `expert` (the waypoint
expert), `tasks` (the registered `<task>_real` and `<task>_real_rgb`); the safety rules' parts:
`config_types` / `config_checks` (the validated config), `target_rule` (targets within a lead of
the measured pose), `port_lock` (one commander per port), `stop_latch` (a stop holds until
acknowledged), `exit_guard` (every signal-driven exit stops the arm)."""
