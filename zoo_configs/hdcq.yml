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
