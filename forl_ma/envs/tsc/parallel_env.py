"""The generic traffic-signal PettingZoo ``ParallelEnv`` over any SUMO network: a thin shell.

One agent per traffic light (agent id = SUMO tls id); a decision every ``delta_t`` s;
SUMO is stepped one second at a time inside a decision, with optional listeners called
after every simulated second (the GLOSA hook). Episodes only truncate (at
``episode_seconds``), never terminate. The pieces, one job each:

- :class:`~forl_ma.envs.tsc.config.TrafficConfig` — every setting, frozen and validated;
- :class:`~forl_ma.envs.tsc.scenario_files.ScenarioFiles` — generated SUMO XML (demand routes,
  actuated programs) in a temporary folder; :func:`~forl_ma.envs.tsc.sumo_command.sumo_command`
  — the SUMO command line;
- :func:`~forl_ma.envs.tsc.actions.validate_actions` — the whole action dict checked before
  any of it is applied (a rejected step changes nothing);
- :class:`~forl_ma.envs.tsc.traffic_signal.TrafficSignal` and
  :mod:`~forl_ma.envs.tsc.signal_rules` — the lights and the phase-change rule;
- observation / reward functions (:mod:`~forl_ma.envs.tsc.components`), measurements,
  :mod:`~forl_ma.envs.tsc.metrics`, :mod:`~forl_ma.envs.tsc.rendering`.

``infos[agent]`` at every step:

- ``sim_time`` [s] of the decision, ``green_phase`` (index), ``in_transition`` (bool),
  ``signal_state`` (SUMO state string); ``action_mask`` (``int8``, shape ``(n_green,)``) only
  when the timings can forbid actions (``min_green > 0`` or ``yellow + all_red > delta_t``);
- ``reward_terms`` {``waiting`` [veh·s], ``braking`` [m/s²], ``co2`` [g]} (all ≤ 0);
- ``incoming_halting``, ``incoming_vehicles`` (aligned with ``signal.incoming_lanes``),
  ``outgoing_vehicles`` (``signal.outgoing_lanes``) — used by scripted controllers;
- ``metrics``: running counts since reset (:func:`~forl_ma.envs.tsc.metrics.running_metrics`);
- at truncation also ``episode_metrics`` (network-wide, from SUMO's tripinfo device, read as
  vehicles arrive by :class:`~forl_ma.envs.tsc.trips.TripRecorder`, see
  :func:`forl_ma.envs.tsc.metrics.summarize`): ``mean_waiting_time_s``, ``total_co2_kg``,
  ``stops_per_vehicle``, ``throughput``, ``teleports``, ``insertion_backlog`` (vehicles due but
  never inserted, :mod:`~forl_ma.envs.tsc.insertion`; also in ``metrics`` while running), ...
  An episode that inserts no vehicle warns (``EmptyEpisodeWarning``). The per-vehicle records of the
  last episode stay available as :attr:`TSCParallelEnv.vehicle_records`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from forl_ma.envs.tsc.actions import validate_actions
from forl_ma.envs.tsc.components import resolve_observation, resolve_reward
from forl_ma.envs.tsc.config import SUMO_PROGRAMS, TrafficConfig
from forl_ma.envs.tsc.insertion import InsertionBacklog, warn_if_no_vehicles
from forl_ma.envs.tsc.measurements import LaneSampler, SignalMeasurement
from forl_ma.envs.tsc.metrics import VehicleRecord, counter_episode_metrics, parse_tripinfo, running_metrics, summarize
from forl_ma.envs.tsc.network import build_signals, read_net
from forl_ma.envs.tsc.perturbation import attach_perturbation
from forl_ma.envs.tsc.rendering import TopDownRenderer
from forl_ma.envs.tsc.rewards import reward_terms
from forl_ma.envs.tsc.scenario_files import ACTUATED_PROGRAM_ID, ScenarioFiles
from forl_ma.envs.tsc.simulation import Simulation, SimulationError
from forl_ma.envs.tsc.sumo_command import sumo_command
from forl_ma.envs.tsc.traffic_signal import TrafficSignal
from forl_ma.envs.tsc.trips import TripRecorder

__all__ = ["ACTUATED_PROGRAM_ID", "SUMO_PROGRAMS", "StepListener", "TSCParallelEnv"]

StepListener = Callable[["TSCParallelEnv"], Any]
_NO_TERMS = {"waiting": 0.0, "braking": 0.0, "co2": 0.0}
#: old keyword names still accepted (same meaning as the config fields they map to)
_ALIASES = {"observation_fn": "observation", "reward_fn": "reward"}


class TSCParallelEnv(ParallelEnv):
    """Traffic-signal control on a SUMO network (PettingZoo parallel API).

    Args:
        net_file, route_file: SUMO ``.net.xml`` and ``.rou.xml`` (``route_file`` may be omitted
            when ``demand`` is given).
        config: a ready :class:`~forl_ma.envs.tsc.config.TrafficConfig` (then no other
            settings may be given).
        **settings: any :class:`TrafficConfig` field (``delta_t=3``, ``co2="none"``, ...; units
            and meaning there); ``observation_fn`` / ``reward_fn`` are accepted for
            ``observation`` / ``reward``.

    Raises:
        TypeError: an unknown keyword argument.
        ValueError: an invalid setting (the message names it).
        NetworkError: a missing or malformed network / route / additional file.

    GLOSA vehicles are attached from outside (:func:`forl_ma.envs.spec.build_env` with an
    ``EnvSpec(glosa={...})``, or :func:`forl_ma.glosa.attach_glosa`), which sets
    :attr:`glosa`; episode metrics then also come split by equipped / unequipped vehicles.
    """

    metadata = {"name": "tsc_v0", "render_modes": ["human", "rgb_array"], "is_parallelizable": True}

    def __init__(
        self,
        net_file: str | None = None,
        route_file: str | None = None,
        *,
        config: TrafficConfig | None = None,
        **settings: Any,
    ) -> None:
        self.config = cfg = self._build_config(net_file, route_file, config, settings)
        self.render_mode = cfg.render_mode
        self.backend = cfg.backend
        self.net_file = cfg.net_file
        self.begin_seconds, self.episode_seconds = cfg.begin_seconds, cfg.episode_seconds
        self.warmup_seconds, self.delta_t = cfg.warmup_seconds, int(cfg.delta_t)
        self.co2 = cfg.co2
        self.sumo_programs = dict(cfg.sumo_programs)

        self._net = read_net(cfg.net_file)
        #: agent id → :class:`TrafficSignal` (static description + per-episode dynamics).
        self.signals: dict[str, TrafficSignal] = build_signals(
            self._net,
            cfg.net_file,
            tls_ids=cfg.tls_ids,
            delta_t=cfg.delta_t,
            yellow_time=cfg.yellow_time,
            all_red_time=cfg.all_red_time,
            min_green=cfg.min_green,
        )
        for tid in self.sumo_programs:
            if tid not in self.signals:
                raise ValueError(f"sumo_programs names unknown traffic light {tid!r}; lights: {sorted(self.signals)}")
        self.files = ScenarioFiles(cfg, self.signals)
        self.observation_fn = resolve_observation(cfg.observation, cfg)
        self.reward_fn = resolve_reward(cfg.reward, cfg)

        self.possible_agents: list[str] = list(self.signals)
        self.agents: list[str] = []
        self._obs_spaces = {a: self.observation_fn.space(s) for a, s in self.signals.items()}
        self._act_spaces = {a: spaces.Discrete(s.n_green) for a, s in self.signals.items()}
        #: infos carry ``action_mask`` only when the timings can forbid an action (min_green > 0
        #: or yellow + all-red > delta_t); with the defaults every action is always allowed.
        self._masking = any(s.can_mask for s in self.signals.values())
        self._base_seed = int(cfg.seed)
        self._episode = 0
        self._sampler = LaneSampler(self.signals.values(), co2=cfg.co2, waiting=cfg.waiting)
        #: reads the trip records while SUMO runs (not with the emissions device: file instead)
        self._trips = TripRecorder() if cfg.vehicle_records and not cfg.emissions_device else None
        self._backlog = InsertionBacklog()  # vehicles due but not yet inserted (forl_ma.envs.tsc.insertion)
        self._renderer: TopDownRenderer | None = None
        self.sim: Simulation | None = None
        #: the lights whose shown state can change before the next decision (ticked each second)
        self._ticking: list[TrafficSignal] = []
        self._step_listeners: list[StepListener] = []
        self._reset_listeners: list[StepListener] = []
        self._end_time = 0.0
        self.vehicle_records: list[VehicleRecord] = []
        self.episode_metrics: dict[str, float] | None = None

        # the GlosaSystem, set by forl_ma.glosa.attach_glosa (GLOSA is attached from outside)
        self.glosa = None
        #: the Table 4a perturbation (vehicles appearing late), when perturbation_share > 0
        self.perturbation = None
        if cfg.perturbation_share > 0:
            attach_perturbation(self, cfg.perturbation_share, cfg.perturbation_distance_m, seed=cfg.seed)

    @staticmethod
    def _build_config(net_file, route_file, config, settings) -> TrafficConfig:
        if config is not None:
            if not isinstance(config, TrafficConfig):
                raise TypeError(f"config must be a TrafficConfig, got {type(config).__name__}")
            if net_file is not None or route_file is not None or settings:
                raise TypeError("give either config=... or the settings as keyword arguments, not both")
            return config
        for old, new in _ALIASES.items():
            if old in settings:
                if new in settings:
                    raise TypeError(f"give {new}=... or {old}=..., not both")
                value = settings.pop(old)
                if value is not None:
                    settings[new] = value
        unknown = sorted(set(settings) - set(TrafficConfig.field_names()))
        if unknown:
            raise TypeError(
                f"unknown keyword arguments {unknown}; the env accepts "
                f"{sorted(TrafficConfig.field_names()) + ['config']}"
            )
        if net_file is None:
            raise TypeError("net_file is required (a SUMO .net.xml)")
        return TrafficConfig(net_file=net_file, route_file=route_file, **settings)

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._act_spaces[agent]

    @property
    def action_masking(self) -> bool:
        """Whether infos carry ``action_mask`` (the timings can forbid an action: ``min_green > 0``
        or yellow + all-red longer than ``delta_t``); trainers then use masked learners."""
        return self._masking

    @property
    def route_file(self) -> str:
        """The route file SUMO reads (given, or generated from ``demand``)."""
        return self.files.route_file

    # ------------------------------------------------------------------ hooks
    def add_step_listener(self, fn: StepListener) -> StepListener:
        """Call ``fn(env)`` after **every simulated second** (inside a decision step).

        ``env.conn`` is the backend (libsumo module or traci connection): read vehicles,
        call ``env.conn.vehicle.setSpeed``/``slowDown``; ``env.sim_time`` is the time [s].
        Listeners stay registered across resets. Returns ``fn``.
        """
        self._step_listeners.append(fn)
        return fn

    def remove_step_listener(self, fn: StepListener) -> None:
        self._step_listeners.remove(fn)

    def add_reset_listener(self, fn: StepListener) -> StepListener:
        """Call ``fn(env)`` right after every reset started a simulation (before warm-up)."""
        self._reset_listeners.append(fn)
        return fn

    @property
    def conn(self) -> Any:
        """Backend API of the running simulation (``libsumo`` or a traci ``Connection``)."""
        if self.sim is None or not self.sim.running:
            raise SimulationError("no simulation is running; call reset()")
        return self.sim.conn

    @property
    def sim_time(self) -> float:
        """Current simulated time [s] (0 before the first reset)."""
        return self.sim.time if self.sim is not None else 0.0

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a fresh simulation; returns ``(observations, infos)`` at ``warmup_seconds``."""
        self._close_sim()
        self.files.ensure()
        if seed is not None:
            self._base_seed, self._episode = int(seed), 0
        episode_seed = self._base_seed + self._episode
        self.sim = Simulation(
            sumo_command(self.config, self.files, episode_seed), backend=self.backend, gui=self.render_mode == "human"
        )
        self._episode += 1
        self.vehicle_records, self.episode_metrics = [], None
        try:
            self._bind(self.sim.time)
            for fn in self._reset_listeners:
                fn(self)
            self.agents = list(self.possible_agents)
            self._end_time = self.sim.time + self.warmup_seconds + self.episode_seconds
            for _ in range(self.warmup_seconds):
                self._advance_one_second()
        except Exception:
            self._close_sim()
            self.agents = []
            raise
        meas = self._measure()
        metrics = self._running_metrics()
        return self._observe(meas), {a: self._info(a, meas[a], None, metrics) for a in self.agents}

    def _bind(self, now: float) -> None:
        """Attach the lights, the lane sampler and the trip recorder to the new simulation."""
        conn = self.sim.conn
        for tid, sig in self.signals.items():
            prog = self.sumo_programs.get(tid)
            pid = ACTUATED_PROGRAM_ID if prog == "actuated" else sig.program_id
            sig.bind(conn, now, external=prog, program_id=pid)
        self._ticking = [s for s in self.signals.values() if s.changes_state]
        self._sampler.bind(conn, self.sim.fast)
        self._backlog.reset()
        if self._trips is not None:
            self._trips.bind(self.sim.fast)

    # ------------------------------------------------------------------ step
    def step(self, actions: Mapping[str, Any]):
        """Apply one decision per agent and simulate ``delta_t`` seconds.

        All or nothing: the whole action dict is validated first; a rejected step raises
        ``ValueError``/``TypeError`` and leaves every light as it was.

        Returns ``(observations, rewards, terminations, truncations, infos)``; truncation
        (all agents at once) when ``episode_seconds`` have been simulated.
        """
        if self.sim is None or not self.sim.running or not self.agents:
            raise SimulationError("no running episode: call reset() first")
        decisions = validate_actions(actions, self.agents, self.signals, self.sim.time)
        self._apply_actions(decisions)
        meas = self._simulate()
        agents = list(self.agents)
        obs = self._observe(meas)
        rewards, terms = self._reward(meas)
        metrics = self._running_metrics()
        infos = {a: self._info(a, meas[a], terms[a], metrics) for a in agents}
        done = self.sim.time >= self._end_time
        if done:
            self._finish_episode(infos)
        terminations = {a: False for a in agents}
        truncations = {a: done for a in agents}
        return obs, rewards, terminations, truncations, infos

    def _apply_actions(self, decisions: Mapping[str, int]) -> None:
        now = self.sim.time
        for agent, a in decisions.items():
            self.signals[agent].apply_action(a, now)
        self._ticking = [s for s in self.signals.values() if s.changes_state]

    def _simulate(self) -> dict[str, SignalMeasurement]:
        """Run up to ``delta_t`` simulated seconds; the lights' measurements at its end."""
        try:
            for _ in range(self.delta_t):
                self._advance_one_second()
                if self.sim.time >= self._end_time:
                    break
            return self._measure()
        except SimulationError:
            self.agents = []
            self._close_sim()
            raise
        except Exception as exc:  # a listener or a TraCI call failed: leave no half-run SUMO behind
            self.agents = []
            t = self.sim.time if self.sim is not None else float("nan")
            self._close_sim()
            if type(exc).__name__ in ("FatalTraCIError", "TraCIException"):
                raise SimulationError(f"SUMO died or raised at t={t:g} s: {exc}") from exc
            raise

    def _advance_one_second(self) -> None:
        for sig in self._ticking:  # (the others show the same state all interval: nothing to set)
            sig.tick()
        self.sim.step()
        self._sampler.sample()
        if self._trips is not None:
            self._trips.sample(self.sim.time)
        for fn in self._step_listeners:
            fn(self)

    def _measure(self) -> dict[str, SignalMeasurement]:
        meas = self._sampler.measure()
        self._backlog.sample(self.sim.conn)
        for tid in self.sumo_programs:
            self.signals[tid].sync_external(self.sim.time)
        return meas

    def _observe(self, meas: Mapping[str, SignalMeasurement]) -> dict[str, np.ndarray]:
        fn = self.observation_fn
        agents = self.agents
        batch = getattr(fn, "observe_all", None)
        if batch is not None and len(agents) > 1:  # all lights at once (same values)
            return dict(zip(agents, batch([self.signals[a] for a in agents], [meas[a] for a in agents])))
        return {a: fn(self.signals[a], meas[a]) for a in agents}

    def _reward(self, meas: Mapping[str, SignalMeasurement]) -> tuple[dict[str, float], dict[str, dict]]:
        rewards, terms = {}, {}
        fn = self.reward_fn
        for a in self.agents:
            m = meas[a]
            terms[a] = t = reward_terms(m)
            rewards[a] = float(fn(t, m))
        return rewards, terms

    def _running_metrics(self) -> dict[str, float]:
        """``info["metrics"]`` of this decision (each agent's info gets its own copy)."""
        return {**running_metrics(self._sampler.counters), **self._backlog.running()}

    def _info(self, agent: str, m: SignalMeasurement, terms: dict | None, metrics: dict[str, float]) -> dict:
        sig = self.signals[agent]
        info = {
            "sim_time": float(m.now),
            "green_phase": int(sig.green),
            "in_transition": bool(sig.in_transition),
            "signal_state": sig.state,
            "reward_terms": terms if terms is not None else dict(_NO_TERMS),
            "incoming_halting": m.halting,
            "incoming_vehicles": m.vehicles,
            "outgoing_vehicles": m.outgoing_vehicles,
            "metrics": dict(metrics),
        }
        if self._masking:
            info["action_mask"] = sig.action_mask(m.now)
        return info

    def _finish_episode(self, infos: dict[str, dict]) -> None:
        """Episode end: close SUMO, compute the episode metrics, put them into ``infos``."""
        cfg, c = self.config, self._sampler.counters
        if self._trips is not None:
            self.vehicle_records = self._trips.finish(self.sim.time)
        self._close_sim()  # (with the emissions device: flushes tripinfo, write-unfinished, to disk)
        if cfg.emissions_device:
            self.vehicle_records = parse_tripinfo(self.files.tripinfo)
            try:
                os.remove(self.files.tripinfo)
            except OSError:
                pass
        if cfg.vehicle_records:
            self.episode_metrics = summarize(self.vehicle_records, teleports=c.teleports)
        else:
            self.episode_metrics = counter_episode_metrics(c)
        if not cfg.emissions_device:  # records carry no CO2: use the lane totals
            self.episode_metrics["total_co2_kg"] = c.network_co2_mg / 1e6 if cfg.co2 == "all" else float("nan")
        self.episode_metrics.update(self._backlog.episode())
        warn_if_no_vehicles(
            self.episode_metrics, route_file=self.route_file, begin_seconds=cfg.begin_seconds, end_time=self._end_time
        )
        if self.glosa is not None:  # GLOSA wiring: split by equipped / unequipped vehicles
            self.episode_metrics.update(self.glosa.episode_metrics(self.vehicle_records))
        for info in infos.values():
            info["episode_metrics"] = dict(self.episode_metrics)
        self.agents = []

    # ------------------------------------------------------------------ render / close
    def render(self) -> np.ndarray | None:
        """``"human"``: sumo-gui draws itself while the simulation runs; nothing to return.
        ``"rgb_array"``: a headless top-down picture (H, W, 3) uint8 of lanes, vehicles coloured
        by speed and signal states (:mod:`forl_ma.envs.tsc.rendering`)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = TopDownRenderer(self._net)
        return self._renderer.render(self.conn, self.signals)

    def _close_sim(self) -> None:
        if self.sim is not None:
            self.sim.close()
            self.sim = None

    def close(self) -> None:
        """Close SUMO (kills the traci child) and delete temporary files. Idempotent."""
        self.agents = []
        self._close_sim()
        files = getattr(self, "files", None)
        if files is not None:
            files.cleanup()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
