#!/bin/sh
# Reproduces docs/agents.md: PPO on flagellum/Swim-v0, then the evaluation table and figure.
set -e
.venv/bin/python -m agents.train configs/agents/ppo_swim.toml --out runs/ppo_swim
.venv/bin/python -m agents.evaluate runs/ppo_swim --episodes 10 --seed 1000 \
    --plot docs/img/agents_ppo_swim.png
