# SB3 DQN baselines, one entry per env id (rl-zoo3 format, read by sb3-hdc compare / train).
# - classic control: rl-zoo3's tuned hyperparameters (its hyperparams/dqn.yml), copied unchanged.
# - LiDAR tasks and GridNav: DQN with the paper's DNN (3 fully connected layers of 512) on the same
#   schedule as zoo_configs/hdcq.yml (one gradient step per 4 env steps on both sides), so the
#   comparison changes only the Q-function; lr 1e-4 is SB3's DQN default, not swept, as HDCQ's
#   LiDAR entries keep HDCQ's defaults. The navigation entries train through the same progress
#   shaping wrapper as hdcq.yml's.
# - Input scaling: the LiDAR entries put sb3_hdc.envs.scaling.ScaleRanges on DQN's env (training and the
#   report's evaluation): ranges divided by the max range (12 m), to [0, 1], the scale the HDC
#   encoder applies inside HDCQ. Before it DQN saw raw metres.

CartPole-v1:
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  learning_rate: !!float 2.3e-3
  batch_size: 64
  buffer_size: 100000
  learning_starts: 1000
  gamma: 0.99
  target_update_interval: 10
  train_freq: 256
  gradient_steps: 128
  exploration_fraction: 0.16
  exploration_final_eps: 0.04
  policy_kwargs: "dict(net_arch=[256, 256])"

Acrobot-v1:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  learning_rate: !!float 6.3e-4
  batch_size: 128
  buffer_size: 50000
  learning_starts: 0
  gamma: 0.99
  target_update_interval: 250
  train_freq: 4
  gradient_steps: -1
  exploration_fraction: 0.12
  exploration_final_eps: 0.1
  policy_kwargs: "dict(net_arch=[256, 256])"

MountainCar-v0:
  n_timesteps: !!float 1.2e5
  policy: 'MlpPolicy'
  learning_rate: !!float 4e-3
  batch_size: 128
  buffer_size: 10000
  learning_starts: 1000
  gamma: 0.98
  target_update_interval: 600
  train_freq: 16
  gradient_steps: 8
  exploration_fraction: 0.2
  exploration_final_eps: 0.07
  policy_kwargs: "dict(net_arch=[256, 256])"

GridNav-v0:
  n_timesteps: !!float 3e4
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-4
  buffer_size: 30000
  learning_starts: 500
  batch_size: 64
  gamma: 0.95
  target_update_interval: 500
  train_freq: 4
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
  policy_kwargs: "dict(net_arch=[512, 512, 512])"

LidarEnv: &lidar
  n_timesteps: !!float 2e4
  policy: 'MlpPolicy'
  learning_rate: !!float 1e-4
  buffer_size: 50000
  learning_starts: 1000
  batch_size: 64
  train_freq: 4
  target_update_interval: 1000
  exploration_fraction: 0.3
  gamma: 0.98
  policy_kwargs: "dict(net_arch=[512, 512, 512])"
  env_wrapper:
    - sb3_hdc.envs.scaling.ScaleRanges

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
    - sb3_hdc.envs.scaling.ScaleRanges
    - sb3_hdc.envs.shaping.ProgressShaping:
        coef: 5.0
        gamma: 0.99

LidarNav2-v0:
  <<: *nav
  # a curriculum of map difficulty (envs/curriculum.py): the first maps sparser, the task's own from 10k steps
  env_wrapper:
    - sb3_hdc.envs.scaling.ScaleRanges
    - sb3_hdc.envs.shaping.ProgressShaping:
        coef: 5.0
        gamma: 0.99
    - sb3_hdc.envs.curriculum.MapCurriculum:
        ramp_steps: 10000

# NAV2 on one fixed map, as the paper's robot in its room (the RL benchmark's NAV2)
LidarNav2Fixed-v0:
  <<: *nav
