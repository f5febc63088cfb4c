"""The robosuite tasks' closed-loop scripted experts that produce the shared offline logs (one module per task).

Shared pieces: `motion` (Cartesian targets -> OSC_POSE actions) and `grasping` (a funnel grasp
that re-tries). The other families' experts live in their own packages (tasks/maniskill/experts/,
tasks/twin/experts.py, tasks/mycobot/expert.py).
"""
