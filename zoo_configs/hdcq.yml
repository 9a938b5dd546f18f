# rl-zoo3 hyperparameters for HDCQ, one entry per env id.
#   python -m sb3_hdc.zoo train --algo hdcq --env ENV          (this file is the default -conf)
#   sb3-hdc train hdcq ENV / sb3-hdc compare ENV               (read the same entries)
# How they were set: on tuning seeds; but some entries were changed after a run on the report's seeds
# 100-104 had been seen (issue 38's audit: Acrobot three times, the NAV2 sweep started because HDCQ trailed there).
# From 2026-12-22 seeds from 100 are sealed (docs/reproducing-the-paper.md, Seeds): a change is scored on new ones.
# - LiDAR tasks (all five, navigation included): the paper's D = 10000 and L = 7 (the env's
#   history), kappa = 10, HDCQ's default step learning_rate = 0.2 and its default batch-mean
#   update; the schedule (buffer, batch, one gradient step per 4 env steps, target interval,
#   exploration) is the DQN entry's, so the two differ only in the Q-function. gamma 0.98 for the
#   survival tasks, 0.99 for navigation. Not swept, as DQN's LiDAR entries are not: equal tuning. The exception:
#   NAV2 (both maps), where HDCQ trailed DQN (0.8 against 4.0 on the fixed map at 20k steps, RESULTS.md at
#   39255ab) and its Q-function (step, averaging, D, bandwidth, kappa, priority exponent) is swept; the schedule
#   stays DQN's (see the entries below).
#   (Earlier navigation entries used average_per_action at lr 0.5, picked by hand probes on seeds
#   0 and 1 with no matching sweep for DQN; they were dropped for that reason. The probes, 20k
#   steps, final score on LidarNav2Fixed-v0: batch mean 0.33 at lr 0.2, per-action mean 3.67 at
#   lr 0.5; LidarNav1-v0 2.0 and 2.83 per-action at 0.2 / 0.5. average_per_action stays an option.)
# - CartPole-v1: dim and bandwidth from a hand sweep (bandwidth 0.5/1/2/4) at 20k steps, seeds 0-1;
#   one gradient step per 2 env steps, as rl-zoo's DQN entry (128 per 256). The report's seeds at 50k steps
#   (RESULTS.md, Classic control: CartPole-v1, 2026-12-17 23:20, commit 5921043): 406.8 [341.4, 472.3] against
#   DQN's 394.1 [200.5, 500.0]: level.
# - Acrobot-v1: the best of 50 trials of an optuna sweep on PostgreSQL (2026-12-17; study
#   'hdcq-acrobot-30k': two workers of `python -m sb3_hdc.zoo train --algo hdcq --env Acrobot-v1
#   -optimize --storage postgresql+psycopg2://... -n 30000 --n-evaluations 3 --eval-episodes 10
#   --sampler tpe --pruner median --n-startup-trials 6 --n-trials 25`, tuning seeds 1 and 2;
#   18 trials finished, 32 pruned; objective: the last evaluation's mean return at 30k steps),
#   written by `python -m sb3_hdc.zoo best`. Best trial 36: -87.0 at 30k steps; the runners-up
#   (-95.0, -101.7, -102.2) share its shape: dim 4096, batch 32-64, 16 gradient steps per 16 env
#   steps, lr 0.06-0.08, per-action averaging, bandwidth 0.2-0.7. The previous entry (hand-tuned
#   bandwidth 1, lr 0.2, rl-zoo DQN's schedule) got -95.7 at 100k steps on seed 100 (a report seed, before the seal).
#   Every trial (parameters, value, state, worker): benchmarks/sweeps/hdcq-acrobot-30k.csv.
#   At rl-zoo's 100k steps, seeds 100-104: -107.2 [-118.5, -95.7] in a first run and -123.9
#   [-157.3, -106.1] in a rerun (RESULTS.md, Classic control; DQN -75.4 [-77.7, -73.4]: behind),
#   no better than the previous entry: the 30k-step objective did not carry to the full budget.
#   The two runs were on different machines: a seed repeats a run exactly only on one CPU (docs/reproducing-the-paper.md, Reproducibility).
#   A decaying step (rl-zoo's lin_<x>, 2026-12-17, `python -m benchmarks.sweep --env Acrobot-v1 --steps 100000
#   --seeds 1 2 --eval-episodes 10 --evaluations 10`, tuning seeds): constant 0.0577 -103.5 (-86.4, -120.6), lin_0.0577
#   -110.5, lin_0.1 -105.6: no gain, the entry keeps its constant step.
#   More features, same command: dim 10000 at bandwidth 0.59 -101.3 (-86.6, -116.0), at 1.2 -105.6: no gain either
#   (dim 4096: -103.5). gamma 0.99 (DQN's) -112.5 (-105.9, -119.0). The linear read-out over random features
#   plateaus near -100 where DQN's MLP reaches -75.
#   n-step returns (HDCQ's n_steps, as DQN's; same command, --grid n_steps=...): n_steps 3 -93.9 (-98.3, -89.4),
#   5 -90.1 (-90.6, -89.6), 8 -95.5, 16 -98.3, against -103.5 one-step: the entry takes n_steps 5. With it, RFF features
#   at two bandwidths (half the dimensions each, a scratch change to RFFEncoder) gave -94.4 at [0.3, 1.2] and -100.9
#   at [0.59, 2.0]: no gain, not kept. The report's seeds with n_steps 5 (RESULTS.md, Classic control, 2026-12-17 18:16,
#   commit 583bd73): -102.4 [-113.2, -92.6], against -123.9 one-step on this CPU; it reaches -100 by 10k steps (DQN at
#   30k) and stays there: behind DQN's -75.4. With n_steps 5, target_update_interval 600 -92.9, 2400 -104.8: no gain.
#   Not the encoder: a ridge read-out of a trained DQN's Q-values over this entry's hypervectors acts as DQN does
#   (`python -m benchmarks.acrobot_readout`, seed 1: -76.0 [-79.6, -72.8] against DQN's -75.8 [-78.3, -73.4] on the
#   same 20 episodes; through the report, seed 100: -80.0 [-87.0, -73.5] against -75.6 [-84.5, -68.8], level; RESULTS.md,
#   "What holds HDCQ back on Acrobot"): the gap is in HDCQ's learning rule.
#   The learning rule (2026-12-17, same command): an exact solve in place of the steps (fitted Q: every 1000
#   steps, 10 rounds of ridge regression of the TD targets on every stored encoding, uniform replay; a scratch
#   script) scored -140 to -250 at 8k-20k steps on seed 1 (ridge 1e-4 or 1e-5 per sample) where the steps reach
#   -100 by 10k: no gain. DQN's Huber loss (huber_delta, the TD error clipped in the step): 1.0 -82.3 (-85.5,
#   -79.0), 0.5 -85.5, 2.0 -105.3, against -90.1 without: the entry takes huber_delta 1 (DQN's threshold). With it,
#   learning_rate 0.03 -85.4 and 0.1 -88.8 against -82.3 at the entry's 0.0577: the step stays; batch_size 32 -82.6,
#   128 -86.5 (entry: 64); n_steps 3 -92.6, 8 -91.2 (entry: 5); double Q-learning (online argmax, target value; a
#   scratch change) -81.9. The report's seeds
#   (RESULTS.md, Classic control, 2026-12-17 20:58, commit bcb1a15): -84.6 [-93.9, -75.5], level with DQN's -75.4.
#   A shared step (every action's hypervector taking 0.7 of the batch-mean step, a scratch change) -97.7: no gain.
#   A second optuna study from this entry (2026-12-18, 'hdcq-acrobot-qf-50k', 50 trials, 19 finished and 31 pruned;
#   two workers on PostgreSQL, tuning seeds 1 and 2, of `python -m sb3_hdc.zoo train --algo hdcq --env Acrobot-v1
#   -optimize --search-space q-function --enqueue-entry -n 50000 --n-evaluations 5 --eval-episodes 10 --sampler tpe
#   --pruner median --n-startup-trials 6 --n-trials 50 --max-total-trials 50`; the entry its trial 0; every trial:
#   benchmarks/sweeps/hdcq-acrobot-qf-50k.csv): the entry -87.3 at 50k steps, best trial 1 -80.6 (lr 0.120,
#   bandwidth 0.347, alpha 0.330; the runners-up share dim 4096, per-action mean and huber_delta 1). At 100k steps
#   (`python -m benchmarks.sweep --env Acrobot-v1 --steps 100000 --seeds 1 2 --eval-episodes 10 --evaluations 10`,
#   one CPU, AMD EPYC): trial 1 -92.0 (-93.8, -90.1) against the entry's -82.1 (-91.2, -72.9): the 50k-step
#   objective did not carry to the full budget either, and the entry stays.
# - MountainCar-v0: rl-zoo's DQN schedule for the env (0.5 gradient steps per env step) and HDCQ's Q-function from
#   an optuna sweep on PostgreSQL (2026-12-18, study 'hdcq-mountaincar-qf-50k', 50 trials, 25 finished and 25
#   pruned; two workers, tuning seeds 1 and 2, of `python -m sb3_hdc.zoo train --algo hdcq --env MountainCar-v0
#   -optimize --search-space q-function --enqueue-entry -n 50000 --n-evaluations 5 --eval-episodes 10 --sampler tpe
#   --pruner median --n-startup-trials 6 --n-trials 50 --max-total-trials 50`; trial 0 the previous entry, trial 1
#   it with bandwidth 8, enqueued by hand; every trial: benchmarks/sweeps/hdcq-mountaincar-qf-50k.csv). The
#   previous entry (lr 0.2, dim 4096, bandwidth 4, a finer kernel than CartPole's since MountainCar's value
#   function changes over small velocity differences) got -145.1 at 50k steps, best trial 27 -113.4 (dim 10000,
#   lr 1.24, bandwidth 2.19); eight of the ten best share dim 4096, per-action averaging, huber_delta 2 and lr
#   0.58-2.5. HDCQ reaches its plateau on MountainCar within about 30k steps (the report's curves), so the 50k-step
#   objective measures the plateau. The three best at the full 120k steps (`python -m benchmarks.sweep --env
#   MountainCar-v0 --steps 120000 --seeds 1 2 --eval-episodes 10 --evaluations 10 --setting "" --setting
#   "<trial's values>" ...`, 2026-12-18): trial 31 -112.6 (-115.2, -110.0), trial 45 -116.8 (-121.1, -112.5),
#   trial 27 -127.5 (-138.7, -116.2), the previous entry -147.2 (-138.1, -156.2): the entry is trial 31.
#   Earlier, a hand probe at 120k steps on tuning seeds 0, 1 (`--grid n_steps=1,3
#   policy_kwargs.encoder_kwargs.bandwidth=4.0,8.0`, AMD EPYC): n_steps 3 with bandwidth 8 -126.8 (-141.9,
#   -111.7), the entry -138.2, n_steps 3 with bandwidth 4 -148.8, n_steps 1 with bandwidth 8 -160.5; it led to
#   the sweep's wider bandwidth range (up to 20). n_steps stays 1, as DQN's entry.
# - GridNav-v0: not swept. rl-zoo's DQN schedule for the LiDAR env, shorter, with HDCQ's step, dim 4096,
#   bandwidth 2 as CartPole's.
# - Classic control's DQN entries are rl-zoo's tuned ones: there DQN had the larger tuning budget.
# - LidarNav1-v0, LidarNav2-v0, LidarNav2Fixed-v0: trained through sb3_hdc.envs.shaping.ProgressShaping
#   (5 per metre of progress towards the next checkpoint; 0.5 and 2 were too weak in 20k-step
#   NAV1 probes, and a true distance-to-go potential crashed more: see its docstring), in both
#   files; the experiments score on the task's own reward.
# `-optimize` (HDCQ's optuna sampler in sb3_hdc/zoo.py) re-tunes any entry.

