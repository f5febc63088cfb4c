# MAPLE: hybrid SAC over the primitive library (atomic, reach, grasp, push, release) on the
# task's primitive view; affordance reward lambda_aff = 15 (methods/README.md, "MAPLE").
defaults:
  hidden: [256, 256]           # actor (task and parameter heads) and critic hidden layers
  learning_rate: 0.0003
  batch_size: 256
  gamma: 0.99                  # per low-level step under primitive_reward: smdp (the default); per primitive (one high-level step) under last and sum
  tau: 0.005
  init_alpha: 1.0              # both temperatures start here
  task_entropy_scale: 0.5      # target entropy of the primitive choice: 0.5 * log K
  affordance_penalty: 15.0     # lambda_aff: MAPLE's aff_penalty_fac (scripts/train.py)
  reward_scale: 5.0            # multiplies the task's shaped reward (robosuite: [0, 1] a step), as MAPLE's env reward_scale 5: the penalty is 3x the best step
  primitive_reward: smdp       # a primitive's task reward: smdp (discounted over its steps, next state discounted gamma^steps), last (its last low-level step's, MAPLE's) or sum (over its steps);
                               # smdp since 2026-12-24: under this harness's horizon in low-level steps `last` pays short primitives per decision and the choice collapses to atomic (reports/credibility/README.md, MAPLE)
  updates_per_env_step: 1.0    # gradient steps per low-level env step a primitive spent (sac: 1)
  random_primitives: 50        # warm-up: uniform primitives and parameters, no updates before it ends
  offline_logs: atomic         # atomic: the shared logs enter the replay as atomic primitives; none
  offline_log_every: 100       # offline gradient steps per train.csv row / checkpoint chance
budgets:
  smoke:
    hidden: [32, 32]
    batch_size: 32
    random_primitives: 2
    offline_log_every: 10
  quick:                       # sac's quick sizes: on the shared 2-core machine a 256x2 / 256 update took ~1 s
    hidden: [128, 128]
    batch_size: 128
    random_primitives: 20
  medium:
    hidden: [128, 128]
    batch_size: 128
    random_primitives: 50
  paper:                       # MAPLE's scripts/train.py: layer_size 256, batch 1024, lr 3e-5, tau 1e-3 (its 30k warm-up steps: methods/README.md)
    hidden: [256, 256]
    batch_size: 1024
    learning_rate: 0.00003
    tau: 0.001
    random_primitives: 1000
  credibility:                 # issue 32's check that it learns (reports/credibility/PLAN.md, 3): from scratch, MAPLE's
    # own warm-up (scripts/train.py) and 10x its update ratio (0.33 updates a primitive, ~0.03 a low-level step):
    # at 0.03 the 100,000 steps leave 1,642 updates after the warm-up and no evaluation lifts; at 0.3 two seeds do
    hidden: [256, 256]
    batch_size: 256
    random_primitives: 3000
    updates_per_env_step: 0.3
    offline_logs: none
