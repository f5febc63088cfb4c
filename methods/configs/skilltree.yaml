# SkillTree (Wen et al., AAAI 2025, on SPiRL): a VQ codebook of K skills learnt from h-step segments
# of the shared offline logs, a closed-loop skill decoder, a soft-decision-tree skill prior; online,
# a soft-tree high-level policy picks a skill every h env steps, trained by discrete SAC with a KL
# to the prior; at the end a CART tree distils it. Every choice: methods/README.md, "SkillTree".
# `defaults` are the published sizes (K = 16, tree depth 6, code dim D = 10), for a GPU.
defaults:
  # --- skills (offline)
  h: 10                    # skill length in env steps (segment length)
  n_skills: 16             # K, codebook size
  code_dim: 10             # D, code dimension
  hidden: 128              # GRU encoder width, decoder and critic MLP width
  layers: 2                # hidden layers of the decoder and critic MLPs
  prior_depth: 6           # soft decision tree depth of the skill prior and the high-level policy
  commitment: 0.25         # beta of the VQ commitment loss
  skill_batch_size: 128    # segments per offline gradient step
  skill_lr: 1.0e-3
  restart_every: 100       # offline steps between re-seeding unused codes from encoder outputs (0: never)
  # --- high level (online, discrete KL-to-prior SAC)
  gamma: 0.99              # discount per skill (per high-level step)
  batch_size: 128
  policy_lr: 3.0e-4
  q_lr: 3.0e-4
  alpha_lr: 3.0e-4
  init_alpha: 0.1
  target_kl: 0.5           # target KL(pi_h || prior) in nats; alpha is tuned towards it
  tau: 0.01                # Polyak rate of the target critics
  learning_starts: 32      # skill transitions in the buffer before the first update
  updates_per_skill: 1     # gradient updates after each skill transition
  # --- distillation (after training)
  distill_depth: 6         # CART max depth (the paper's explainable tree: depth <= 6)
  distill_states: 5000     # states labelled by the soft policy: the online skill states, topped up from the logs
  distill_heldout: 0.2     # fraction of them withheld to measure the tree's agreement
  log_every: 100           # offline steps between train.csv rows
budgets:
  smoke:
    n_skills: 4
    code_dim: 4
    hidden: 32
    prior_depth: 2
    skill_batch_size: 16
    batch_size: 8
    learning_starts: 4
    restart_every: 10
    distill_depth: 3
    distill_states: 200
    log_every: 10
  quick:                   # the issue's 2-core scale-down: K = 8, depth 4, small networks
    n_skills: 8
    code_dim: 8
    hidden: 64
    prior_depth: 4
    skill_batch_size: 64
    batch_size: 64
    distill_depth: 4
  medium:
    n_skills: 8
    code_dim: 8
    hidden: 64
    prior_depth: 4
    skill_batch_size: 64
    batch_size: 64
    distill_depth: 4