CartPole-v1:
  n_timesteps: !!float 5e4
  policy: 'HDCPolicy'
  learning_rate: 0.2
  train_freq: 2
  gradient_steps: 1
  policy_kwargs: "dict(dim=2048, encoder_kwargs=dict(bandwidth=2.0))"

Acrobot-v1:
  # best trial (36, value -87) of optuna study 'hdcq-acrobot-30k', with n_steps 5 and huber_delta 1 (hand probes, above)
  n_timesteps: 100000
  policy: HDCPolicy
  learning_rate: 0.05765438790132315
  buffer_size: 50000
  learning_starts: 0
  batch_size: 64
  gamma: 0.99881219824371
  target_update_interval: 154
  train_freq: 16
  gradient_steps: 16
  exploration_fraction: 0.090015852452344
  exploration_final_eps: 0.0715990669600338
  policy_kwargs: "dict(dim=4096, encoder_kwargs=dict(bandwidth=0.5910391677409851))"
  average_per_action: true
  n_steps: 5
  huber_delta: 1.0
  replay_buffer_kwargs:
    alpha: 0.14696946148604198

MountainCar-v0:
  # trial 31 of optuna study 'hdcq-mountaincar-qf-50k', the best of its three best trials at 120k steps (above)
  n_timesteps: !!float 1.2e5
  policy: 'HDCPolicy'
  learning_rate: 0.5772103832188713
  buffer_size: 10000
  learning_starts: 1000
  batch_size: 128
  gamma: 0.98
  target_update_interval: 600
  train_freq: 16
  gradient_steps: 8
  exploration_fraction: 0.2
  exploration_final_eps: 0.07
  policy_kwargs: "dict(dim=4096, encoder_kwargs=dict(bandwidth=6.10329078949077))"
  average_per_action: true
  huber_delta: 2.0
  replay_buffer_kwargs:
    alpha: 0.47788766331051963

