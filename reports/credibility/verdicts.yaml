# The RL baselines' credibility verdicts (issue 32, item 1), read by `harness report` (default
# --learning-verdicts): a method with shown_to_learn: false carries a dagger wherever a report
# names it, and the index page gives its `why`. Each verdict is a credibility run's, README.md here; one with
# `when` speaks only for runs whose config has those values (harness/report/learning_verdicts.py).
- method: sac
  shown_to_learn: true
  why: on lift from scratch (credibility budget, seed 0) it learns as rlkit's SAC did to 60,000 env steps, a first lift at 20,000 env steps, then levels off at the reference's lowest seeds
  see: reports/credibility/README.md
- method: her
  shown_to_learn: false
  why: on lift from scratch (credibility budget, seed 0) no evaluation succeeds in 100,000 env steps; its goal (the cube's height, the same every episode) gives relabelling no signal before a first lift, and three chance lifts were too few
  see: reports/credibility/README.md
- method: maple
  shown_to_learn: false
  why: on lift from scratch (credibility budget, seed 0) no evaluation succeeds in 100,000 env steps in four set-ups; with MAPLE's per-primitive reward (primitive_reward last, the default until 2026-12-24) and this harness's low-level horizon its choice collapses to the shortest primitive (atomic), with the reward summed or semi-MDP at MAPLE's update ratio (0.03 a low-level step, 1,642 updates) to push
  see: reports/credibility/README.md
- method: maple
  shown_to_learn: true
  when: {primitive_reward: smdp, updates_per_env_step: ">= 0.3"}
  why: on lift from scratch (credibility budget, seeds 0 and 1) the semi-MDP reward at 0.3 updates a low-level step lifts, from 60,000 and 70,000 env steps, 0.15 and 0.20 at 100,000
  see: reports/credibility/README.md
- method: synther
  shown_to_learn: true
  why: on lift from scratch (credibility budget, seed 0) it lifts, a first success at 90,000 env steps and 0.20 at 100,000, but behind sac at equal env steps until then (its evaluation return below sac's at every evaluation from 20,000 to 90,000, by 64-82 % at 40,000-60,000), so SynthER's sample-efficiency gain over SAC is not seen here
  see: reports/credibility/README.md
