# Published learning curves the credibility runs are judged against (issue 32, item 1), drawn by
#   harness report --results reports/credibility/records --out reports/credibility \
#       --budget credibility --reference-curves reports/credibility/reference_curves.yaml
# Numbers: computed from the raw rlkit logs named in `source` (the 5 seeds' progress.csv, epochs 0-40:
# exploration/num steps total, evaluation/Returns Mean, evaluation/Rewards Max); reports/credibility/PLAN.md, 1a.
- task: lift
  method: sac
  label: rlkit SAC, robosuite v1.0 benchmark
  source: ARISE-Initiative/robosuite-benchmark (commit b229f74), runs/Lift-Panda-OSC-POSE-SEED{17,59,83,129,251}, progress.csv; Panda, OSC_POSE, 20 Hz, shaped reward, 256x256 nets, 3,300 random steps then 0.4 updates a step
  horizon: 500
  return:            # env steps: [lowest, highest] evaluation return (mean of its 5 episodes) over its 5 seeds, epochs 0-40
    5800: [5.8, 6.9]
    8300: [2.1, 14.4]
    10800: [4.6, 13.2]
    13300: [4.3, 18.7]
    15800: [3.8, 80.2]
    18300: [2.3, 82.1]
    20800: [4.2, 33.8]
    23300: [8.4, 52.7]
    25800: [4.0, 49.8]
    28300: [3.7, 41.0]
    30800: [3.3, 65.9]
    33300: [4.7, 89.5]
    35800: [19.3, 120.9]
    38300: [30.2, 130.3]
    40800: [36.4, 129.0]
    43300: [45.7, 149.9]
    45800: [89.2, 161.9]
    48300: [67.3, 161.7]
    50800: [69.9, 185.6]
    53300: [94.0, 166.8]
    55800: [93.3, 213.6]
    58300: [102.8, 181.9]
    60800: [159.4, 201.6]
    63300: [116.4, 196.4]
    65800: [156.2, 206.5]
    68300: [114.4, 212.2]
    70800: [167.1, 195.6]
    73300: [124.6, 199.9]
    75800: [146.5, 197.8]
    78300: [144.6, 235.3]
    80800: [138.7, 226.0]
    83300: [171.9, 218.4]
    85800: [158.2, 217.9]
    88300: [193.7, 215.3]
    90800: [163.0, 219.5]
    93300: [168.1, 215.2]
    95800: [158.9, 230.9]
    98300: [171.7, 210.3]
    100800: [153.7, 217.0]
    103300: [166.4, 212.1]
    105800: [160.6, 221.7]
  first_success: [33300, 35800, 48300, 65800, 68300]   # per seed: the first evaluation whose best step reward is >= 0.99 (the cube lifted)