# The older HDC robot work's grid world (7 features: obstacle flags, goal direction, last action).
GridNav-v0:
  n_timesteps: !!float 3e4
  policy: 'HDCPolicy'
  learning_rate: 0.2
  buffer_size: 30000
  learning_starts: 500
  batch_size: 64
  gamma: 0.95
  target_update_interval: 500
  train_freq: 4
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
  policy_kwargs: "dict(dim=4096, encoder_kwargs=dict(bandwidth=2.0))"

# The LiDAR robot: obstacle avoidance (LidarEnv's default task), the paper's L. D = 4096 with the library's default
# permuted pivots (2026-12-22, `python -m benchmarks.dim_sweep` and its --rl part, tuning seeds 0-2, TRA 0-4): at the
# report's short-budget steps HDCQ's final score is level with D = 10,000 dense pivots by the interval rule on AVO
# (134 against 141), TRA (88 against 112, five seeds) and NAV1 (1.0 both), and so is HDC-IL on the four LiDAR tasks;
# D = 2048 is behind on TRA (83 against 123). The decision is about twice as fast (docs/reproducing-the-paper.md).
LidarEnv: &lidar
  n_timesteps: !!float 2e4
  policy: 'HDCPolicy'
  learning_rate: 0.2
  buffer_size: 50000
  learning_starts: 1000
  batch_size: 64
  train_freq: 4
  target_update_interval: 1000
  exploration_fraction: 0.3
  gamma: 0.98
  policy_kwargs: "dict(dim=4096, kappa=10)"

