# Paper-budget runs on one GPU per task:
#   harness run --method e2dt,dt --task nut_assembly --seeds 0-4 --budget paper \
#       --device cuda --launcher slurm --slurm-profile gpu --workers 10
partition: gpu
timeout_min: 720
cpus_per_task: 4
mem_gb: 32
gpus_per_node: 1          # or gres: gpu:a100:1 where the cluster wants --gres (launchers/README.md)
max_requeues: 5
setup: []
