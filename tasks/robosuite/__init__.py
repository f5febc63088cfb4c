"""The robosuite suite (Panda, OSC_POSE; tasks/README.md): `env` (the gymnasium adapter), `tasks`
(the five registered tasks), `stages` (stage labels), `goals` (HER's goal view), `primitives`
(MAPLE's primitive view), `replay` (robomimic-style replay of a logged demo), `experts/`."""
