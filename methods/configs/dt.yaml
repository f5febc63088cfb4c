# Decision Transformer learner (Online-DT style) with uniform replay over all windows of the
# replay buffer: the paper's DT baseline and its "Uniform Replay" ablation. E²DT, its ablations
# and ReLo extend this file (`base: dt`) and differ from it only in the experience sampler.
# Every choice is explained in methods/README.md. `defaults` are the paper-budget sizes.
defaults:
  # --- model
  H: 20                        # context length (window length) in steps
  embed_dim: 128
  n_layers: 3
  n_heads: 4
  dropout: 0.1                 # in embeddings, attention and MLPs (MC-dropout needs it)
  log_std_min: -5.0            # learned log σ of the Gaussian action head, squashed into this range
  log_std_max: 0.0             # σ <= 1 on actions in [-1, 1]
  # --- action loss (methods/dt/action_loss.py; the default is measured, methods/README.md)
  action_loss: nll_fixed_sigma # nll_learned_sigma (ODT, the paper's L_DT), nll_fixed_sigma, beta_nll, mse
  fixed_log_std: -1.0          # log σ of nll_fixed_sigma (σ = 0.37 on actions in [-1, 1])
  beta_nll_exponent: 0.5       # β of beta_nll (0: the NLL, 1: MSE gradients for the mean)
  heldout_episodes: 2          # successful offline episodes withheld for train.csv's heldout_presuccess_mse (0: none)
  # --- optimisation
  batch_size: 256              # B, windows per mini-batch
  lr: 1.0e-4
  weight_decay: 5.0e-4
  warmup_steps: 10000          # linear learning-rate warmup (ODT)
  grad_clip: 5.0               # gradient-norm clip (0: none); the loss sums NLL over a window's H steps
  init_temperature: 0.1        # ODT entropy temperature T, learned
  temperature_lr: 1.0e-4
  target_entropy_per_dim: -1.0 # target entropy = this · act_dim (ODT: -act_dim)
  # --- returns
  rtg_scale: 100.0             # return-to-go is divided by this before embedding
  eval_target_mult: 1.0        # evaluation conditions on G* + (m-1)|G*|, G* the best offline episode return
  rollout_target_mult: 1.0     # online rollouts condition on G* too (ODT: 2x); both targets are capped at the task's max return
  # --- online exploration (methods/dt/exploration.py; the defaults are measured, methods/README.md)
  rollout_noise: added         # added: a = clip(μ + σ·ε); policy: sample the action head's own σ (before these settings)
  rollout_noise_std: 0.0       # σ on every action dimension (0: deterministic rollouts)
  rollout_noise_std_per_dim: null  # or one σ per action dimension, e.g. 0 on the gripper
  rollout_noise_correlation: 0.0   # AR(1) coefficient ρ of the noise over an episode's steps
  rollout_noise_episodes: 1.0  # share of rollout episodes that get noise
  # --- online optimisation
  online_lr: null              # learning rate of the online updates (null: the pretraining schedule goes on)
  online_lr_decay: none        # none, linear, cosine: over the planned online updates, to 0 at the end
  ema_decay: 0.0               # > 0: evaluate an exponential moving average of the weights (updated every update)
  online_batch_share: 0.0      # share of each online batch drawn uniformly from online episodes (RLPD); 0: off
  # --- replay and online finetuning
  buffer_capacity: 1000        # trajectories, FIFO; offline logs above this keep their best-return episodes
  updates_per_env_step: 1.0    # gradient updates after each rollout episode = round(its length · this)
  select_during_pretraining: false  # true: the sampler also picks the offline-pretraining batches
  log_every: 100               # offline pretraining: one train.csv row per this many updates
  embed_batch_size: 256        # windows per forward pass when embedding / scoring a pool
  # --- selection diagnostics (same quantities E²DT logs; for the Uniform row of the ablation table)
  log_selection_diagnostics: true  # every K updates: embed a uniform pool of N, take k uniform windows, log a selection.csv row
  N: 10000                     # pool size
  k_over_n: 0.1                # k = round(k_over_n · N)
  K: 10000                     # updates between refreshes / diagnostic rows
  sigma: median                # RBF bandwidth: median pairwise distance of the pool, or a number
  median_max_points: 2000      # median heuristic on a subsample of this many pool windows
  redundancy_threshold: 0.9    # a member of Y is redundant if another member has S_ij >= this
  gamma: 0.99                  # discount of the window return G(w) behind the RTG-quantile score
  stage_smoothing: 1.0         # add-α smoothing of the stage counts behind the rarity score
budgets:
  smoke:
    heldout_episodes: 0        # smoke logs hold only 2 successful episodes
    H: 5
    embed_dim: 16
    n_layers: 1
    n_heads: 1
    batch_size: 8
    lr: 1.0e-3
    warmup_steps: 5
    log_every: 10
    N: 32
    K: 20
    median_max_points: 64
    embed_batch_size: 64
  quick:                       # sized for 2 CPU cores: one update ~25 ms, a 512-window refresh ~1 s
    H: 10
    embed_dim: 64
    n_layers: 2
    n_heads: 2
    batch_size: 32
    lr: 1.0e-3                 # the small model learns the toy and lift logs in 1500 updates at 1e-3, not at 3e-4
    warmup_steps: 200
    N: 512
    K: 300
    median_max_points: 512
  medium:                      # quick's model; the pool and refresh period scaled to 6000 online updates
    H: 10
    embed_dim: 64
    n_layers: 2
    n_heads: 2
    batch_size: 32
    lr: 1.0e-3
    warmup_steps: 200
    N: 1000
    K: 600
    median_max_points: 1000
