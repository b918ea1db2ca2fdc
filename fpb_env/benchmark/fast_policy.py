"""A batched numpy forward pass of a trained SB3 MLP policy, for long evaluations.

Evaluating a policy on all the test records at once calls ``predict`` once per control step
(8420 steps for the longest record) on a batch of a few dozen observations. SB3's ``predict``
then costs about 2-3.5 ms a call on the shared 2-core machine (module mode switches, tensor
conversions, a distribution object, torch's per-operation overhead); the same MLP in numpy
takes a few tens of microseconds. :func:`numpy_policy` reads the weights of the deterministic
actor of an :class:`~fpb_env.benchmark.policy.RLPolicy` (PPO/A2C ``ActorCriticPolicy``: the Gaussian mean,
clipped to the action space; SAC: ``tanh`` of the mean; TD3: the actor's output; both unscaled to
the action space) and returns a :class:`NumpyPolicy` with the same ``predict``, computed in
float64 from the same float32 normalised observation. It checks itself against SB3's
``predict`` on random observations when built and returns None (use SB3's) where it does not
agree to ``1e-5`` or the policy is of another kind. Its actions differ from SB3's float32 ones
in the last float32 bits only.

torch is never imported here: the weights are read from the modules the loaded model holds.

Units: actions in the env's action space.
"""

from __future__ import annotations

from typing import Any

import numpy as np

_ACTIVATIONS = {"Tanh": np.tanh, "ReLU": lambda x: np.maximum(x, 0.0), "Identity": lambda x: x}
TOLERANCE = 1e-5  # largest |numpy - SB3| action difference accepted by the self-check


def _layers(seq: Any) -> list | None:
    """``[(W, b, activation)]`` of a ``Sequential`` of ``Linear`` and supported activations."""
    out: list = []
    for mod in seq:
        kind = type(mod).__name__
        if kind == "Linear":
            out.append([mod.weight.detach().cpu().double().numpy().T.copy(),
                        mod.bias.detach().cpu().double().numpy().copy(), None])  # fmt: skip
        elif kind in _ACTIVATIONS and out and out[-1][2] is None:
            out[-1][2] = _ACTIVATIONS[kind]
        else:
            return None
    return [(W, b, f) for W, b, f in out]


def _plan(model: Any) -> tuple[list, str] | None:
    """The layers of the deterministic actor and its output rule, or None if unsupported."""
    pol = model.policy
    name = type(pol).__name__
    try:
        if hasattr(pol, "mlp_extractor") and hasattr(pol, "action_net"):  # PPO, A2C
            if type(pol.pi_features_extractor).__name__ != "FlattenExtractor" or pol.squash_output:
                return None
            if type(pol.action_dist).__name__ != "DiagGaussianDistribution":
                return None
            body = _layers(pol.mlp_extractor.policy_net)
            head = _layers([pol.action_net])
            return (None if body is None or head is None else (body + head, "clip"))
        actor = getattr(pol, "actor", None)
        if actor is None or type(actor.features_extractor).__name__ != "FlattenExtractor":
            return None
        if name.startswith("SAC") or hasattr(actor, "latent_pi"):  # SAC: tanh of the mean
            body, head = _layers(actor.latent_pi), _layers([actor.mu])
            return None if body is None or head is None else (body + head, "tanh")
        layers = _layers(actor.mu)  # TD3: the actor ends in a Tanh
        return None if layers is None else (layers, "unscale")
    except (AttributeError, TypeError):
        return None


class NumpyPolicy:
    """SB3's deterministic ``predict`` of an MLP policy, in numpy (see the module doc)."""

    def __init__(self, policy: Any, layers: list, output: str) -> None:
        self.inner = policy
        self.layers, self.output = layers, output
        space = policy.action_space
        self.low = np.asarray(space.low, dtype=np.float64)
        self.high = np.asarray(space.high, dtype=np.float64)
        self.path = getattr(policy, "path", None)

    def _forward(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(self.inner.normalize(obs), dtype=np.float64)
        for W, b, act in self.layers:
            x = x @ W + b
            if act is not None:
                x = act(x)
        if self.output == "clip":
            x = np.clip(x, self.low, self.high)
        else:
            if self.output == "tanh":
                x = np.tanh(x)
            x = self.low + 0.5 * (x + 1.0) * (self.high - self.low)
        amap = getattr(self.inner, "action_map", None)  # the run's agent-side action map
        return x if amap is None else np.asarray(amap(x), dtype=np.float64)

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        """SB3's ``predict`` (deterministic; a stochastic call goes to SB3)."""
        if not deterministic:
            return self.inner.predict(observation, state, episode_start, deterministic)
        obs = np.asarray(observation)
        single = obs.ndim == 1
        a = self._forward(obs[None] if single else obs).astype(np.float32)
        return (a[0] if single else a), state

    def reset(self) -> None:
        """No internal state (MLP policies)."""

    def __repr__(self) -> str:
        return f"NumpyPolicy({self.inner!r})"


def numpy_policy(policy: Any, n_check: int = 64, seed: int = 0) -> NumpyPolicy | None:
    """A :class:`NumpyPolicy` of an :class:`~fpb_env.benchmark.policy.RLPolicy`, or None where unsupported or
    where it differs from SB3's ``predict`` by more than :data:`TOLERANCE` on ``n_check``
    random observations."""
    plan = _plan(policy.model)
    if plan is None or getattr(policy, "frame_stack", 1) > 1:  # stacked frames: SB3's path
        return None
    fast = NumpyPolicy(policy, *plan)
    shape = policy.observation_space.shape
    obs = np.random.default_rng(seed).normal(0.0, 1.0, (n_check, *shape)).astype(np.float32)
    ref, _ = policy.predict(obs, deterministic=True)
    got, _ = fast.predict(obs)
    if np.shape(ref) != np.shape(got) or not np.max(np.abs(np.asarray(ref, float) - got)) <= TOLERANCE:
        return None
    return fast
