"""The public closed loop: fly a generated controller against any plant (SPEC §12, "fly anywhere").

    from ftgc_codegen import load_controller
    from ftgc_codegen.closed_loop import AircraftPlant, fly
    ctrl = load_controller("b747")
    plant = AircraftPlant("b747", damage="elevator=0.5")
    flight = fly(ctrl, plant, 60.0, x0=trim.x, u0=trim.u, inputs={...})

A plant is anything with ``state_names``, ``input_names``, ``reset(x0, u0)`` and ``step(t, u, dt) -> x`` (the
``Plant`` protocol); the project's generated plant (``AircraftPlant``) is one, JSBSim (ftgc_codegen.plants) another.
The controller and the plant are joined by names (``Binding``): controller inputs named like plant states receive the
(measured) state, ``<input>_applied`` inputs the actuator positions the plant actually has, ``t`` the time; plant
inputs named like controller outputs receive those outputs, the others hold their initial value.

Per control period t_k = k dt: measure (sensor model) -> set inputs -> one controller call -> actuator model
(lag, delay) -> log -> plant.step over dt -> state perturbations due at t_{k+1}.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .errors import FtgcError


class NonFiniteState(FtgcError):
    """The simulation produced a non-finite state or control."""


@dataclass(frozen=True)
class StateBelow:
    """stop=StateBelow("h", 0.0): end the run at the first step whose state ``h`` is at or below 0 (touchdown).

    Equal to ``stop=lambda t, x: x[i] <= value``, but declared: the C-stepped loop checks it over a whole block of
    logged states instead of calling Python every step (closed_loop_c)."""

    state: str
    value: float
    index: int = -1  # set by bind() from the plant's state names

    def bind(self, state_names: Sequence[str]) -> StateBelow:
        if self.state not in state_names:
            raise FtgcError(f"StateBelow names state '{self.state}', which the plant does not have "
                            f"({', '.join(state_names)})")
        return StateBelow(self.state, float(self.value), list(state_names).index(self.state))

    def __call__(self, t: float, x: np.ndarray) -> bool:
        if self.index < 0:
            raise FtgcError(f"StateBelow('{self.state}') is not bound to a plant's states; fly() binds it")
        return bool(x[self.index] <= self.value)


@runtime_checkable
class Plant(Protocol):
    """What fly() needs of a plant. Units: SI and radians, the aircraft state of ftgc_codegen.aircraft.base."""

    state_names: Sequence[str]
    input_names: Sequence[str]

    def reset(self, x0: np.ndarray, u0: np.ndarray) -> None:
        """Start at state x0 with the actuators at u0."""

    def step(self, t: float, u: np.ndarray, dt: float) -> np.ndarray:
        """Advance from t to t + dt with the actuator commands u held; return the new state."""


class AircraftPlant:
    """The project's generated nonlinear 6-DOF plant (C RK4) with damage and an environment.

    damage: a damage string (ftgc_codegen.aircraft.damage) acting on the plant only; environment: an object with
    ``environment(t, x, dt) -> env`` (rigid_body.ENV_NAMES; e.g. ftgc_codegen.environment.Disturbances), None for
    still air; substeps: RK4 steps per control period.
    """

    def __init__(self, model: str, damage: str = "", environment: Any = None, substeps: int = 2,
                 aircraft: Any = None, runtime_values: Mapping[str, np.ndarray] | None = None) -> None:
        from .aircraft.damage import Damage
        from .registry import load_aircraft
        from .runtime import load_plant

        self.aircraft = aircraft if aircraft is not None else load_aircraft(model)
        self.model = model
        self._plant = load_plant(model, runtime_values=runtime_values)
        self.state_names = list(self._plant.state_names)
        self.input_names = list(self._plant.input_names)
        self.damage = Damage.parse(damage, self.aircraft)
        self.environment = environment
        self.substeps = int(substeps)
        self._onsets = sorted(set(self.damage.onset_times))
        self._varies = self.damage.time_varying(self.aircraft)
        self._p_cache: dict[int, np.ndarray] = {}
        self.x = np.zeros(len(self.state_names))
        self.applied = np.zeros(len(self.input_names))  # what the surfaces do (stuck ones where they stuck)
        self.env = np.zeros(len(self._plant.env_names))
        self._w_start = np.zeros(3)
        self._dt_last = 0.0
        # the actuators' own position and rate limits (the aircraft's InputSpec): a command beyond them is not flown
        spec = self.aircraft.inputs
        self._lo = np.array([s.lo for s in spec], dtype=float)
        self._hi = np.array([s.hi for s in spec], dtype=float)
        self._rate = np.array([np.inf if s.rate is None else s.rate for s in spec], dtype=float)
        self._pos = np.zeros(len(spec))

    @property
    def wind_ned(self) -> np.ndarray:
        """The wind over the ground the plant flew the last step in (north, east, down, m/s), at its start."""
        return self._w_start

    @property
    def wind_at_state(self) -> np.ndarray:
        """The wind where the plant's state is now (the end of the last step): what INS minus air data measure.
        Within a step the wind moves linearly, W(t) + W_dot (t' - t) (environment.bundle), and the air-relative
        state flown through it ends in W(t + dt); the start value lags it by one step, and in turbulence that lag
        is a white error of the filters' increment per step (~0.2 m/s at 1.4 m of air) in the ground velocity."""
        return self._w_start + self.env[3:6] * self._dt_last

    def params(self, t: float) -> np.ndarray:
        """Damage parameters p(t): piecewise constant between onsets, evaluated once per interval."""
        if self._varies:  # a parameter runaway (e.g. the stabilizer) moves p between onsets
            return np.asarray(self.damage.params(t, self.aircraft), dtype=float)
        k = int(np.searchsorted(self._onsets, t, side="right"))
        if k not in self._p_cache:
            self._p_cache[k] = np.asarray(self.damage.params(t, self.aircraft), dtype=float)
        return self._p_cache[k]

    def reset(self, x0: np.ndarray, u0: np.ndarray) -> None:
        self.damage.reset()
        self.x = np.array(x0, dtype=float)
        self.applied = np.array(u0, dtype=float)
        self._pos = np.clip(np.array(u0, dtype=float), self._lo, self._hi)
        self.env[:] = 0.0
        self._w_start = np.zeros(3)
        self._dt_last = 0.0
        if self.environment is not None and hasattr(self.environment, "reset"):
            self.environment.reset()

    def step(self, t: float, u: np.ndarray, dt: float) -> np.ndarray:
        du = np.clip(np.asarray(u, dtype=float) - self._pos, -self._rate * dt, self._rate * dt)
        self._pos = np.clip(self._pos + du, self._lo, self._hi)
        self.applied = np.asarray(self.damage.effective_u(t, self._pos, self.aircraft), dtype=float)
        if self.environment is not None:
            # (wind NED, its rate along the path, rotational gusts): rigid_body.ENV_NAMES 0-5 and 9-11; the
            # translational turbulence is part of the wind (ftgc_codegen.environment)
            w, wd, pqr = self.environment.environment(t, self.x, dt)
            # the plant holds env over the step: its navigation rates take the step's mean wind W + W' dt/2, so
            # the ground velocity stays continuous while the air-relative state absorbs W' (a start value there
            # moved the position with v_air(t') + W, off by W' (t' - t) inside every step)
            self._w_start = np.asarray(w, dtype=float).copy()
            self.env[0:3], self.env[3:6], self.env[9:12] = w + wd * (0.5 * dt), wd, pqr
            self._dt_last = float(dt)
        x = self._plant.step(self.x, self.applied, self.params(t), dt, self.substeps, self.env)
        if self._plant.status < 0:
            raise NonFiniteState(f"{self.model} plant: non-finite state at t = {t:.2f} s; the run is stopped")
        self.x = x.copy()
        return self.x


def wind_now(plant: Any) -> np.ndarray:
    """The wind at the plant's current state: ``wind_at_state`` where the plant tells it apart from the wind it flew
    the last step in (a plant that holds the wind over a step, as JSBSim's, has one value: ``wind_ned``)."""
    return plant.wind_at_state if hasattr(plant, "wind_at_state") else plant.wind_ned


@dataclass
class Binding:
    """How controller and plant are joined, by names (defaults: see the module docstring)."""

    measured: dict[str, str] = field(default_factory=dict)  # controller input -> plant state
    applied: dict[str, str] = field(default_factory=dict)  # controller input -> plant input (its applied position)
    commands: dict[str, str] = field(default_factory=dict)  # plant input -> controller output
    time_input: str | None = None
    # controller inputs fed the wind the plant reports (plant.wind_ned: what INS minus air data measure)
    wind_inputs: tuple[str, ...] = ()

    @staticmethod
    def by_name(controller: Any, plant: Any) -> Binding:
        ins, outs = list(controller.input_names), list(controller.output_names)
        b = Binding()
        b.measured = {n: n for n in plant.state_names if n in ins}
        b.applied = {f"{n}_applied": n for n in plant.input_names if f"{n}_applied" in ins}
        b.commands = {n: n for n in plant.input_names if n in outs}
        b.time_input = "t" if "t" in ins else None
        wind = ("wind_n_est", "wind_e_est", "wind_d_est")
        b.wind_inputs = wind if all(w in ins for w in wind) and hasattr(plant, "wind_ned") else ()
        if not b.commands:
            raise FtgcError(f"controller {getattr(controller, 'model', '?')} has no output named like an input of the "
                            f"plant ({', '.join(plant.input_names)}); give a Binding")
        return b


@dataclass
class Flight:
    """One flight: time, plant state, actuator commands and applied positions, controller outputs and telemetry."""

    t: np.ndarray
    x: np.ndarray
    u_cmd: np.ndarray
    u: np.ndarray
    out: np.ndarray
    tel: np.ndarray
    state_names: list[str]
    input_names: list[str]
    output_names: list[str]
    telemetry_names: list[str]
    status: np.ndarray
    wind: np.ndarray | None = None  # (N, 3) wind over the ground the plant flew each step in (NED), if it says
    stepping: str = "python"  # how it was flown: "python" or "c" (closed_loop_c)

    def state(self, name: str) -> np.ndarray:
        return self.x[:, self.state_names.index(name)]

    def applied(self, name: str) -> np.ndarray:
        return self.u[:, self.input_names.index(name)]

    def command(self, name: str) -> np.ndarray:
        return self.u_cmd[:, self.input_names.index(name)]

    def output(self, name: str) -> np.ndarray:
        return self.out[:, self.output_names.index(name)]

    def telemetry(self, name: str) -> np.ndarray:
        return self.tel[:, self.telemetry_names.index(name)]

    def total(self, field_name: str) -> np.ndarray:
        """A telemetry field summed over the loops (e.g. 'fallbacks')."""
        cols = [k for k, n in enumerate(self.telemetry_names) if n.endswith("." + field_name)]
        return self.tel[:, cols].sum(axis=1) if cols else np.zeros(len(self.t))


@dataclass(frozen=True)
class _Constant:
    """A constant configuration as a configure function (closed_loop_c holds it instead of calling it)."""

    values: Mapping[str, float]

    def __call__(self, t: float, x: np.ndarray) -> Mapping[str, float]:
        return self.values


def fly(controller: Any, plant: Plant, duration_s: float, *, x0: np.ndarray, u0: np.ndarray,
        inputs: Mapping[str, float] | None = None, schedule: Callable[[float, dict], None] | None = None,
        binding: Binding | None = None, sensors: Callable[[np.ndarray], np.ndarray] | None = None,
        actuators: Any = None, perturb: Callable[[float, np.ndarray], np.ndarray] | None = None,
        stop: Callable[[float, np.ndarray], bool] | None = None, dt: float | None = None,
        configure: Callable[[float, np.ndarray], Mapping[str, float]] | Mapping[str, float] | None = None,
        disturbances: Any = None, air_data: Any = None,
        reset: bool = True, stepping: str = "auto") -> Flight:
    """Fly ``controller`` (a loaded generated controller) against ``plant`` for ``duration_s`` seconds.

    inputs: constant controller inputs by name (operating point, commands, mode flags, damage estimates);
    schedule(t, cmd): sets time-varying inputs by name into ``cmd`` each step; sensors(x) -> measured state;
    actuators: an object with reset(u0) and step(u_cmd) -> u (lag, delay); perturb(t, x) -> x (state jumps);
    stop(t, x) -> True ends the run after logging that step (``StateBelow("h", 0.0)`` declares the common one, which
    the C-stepped loop checks without a Python call per step). dt defaults to the controller's period.
    configure(t, x) -> {plant input: command} commands plant inputs the controller does not (flaps, gear,
    speedbrake: scenario events); they hold their last value between calls. A mapping instead of a function is a
    constant configuration, set at every step.
    disturbances: an ftgc_codegen.environment.Disturbances (sensors, actuators, state jumps; and the environment of
    an AircraftPlant that has none), used where sensors/actuators/perturb are not given.
    air_data: None, or an object with reset() and apply(x_measured, wind) -> (x, wind_estimate)
    (environment.InertialSmoothing): what the controller is given as its air data and its wind_*_est inputs, from
    the measured state and the wind at the plant's state; stepped in Python.
    stepping: "auto" steps the loop in C (ftgc_codegen.closed_loop_c, the same results bit for bit) when the plant is
    the generated AircraftPlant and no sensor, actuator or wind model needs Python each step, else in Python;
    "python" or "c" force one (an error if C cannot).
    """
    if stepping not in ("auto", "python", "c"):
        raise FtgcError(f"stepping must be 'auto', 'python' or 'c', got {stepping!r}")
    if disturbances is not None and getattr(disturbances, "active", True):
        sensors = sensors or disturbances.measure
        actuators = actuators or disturbances.actuators
        perturb = perturb or disturbances.perturb
        if getattr(plant, "environment", False) is None:  # a plant that takes an environment and has none
            plant.environment = disturbances
    dt = float(controller.dt if dt is None else dt)
    if not (np.isfinite(duration_s) and duration_s > 0):
        raise FtgcError(f"duration must be a finite number > 0 s, got {duration_s}")
    b = binding or Binding.by_name(controller, plant)
    names_in = list(controller.input_names)
    idx = {n: k for k, n in enumerate(names_in)}
    for n in list(b.measured) + list(b.applied) + ([b.time_input] if b.time_input else []):
        if n not in idx:
            raise FtgcError(f"binding names controller input '{n}', which controller {controller.model} does not have")
    s_idx = {n: k for k, n in enumerate(plant.state_names)}
    u_idx = {n: k for k, n in enumerate(plant.input_names)}
    if isinstance(stop, StateBelow):
        stop = stop.bind(list(plant.state_names))
    if isinstance(configure, Mapping):
        for name in configure:
            if name not in u_idx:
                raise FtgcError(f"configure names '{name}', which is not an input of the plant "
                                f"({', '.join(plant.input_names)})")
        const_conf = {name: float(v) for name, v in configure.items()}
        configure = _Constant(const_conf)
    o_idx = {n: k for k, n in enumerate(controller.output_names)}
    meas_c = np.array([idx[c] for c in b.measured], dtype=int)
    meas_s = np.array([s_idx[s] for s in b.measured.values()], dtype=int)
    app_c = np.array([idx[c] for c in b.applied], dtype=int)
    app_u = np.array([u_idx[u] for u in b.applied.values()], dtype=int)
    cmd_u = np.array([u_idx[u] for u in b.commands], dtype=int)
    cmd_o = np.array([o_idx[o] for o in b.commands.values()], dtype=int)
    t_in = idx[b.time_input] if b.time_input else None
    wind_in = np.array([idx[w] for w in b.wind_inputs], dtype=int)

    if reset:
        controller.reset()
    buf = controller.buffer_in
    for n, v in (inputs or {}).items():
        if n not in idx:
            raise FtgcError(f"controller {controller.model} has no input '{n}'; inputs: {', '.join(names_in)}")
        buf[idx[n]] = v
    if hasattr(controller, "ready"):  # a required input never set is an error, not a silent NaN or zero
        controller.ready(list(b.measured) + list(b.applied) + ([b.time_input] if b.time_input else [])
                         + list(b.wind_inputs))
    x = np.array(x0, dtype=float)
    u0 = np.array(u0, dtype=float)
    plant.reset(x, u0)
    if air_data is not None:
        air_data.reset()
    if actuators is not None:
        actuators.reset(u0)
    u_cmd = u0.copy()
    applied = u0.copy()
    n = int(round(duration_s / dt))
    nx, nu = len(plant.state_names), len(plant.input_names)
    n_out = len(controller.output_names)
    tel_names = list(controller.telemetry_names)
    T = np.zeros(n + 1)
    X = np.zeros((n + 1, nx))
    UC = np.zeros((n + 1, nu))
    UA = np.zeros((n + 1, nu))
    OUT = np.zeros((n + 1, n_out))
    TEL = np.zeros((n + 1, len(tel_names)))
    ST = np.zeros(n + 1)
    WIND = np.zeros((n + 1, 3)) if hasattr(plant, "wind_ned") else None
    if stepping != "python":
        from . import closed_loop_c

        why = "air-data smoothing is stepped in Python" if air_data is not None else \
            closed_loop_c.unsupported(controller, plant, sensors, actuators, AircraftPlant)
        if why is None:
            k_end = closed_loop_c.run(controller, plant, n=n, dt=dt, x=x, applied=applied, u_cmd=u_cmd,
                                      meas_c=meas_c, meas_s=meas_s, app_c=app_c, app_u=app_u, t_in=t_in,
                                      wind_in=wind_in, cmd_u=cmd_u, cmd_o=cmd_o, idx=idx, u_idx=u_idx,
                                      perturb=perturb, schedule=schedule,
                                      configure=None if isinstance(configure, _Constant) else configure,
                                      stop=stop,
                                      logs=dict(t=T, x=X, u_cmd=UC, u=UA, out=OUT, tel=TEL, status=ST, wind=WIND),
                                      nonfinite=NonFiniteState,
                                      configure_const=configure.values if isinstance(configure, _Constant) else None,
                                      stop_below=(stop.index, stop.value) if isinstance(stop, StateBelow) else None)
            e = k_end + 1
            return Flight(T[:e], X[:e], UC[:e], UA[:e], OUT[:e], TEL[:e], list(plant.state_names),
                          list(plant.input_names), list(controller.output_names), tel_names, ST[:e],
                          None if WIND is None else WIND[:e], stepping="c")
        if stepping == "c":
            raise FtgcError(f"this flight cannot be stepped in C: {why}")
    cmd: dict[str, float] = {}
    k_end = n
    for k in range(n + 1):
        t = k * dt
        if perturb is not None:
            x = perturb(t, x)
            if hasattr(plant, "x"):
                plant.x = x.copy()
        xm = sensors(x) if sensors is not None else x
        w_est = None
        if air_data is not None:
            xm, w_est = air_data.apply(xm, wind_now(plant))
        buf[meas_c] = xm[meas_s]
        buf[app_c] = applied[app_u]
        if t_in is not None:
            buf[t_in] = t
        if wind_in.size:
            buf[wind_in] = wind_now(plant) if w_est is None else w_est
        if schedule is not None:
            cmd.clear()
            schedule(t, cmd)
            for name, v in cmd.items():
                buf[idx[name]] = v
        ST[k] = controller.step_buffer()
        out = controller.outputs
        u_cmd[cmd_u] = out[cmd_o]
        if configure is not None:
            for name, v in configure(t, x).items():
                if name not in u_idx:
                    raise FtgcError(f"configure names '{name}', which is not an input of the plant "
                                    f"({', '.join(plant.input_names)})")
                u_cmd[u_idx[name]] = v
        u_act = actuators.step(u_cmd) if actuators is not None else u_cmd
        T[k] = t
        X[k] = x
        UC[k] = u_cmd
        OUT[k] = out
        TEL[k] = controller.telemetry_vector
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(out))):
            raise NonFiniteState(f"{controller.model} closed loop: non-finite state or output at t = {t:.2f} s "
                                 f"(state {np.array2string(x, precision=3)}); the run is stopped")
        if stop is not None and stop(t, x):
            UA[k] = applied
            k_end = k
            break
        if k < n:
            x = plant.step(t, u_act, dt)
            applied = np.asarray(getattr(plant, "applied", u_act), dtype=float)
        UA[k] = applied
        if WIND is not None:
            WIND[k] = plant.wind_ned
    e = k_end + 1
    return Flight(T[:e], X[:e], UC[:e], UA[:e], OUT[:e], TEL[:e], list(plant.state_names), list(plant.input_names),
                  list(controller.output_names), tel_names, ST[:e], None if WIND is None else WIND[:e])
