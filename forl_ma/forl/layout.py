"""The augmented action of a FoRL agent and everything derived from it (paper eq. 4–7).

A FoRL agent with horizon ``L`` emits Ã_t = (A_t, Â_{t+1}, …, Â_{t+L-1}) (eq. 4). For a primitive
``Discrete(n)`` action space the augmented space is ``MultiDiscrete([n]*L)`` (eq. 5); for a flat
``Box(d)`` it is ``Box(L·d)``: L tiles of the primitive bounds (eq. 6). Element 0 (the first ``d``
entries for a Box) is executed; elements 1..L-1 are forecasts.

The forecast-augmented observation (eq. 7) appends the L-1 forecasts emitted at t-1 for the
steps t … t+L-2 to the env's (flattened) observation: one-hot per slot for discrete actions
((L-1)·n entries), the raw values for continuous ones ((L-1)·d entries); all zeros after reset.

:class:`PrimitiveAction` says what one primitive action is (it is also the action spec stored in
probe datasets); :class:`ActionLayout` is the one place that knows how L of them are laid out:
spaces, the split into executed action and forecasts (single and batched), the feedback
encoding of eq. 7 (single and batched) and the per-distance weights of eq. 8–9.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = ["PrimitiveAction", "ActionLayout", "decay_weights", "rc_weights"]


@dataclass(frozen=True)
class PrimitiveAction:
    """One agent's *primitive* action space (not the FoRL-augmented one).

    Attributes:
        kind: ``"discrete"`` (``n`` choices 0..n-1) or ``"continuous"`` (``dim`` components
            with bounds ``low``/``high``).
        n: number of choices (discrete), else 0.
        dim: number of components d (continuous), else 0.
        low, high: per-component bounds (continuous), as tuples of floats.
        space: the gymnasium space it was read from (None when loaded from JSON); not compared.
    """

    kind: str
    n: int = 0
    dim: int = 0
    low: tuple = ()
    high: tuple = ()
    space: spaces.Space | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in ("discrete", "continuous"):
            raise ValueError(f"action kind must be 'discrete' or 'continuous', got {self.kind!r}")

    @property
    def discrete(self) -> bool:
        return self.kind == "discrete"

    @property
    def size(self) -> int:
        """n (discrete) or d (continuous): the width of one slot of the eq. 7 feedback."""
        return self.n if self.discrete else self.dim

    @property
    def dtype(self) -> np.dtype:
        """dtype of one continuous action (the Box's; float32 when loaded from JSON)."""
        return np.dtype(self.space.dtype) if self.space is not None else np.dtype(np.float32)

    @property
    def low_array(self) -> np.ndarray:
        low = self.low if self.space is None else self.space.low  # type: ignore[attr-defined]  # a Box here
        return np.asarray(low, dtype=self.dtype).reshape(-1)

    @property
    def high_array(self) -> np.ndarray:
        high = self.high if self.space is None else self.space.high  # type: ignore[attr-defined]  # a Box here
        return np.asarray(high, dtype=self.dtype).reshape(-1)

    @classmethod
    def of(cls, space: spaces.Space, agent: str = "?") -> PrimitiveAction:
        """Read a ``Discrete(n)`` (starting at 0) or float ``Box`` action space.

        A Box of any shape gives ``dim = prod(shape)`` (probes flatten it); only a flat Box can
        be augmented (:class:`ActionLayout` checks).

        Raises:
            TypeError: for any other space, naming ``agent``.
        """
        if isinstance(space, spaces.Discrete):
            if int(space.start) != 0:
                raise TypeError(f"agent {agent!r}: Discrete action space must start at 0, got {space}")
            return cls("discrete", n=int(space.n), space=space)
        if isinstance(space, spaces.Box) and np.issubdtype(space.dtype, np.floating):
            return cls(
                "continuous",
                dim=int(np.prod(space.shape)),
                low=tuple(float(x) for x in np.ravel(space.low)),
                high=tuple(float(x) for x in np.ravel(space.high)),
                space=space,
            )
        raise TypeError(
            f"agent {agent!r}: FoRL needs a Discrete or flat float Box action space, got {space}; "
            "flatten or discretise it first"
        )

    from_space = of  # the name probe code has used

    def to_json(self) -> dict:
        """The manifest form: ``{"kind", "n", "dim", "low", "high"}``."""
        return {"kind": self.kind, "n": self.n, "dim": self.dim, "low": list(self.low), "high": list(self.high)}

    @classmethod
    def from_json(cls, d: dict) -> PrimitiveAction:
        """Inverse of :meth:`to_json` (reads every manifest written so far)."""
        return cls(
            d["kind"], int(d.get("n", 0)), int(d.get("dim", 0)), tuple(d.get("low", ())), tuple(d.get("high", ()))
        )


def decay_weights(horizon: int, beta: float) -> np.ndarray:
    """β^{k-1} for forecast distance k = 1..L-1 (eq. 8 and eq. 9), shape (L-1,) float64."""
    return float(beta) ** np.arange(max(horizon - 1, 0), dtype=np.float64)


def rc_weights(horizon: int, kappa: float, beta: float) -> np.ndarray:
    """Eq. 8's weights κ β^{k-1} for k = 1..L-1, shape (L-1,) float64."""
    return float(kappa) * decay_weights(horizon, beta)


class ActionLayout:
    """How L primitive actions form one augmented action (eq. 4–6) and its feedback (eq. 7).

    Args:
        primitive: the agent's primitive action (``PrimitiveAction`` or a gymnasium space).
        horizon: L ≥ 1 [steps].
        agent: name used in error messages.
    Raises:
        TypeError: a continuous primitive action that is not a flat Box.
    """

    def __init__(self, primitive: PrimitiveAction | spaces.Space, horizon: int, agent: str = "?"):
        if not isinstance(primitive, PrimitiveAction):
            primitive = PrimitiveAction.of(primitive, agent)
        if primitive.space is not None and not primitive.discrete and len(primitive.space.shape or ()) != 1:
            raise TypeError(
                f"agent {agent!r}: FoRL needs a Discrete or flat float Box action space, got {primitive.space}; "
                "flatten or discretise it first"
            )
        self.primitive = primitive
        self.horizon = int(horizon)
        self.agent = agent
        self.discrete = primitive.discrete
        #: n (discrete) or d (continuous)
        self.size = primitive.size
        #: entries of one element in a flat augmented action: 1 (discrete) or d
        self.width = 1 if self.discrete else primitive.dim
        #: entries that eq. 7 appends: (L-1)·n or (L-1)·d
        self.feedback_size = (self.horizon - 1) * self.size

    @classmethod
    def from_augmented(cls, action_space: spaces.Space, horizon: int) -> ActionLayout:
        """The layout behind an augmented action space (the inverse of :meth:`action_space`).

        Args:
            action_space: MultiDiscrete([n]*L) or Box(L·d).
            horizon: L.
        Raises:
            ValueError: a space that is not L slots of one primitive action.
        """
        if isinstance(action_space, spaces.MultiDiscrete):
            nvec = np.asarray(action_space.nvec)
            if nvec.shape != (horizon,) or not np.all(nvec == nvec[0]):
                raise ValueError(f"{action_space} is not MultiDiscrete([n]*L) with L={horizon}")
            return cls(spaces.Discrete(int(nvec[0])), horizon)
        if (
            isinstance(action_space, spaces.Box)
            and len(action_space.shape) == 1
            and action_space.shape[0] % horizon == 0
        ):
            d = action_space.shape[0] // horizon
            return cls(spaces.Box(action_space.low[:d], action_space.high[:d], dtype=action_space.dtype), horizon)
        raise ValueError(f"action space {action_space} is not a FoRL space with horizon {horizon}")

    def __repr__(self) -> str:
        return f"ActionLayout({self.primitive!r}, horizon={self.horizon})"

    # ------------------------------------------------------------------ spaces
    def action_space(self) -> spaces.Space:
        """Eq. 5 / 6: a new space of (A_t, Â_{t+1}, …, Â_{t+L-1})."""
        if self.discrete:
            return spaces.MultiDiscrete(np.full(self.horizon, self.size, dtype=np.int64), seed=None)
        p = self.primitive
        return spaces.Box(
            low=np.tile(p.low_array, self.horizon), high=np.tile(p.high_array, self.horizon), dtype=p.dtype
        )

    def feedback_space(self, dtype: Any = np.float32) -> spaces.Box:
        """Bounds of the eq. 7 feedback: [0, 1] per one-hot entry; for continuous actions the
        primitive bounds widened to include 0 (the value after reset)."""
        k = self.feedback_size
        if self.discrete:
            low, high = np.zeros(k), np.ones(k)
        else:
            low = np.tile(np.minimum(self.primitive.low_array, 0.0), self.horizon - 1)
            high = np.tile(np.maximum(self.primitive.high_array, 0.0), self.horizon - 1)
        return spaces.Box(low=low.astype(dtype), high=high.astype(dtype), dtype=dtype)

    def observation_space(self, obs_space: spaces.Space) -> spaces.Box:
        """Eq. 7: the flattened env observation ⊕ the previous step's L-1 forecasts."""
        flat = spaces.flatten_space(obs_space)
        if not isinstance(flat, spaces.Box):
            raise TypeError(f"observation space {obs_space} does not flatten to a Box")
        dtype = np.result_type(flat.dtype, np.float32)
        fb = self.feedback_space(dtype)
        return spaces.Box(
            low=np.concatenate([flat.low.astype(dtype), fb.low]),
            high=np.concatenate([flat.high.astype(dtype), fb.high]),
            dtype=dtype,
        )

    # ------------------------------------------------------------------ splitting
    def split(self, action: Any) -> tuple[Any, Any, np.ndarray]:
        """Validate one augmented action and split it (eq. 4).

        Args:
            action: what the augmented space holds: L ints (discrete) or L·d floats.
        Returns:
            (executed, forecasts, full): discrete: A_t as int, the L-1 forecasts as a list of
            ints, full (L,) int64; continuous: A_t (d,), forecasts (L-1, d), full (L, d).
        Raises:
            ValueError: outside the space, NaN/inf, non-integer discrete values; naming the agent.
        """
        L = self.horizon
        if self.discrete:
            n = self.size
            # fast path (what SB3 sends): an integer array of shape (L,)
            if type(action) is np.ndarray and action.dtype.kind in "iu" and action.shape == (L,):
                values = action.tolist()
                if min(values) < 0 or max(values) >= n:
                    raise ValueError(
                        f"action {action!r} for agent {self.agent!r} is outside its space {self.action_space()}"
                    )
                return values[0], values[1:], action.astype(np.int64)
            arr = np.asarray(action)
            if arr.dtype.kind == "f":
                if not np.all(np.isfinite(arr)):
                    raise ValueError(f"action for agent {self.agent!r} contains NaN or inf: {arr}")
                if not np.all(arr == np.round(arr)):
                    raise ValueError(f"action for agent {self.agent!r} must be integers, got {arr}")
            elif arr.dtype.kind not in "iu":
                raise ValueError(f"action {arr!r} for agent {self.agent!r} is outside its space {self.action_space()}")
            values = [int(v) for v in arr.reshape(-1).tolist()]
            if len(values) != L or min(values) < 0 or max(values) >= n:
                raise ValueError(f"action {arr!r} for agent {self.agent!r} is outside its space {self.action_space()}")
            return values[0], values[1:], np.array(values, dtype=np.int64)
        arr = np.asarray(action)
        d = self.size
        if arr.dtype.kind not in "iuf" or arr.size != L * d:
            raise ValueError(f"action {arr!r} for agent {self.agent!r} is outside its space {self.action_space()}")
        flat = arr.astype(self.primitive.dtype).reshape(-1)
        if not np.all(np.isfinite(flat)):
            raise ValueError(f"action for agent {self.agent!r} contains NaN or inf: {arr}")
        low, high = self._bounds()
        if np.any(flat < low) or np.any(flat > high):
            raise ValueError(f"action {arr!r} for agent {self.agent!r} is outside its space {self.action_space()}")
        full = flat.reshape(L, d)
        return full[0].copy(), full[1:], full

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        bounds = self.__dict__.get("_bounds_cache")
        if bounds is None:
            p = self.primitive
            bounds = (np.tile(p.low_array, self.horizon), np.tile(p.high_array, self.horizon))
            self.__dict__["_bounds_cache"] = bounds
        return bounds

    def elements(self, actions: Any) -> Any:
        """Batched augmented actions as per-element arrays: (..., L) for discrete (unchanged) and
        (..., L·d) → (..., L, d) for continuous. numpy arrays and torch tensors alike."""
        if not hasattr(actions, "reshape"):
            actions = np.asarray(actions)
        if self.discrete:
            return actions
        return actions.reshape(*actions.shape[:-1], self.horizon, self.size)

    def executed(self, actions: Any) -> Any:
        """Element 0 of batched augmented actions: (..., L) → (...), (..., L·d) → (..., d)."""
        return self.executed_head(self.elements(actions)) if not self.discrete else self.elements(actions)[..., 0]

    def forecasts(self, actions: Any) -> Any:
        """Elements 1..L-1 of batched augmented actions: (..., L-1) or (..., L-1, d)."""
        return self.forecast_heads(self.elements(actions)) if not self.discrete else self.elements(actions)[..., 1:]

    def split_batch(self, actions: Any) -> tuple[Any, Any]:
        """(executed, forecasts) of batched augmented actions (see :meth:`executed`)."""
        return self.executed(actions), self.forecasts(actions)

    @staticmethod
    def executed_head(per_head: Any) -> Any:
        """A_t's row of per-head values shaped (..., L, k) (e.g. logits (B, L, n)) → (..., k)."""
        return per_head[..., 0, :]

    @staticmethod
    def forecast_heads(per_head: Any) -> Any:
        """The forecast rows 1..L-1 of per-head values shaped (..., L, k) → (..., L-1, k)."""
        return per_head[..., 1:, :]

    # ------------------------------------------------------------------ feedback (eq. 7)
    def encode_feedback(self, forecasts: Any | None) -> np.ndarray:
        """Eq. 7's feedback of one step.

        Args:
            forecasts: ``None`` right after reset, else the L-1 forecasts of the previous step:
                ints (discrete; any sequence) or shape (L-1, d).
        Returns:
            shape ((L-1)·n,) one-hot (discrete) or ((L-1)·d,) raw values, float32; zeros for None.
        """
        out = np.zeros(self.feedback_size, dtype=np.float32)
        if forecasts is not None and self.discrete:
            forecasts = [int(f) for f in forecasts]
        self.write_feedback(out, 0, forecasts)
        return out

    def write_feedback(self, out: np.ndarray, offset: int, forecasts: Any | None) -> None:
        """Write eq. 7's feedback into ``out[offset : offset + feedback_size]`` (zeros there),
        without temporaries (the wrapper's hot path builds whole observations this way).

        Args:
            out: a zero-initialised 1-D array. offset: where the feedback starts.
            forecasts: ``None`` (nothing written), L-1 Python ints (discrete) or (L-1, d) values.
        """
        if forecasts is None or self.horizon == 1:
            return
        if self.discrete:
            n = self.size
            for k, f in enumerate(forecasts):
                out[offset + k * n + f] = 1.0
        else:
            out[offset : offset + self.feedback_size] = np.asarray(forecasts, dtype=np.float32).reshape(-1)

    def encode_feedback_batch(self, forecasts: np.ndarray) -> np.ndarray:
        """Eq. 7's feedback of a batch: (B, L-1) ints → (B, (L-1)·n) one-hot, or
        (B, L-1, d) floats → (B, (L-1)·d); float32."""
        B = len(forecasts)
        if self.discrete:
            out = np.zeros((B, self.feedback_size), dtype=np.float32)
            if self.horizon > 1:
                cols = np.arange(self.horizon - 1)[None, :] * self.size + np.asarray(forecasts, dtype=np.int64)
                np.put_along_axis(out, cols, 1.0, axis=1)
            return out
        return np.asarray(forecasts, dtype=np.float32).reshape(B, self.feedback_size)

    # ------------------------------------------------------------------ weights
    def decay_weights(self, beta: float) -> np.ndarray:
        """β^{k-1}, k = 1..L-1 (eq. 9)."""
        return decay_weights(self.horizon, beta)

    def rc_weights(self, kappa: float, beta: float) -> np.ndarray:
        """κ β^{k-1}, k = 1..L-1 (eq. 8)."""
        return rc_weights(self.horizon, kappa, beta)
