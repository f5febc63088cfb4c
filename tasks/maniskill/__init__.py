"""The ManiSkill 3 suite (tasks/maniskill/README.md): `env` (the gymnasium adapter, CPU, state / RGB-D),
`vector_env` (ManiSkill's own batched env), `tasks` (the registered tasks), `stages` and
`stages_batched` (stage labels), `experts/`."""
