"""The ManiSkill tasks' closed-loop scripted experts (privileged state): `motion` (Cartesian targets
as `pd_ee_delta_pose` actions, a top-down grasp), `pick`, `stack`, `peg` and `valve`."""
