"""Methods: each module registers itself with harness.registry.register_method."""

from methods import bc, dt, her, selection, synther  # noqa: F401
