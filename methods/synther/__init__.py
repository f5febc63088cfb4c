"""`synther`: SynthER, SAC whose replay is upsampled by a diffusion model over whole transitions.

- edm.py          EDM noise levels, preconditioning, loss and the stochastic Heun sampler
- denoiser.py     the residual-MLP denoiser with a random-Fourier-feature time embedding
- normalizer.py   transitions as flat [s, a, r, s', done] vectors, z-scored (done kept as is)
- diffusion.py    one retrain: AdamW + cosine schedule + grad clip + EMA; sampling from the EMA
- fidelity.py     marginal Wasserstein-1 and nearest-neighbour dynamics error
- mixed_buffer.py SB3's replay buffer with a synthetic store; 50/50 batches
- run.py          the run: train_sb3 (methods/her/sb3_run.py) with SynthER's extension
- settings.py, method_synther.py: config checks and the registration

The maths modules (edm, denoiser, normalizer, diffusion, fidelity) import no learner.
"""

from methods.synther import method_synther  # noqa: F401
