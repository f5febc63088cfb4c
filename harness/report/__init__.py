"""`harness report`: the paper's tables and curves regenerated from raw run records.

Modules, one idea each:

    layout.py            what the paper's tables are (rows, columns, labels); one colour per method
    records.py           finished run records -> tidy frames (runs, eval curves, selection diagnostics, choice usage, online episodes)
    protocol_check.py    the runs a report compares on a task ran under one set of budget fields
    statistics.py        rliable estimates (stratified bootstrap, fixed seed), env steps to a threshold
    tables.py            a table model rendered as Markdown and as LaTeX (booktabs)
    figures.py           matplotlib/rliable figures as deterministic PNG and PDF bytes
    paper_values.py      the paper's typed numbers (reports/paper_values.yaml)
    model.py             the report being assembled (options, files, index entries, results rows)
    paper_tables.py      Tables I, II, III and the ManiSkill2 numbers
    rliable_sections.py  IQM / mean aggregates, performance profiles, probability of improvement,
                         sample-efficiency curves, env steps to X% success
    power.py             the two-level model of a run's success (seeds, then episodes), its bootstrap, Welch power and the MDE
    detectable.py        beside the headline: the MDE of each comparison, and return and max stage beside success
    online_gain.py       a run's online gain: final success_once minus its evaluation at 0 env steps
    online_phase.py      the DT family's online phase: exploration gap, online batch share, rollout vs eval return
    sensitivity.py       success vs k/N, eta, H, K from sweep runs; Optuna importances
    choice_usage.py      per-evaluation usage of named discrete choices (MAPLE's primitives)
    reference_curves.py  `--reference-curves`: published learning curves beside a method's runs, first success judged
    learning_verdicts.py `--learning-verdicts`: a dagger on every label of a baseline not shown to learn, and why
    index_page.py        reports/index.md
    build.py             builds every output in memory, then writes them; results.csv
    cli.py               `report_command`, the Typer command (registered in harness/cli.py)
    reference_context.py the last lines of `harness run`: a result beside the reference benchmark's and the paper's
"""
