"""Reinforcement learning on flagellum's environments with Stable-Baselines3 and torch.

``python -m agents.train configs/agents/ppo_swim.toml`` trains an agent from a config
(:mod:`agents.common` reads and validates it); ``python -m agents.evaluate runs/ppo_swim``
runs seeded episodes of the saved model and of the baselines (LOS on PathFollowing, a random
and an open-loop travelling-wave policy on Swim) through one loop and prints the table.
"""
