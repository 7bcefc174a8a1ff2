"""Load a generated controller and step it: one foreign call per control step on preallocated buffers (SPEC §5).

    from ftgc_codegen import load_controller
    ctrl = load_controller("ref_scalar")
    u = ctrl.step([0.5])

The loader refuses a generated folder whose files differ from manifest.json, a folder that is stale against
models/ and templates/ (unless allow_stale=True), and a library whose compiled-in source hash differs.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from .build import compile_library, generated_dir
from .errors import FtgcError, ManifestMismatch
from .manifest import input_hash, read_manifest, verify_files
from .named import NamedController, NamedPlant


class GeneratedController(NamedController):
    """A loaded controller. step() copies the inputs into a preallocated buffer and makes one ctypes call; the
    named API (set_inputs, step_named, output, telemetry, ftgc_codegen/named.py) works on the same buffers."""

    def __init__(self, model: str, library: Path, manifest: dict) -> None:
        self.model = model
        self.library = library
        self.manifest = manifest
        lay = manifest["layout"]
        self.input_names: list[str] = lay["inputs"]
        self.output_names: list[str] = lay["outputs"]
        self.telemetry_names: list[str] = lay["telemetry"]
        self.loops: list[dict] = lay["loops"]
        self.dt: float = lay["dt"]
        self._lib = ctypes.CDLL(str(library))
        sh = getattr(self._lib, f"{model}_source_hash")
        sh.restype = ctypes.c_char_p
        if sh().decode() != manifest["source_hash"]:
            raise ManifestMismatch(f"{library} was built from other sources than generated/{model} "
                                   f"(hash {sh().decode()[:12]} vs {manifest['source_hash'][:12]}); rebuild it")
        size = getattr(self._lib, f"{model}_ws_size")
        size.restype = ctypes.c_long
        self._ws = np.zeros((size() + 7) // 8 + 1, dtype=np.float64)  # 8-byte aligned workspace
        self.n_in = len(self.input_names)
        self.n_out = len(self.output_names)
        self._in = np.zeros(self.n_in)
        self._out = np.zeros(self.n_out + len(self.telemetry_names))
        self._init_named()  # declared defaults into the input buffer, NaN where required
        self._init = getattr(self._lib, f"{model}_init")
        self._init.argtypes = [ctypes.c_void_p]
        self._init.restype = None
        self._step = getattr(self._lib, f"{model}_step")
        self._step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
        self._step.restype = ctypes.c_int
        self._gain = getattr(self._lib, f"{model}_gain")
        self._gain.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p]
        self._gain.restype = ctypes.c_int
        self.state_names: list[str] = lay.get("controller_states", [])
        self._xc = np.zeros(max(1, len(self.state_names)))
        self._get_states = getattr(self._lib, f"{model}_states")
        self._get_states.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        self._set_states = getattr(self._lib, f"{model}_set_states")
        self._set_states.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        self.dynamic_state_names: list[str] = lay.get("dynamic_state", [])
        self._dyn = np.zeros(max(1, len(self.dynamic_state_names)))
        self._get_dyn = getattr(self._lib, f"{model}_get_dyn")
        self._get_dyn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        self._set_dyn = getattr(self._lib, f"{model}_set_dyn")
        self._set_dyn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        # Pointers taken once: the per-step call passes these pre-built c_void_p objects.
        self._args = (ctypes.c_void_p(self._ws.ctypes.data), ctypes.c_void_p(self._in.ctypes.data),
                      ctypes.c_void_p(self._out.ctypes.data))
        self.status = 0
        self.reset()

    def reset(self) -> None:
        """Zero the workspace: cold Riccati start, integrators at zero."""
        self._init(self._args[0])

    def step(self, inputs) -> np.ndarray:
        """One control step. Returns a view of the outputs (copy it if you keep it across steps)."""
        if len(inputs) != self.n_in:
            raise FtgcError(f"controller {self.model} takes {self.n_in} inputs ({', '.join(self.input_names)}), "
                            f"got {len(inputs)}")
        self._in[:] = inputs
        self.status = self._step(*self._args)
        return self._out[: self.n_out]

    @property
    def buffer_in(self) -> np.ndarray:
        """The input buffer: write into it and call step_buffer() to skip the copy."""
        return self._in

    def step_buffer(self) -> int:
        self.status = self._step(*self._args)
        return self.status

    @property
    def outputs(self) -> np.ndarray:
        return self._out[: self.n_out]

    @property
    def telemetry_vector(self) -> np.ndarray:
        """The telemetry of the last step in ``telemetry_names`` order (a view: copy it to keep it)."""
        return self._out[self.n_out:]

    @property
    def telemetry(self) -> dict[str, float]:
        return dict(zip(self.telemetry_names, self._out[self.n_out:].tolist()))

    @property
    def states(self) -> np.ndarray:
        """The controller states x_c (e.g. reference model and adaptive gains), a copy."""
        self._get_states(self._args[0], ctypes.c_void_p(self._xc.ctypes.data))
        return self._xc[: len(self.state_names)].copy()

    @states.setter
    def states(self, values) -> None:
        self._xc[: len(self.state_names)] = values
        self._set_states(self._args[0], ctypes.c_void_p(self._xc.ctypes.data))

    @property
    def dynamic_state(self) -> np.ndarray:
        """The controller's dynamic state (``dynamic_state_names``: integral states, previous outputs, x_c), a copy."""
        self._get_dyn(self._args[0], ctypes.c_void_p(self._dyn.ctypes.data))
        return self._dyn[: len(self.dynamic_state_names)].copy()

    @dynamic_state.setter
    def dynamic_state(self, values) -> None:
        v = np.asarray(values, dtype=float)
        if v.shape != (len(self.dynamic_state_names),):
            raise FtgcError(f"controller {self.model} has {len(self.dynamic_state_names)} dynamic states "
                            f"({', '.join(self.dynamic_state_names)}), got shape {v.shape}")
        self._dyn[: v.size] = v
        self._set_dyn(self._args[0], ctypes.c_void_p(self._dyn.ctypes.data))

    def save(self) -> np.ndarray:
        """A copy of the whole workspace (warm-start data included), for restore()."""
        return self._ws.copy()

    def restore(self, ws: np.ndarray) -> None:
        self._ws[:] = ws

    def gain(self, loop: int | str = 0) -> np.ndarray:
        """The last valid gain K (m x n_aug) of a loop; an error while the loop has none (no step yet, or every
        solve so far rejected), never zeros."""
        names = [lp["loop"] for lp in self.loops]
        if not isinstance(loop, int) and loop not in names:
            raise FtgcError(f"controller {self.model} has no loop {loop!r}; loops: {', '.join(names)}")
        k = loop if isinstance(loop, int) else names.index(loop)
        if not 0 <= k < len(self.loops):
            raise FtgcError(f"controller {self.model} has no loop {loop}")
        lay = self.loops[k]
        K = np.zeros(lay["m"] * lay["n_aug"])
        n = self._gain(self._args[0], k, ctypes.c_void_p(K.ctypes.data))
        if n == 0:
            raise FtgcError(f"controller {self.model}: loop '{names[k]}' has no gain yet (no step taken since "
                            f"load/reset, or every Riccati solve so far was rejected; see telemetry "
                            f"'{names[k]}.fallbacks')")
        if n < 0:
            raise FtgcError(f"controller {self.model} has no loop {loop}")
        return K.reshape((lay["m"], lay["n_aug"]), order="F")


