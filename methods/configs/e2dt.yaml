# E²DT: the DT learner of dt.yaml with DT-guided k-DPP experience selection on the
# quality-diversity kernel L = Q^½ S Q^½ + λI and debiased mixed replay (paper, Algorithm 1).
# Names follow the paper. k/N = 0.1 and η = 0.7 are the paper's defaults; the paper is silent on
# the others (our choices are explained in methods/README.md). K and N are scaled to each budget.
base: dt
defaults:
  H: 20                    # window length
  N: 10000                 # candidate pool size |C|
  k_over_n: 0.1            # k = round(k_over_n · N) selected windows (paper: stable for 0.08-0.20)
  K: 10000                 # refresh period in updates (paper: K in [5k, 15k] at its scale)
  eta: 0.7                 # fraction ⌊ηB⌋ of each batch drawn from Y (paper: stable for 0.6-0.8)
  alpha: 0.5               # weight of the RTG-quantile score (exploitation)
  beta: 0.25               # weight of the MC-dropout uncertainty (exploration)
  zeta: 0.25               # weight of the stage rarity (coverage); alpha + beta + zeta = 1
  sigma: median            # RBF bandwidth: median pairwise distance of z over the pool, or a number
  lam: 1.0e-3              # kernel regulariser λ
  mc_passes: 8             # M stochastic forward passes (dropout on) for u(w)
  stage_source: env        # env: info["stage"] of the window's last step; kmeans: K-means on z(w)
  kmeans_stages: 0         # clusters for stage_source=kmeans (0: the task's number of stages)
  gamma: 0.99              # discount of the window return G(w)
  stage_smoothing: 1.0     # add-α smoothing of the stage counts in the rarity score
  self_normalise: true     # importance weights divided by their batch mean
  is_exponent: 1.0         # β: weights ω^β; 1 = the paper's Algorithm 1, 0 = all ω = 1 (the mixed batch as drawn)
  is_exponent_start: null  # a float: β anneals linearly from it to is_exponent over the online updates (PER)
  redundancy_threshold: 0.9
budgets:
  smoke:
    H: 5
    N: 32
    K: 20
    mc_passes: 2
  quick:
    H: 10
    N: 512
    K: 300
    mc_passes: 4
  medium:
    H: 10
    N: 1000
    K: 600
    mc_passes: 4
renamed:
  importance_weights: "is_exponent (importance_weights=false is is_exponent=0, true is is_exponent=1)"
