"""The budget protocol: what every method of a comparison shares, so that runs compare fairly.

budget.py             the budget profiles (smoke / quick / medium / medium_long / paper / credibility) of budgets.yaml (package data),
                      and a task's calibration of them (Task.budget_overrides, Budget.for_task)
spec.py               RunSpec: one run (method, task, seed, budget, overrides) and its stable run id
episode_end.py        where an episode ends (horizon, or also the first success) and its success credit
evaluation.py         the protocol's evaluator, one episode at a time: fixed reset seeds, harness metrics
vector_evaluation.py  the batched evaluator: an evaluation's episodes in lock-step over a vector env
one_env.py            the one env a single-instance task's run (a real arm) trains and evaluates through
quality_levels.py     how the scripted expert is corrupted for the shared offline logs' quality mix
determinism.py        `--deterministic`: the same seed gives the same records on a device
device_options.py     what a run does with its device beyond `--device` (determinism, sim backends, device changes)
rng_state.py          the global RNG states (python, numpy, torch CPU and CUDA) captured for exact resumes
"""
