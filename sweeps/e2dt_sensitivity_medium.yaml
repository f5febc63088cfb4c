# E²DT sensitivity study at the calibrated `medium` budget (issue 32, item 4): one-at-a-time grids
# on nut_assembly, 3 seeds a point, each point's other parameters at e2dt's medium defaults
# (k/N 0.1, eta 0.7, H 10, K 600 updates: methods/configs/e2dt.yaml). The paper's statements
# (sweeps/e2dt_sensitivity.yaml has them verbatim) are judged on it:
#
#   harness sweep --space e2dt_sensitivity_medium --mode grid --workers 2
#
# K is swept as a multiplier of e2dt's default for the run's budget (`scale_by: default`): at
# medium 0.5 / 1 / 2 x 600 = 300 / 600 / 1200 updates, the issue's {300, 600, 1200} (medium's 6,000
# online env steps at one update a step, 6,000 updates, make 20 / 10 / 5 refreshes of Y). The paper's "K in [5k, 15k]"
# is 0.5x-1.5x its default 10,000 at its scale; 2x (1,200 here) lies beyond it on purpose, so that
# a drop outside the paper's band could be seen. H 5 / 10 / 20 are window lengths in env steps
# (nut_assembly's horizon of 300 steps leaves every one many windows an episode).
# eta adds 0.6 and 0.8 to the issue's {0.3, 0.5, 0.7, 0.9}: the paper's "stable for eta in [0.6, 0.8]"
# is judged on the swept values inside its range (harness/report/paper_claims.py), and the issue's
# grid has only 0.7 there. 13 distinct points (the baseline shared with every grid at its default)
# x 3 seeds = 39 runs; the baseline's are the default-variant e2dt runs, seeds 0-2 (reused when
# done, as v2's are), so 36 to run.
description: E²DT sensitivity to k/N, eta, H and K at medium (issue 32, item 4)
method: e2dt
task: nut_assembly
budget: medium
mode: grid
trials: 13
seeds_per_trial: 3
params:
  k_over_n:
    low: 0.05
    high: 0.30
    grid: [0.05, 0.1, 0.2, 0.3]
  eta:
    low: 0.3
    high: 0.9
    grid: [0.3, 0.5, 0.6, 0.7, 0.8, 0.9]
  H:
    choices: [5, 10, 20]
  K:
    scale_by: default
    low: 0.5
    high: 2.0
    grid: [0.5, 1.0, 2.0]
pruner:
  type: none
claims:
  k_over_n: {stable: [0.08, 0.20], tolerance: 0.1}
  eta: {stable: [0.6, 0.8], tolerance: 0.1}
  K: {stable: [0.5, 1.5], tolerance: 0.1}   # the paper's [5k, 15k], scaled like K
