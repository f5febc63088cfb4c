# SAC + hindsight experience relabelling (stable-baselines3 HerReplayBuffer) on the task's
# goal-conditioned view: dict observations, sparse goal reward 0 / -1 (tasks/robosuite/goals.py).
# Extends sac.yaml: the same network, optimiser, replay and per-budget sizes (its `budgets`
# sections, the `credibility` one included), plus the relabelling and HER's discount (methods/HER.md).
base: sac
defaults:
  gamma: 0.98                  # HER's usual discount for -1/0 rewards (sac: 0.99)
  n_sampled_goal: 4            # relabelled goals per real one (HER ratio 0.8)
  goal_selection_strategy: future
