"""The DT-family methods: one row per registered method name, binding it to its experience sampler.

Adding a DT-family method is one sampler module in this folder, one row here and one
methods/configs/<name>.yaml (its hyperparameters, usually `_base: e2dt` or `_base: dt`).
"""

from __future__ import annotations

from harness.registry import register_method
from methods.dt.sampling.diversity_only import DiversityOnlySampler
from methods.dt.sampling.e2dt_sampler import E2DTSampler
from methods.dt.sampling.quality_only import QualityOnlySampler
from methods.dt.sampling.relo import ReLoSampler
from methods.dt.sampling.sampler_api import ExperienceSampler
from methods.dt.sampling.uniform import UniformSampler
from methods.dt.training import DTFamilyMethod

# method name -> (class name, sampler, what the method is: the line `harness list` shows)
DT_FAMILY_METHODS: dict[str, tuple[str, type[ExperienceSampler], str]] = {
    "dt": ("DecisionTransformerMethod", UniformSampler, "Decision Transformer (Online-DT style) with uniform replay: the paper's DT baseline."),
    "e2dt": ("E2DTMethod", E2DTSampler, "E²DT: the DT learner with DT-guided k-DPP experience selection and debiased mixed replay."),
    "e2dt-quality-only": ("E2DTQualityOnlyMethod", QualityOnlySampler, "E²DT ablation Quality-Only: top-k windows by q(w), no k-DPP; same mixed replay."),
    "e2dt-diversity-only": ("E2DTDiversityOnlyMethod", DiversityOnlySampler, "E²DT ablation Diversity-Only: k-DPP with q(w) constant (latent diversity only); same mixed replay."),
    "relo": ("ReLoMethod", ReLoSampler, "ReLo: the DT learner with replay prioritised by reducible loss (online minus lagged-target NLL)."),
}


def dt_family_method(class_name: str, sampler_cls: type[ExperienceSampler], summary: str) -> type[DTFamilyMethod]:
    """The DTFamilyMethod subclass that trains with `sampler_cls` (pretraining on uniform windows
    unless the config sets select_during_pretraining)."""
    attrs = {"__doc__": summary, "__module__": __name__, "__qualname__": class_name, "sampler_cls": sampler_cls, "pretraining_sampler_cls": ExperienceSampler}
    return type(class_name, (DTFamilyMethod,), attrs)


# the registered classes, by method name
METHOD_CLASSES: dict[str, type[DTFamilyMethod]] = {name: register_method(name)(dt_family_method(*row)) for name, row in DT_FAMILY_METHODS.items()}