LidarAvoid-v0:
  <<: *lidar

LidarTrack-v0:
  <<: *lidar

# navigation: the tasks below share this entry
LidarNav1-v0: &nav
  <<: *lidar
  n_timesteps: !!float 5e4
  gamma: 0.99
  # progress reward towards the next checkpoint (envs/shaping.py), the same for HDCQ and DQN
  env_wrapper:
    - sb3_hdc.envs.shaping.ProgressShaping:
        coef: 5.0
        gamma: 0.99

# NAV2 on one fixed map, as the paper's robot in its room (the RL benchmark's NAV2). Its Q-function is the best
# trial (22, value 5.0, the task's ceiling, reached by 7 of the 15 finished trials; ties broken by the trial's mean
# evaluation) of optuna study 'hdcq-nav2fixed-20k' (2026-12-17, PostgreSQL, two workers of `python -m sb3_hdc.zoo
# train --algo hdcq --env LidarNav2Fixed-v0 -optimize --search-space q-function -n 20000 --n-evaluations 4
# --eval-episodes 10 --sampler tpe --pruner median --n-startup-trials 6 --n-trials 20`, tuning seeds 1 and 2; 40
# trials, 15 finished, 25 pruned; objective: the task's return at 20k steps). Only HDCQ's own parameters were
# sampled; the schedule stays the navigation entry's, i.e. DQN's (whose NAV2 entries were not swept). What the
# ceiling trials share: kappa 20 and a bandwidth of 0.05-0.16 (a smoother kernel than the default 1.0). Every
# trial: benchmarks/sweeps/hdcq-nav2fixed-20k.csv. At 20k steps, seeds 100-104 (RESULTS.md, NAV2 section): final
# return 4.08 on the fixed map (DQN 3.72; the earlier entry had 0.8) and 0.23 on drawn maps (DQN 0.24).
# Its pivots stay dense, as swept: with the default permuted pivots this entry's final return fell from 5.0 to 0.9
# [0.5, 1.1] on tuning seeds 0-2 (behind; `benchmarks/dim_sweep.py --rl`, 2026-12-22).
LidarNav2Fixed-v0: &nav2
  <<: *nav
  learning_rate: 0.29829981854398524
  average_per_action: true
  policy_kwargs: "dict(dim=4096, kappa=20, encoder_kwargs=dict(bandwidth=0.05600342527114836, pivot_structure='dense'))"
  replay_buffer_kwargs:
    alpha: 0.9915916837173292

