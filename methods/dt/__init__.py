"""The Decision Transformer learner shared by `dt`, `e2dt`, `e2dt-quality-only`,
`e2dt-diversity-only` and `relo` (they differ only in the experience sampler, methods/dt/sampling/).
Importing this package registers them (methods/dt/sampling/method_table.py)."""

from methods.dt.sampling import method_table  # noqa: F401
