"""Methods: each module registers itself with harness.registry.register_method."""

from methods import bc, bench_encoder, dt, her, samplers  # noqa: F401
