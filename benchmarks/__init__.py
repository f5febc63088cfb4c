"""Benchmarks and measurements run by `harness bench NAME`; importing this package registers them.

bench_dpp             `bench dpp`: greedy MAP k-DPP alone, fast vs naive
bench_sampler         `bench sampler`: one E²DT refresh stage by stage, and its share of a run
bench_encoder         `bench encoder`: a DT update with state vs RGB-D observations
expert_success        the scripted experts' success rate
maniskill_throughput  ManiSkill env steps per second, harness adapter vs raw

benchmarks/ may import harness, methods and tasks; nothing under methods/ or tasks/ imports it.
"""

from benchmarks import bench_dpp, bench_encoder, bench_sampler  # noqa: F401
