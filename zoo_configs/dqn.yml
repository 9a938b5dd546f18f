# rl-zoo3's tuned DQN hyperparameters (hyperparams/dqn.yml), the baseline HDCQ is compared with.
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

# DQN with the paper's DNN (3 x 512) on the same schedule as zoo_configs/hdcq.yml's LidarEnv.
LidarEnv:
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
