"""Imitation learning (the paper's second phase) on stable-baselines3 with Unity ML-Agents semantics."""
