# rl-zoo3 hyperparameters for HDCQ (run with: python -m sb3_hdc.zoo train --algo hdcq --env ENV -conf zoo_configs/hdcq.yml)
CartPole-v1:
  n_timesteps: !!float 5e4
  policy: 'HDCPolicy'
  learning_rate: 0.2
  policy_kwargs: "dict(dim=2048, encoder_kwargs=dict(bandwidth=2.0))"

Acrobot-v1:
  n_timesteps: !!float 1e5
  policy: 'HDCPolicy'
  learning_rate: 0.2
  policy_kwargs: "dict(dim=4096, encoder_kwargs=dict(bandwidth=2.0))"

# The LiDAR robot's obstacle avoidance (LidarEnv's default task), D and L of the paper.
LidarEnv:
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
  policy_kwargs: "dict(dim=10000, kappa=10)"
