"""``flagellum train CONFIG`` and ``flagellum evaluate RUN_DIR`` (:mod:`flagellum.agents`;
training and evaluation need the ``rl`` extra: torch, stable-baselines3)."""

from __future__ import annotations

import argparse
from typing import Any

from ..agents import evaluate, train


def register(sub: Any) -> None:
    """Adds the ``train`` and ``evaluate`` subcommands (torch loads on use)."""
    p = sub.add_parser("train", help="train a Stable-Baselines3 agent from a config (rl extra)")
    train.add_arguments(p)
    p.set_defaults(handler=_train)
    e = sub.add_parser("evaluate", help="evaluate a training run against the baselines")
    evaluate.add_arguments(e)
    e.set_defaults(handler=_evaluate)


def _train(args: argparse.Namespace) -> int:
    return train.run(args)


def _evaluate(args: argparse.Namespace) -> int:
    return evaluate.run(args)
