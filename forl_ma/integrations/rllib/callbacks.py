"""RLlib metrics of what FoRL is about: r_env, r_pred and IF(h) / ERR(h), from the library's infos.

RLlib's ``episode_return_mean`` is the shaped return r* = r_env + r_pred. The
:class:`FoRLMetrics` callback (``config.callbacks(FoRLMetrics)``) reads the episode totals that
the env adapter (:mod:`.env`) folded from the FoRL wrapper's infos with the library's
:class:`~forl_ma.forl.outcomes.ForecastStats` and logs, under ``result["env_runners"]``:

* ``forl/r_env``, ``forl/r_pred``: per-agent episode sums, means over the last 100 episodes
  [reward units] (``forl/r_env`` excludes r_pred: it is the env's own return);
* ``forl/IF_h`` (discrete) or ``forl/ERR_h`` (continuous), h = 2..L: the mean window outcome
  over the windows of the episodes that ended in this iteration, pooled over agents and env
  runners (per-iteration sums ``forl/_IF_h_sum`` / ``forl/_IF_h_n`` are added up across runners
  and divided in ``on_train_result``); IF(1) = 1 always and is not logged (as in the library);
* ``forl/episode/<name>``: a traffic env's ``episode_metrics`` (its last info: trips, waiting
  times, CO2 ...), means over the last 100 episodes.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from ray.rllib.callbacks.callbacks import RLlibCallback

from forl_ma.integrations.rllib.env import SUMMARY_KEY

__all__ = ["FoRLMetrics", "episode_summaries", "if_rates"]

PREFIX = "forl/"
_WINDOW = 100


def last_infos(episode: Any) -> list[Mapping]:
    """The last info of each agent of an RLlib episode (a SingleAgentEpisode or a MultiAgentEpisode)."""
    agent_episodes = getattr(episode, "agent_episodes", None)
    chunks: Iterable[Any] = agent_episodes.values() if agent_episodes is not None else [episode]
    out = []
    for sa in chunks:
        info = sa.get_infos(-1) if len(sa.get_infos()) else None
        if isinstance(info, Mapping):
            out.append(info)
    return out


def episode_summaries(episode: Any) -> list[dict]:
    """The ``forl_episode`` summaries (:class:`~forl_ma.integrations.rllib.env.EpisodeTally`)
    on the last info of each agent of an RLlib episode."""
    return [info[SUMMARY_KEY] for info in last_infos(episode) if SUMMARY_KEY in info]


def if_rates(env_runner_results: Mapping[str, Any]) -> dict[str, float]:
    """``{"forl/IF_h": sum / count}`` from the pooled per-iteration sums in an RLlib result."""
    out = {}
    for key, total in env_runner_results.items():
        if not (isinstance(key, str) and key.startswith(PREFIX + "_") and key.endswith("_sum")):
            continue
        name = key[len(PREFIX) + 1 : -len("_sum")]
        count = env_runner_results.get(f"{PREFIX}_{name}_n")
        if count:
            out[PREFIX + name] = float(total) / float(count)
    return out


class FoRLMetrics(RLlibCallback):
    """Logs r_env, r_pred and IF(h) / ERR(h) per iteration (see the module docstring)."""

    def on_episode_end(self, *, episode, metrics_logger=None, **kwargs) -> None:
        if metrics_logger is None:
            return
        infos = last_infos(episode)
        traffic: Mapping[str, Any] = next(
            (i["episode_metrics"] for i in infos if isinstance(i.get("episode_metrics"), Mapping)), {}
        )
        for name, value in traffic.items():  # network-wide: once per episode, not per agent
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                metrics_logger.log_value(f"{PREFIX}episode/{name}", float(value), reduce="mean", window=_WINDOW)
        for s in (info[SUMMARY_KEY] for info in infos if SUMMARY_KEY in info):
            metrics_logger.log_value(PREFIX + "r_env", s["r_env"], reduce="mean", window=_WINDOW)
            metrics_logger.log_value(PREFIX + "r_pred", s["r_pred"], reduce="mean", window=_WINDOW)
            for h, total in s["sums"].items():
                name = f"{s['prefix']}_{h}"
                metrics_logger.log_value(f"{PREFIX}_{name}_sum", float(total), reduce="sum")
                metrics_logger.log_value(f"{PREFIX}_{name}_n", int(s["counts"][h]), reduce="sum")

    def on_train_result(self, *, algorithm, metrics_logger=None, result: dict, **kwargs) -> None:
        runners = result.get("env_runners")
        if isinstance(runners, dict):
            runners.update(if_rates(runners))
