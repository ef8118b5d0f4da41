"""Reinforcement learning on flagellum's environments with Stable-Baselines3 and torch
(the ``rl`` extra): agent configs (:mod:`.common`), training (:mod:`.train`, ``flagellum
train CONFIG``), evaluation against the baselines (:mod:`.evaluate`, ``flagellum evaluate
RUN_DIR``) and the Swim baselines (:mod:`.policies`).

It is a subpackage of the installed package (not a folder of the checkout) so the commands
work from any directory; ``agents/`` in the repository keeps ``python -m agents.train`` as
thin entry points.
"""
