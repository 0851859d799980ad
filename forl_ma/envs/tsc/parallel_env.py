"""The generic traffic-signal PettingZoo ``ParallelEnv`` over any SUMO network.

One agent per traffic light (agent id = SUMO tls id); a decision every ``delta_t`` s;
SUMO is stepped one second at a time inside a decision, with optional listeners called
after every simulated second (the GLOSA hook). Episodes only truncate (at
``episode_seconds``), never terminate. See :mod:`forl_ma.envs.tsc.traffic_signal` for the
action/transition rule, :mod:`~forl_ma.envs.tsc.observations`, :mod:`~forl_ma.envs.tsc.rewards`
and :mod:`~forl_ma.envs.tsc.metrics` for what the agents see and what is reported.

``infos[agent]`` at every step:

- ``sim_time`` [s] of the decision, ``green_phase`` (index), ``in_transition`` (bool),
  ``signal_state`` (SUMO state string); ``action_mask`` (``int8``, shape ``(n_green,)``) only
  when the timings can forbid actions (``min_green > 0`` or ``yellow + all_red > delta_t``);
- ``reward_terms`` {``waiting`` [veh·s], ``braking`` [m/s²], ``co2`` [g]} (all ≤ 0);
- ``incoming_halting``, ``incoming_vehicles`` (aligned with ``signal.incoming_lanes``),
  ``outgoing_vehicles`` (``signal.outgoing_lanes``) — used by scripted controllers;
- ``metrics``: running counts since reset (``departed``, ``arrived``, ``teleports``,
  ``waiting_veh_s`` and ``co2_kg`` on the controlled incoming lanes, ``network_co2_kg``,
  ``running_mean_waiting_s`` = waiting_veh_s / departed);
- at truncation also ``episode_metrics`` (network-wide, from SUMO's tripinfo device, read as
  vehicles arrive by :class:`~forl_ma.envs.tsc.trips.TripRecorder`, see
  :func:`forl_ma.envs.tsc.metrics.summarize`): ``mean_waiting_time_s``, ``total_co2_kg``,
  ``stops_per_vehicle``, ``throughput``, ``teleports``, ... The per-vehicle records of the
  last episode stay available as :attr:`TSCParallelEnv.vehicle_records`.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from forl_ma.envs.tsc.demand import DemandSpec, write_route_file
from forl_ma.envs.tsc.measurements import LaneSampler, SignalMeasurement
from forl_ma.envs.tsc.metrics import VehicleRecord, parse_tripinfo, summarize
from forl_ma.envs.tsc.network import NetworkError, build_signals, read_net
from forl_ma.envs.tsc.observations import DefaultObservation
from forl_ma.envs.tsc.rewards import DEFAULT_WEIGHTS, reward_terms, weighted_reward
from forl_ma.envs.tsc.simulation import Simulation, SimulationError
from forl_ma.envs.tsc.traffic_signal import TrafficSignal
from forl_ma.envs.tsc.trips import SUMO_ARGS as TRIP_RECORDER_ARGS, TripRecorder

StepListener = Callable[["TSCParallelEnv"], Any]
SUMO_PROGRAMS = ("static", "actuated")
ACTUATED_PROGRAM_ID = "forl_actuated"


class TSCParallelEnv(ParallelEnv):
    """Traffic-signal control on a SUMO network (PettingZoo parallel API).

    Parameters
    ----------
    net_file, route_file:
        SUMO ``.net.xml`` and ``.rou.xml``. ``route_file`` may be omitted if ``demand``
        is given (fringe-to-fringe flows are then generated, see :mod:`.demand`).
    demand:
        Demand specification (veh/h per approach; number, profile name, mapping or callable);
        overrides ``route_file``.
    seed:
        SUMO ``--seed`` of the first episode; later episodes use ``seed + k`` unless
        ``reset(seed=...)`` is given. Same seed → identical observations and rewards.
    begin_seconds:
        SUMO ``--begin`` [s] (e.g. 25200 for RESCO's cologne maps whose routes start at 7:00).
    episode_seconds:
        Simulated seconds per episode (truncation), after ``warmup_seconds``.
    delta_t, yellow_time, all_red_time, min_green:
        Decision period and transition timings [s]; ``yellow_time=None`` takes the
        network's own yellow duration.
    obs_distance_m, cell_length_m:
        Cell-occupancy range and cell size [m] of the default observation.
    reward_weights, reward_scale, reward_fn:
        Default reward ``reward_scale · Σ w_k term_k`` (:mod:`.rewards`); or a custom
        ``reward_fn(terms: dict, measurement) -> float``.
    observation_fn:
        Object with ``space(signal) -> Box`` and ``__call__(signal, measurement) -> ndarray``.
    backend:
        ``"libsumo"`` (default, one simulation per process) or ``"traci"``.
    render_mode:
        ``None`` or ``"human"`` (sumo-gui; needs ``backend="traci"`` and a display).
    sumo_programs:
        ``{tls_id: "static" | "actuated"}``: lights run by SUMO instead of the actions
        (baselines): ``"static"`` = the network's fixed-time program, ``"actuated"`` = an
        actuated program built from it (gap-based, minDur 5 s, maxDur 2× the green).
        Their actions are validated but not applied; ``infos`` report what SUMO shows.
    co2:
        How CO2 is measured (SUMO's emission model, every simulated second, lane/edge getters):
        ``"all"`` (default) every lane of the network, giving the episode's ``total_co2_kg``;
        ``"incoming"`` only the controlled incoming lanes (reward term; ``total_co2_kg`` NaN);
        ``"none"`` no CO2 at all (reward term 0; fastest, like sumo-rl's default).
    vehicle_records:
        Record every vehicle's trip with SUMO's tripinfo device (waiting time, stops, ...),
        the source of the episode metrics (read through libsumo as vehicles arrive, see
        :mod:`.trips`; no output file). ``False`` saves that; the episode metrics
        then come from the lane counters (``mean_waiting_time_s`` = halting vehicle-seconds
        on the controlled incoming lanes / vehicles inserted; ``stops_per_vehicle`` NaN).
    emissions_device:
        Also enable SUMO's emissions device so every :class:`VehicleRecord` carries its own
        CO2 (needed to split CO2 by vehicle group; ``total_co2_kg`` then comes from the
        records). It computes all HBEFA pollutants for every vehicle: about 2x slower SUMO.
    time_to_teleport:
        SUMO ``--time-to-teleport`` [s] (-1 disables teleports).
    tls_ids:
        Control only these lights (default: every light with a green phase).
    additional_files, sumo_args:
        Extra ``-a`` files and raw SUMO options.

    GLOSA vehicles are attached from outside (:func:`forl_ma.envs.spec.build_env` with an
    ``EnvSpec(glosa={...})``, or :func:`forl_ma.glosa.attach_glosa`), which sets
    :attr:`glosa`; episode metrics then also come split by equipped / unequipped vehicles.
    """

    metadata = {"name": "tsc_v0", "render_modes": ["human", "rgb_array"], "is_parallelizable": True}

    def __init__(
        self,
        net_file: str,
        route_file: str | None = None,
        *,
        demand: DemandSpec | None = None,
        seed: int = 0,
        begin_seconds: int = 0,
        episode_seconds: int = 3600,
        warmup_seconds: int = 0,
        delta_t: int = 3,
        yellow_time: int | None = 3,
        all_red_time: int = 0,
        min_green: int = 0,
        obs_distance_m: float = 100.0,
        cell_length_m: float = 10.0,
        reward_weights: Mapping[str, float] | None = None,
        reward_scale: float = 1.0,
        reward_fn: Callable[[dict, SignalMeasurement], float] | None = None,
        observation_fn: Any = None,
        backend: str = "libsumo",
        render_mode: str | None = None,
        sumo_programs: Mapping[str, str] | None = None,
        co2: str = "all",
        vehicle_records: bool = True,
        emissions_device: bool = False,
        time_to_teleport: float = 300,
        tls_ids: Sequence[str] | None = None,
        additional_files: Sequence[str] = (),
        sumo_args: Sequence[str] = (),
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if render_mode == "human" and backend != "traci":
            raise ValueError('render_mode="human" opens sumo-gui, which needs backend="traci"')
        if backend not in ("libsumo", "traci"):
            raise ValueError(f"backend must be 'libsumo' or 'traci', got {backend!r}")
        if int(episode_seconds) != episode_seconds or episode_seconds < 1:
            raise ValueError(f"episode_seconds must be a positive integer, got {episode_seconds!r}")
        if int(warmup_seconds) != warmup_seconds or warmup_seconds < 0:
            raise ValueError(f"warmup_seconds must be a non-negative integer, got {warmup_seconds!r}")
        self.render_mode = render_mode
        self.backend = backend
        self.net_file = os.path.abspath(os.fspath(net_file))
        self.episode_seconds = int(episode_seconds)
        if int(begin_seconds) != begin_seconds or begin_seconds < 0:
            raise ValueError(f"begin_seconds must be a non-negative integer, got {begin_seconds!r}")
        self.begin_seconds = int(begin_seconds)
        self.warmup_seconds = int(warmup_seconds)
        self.delta_t = int(delta_t)
        self.co2 = co2
        self.emissions_device = bool(emissions_device)
        self.vehicle_records_enabled = bool(vehicle_records)
        if emissions_device and not vehicle_records:
            raise ValueError("emissions_device=True needs vehicle_records=True (CO2 is stored in the records)")
        self.time_to_teleport = time_to_teleport
        self.reward_weights = dict(DEFAULT_WEIGHTS if reward_weights is None else reward_weights)
        self.reward_scale = float(reward_scale)
        self.reward_fn = reward_fn
        self.observation_fn = observation_fn or DefaultObservation(obs_distance_m, cell_length_m)
        self.sumo_args = [str(a) for a in sumo_args]
        self._tmpdir: str | None = None

        net = read_net(self.net_file)
        self._net = net
        self._renderer = None
        #: agent id → :class:`TrafficSignal` (static description + per-episode dynamics).
        self.signals: dict[str, TrafficSignal] = build_signals(
            net, self.net_file, tls_ids=tls_ids, delta_t=delta_t, yellow_time=yellow_time,
            all_red_time=all_red_time, min_green=min_green,
        )
        self.sumo_programs = dict(sumo_programs or {})
        for tid, prog in self.sumo_programs.items():
            if tid not in self.signals:
                raise ValueError(f"sumo_programs names unknown traffic light {tid!r}; lights: {sorted(self.signals)}")
            if prog not in SUMO_PROGRAMS:
                raise ValueError(f"sumo_programs[{tid!r}] must be one of {SUMO_PROGRAMS}, got {prog!r}")

        self._demand = demand
        if demand is not None:
            self.route_file = ""
            self._write_demand()
        elif route_file is None:
            raise ValueError("give route_file=... or demand=... (no traffic otherwise)")
        else:
            self.route_file = os.path.abspath(os.fspath(route_file))
            if not os.path.isfile(self.route_file):
                raise NetworkError(f"route file not found: {self.route_file!r}")
        self.additional_files = [os.path.abspath(os.fspath(f)) for f in additional_files]
        for f in self.additional_files:
            if not os.path.isfile(f):
                raise NetworkError(f"additional file not found: {f!r}")
        self._user_additional = list(self.additional_files)
        if "actuated" in self.sumo_programs.values():
            self.additional_files.append(self._write_actuated_programs())

        self.possible_agents: list[str] = list(self.signals)
        self.agents: list[str] = []
        self._obs_spaces = {a: self.observation_fn.space(s) for a, s in self.signals.items()}
        self._act_spaces = {a: spaces.Discrete(s.n_green) for a, s in self.signals.items()}
        #: infos carry ``action_mask`` only when the timings can forbid an action (min_green > 0
        #: or yellow + all-red > delta_t); with the defaults every action is always allowed.
        self._masking = any(s.can_mask for s in self.signals.values())
        self._base_seed = int(seed)
        self._episode = 0
        self._sampler = LaneSampler(self.signals.values(), co2=co2)
        #: reads the trip records while SUMO runs (not with the emissions device: file instead)
        self._trips = TripRecorder() if vehicle_records and not emissions_device else None
        self.sim: Simulation | None = None
        self._step_listeners: list[StepListener] = []
        self._reset_listeners: list[StepListener] = []
        self._end_time = 0.0
        self.vehicle_records: list[VehicleRecord] = []
        self.episode_metrics: dict[str, float] | None = None
        # the GlosaSystem, set by forl_ma.glosa.attach_glosa (GLOSA is attached from outside)
        self.glosa = None

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._act_spaces[agent]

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

    # ------------------------------------------------------------------ lifecycle
    def _workdir(self) -> str:
        if self._tmpdir is None or not os.path.isdir(self._tmpdir):
            self._tmpdir = tempfile.mkdtemp(prefix="forl_tsc_")
        return self._tmpdir

    def _write_demand(self) -> None:
        self.route_file = os.path.join(self._workdir(), "demand.rou.xml")
        write_route_file(self.net_file, self.route_file, self._demand,
                         end_s=float(self.begin_seconds + self.warmup_seconds + self.episode_seconds))

    def _ensure_files(self) -> None:
        """Re-create generated files if :meth:`close` removed them (reset after close)."""
        if self._demand is not None and not os.path.isfile(self.route_file):
            self._write_demand()
        if "actuated" in self.sumo_programs.values() and not all(map(os.path.isfile, self.additional_files)):
            self.additional_files = self._user_additional + [self._write_actuated_programs()]

    def _write_actuated_programs(self) -> str:
        path = os.path.join(self._workdir(), "actuated.add.xml")
        lines = ["<additional>"]
        for tid, prog in self.sumo_programs.items():
            if prog != "actuated":
                continue
            sig = self.signals[tid]
            lines.append(f'    <tlLogic id="{tid}" programID="{ACTUATED_PROGRAM_ID}" type="actuated" offset="0">')
            for ph in sig.fixed_program:
                if ph.state in sig.green_phases:
                    lo, hi = min(5.0, ph.duration), max(2.0 * ph.duration, 10.0)
                    lines.append(f'        <phase duration="{ph.duration:g}" minDur="{lo:g}" maxDur="{hi:g}" state="{ph.state}"/>')
                else:
                    lines.append(f'        <phase duration="{ph.duration:g}" state="{ph.state}"/>')
            lines.append("    </tlLogic>")
        lines.append("</additional>")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n")
        return path

    def _sumo_cmd(self, seed: int) -> list[str]:
        # one file, overwritten by every episode's SUMO (parsed when the episode ends)
        self._tripinfo = os.path.join(self._workdir(), "tripinfo.xml")
        args = ["-n", self.net_file, "-r", self.route_file, "--seed", str(seed),
                "--no-step-log", "true", "--no-warnings", "true", "--duration-log.disable", "true",
                "--time-to-teleport", str(self.time_to_teleport), "--begin", str(self.begin_seconds)]
        if self.emissions_device:  # per-vehicle CO2 is only in the tripinfo file
            args += ["--tripinfo-output", self._tripinfo, "--tripinfo-output.write-unfinished", "true",
                     "--device.emissions.probability", "1"]
        elif self.vehicle_records_enabled:  # (options the user set in sumo_args win: SUMO rejects repeats)
            opts = list(TRIP_RECORDER_ARGS)
            args += [x for k, v in zip(opts[::2], opts[1::2]) if k not in self.sumo_args for x in (k, v)]
        if self.additional_files:
            args += ["-a", ",".join(self.additional_files)]
        if self.render_mode == "human":
            args += ["--start", "true", "--quit-on-end", "true"]
        return args + self.sumo_args

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a fresh simulation; returns ``(observations, infos)`` at ``warmup_seconds``."""
        self._close_sim()
        self._ensure_files()
        if seed is not None:
            self._base_seed, self._episode = int(seed), 0
        episode_seed = self._base_seed + self._episode
        self.sim = Simulation(self._sumo_cmd(episode_seed), backend=self.backend,
                              gui=self.render_mode == "human")
        self._episode += 1
        self.vehicle_records, self.episode_metrics = [], None
        conn = self.sim.conn
        try:
            now = self.sim.time
            for tid, sig in self.signals.items():
                prog = self.sumo_programs.get(tid)
                pid = ACTUATED_PROGRAM_ID if prog == "actuated" else sig.program_id
                sig.bind(conn, now, external=prog, program_id=pid)
            self._sampler.bind(conn, self.sim.fast)
            if self._trips is not None:
                self._trips.bind(self.sim.fast)
            for fn in self._reset_listeners:
                fn(self)
            self.agents = list(self.possible_agents)
            self._end_time = now + self.warmup_seconds + self.episode_seconds
            for _ in range(self.warmup_seconds):
                self._advance_one_second()
        except Exception:
            self._close_sim()
            self.agents = []
            raise
        meas = self._measure()
        obs = {a: self.observation_fn(self.signals[a], meas[a]) for a in self.agents}
        infos = {a: self._info(a, meas[a], None) for a in self.agents}
        return obs, infos

    def _advance_one_second(self) -> None:
        for sig in self.signals.values():
            sig.tick()
        self.sim.step()
        self._sampler.sample()
        if self._trips is not None:
            self._trips.sample(self.sim.time)
        for fn in self._step_listeners:
            fn(self)

    def _measure(self) -> dict[str, SignalMeasurement]:
        meas = self._sampler.measure()
        for tid in self.sumo_programs:
            self.signals[tid].sync_external(self.sim.time)
        return meas

    def _check_actions(self, actions: Mapping[str, Any]) -> dict[str, int]:
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict {{agent: action}}, got {type(actions).__name__}")
        unknown = [a for a in actions if a not in self.signals]
        if unknown:
            raise ValueError(f"actions for unknown agents {unknown}; agents are {self.agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for agents {missing}: every live agent must act each step")
        out = {}
        for agent, act in actions.items():
            if type(act) is int or isinstance(act, np.integer):  # fast path
                a = int(act)
                if not 0 <= a < self._act_spaces[agent].n:
                    raise ValueError(f"action {a} for agent {agent!r} outside its action space {self._act_spaces[agent]}")
                out[agent] = a
                continue
            arr = np.asarray(act)
            if arr.shape != () or not np.issubdtype(arr.dtype, np.integer) and not (
                    np.issubdtype(arr.dtype, np.floating) and float(arr) == int(arr)):
                raise ValueError(f"action for agent {agent!r} must be an integer, got {act!r}")
            a = int(arr)
            if not self._act_spaces[agent].contains(a):
                raise ValueError(f"action {a} for agent {agent!r} outside its action space {self._act_spaces[agent]}")
            out[agent] = a
        return out

    def step(self, actions: Mapping[str, Any]):
        """Apply one decision per agent and simulate ``delta_t`` seconds.

        Returns ``(observations, rewards, terminations, truncations, infos)``; truncation
        (all agents at once) when ``episode_seconds`` have been simulated.
        """
        if self.sim is None or not self.sim.running or not self.agents:
            raise SimulationError("no running episode: call reset() first")
        acts = self._check_actions(actions)
        now = self.sim.time
        for agent, a in acts.items():
            self.signals[agent].set_action(a, now)
        try:
            for _ in range(self.delta_t):
                self._advance_one_second()
                if self.sim.time >= self._end_time:
                    break
            meas = self._measure()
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
        agents = list(self.agents)
        obs, rewards, infos = {}, {}, {}
        for a in agents:
            m = meas[a]
            obs[a] = self.observation_fn(self.signals[a], m)
            terms = reward_terms(m)
            if self.reward_fn is not None:
                rewards[a] = float(self.reward_fn(terms, m))
            else:
                rewards[a] = weighted_reward(terms, self.reward_weights, self.reward_scale)
            infos[a] = self._info(a, m, terms)
        done = self.sim.time >= self._end_time
        terminations = {a: False for a in agents}
        truncations = {a: done for a in agents}
        if done:
            self._finish_episode()
            for a in agents:
                infos[a]["episode_metrics"] = dict(self.episode_metrics)
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _info(self, agent: str, m: SignalMeasurement, terms: dict | None) -> dict:
        sig = self.signals[agent]
        c = self._sampler.counters
        info = {
            "sim_time": float(m.now),
            "green_phase": int(sig.green),
            "in_transition": bool(sig.in_transition),
            "signal_state": sig.state,
            "reward_terms": terms if terms is not None else {"waiting": 0.0, "braking": 0.0, "co2": 0.0},
            "incoming_halting": m.halting,
            "incoming_vehicles": m.vehicles,
            "outgoing_vehicles": m.outgoing_vehicles,
            "metrics": {
                "departed": float(c.departed), "arrived": float(c.arrived),
                "teleports": float(c.teleports), "waiting_veh_s": float(c.waiting_veh_s),
                "co2_kg": c.co2_mg / 1e6,
                "network_co2_kg": c.network_co2_mg / 1e6,
                "running_mean_waiting_s": c.waiting_veh_s / c.departed if c.departed else 0.0,
            },
        }
        if self._masking:
            info["action_mask"] = sig.action_mask(m.now)
        return info

    def _finish_episode(self) -> None:
        teleports = self._sampler.counters.teleports
        c = self._sampler.counters
        if self._trips is not None:
            self.vehicle_records = self._trips.finish(self.sim.time)
        self._close_sim()  # (with the emissions device: flushes tripinfo, write-unfinished, to disk)
        if self.emissions_device:
            self.vehicle_records = parse_tripinfo(self._tripinfo)
            try:
                os.remove(self._tripinfo)
            except OSError:
                pass
        if self.vehicle_records_enabled:
            self.episode_metrics = summarize(self.vehicle_records, teleports=teleports)
        else:
            self.episode_metrics = {
                "vehicles": float(c.departed), "throughput": float(c.arrived),
                "mean_waiting_time_s": c.waiting_veh_s / c.departed if c.departed else 0.0,
                "stops_per_vehicle": float("nan"), "total_co2_kg": float("nan"),
                "mean_travel_time_s": float("nan"), "mean_time_loss_s": float("nan"),
                "teleports": float(teleports),
            }
        if not self.emissions_device:  # records carry no CO2: use the lane totals
            self.episode_metrics["total_co2_kg"] = c.network_co2_mg / 1e6 if self.co2 == "all" else float("nan")
        if self.glosa is not None:  # split by equipped / unequipped vehicles
            self.episode_metrics.update(self.glosa.episode_metrics(self.vehicle_records))

    def _close_sim(self) -> None:
        if self.sim is not None:
            self.sim.close()
            self.sim = None

    def render(self) -> np.ndarray | None:
        """``"human"``: sumo-gui draws itself while the simulation runs; nothing to return.
        ``"rgb_array"``: a headless top-down picture (H, W, 3) uint8 of lanes, vehicles coloured
        by speed and signal states (:mod:`forl_ma.envs.tsc.rendering`)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from forl_ma.envs.tsc.rendering import TopDownRenderer

            self._renderer = TopDownRenderer(self._net)
        return self._renderer.render(self.conn, self.signals)

    def close(self) -> None:
        """Close SUMO (kills the traci child) and delete temporary files. Idempotent."""
        self.agents = []
        self._close_sim()
        if self._tmpdir is not None:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
