"""The real tasks' simulated twins on a MuJoCo myCobot 280 model (tasks/mycobot/README.md, "Simulated
twins"): `model` (the MJCF), `camera` (the off-screen wrist camera), `env` (the twins' envs),
`experts` (their scripted experts), `tasks` (the registered `target_grasp`, `high_shelf`, `stacking`
and their `_rgb` variants). Nothing here imports the real arm's package."""
