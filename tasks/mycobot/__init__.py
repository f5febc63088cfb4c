"""The real myCobot 280 (tasks/mycobot/README.md): `config` (the lab's config file), `arm` (`SafeArm`,
the only code that talks to the arm, and the safety rules), `camera` (the wrist camera), `env`
(the gymnasium adapter), `logic` (per-task stages, detector, waypoints), `expert` (the waypoint
expert), `tasks` (the registered `<task>_real` and `<task>_real_rgb`)."""
