"""Decision Transformer (Online-DT style) with uniform replay: the paper's DT baseline."""

from harness.registry import register_method
from methods.dt.sampling.uniform import UniformSampler
from methods.dt.training import DTFamilyMethod


@register_method("dt")
class DecisionTransformerMethod(DTFamilyMethod):
    sampler_cls = UniformSampler
