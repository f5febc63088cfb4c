"""Everything DT-bound about experience sampling: the sampler interface, pool drawing and the DT's
signals on a pool, the selection.csv row, and the five samplers (uniform, e2dt, quality_only,
diversity_only, relo). The model-agnostic maths they use is in methods/selection/."""
