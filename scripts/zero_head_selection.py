"""The validation-chosen model of zero-head PPO runs (``agents/hyperparams/ppo_zero.yml``), with
the untrained policy (the passive, step 0) as a candidate.

The untrained policy of a zero-head run is the passive level action for action
(``tests/test_train_zero_head.py``), so its validation score is the passive's: this script runs
the passive (``ConstantFriction(level)``) on the training's own validation schedule (every
far-field validation record at ``--val-pga``, the EvalCallback's episodes) with SB3's
``evaluate_policy`` and compares it with each evaluation the run logged (``eval/evaluations.npz``:
mean reward = minus the mean score). The chosen model per seed is the best of the passive and the
evaluations; it prints them, and ``best_model/`` is the chosen one unless the passive wins.

    python scripts/zero_head_selection.py models/ppo-zero_FPBBridgeFriction-v1_seed{0,1,2,3,4} --level 0.4
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    """Print each run's validation scores and its chosen model; exit status 0."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+")
    p.add_argument("--level", type=float, required=True, help="the passive level the runs are centred at")
    p.add_argument("--val-pga", type=float, nargs="+", default=None, help="[g]; default the training's")
    args = p.parse_args(argv)
    import gymnasium as gym
    from stable_baselines3.common.evaluation import evaluate_policy

    import fpb_env  # noqa: F401
    from agents import rl
    from agents.passive import ConstantFriction
    from agents.train import build_vec_env

    out = {}
    for run in map(Path, args.runs):
        cfg = json.loads((run / "config.json").read_text())
        ev = np.load(run / "eval" / "evaluations.npz")
        env_id = cfg["env"]
        kw = {k: v for k, v in cfg["env_kwargs"].items() if k != "ground_motions"}
        schedule = rl.validation_schedule(args.val_pga or rl.VAL_PGA_G)
        venv = build_vec_env("dummy", env_id, 1, 0, kw, [("agents.rl.RecordSchedule", {"episodes": schedule})])
        passive = ConstantFriction(gym.make(env_id), level=args.level)  # the same observation layout
        rew, _ = evaluate_policy(passive, venv, n_eval_episodes=len(schedule), deterministic=True, warn=False)
        means = ev["results"].mean(axis=1)
        best = int(np.argmax(means))
        chosen = "passive (step 0)" if rew >= means[best] else f"evaluation at {int(ev['timesteps'][best])} steps"
        out[run.name] = {"passive_val_score": -float(rew), "eval_steps": ev["timesteps"].tolist(),
                         "eval_val_scores": (-means).tolist(), "chosen": chosen}  # fmt: skip
        print(f"{run.name}: passive validation score {-rew:.4f}; evaluations "
              + ", ".join(f"{int(t)}: {-m:.4f}" for t, m in zip(ev["timesteps"], means, strict=True))
              + f"; chosen: {chosen}")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
