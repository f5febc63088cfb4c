# SAC (stable-baselines3) on the flat observations and the task's shaped reward, no relabelling:
# the off-policy control for `her`. Same network, optimiser and replay as her.yaml; the shared
# offline logs are loaded into the replay buffer first (methods/HER.md).
defaults:
  net_arch: [256, 256]         # actor and critic hidden layers
  learning_rate: 0.0003
  batch_size: 256
  buffer_size: null            # null: exactly the offline transitions + the online budget
  learning_starts: 0           # the replay buffer already holds the offline logs
  tau: 0.005
  gamma: 0.99
  train_freq: 1                # env steps between gradient phases
  gradient_steps: 1            # gradient steps per phase (one per env step)
  ent_coef: auto
  offline_log_every: 100       # offline gradient steps per train.csv row / checkpoint chance
budgets:
  smoke:
    net_arch: [32, 32]
    batch_size: 32
    learning_starts: 10
    offline_log_every: 10
  quick:                       # 2 loaded CPU cores: ~30 ms per gradient step at this size
    net_arch: [128, 128]
    batch_size: 128
  medium:
    net_arch: [128, 128]
    batch_size: 128
  credibility:                 # the robosuite v1.0 benchmark's rlkit SAC (reports/credibility/PLAN.md, 1a)
    net_arch: [256, 256]
    batch_size: 128
    learning_rate: 0.0005      # rlkit: policy 1e-3, critics 5e-4; SB3 has one rate, the critics' here
    learning_starts: 3300      # uniform random actions before the first update (rlkit min_num_steps_before_training)
    train_freq: 5              # 2 updates every 5 env steps: rlkit's 1,000 updates per 2,500 steps (0.4 per step)
    gradient_steps: 2
