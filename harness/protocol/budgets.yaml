# Budget profiles: one protocol shared by every method of a comparison.
#
# Fields (see harness/protocol/budget.py and README "Budget protocol"):
#   dataset_episodes  episodes in the task's shared offline logs
#   dataset_mix       fraction of those episodes per quality level (expert, noisy, perturbed,
#                     early_stop, random; see harness/logs/cache.py)
#   dataset_seed      which shared dataset (one per task and dataset seed)
#   offline_steps     offline gradient steps before any env interaction
#   online_steps      online env-step budget (training rollouts only; evaluation is not counted)
#   eval_every        evaluate after every this many online env steps (and at 0 and at the end)
#   eval_episodes     evaluation episodes, reset with the fixed seeds eval_seed_base + i
#   final_eval_episodes  the last evaluation's episodes (the headline's), reset with the same
#                     seeds eval_seed_base + i, so its first eval_episodes are every other
#                     evaluation's; null (default): eval_episodes. More episodes there buy power
#                     for the headline number at the cost of one longer evaluation per run
#                     (`harness plan` says how many a comparison needs)
#   horizon           null: the task's own horizon; an int: that horizon for every task;
#                     a mapping task -> int
#   end_on_success    false (default): episodes run to the horizon; true: an episode also ends
#                     (terminated) at its first step with info["success"], in the training env,
#                     in evaluation, and in the offline logs a run loads (cut after their first
#                     success; the cached files stay whole; harness/protocol/episode_end.py)
#   success_credit    none (default) | remaining: with end_on_success, the step that ends an
#                     episode on success also earns the task's max_step_reward * (horizon - t),
#                     t the steps done including it (an absorbing success state to the horizon)
#                     remaining needs end_on_success: true and a task with a max_step_reward
#   method_configs    null (default): the methods' `budgets:` section of the profile's own name
#                     (methods/configs/*.yaml); a profile name: that profile's section instead
#
# A task may calibrate dataset_episodes, dataset_mix, offline_steps and horizon of a profile for
# its own runs (Task.budget_overrides; README "Task calibration"; the calibrations and their
# measurements: tasks/README.md, "Calibration").
#
# smoke: for tests, seconds a run. quick: minutes on a 2-core laptop. medium: ~10 min a run,
# the committed reference benchmark. paper: the full protocol
# (numbers the paper does not state are our choices; each is explained in README.md).
# paper ends episodes on success with the remaining steps credited, as the paper does; the others
# run to the horizon, as their committed records do (README "Episode end" has the measurement).
# medium's final evaluation has 100 episodes (reference benchmark v2's design: reports/reference/
# README.md, "v2: its design and cost"); every other profile keeps final_eval_episodes null (its
# final evaluation as long as the others), so medium_long stays comparable with the medium runs
# recorded before (reports/online: 20 final episodes, now a protocol of their own).

smoke:
  dataset_episodes: 4
  dataset_mix: {expert: 0.5, noisy: 0.25, random: 0.25}
  dataset_seed: 0
  offline_steps: 20
  online_steps: 80
  eval_every: 40
  eval_episodes: 2
  eval_seed_base: 100000
  final_eval_episodes: null
  horizon: 40
  end_on_success: false
  success_credit: none

quick:
  dataset_episodes: 40
  dataset_mix: {expert: 0.3, noisy: 0.3, perturbed: 0.15, early_stop: 0.15, random: 0.1}
  dataset_seed: 0
  offline_steps: 1500
  online_steps: 3000
  eval_every: 1500
  eval_episodes: 10
  eval_seed_base: 100000
  final_eval_episodes: null
  horizon: null
  end_on_success: false
  success_credit: none

# medium: the reference benchmark's profile (reports/reference/): about 10 minutes a run on one
# idle core of this project's 2-core machine, sized so that DT neither fails nor saturates on
# nut_assembly (methods/README.md, "The medium budget").
medium:
  dataset_episodes: 100
  dataset_mix: {expert: 0.3, noisy: 0.3, perturbed: 0.15, early_stop: 0.15, random: 0.1}
  dataset_seed: 0
  offline_steps: 8000
  online_steps: 6000
  eval_every: 3000
  eval_episodes: 20
  eval_seed_base: 100000
  final_eval_episodes: 100
  horizon: null
  end_on_success: false
  success_credit: none

# medium_long: medium with three times its online env steps (18,000: about 60 nut_assembly
# episodes) and an evaluation every 6,000 (so its 6,000-step point is medium's final one), for
# measuring whether online finetuning needs a longer online phase (issue 33). Same offline logs,
# and the methods' medium settings (method_configs: medium).
medium_long:
  method_configs: medium
  dataset_episodes: 100
  dataset_mix: {expert: 0.3, noisy: 0.3, perturbed: 0.15, early_stop: 0.15, random: 0.1}
  dataset_seed: 0
  offline_steps: 8000
  online_steps: 18000
  eval_every: 6000
  eval_episodes: 20
  eval_seed_base: 100000
  final_eval_episodes: null
  horizon: null
  end_on_success: false
  success_credit: none

# credibility: issue 32's check that an RL baseline learns at all, at a budget where a published
# reference shows learning (reports/credibility/PLAN.md: rlkit SAC on robosuite Lift, OSC_POSE,
# 20 Hz, first success at 33k-68k env steps in 5 of 5 seeds). From scratch: one random log
# episode (the harness needs >= 1; 100 transitions beside 100,000) and no offline updates, then
# 100,000 online env steps with an evaluation every 10,000. Not a comparison profile: the methods'
# `credibility` sections (sac, her) carry the reference's settings; other methods run their defaults.
credibility:
  dataset_episodes: 1
  dataset_mix: {random: 1.0}
  dataset_seed: 0
  offline_steps: 0
  online_steps: 100000
  eval_every: 10000
  eval_episodes: 20
  eval_seed_base: 100000
  final_eval_episodes: null
  horizon: null
  end_on_success: false
  success_credit: none

paper:
  dataset_episodes: 500
  dataset_mix: {expert: 0.3, noisy: 0.3, perturbed: 0.15, early_stop: 0.15, random: 0.1}
  dataset_seed: 0
  offline_steps: 20000
  online_steps: 300000
  eval_every: 15000
  eval_episodes: 50
  eval_seed_base: 100000
  final_eval_episodes: null
  horizon: null
  end_on_success: true
  success_credit: remaining