# NAV2 on a new map each episode: the fixed map's Q-function, and a curriculum of map difficulty
# (envs/curriculum.py: the first maps sparser, the task's own from 10k steps), as in dqn.yml.
# Seeds 100-104 (RESULTS.md, run before the seal): 0.23 at 20k steps, 0.50 at 100k; a reactive rule on the scan alone
# scores 1.13 (benchmarks/nav2_ceiling.py), so the gap is the learning's. Goal-progress shaping
# (ProgressShaping towards: goal) gave 0.33 at 20k on tuning seeds 1-2: not taken.
# The exploration schedule (2026-12-17, `python -m benchmarks.sweep --env LidarNav2-v0 --steps 20000 --seeds 1 2
# --eval-episodes 10 --grid exploration_fraction=0.1,0.3,0.6 exploration_final_eps=0.05,0.2`): every setting
# between -0.05 and 0.28 (this entry's 0.3 / 0.05: 0.20), within the seeds' spread: not changed.
# The encoder (2026-12-18): HDC-IL on the scan-only rule's own demonstrations fits 93-97% of its actions on the
# maps it trained on and 49-50% on new ones, with 12 or 48 episodes (nav2_ceiling), so the circular encoding does
# not carry what the rule reads to new maps. CorridorEncoder (encoder="corridors": the free corridor length in each
# of the 8 move directions) in its place, the rest of this entry unchanged (`python -m benchmarks.sweep --env
# LidarNav2-v0 --steps 20000 --seeds 1 2 --eval-episodes 10 --evaluations 4 --setting "" --setting
# "policy_kwargs={'encoder':'corridors','dim':4096,'history':1,'encoder_kwargs':{'bandwidth':1.0}}" ...`, AMD EPYC):
# history 1, bandwidth 1 0.68 (0.70, 0.65); bandwidth 2 0.47; history 3 0.32; this entry -0.10 (0.10, -0.30). The
# report's nav2_long part runs it beside this entry at 100k steps (benchmarks/report/budgets.py: CORRIDOR_POLICY): on seeds
# 100-104 0.52 [0.4, 0.6] against this entry's 0.50 [0.3, 0.8], level (RESULTS.md, 2026-12-18, commit 4298a4f), so
# the tuning seeds' lead did not carry and this entry keeps the circular encoding.
LidarNav2-v0:
  <<: *nav2
  env_wrapper:
    - sb3_hdc.envs.shaping.ProgressShaping:
        coef: 5.0
        gamma: 0.99
    - sb3_hdc.envs.curriculum.MapCurriculum:
        ramp_steps: 10000
