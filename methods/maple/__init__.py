"""`maple`: MAPLE (Nasiriany, Liu, Zhu, ICRA 2022), reinforcement learning over a library of
parameterised behaviour primitives, with a hybrid discrete-continuous SAC and the affordance
reward, on the task's primitive view (harness/primitive_view.py; methods/README.md, "MAPLE").

- primitives.py: atomic, reach, grasp, push, release as closed loops of low-level actions;
- affordance.py: the affordance score of a primitive's parameters at the task's keypoints;
- hybrid_sac.py: the hybrid SAC networks and update (exact expectation over primitives);
- replay.py: the primitive-level replay; training.py: the run; method_maple.py: registration.
"""

from methods.maple import method_maple  # noqa: F401
