# SynthER (Lu et al. 2023) on the SAC of sac.yaml: a diffusion model over whole transitions
# upsamples the replay; SAC trains on 50 % real / 50 % synthetic batches at a higher
# update-to-data ratio. `defaults` are SynthER's published online sizes (the `paper` profile;
# meant for a GPU, --device cuda); the other budgets are scaled to this project's 2-core machine
# (methods/README.md, "SynthER").
base: sac
defaults:
  net_arch: [256, 256]
  gradient_steps: 20             # SAC updates per env step (UTD); sac takes 1
  real_ratio: 0.5                # real share of every SAC batch once the synthetic store is filled
  retrain_every: 10000           # env steps between retrain + refill of the synthetic store
  synthetic_size: 1000000        # synthetic transitions per refill
  diffusion_width: 1024          # residual-MLP denoiser width
  diffusion_blocks: 6            # residual blocks
  diffusion_steps: 100000        # diffusion gradient steps per retrain (fresh model each time)
  diffusion_batch_size: 256
  diffusion_learning_rate: 0.0003
  diffusion_weight_decay: 0.0
  ema_beta: 0.995                # EMA of the denoiser weights (samples come from the EMA)
  ema_update_every: 10
  sample_steps: 128              # stochastic Heun steps
  sample_batch: 10000            # transitions generated per sampler call
  fidelity_queries: 1000         # synthetic / held-out real transitions per fidelity check
budgets:
  smoke:
    net_arch: [32, 32]
    batch_size: 32
    learning_starts: 10
    offline_log_every: 10
    gradient_steps: 2
    retrain_every: 40
    synthetic_size: 256
    diffusion_width: 32
    diffusion_blocks: 1
    diffusion_steps: 20
    diffusion_batch_size: 64
    sample_steps: 4
    sample_batch: 128
    fidelity_queries: 64
  quick:                         # aimed at ~8 min a run on the 2-core machine; lift took 540 s and 2,326 s under load (methods/README.md, c1ed368)
    net_arch: [128, 128]
    batch_size: 128
    gradient_steps: 2
    retrain_every: 1500
    synthetic_size: 10000
    diffusion_width: 256
    diffusion_blocks: 3
    diffusion_steps: 1000
    sample_steps: 32
  medium:                        # the low end of the issue's ranges: one cycle ~3 min beside one other run
    # (width 512 / 4 blocks / 10k steps / 100k x 64 Heun steps: ~33 min; methods/README.md, "SynthER")
    net_arch: [128, 128]
    batch_size: 128
    gradient_steps: 5
    retrain_every: 2000
    synthetic_size: 50000
    diffusion_width: 256
    diffusion_blocks: 3
    diffusion_steps: 5000
    sample_steps: 32
  credibility:                   # issue 32's check that it learns (reports/credibility/PLAN.md, 3): sac's credibility
    # section (256x256, batch 128, lr 5e-4, 3,300 random steps, updates every 5 env steps) at 5x its
    # update-to-data ratio (2 a step; SynthER's own 20 is ~7 h a run here), medium's diffusion sizes
    gradient_steps: 10
    retrain_every: 10000
    synthetic_size: 50000
    diffusion_width: 256
    diffusion_blocks: 3
    diffusion_steps: 5000
    sample_steps: 32
