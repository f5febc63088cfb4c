"""ReLo: the DT learner with replay prioritised by reducible loss (online minus lagged-target NLL)."""

from harness.registry import register_method
from methods.dt.sampling.relo import ReLoSampler
from methods.dt.training import DTFamilyMethod


@register_method("relo")
class ReLoMethod(DTFamilyMethod):
    sampler_cls = ReLoSampler
