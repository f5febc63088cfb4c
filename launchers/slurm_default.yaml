# Slurm profile for `harness run/sweep --launcher slurm --slurm-profile default`.
# Any key can be overridden on the command line (--slurm-partition, --slurm-time-min, ...).
# Keys: partition, timeout_min, cpus_per_task, mem_gb, gpus_per_node, gres, account, qos, constraint,
#       setup (shell lines run before each task), additional (other sbatch options, e.g.
#       {exclude: node12}), max_requeues, folder (submitit logs), cluster (slurm | local | debug),
#       job_name, poll_s.
partition: null          # the cluster's default partition
timeout_min: 120         # per array task (one run, or one sweep worker)
cpus_per_task: 2         # also the run's torch threads (HARNESS_TORCH_THREADS)
mem_gb: 8
gpus_per_node: 0         # --device cuda needs a GPU here (or gres: gpu:1): launchers/README.md
max_requeues: 3          # preemptions/timeouts a task may be requeued after (it resumes from its checkpoint)
setup:
  # - module load python/3.11
  # - source $HOME/e2dt-harness/.venv/bin/activate
