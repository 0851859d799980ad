"""Open-loop action chunking (paper section 4.3, after Q-chunking, Li et al. 2025).

:class:`OpenLoopChunkWrapper` makes every agent of a PettingZoo ``ParallelEnv`` choose L actions
at once (the augmented space of eq. 5–6: ``MultiDiscrete([n]*L)`` or ``Box(L·d)``, laid out by
:class:`~forl_ma.forl.layout.ActionLayout`) and executes them one per env step, *without
returning the observations in between*: one wrapper step is one chunk of up to L env steps.
The policy is therefore open loop inside a chunk; it sees the observation at the chunk's end
only. A chunk ends early when the episode ends (all live agents terminated or truncated, or no
agent left).

What a wrapper step returns: the last observation of the chunk; the reward summed over the
chunk's env steps (undiscounted; ``infos[agent]["r_env"]`` holds the same sum); the last
terminations, truncations and infos, with ``infos[agent]["chunk_steps"]`` = env steps
executed. An agent done mid-chunk keeps its last observation, reward sum and info. The
learner counts decisions (chunks), so a budget of T env steps is about T / L learner steps.

An env ``action_mask`` constrains the chunk's first action only (the later elements are free,
as for FoRL's forecasts); a later element that the env's mask forbids when its turn comes is
an error (open-loop commitment cannot be revised). Build it with ``EnvSpec(chunk=L)`` (CLI:
``forl-ma train --method chunking -L L``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from forl_ma.forl.layout import ActionLayout

__all__ = ["OpenLoopChunkWrapper"]


class OpenLoopChunkWrapper(BaseParallelWrapper):
    """Every agent commits to L actions per decision and executes them open loop.

    Args:
        env: any PettingZoo ParallelEnv with Discrete or flat Box action spaces.
        chunk: L ≥ 1, actions per chunk [env steps] (L = 1 is the env itself).
    Raises:
        ValueError: ``chunk`` not an integer ≥ 1. TypeError: an action space that cannot be chunked.
    """

    def __init__(self, env: ParallelEnv, chunk: int):
        if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
            raise ValueError(f"chunk must be an integer ≥ 1, got {chunk!r}")
        super().__init__(env)
        self.chunk = int(chunk)
        self._layouts = {a: ActionLayout(env.action_space(a), self.chunk, a) for a in env.possible_agents}
        self._spaces = {a: lay.action_space() for a, lay in self._layouts.items()}
        self._masks: dict[str, np.ndarray] = {}
        self.metadata = dict(getattr(env, "metadata", {}))
        self.render_mode = getattr(env, "render_mode", None)

    def action_space(self, agent: str) -> spaces.Space:
        return self._spaces[agent]

    def observation_space(self, agent: str) -> spaces.Space:
        return self.env.observation_space(agent)

    @property
    def action_spaces(self) -> dict[str, spaces.Space]:
        return dict(self._spaces)

    @property
    def observation_spaces(self) -> dict[str, spaces.Space]:
        return {a: self.env.observation_space(a) for a in self.possible_agents}

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        return obs, self._chunk_infos(dict(infos))

    def step(self, actions: dict[str, Any]):
        """Execute one chunk: element k of every agent's action at the chunk's k-th env step.

        Raises:
            KeyError: actions for agents that are not live, or a live agent without one.
            ValueError: an action outside its space, or a committed element the env's mask
                forbids when its turn comes.
        """
        live = list(self.env.agents)
        unknown = [a for a in actions if a not in live]
        if unknown:
            raise KeyError(f"actions for agents {unknown} that are not live; live agents: {live}")
        missing = [a for a in live if a not in actions]
        if missing:
            raise KeyError(f"missing actions for live agents {missing}")
        plans = {a: self._layouts[a].split(actions[a])[2] for a in live}  # (L,) ints or (L, d)
        obs_out: dict[str, Any] = {}
        rew_out = {a: 0.0 for a in live}
        terms_out: dict[str, bool] = {}
        truncs_out: dict[str, bool] = {}
        infos_out: dict[str, dict] = {}
        steps = {a: 0 for a in live}
        acting = list(live)
        for k in range(self.chunk):
            step_actions = {a: self._element(a, plans[a], k) for a in acting}
            obs, rewards, terms, truncs, infos = self.env.step(step_actions)
            for a in acting:
                steps[a] += 1
                rew_out[a] += float(rewards.get(a, 0.0))
            obs_out.update(obs)  # mid-chunk observations are only held, never looked at
            terms_out.update(terms)
            truncs_out.update(truncs)
            infos_out.update(infos)
            self._masks = {a: info["action_mask"] for a, info in infos.items() if "action_mask" in info}
            acting = [a for a in acting if a in self.env.agents and not (terms.get(a, False) or truncs.get(a, False))]
            if not acting:
                break
        for a in live:
            info = dict(infos_out.get(a, {}))
            info["r_env"] = rew_out[a]
            info["chunk_steps"] = steps[a]
            infos_out[a] = info
        return obs_out, rew_out, terms_out, truncs_out, self._chunk_infos(infos_out, record=False)

    # ------------------------------------------------------------------ helpers
    def _element(self, agent: str, plan: np.ndarray, k: int) -> Any:
        value = int(plan[k]) if self._layouts[agent].discrete else plan[k].copy()
        mask = self._masks.get(agent)
        if k > 0 and mask is not None and not np.asarray(mask)[value]:
            raise ValueError(
                f"agent {agent!r}: chunk element {k} (action {value}) is forbidden by the env's action_mask "
                f"{np.asarray(mask).tolist()} when its turn comes; open-loop chunking cannot revise it "
                "(use an env whose masks never forbid a committed action, e.g. min_green=0)"
            )
        return value

    def _chunk_infos(self, infos: dict[str, dict], record: bool = True) -> dict[str, dict]:
        """Record the env's masks (for the chunk's first element) and give the policy the
        per-slot mask tuple: the env's mask for element 0, all allowed for the others."""
        if record:
            self._masks = {a: info["action_mask"] for a, info in infos.items() if "action_mask" in info}
        for a, info in infos.items():
            if "action_mask" in info:
                mask = np.asarray(info["action_mask"], dtype=np.int8)
                infos[a] = {**info, "action_mask": (mask,) + tuple(np.ones_like(mask) for _ in range(self.chunk - 1))}
        return infos
