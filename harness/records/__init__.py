"""What a run leaves on disk: its folder, its record files, and the commands that read them.

store.py            the results layout: one folder per run, status, locking, checkpoints with a backup
checkpoint_file.py  checkpoints load as data, never code (weights_only=True and a short type allow-list)
atomic_files.py     write-then-rename writes, so a reader never sees a half-written file
writable.py         pre-flight: can this process write where a command will write?
csv_log.py          append-only record CSVs (eval.csv, train.csv, selection.csv) that can be cut back
tensorboard_log.py  every record row also as TensorBoard scalars
device_segments.py  the device of every segment of a run (first start and each resume), in status.json
recorded_budget.py  a finished or resumable run recorded under other budget fields is refused, not reused
git_info.py         the harness checkout's git commit, in status.json
simulator_log.py    MuJoCo's own warnings into the run folder's MUJOCO_LOG.TXT
status.py           where the runs under a results folder stand, read from their files only
cli.py              `harness status` (its tables)
export.py           `harness export`: finished runs' small records into another results tree
"""
