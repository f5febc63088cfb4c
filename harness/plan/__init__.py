"""`harness plan`: how many seeds and final-evaluation episodes a comparison needs for 80% power,
and how long they take. Modules, one idea each:

    records.py   the finished runs it reads (final success, episodes, run profile), per method and task from one source
    arms.py      each method's two-level model on each task, from its records or a stated prior
    design.py    the grid of seeds x final episodes reaching the target power, and the cheapest
    run_cost.py  a run's wall time from its profile, and a grid's with N workers (longest first)
    wall_backtest.py  `--backtest`: each run made, its wall predicted from the runs finished before it
    machine_speed.py  each machine's speed and each arm's profile at speed 1 (a two-factor fit), the speed priced at
    cli.py       `plan_command`, the Typer command (registered in harness/cli.py)

The power maths itself is harness/report/power.py, shared with the report's detectable effect.
"""