class GeneratedPlant(NamedPlant):
    """The generated plant: step() integrates n_sub RK4 steps in C with one foreign call; state_vector,
    input_vector, param_vector build its vectors from names (ftgc_codegen/named.py)."""

    def __init__(self, model: str, library: Path, manifest: dict, runtime_values: dict[str, np.ndarray]) -> None:
        info = manifest["layout"]["plant"]
        self.model = model
        self.state_names: list[str] = info["states"]
        self.input_names: list[str] = info["inputs"]
        self.param_names: list[str] = info["params"]
        self.param_defaults = np.array(info["param_defaults"])
        self._init_named_plant(manifest)
        self._lib = ctypes.CDLL(str(library))
        sh = getattr(self._lib, f"{model}_plant_source_hash")
        sh.restype = ctypes.c_char_p
        if sh().decode() != manifest["source_hash"]:
            raise ManifestMismatch(f"{library} was built from other sources than generated/{model}; rebuild it")
        size = getattr(self._lib, f"{model}_plant_ws_size")
        size.restype = ctypes.c_long
        self._ws = np.zeros((size() + 7) // 8 + 1)
        self.x = np.zeros(12)
        self.u = np.zeros(len(self.input_names))
        self.p = self.param_defaults.copy()
        self.env_names: list[str] = info.get("environment", [])
        self.env = np.zeros(len(self.env_names))  # still air unless set (rigid_body.ENV_NAMES)
        self._xdot = np.zeros(12)
        missing = [r for r in info["runtime"] if r not in runtime_values]
        if missing:
            raise FtgcError(f"plant {model} needs run-time input(s) {missing} (e.g. the GTM tables)")
        self._rt = [np.ascontiguousarray(runtime_values[r], dtype=float) for r in info["runtime"]]
        vp = ctypes.c_void_p
        self._stepf = getattr(self._lib, f"{model}_plant_step")
        self._stepf.argtypes = [vp] * (5 + len(self._rt)) + [ctypes.c_double, ctypes.c_int, vp]
        self._stepf.restype = ctypes.c_int
        self._ff = getattr(self._lib, f"{model}_plant_f")
        self._ff.argtypes = [vp] * (6 + len(self._rt))
        self._ff.restype = ctypes.c_int
        ptr = [vp(a.ctypes.data) for a in (self._ws, self.x, self.u, self.p, self.env)]
        rts = [vp(a.ctypes.data) for a in self._rt]
        self._args_head = (*ptr, *rts)
        self._x_ptr = ptr[1]
        self._xdot_ptr = vp(self._xdot.ctypes.data)
        self.status = 0

    def step(self, x, u, p, dt: float, n_sub: int = 1, env=None) -> np.ndarray:
        """Integrate from x over dt with u, p and the environment held (ZOH); returns the new state (a view, copy
        to keep). env: the ENV_NAMES vector (wind, its rate, gusts); None keeps the last one set (still air)."""
        self.x[:] = x
        self.u[:] = u
        self.p[:] = p
        if env is not None:
            self.env[:] = env
        self.status = self._stepf(*self._args_head, dt, n_sub, self._x_ptr)
        return self.x

    def f(self, x, u, p, env=None) -> np.ndarray:
        self.x[:] = x
        self.u[:] = u
        self.p[:] = p
        if env is not None:
            self.env[:] = env
        self.status = self._ff(*self._args_head, self._xdot_ptr)
        return self._xdot


def _checked_manifest(model: str, allow_stale: bool) -> dict:
    folder = generated_dir(model)
    if not folder.exists():
        raise FtgcError(f"generated/{model} does not exist; run `ftgc-gen build {model}`")
    doc = read_manifest(folder)
    verify_files(folder, doc)
    if not allow_stale and doc["source_hash"] != input_hash(model):
        raise ManifestMismatch(f"generated/{model} is stale: models/{model}, templates/ or the generator changed "
                               f"since it was generated; run `ftgc-gen build {model}`")
    return doc


def load_controller(model: str, allow_stale: bool = False, extra_flags: list[str] | None = None) -> GeneratedController:
    doc = _checked_manifest(model, allow_stale)
    if not doc["layout"].get("controller"):
        raise FtgcError(f"model '{model}' has no controller (no loops); its generated code is the plant only")
    lib, _ = compile_library(model, extra_flags)
    return GeneratedController(model, lib, doc)


def load_plant(model: str, runtime_values: dict[str, np.ndarray] | None = None, allow_stale: bool = False,
               extra_flags: list[str] | None = None) -> GeneratedPlant:
    """Load the generated plant of a model (f and the RK4 step). runtime_values: e.g. {"tables": ...} for GTM."""
    doc = _checked_manifest(model, allow_stale)
    if not doc["layout"].get("plant"):
        raise FtgcError(f"model '{model}' has no plant in its generated code")
    lib, _ = compile_library(model, extra_flags)
    return GeneratedPlant(model, lib, doc, runtime_values or {})
