"""The paper's DQN baselines (learned policies)."""
