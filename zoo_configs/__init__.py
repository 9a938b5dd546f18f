"""The rl-zoo configs (``ALGO.yml``), kept at the top of the repository and shipped in the wheel as ``sb3_hdc.zoo_configs``."""
