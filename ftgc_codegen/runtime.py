"""Load a generated controller and step it: one foreign call per control step on preallocated buffers (SPEC §5).

    from ftgc_codegen import load_controller
    ctrl = load_controller("ref_scalar")
    u = ctrl.step([0.5])

Nothing on disk is trusted by name. The loader refuses a generated folder whose files differ from manifest.json,
a manifest whose layout is not the one the hashed sources were generated with, a folder that is stale against
models/ and templates/ (unless allow_stale=True), a library whose bytes are not its build record's (checked before
it is opened: a truncated, empty or foreign file never runs), and, once loaded, a library whose own
self-description (<model>_describe: counts and layout hash) or compiled-in source hash differs from the manifest.
Loading holds the model's build lock (build.model_lock), so a concurrent `ftgc-gen build --force` is waited for.

Threads: a controller or plant object may be shared between threads. Every call that touches its buffers or its
workspace (step, step_buffer, reset, states, gain, telemetry, plant step and f) holds the object's lock, and step()
returns a copy of the outputs taken under it, so no thread ever reads another's result. Calls are serialised, not
parallel: the workspace is the controller's state (warm Riccati start, integrators), and stepping one controller
from several threads interleaves their inputs into one flight. For parallel flights load one object per thread.
buffer_in / outputs (the zero-copy path) are one shared buffer: use them from one thread at a time.
"""

from __future__ import annotations

import ctypes
import threading
from pathlib import Path

import numpy as np

from .build import check_model_name, compile_library, generated_dir, model_lock, verified_library
from .errors import FtgcError, ManifestMismatch
from .manifest import input_hash, layout_hash, read_manifest, verify_files
from .named import NamedController, NamedPlant


def _vector(values: object, n: int, what: str) -> np.ndarray | list:
    """``values`` as n real numbers (a float64 array is passed through); complex, text, booleans and other shapes
    are refused instead of converted."""
    if isinstance(values, np.ndarray) and values.dtype == np.float64 and values.shape == (n,):
        return values
    if isinstance(values, (str, bytes)):
        raise FtgcError(f"{what} takes {n} numbers, got text {values[:40]!r}")
    try:
        a = np.asarray(values)
    except (ValueError, TypeError):
        raise FtgcError(f"{what} takes {n} numbers, got {type(values).__name__}") from None
    if a.dtype.kind not in "fiu":
        kind = {"c": "complex numbers", "b": "booleans", "U": "text", "S": "text"}.get(a.dtype.kind,
                                                                                    f"{a.dtype} values")
        raise FtgcError(f"{what} takes {n} real numbers, got {kind}")
    if a.shape != (n,):
        raise FtgcError(f"{what} takes {n} numbers, got shape {a.shape}")
    return a


def _describe(lib: ctypes.CDLL, fn: str, n: int) -> tuple[str, list[int]]:
    f = getattr(lib, fn, None)
    if f is None:
        return "", []
    f.argtypes = [ctypes.c_void_p]
    f.restype = ctypes.c_char_p
    counts = (ctypes.c_int * n)()
    h = f(counts)
    return (h or b"").decode(errors="replace"), list(counts)


def _check_self_description(library: Path, model: str, manifest: dict, got: tuple[str, list[int]],
                            want: list[int], what: str) -> None:
    """The loaded library's own counts and layout hash equal the manifest's: buffers sized from the manifest fit."""
    h, counts = got
    if h != layout_hash(manifest["layout"]) or counts != want:
        raise ManifestMismatch(f"{library} describes another {what} (counts {counts}, layout {h[:12] or 'none'}) than "
                               f"generated/{model}/manifest.json (counts {want}); run `ftgc-gen build {model}`")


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
        _check_self_description(library, model, manifest, _describe(self._lib, f"{model}_describe", 5),
                                [len(self.input_names), len(self.output_names), len(self.telemetry_names),
                                 len(lay.get("controller_states", [])), len(self.loops)], "controller")
        self._lock = threading.Lock()
        size = getattr(self._lib, f"{model}_ws_size")
        size.restype = ctypes.c_long
        self._ws = np.zeros((size() + 7) // 8 + 1, dtype=np.float64)  # 8-byte aligned workspace
        self.n_in = len(self.input_names)
        self.n_out = len(self.output_names)
        self._label = f"controller {model} ({', '.join(self.input_names)})"  # for step()'s messages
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
        with self._lock:
            self._init(self._args[0])

    def step(self, inputs) -> np.ndarray:
        """One control step. Returns the outputs (a copy: safe to keep, and to use from several threads)."""
        a = _vector(inputs, self.n_in, self._label)
        with self._lock:
            self._in[:] = a
            self.status = self._step(*self._args)
            return self._out[: self.n_out].copy()

    @property
    def buffer_in(self) -> np.ndarray:
        """The input buffer: write into it and call step_buffer() to skip the copy (one thread at a time)."""
        return self._in

    def step_buffer(self) -> int:
        with self._lock:
            self.status = self._step(*self._args)
            return self.status

    @property
    def outputs(self) -> np.ndarray:
        """A view of the last step's outputs (the zero-copy path: one thread at a time)."""
        return self._out[: self.n_out]

    @property
    def telemetry_vector(self) -> np.ndarray:
        """The telemetry of the last step in ``telemetry_names`` order (a view: copy it to keep it)."""
        return self._out[self.n_out:]

    @property
    def telemetry(self) -> dict[str, float]:
        with self._lock:
            return dict(zip(self.telemetry_names, self._out[self.n_out:].tolist()))

    @property
    def states(self) -> np.ndarray:
        """The controller states x_c (e.g. reference model and adaptive gains), a copy."""
        with self._lock:
            self._get_states(self._args[0], ctypes.c_void_p(self._xc.ctypes.data))
            return self._xc[: len(self.state_names)].copy()

    @states.setter
    def states(self, values) -> None:
        a = _vector(values, len(self.state_names), f"controller {self.model} states")
        with self._lock:
            self._xc[: len(self.state_names)] = a
            self._set_states(self._args[0], ctypes.c_void_p(self._xc.ctypes.data))

    @property
    def dynamic_state(self) -> np.ndarray:
        """The controller's dynamic state (``dynamic_state_names``: integral states, previous outputs, x_c), a copy."""
        with self._lock:
            self._get_dyn(self._args[0], ctypes.c_void_p(self._dyn.ctypes.data))
            return self._dyn[: len(self.dynamic_state_names)].copy()

    @dynamic_state.setter
    def dynamic_state(self, values) -> None:
        v = _vector(values, len(self.dynamic_state_names),
                    f"controller {self.model} dynamic state ({', '.join(self.dynamic_state_names)})")
        with self._lock:
            self._dyn[: v.size] = v
            self._set_dyn(self._args[0], ctypes.c_void_p(self._dyn.ctypes.data))

    def save(self) -> np.ndarray:
        """A copy of the whole workspace (warm-start data included), for restore()."""
        with self._lock:
            return self._ws.copy()

    def restore(self, ws: np.ndarray) -> None:
        """Put back a workspace save() returned (of this controller: same size, real numbers)."""
        a = _vector(ws, self._ws.size, f"controller {self.model} workspace")
        with self._lock:
            self._ws[:] = a

    def gain(self, loop: int | str = 0) -> np.ndarray:
        """The last valid gain K (m x n_aug) of a loop; an error while the loop has none (no step yet, or every
        solve so far rejected), never zeros."""
        names = [lp["loop"] for lp in self.loops]
        if isinstance(loop, str) and loop in names:
            k = names.index(loop)
        elif isinstance(loop, (int, np.integer)) and not isinstance(loop, bool) and 0 <= loop < len(names):
            k = int(loop)
        else:
            raise FtgcError(f"controller {self.model} has no loop {loop!r}; loops: {', '.join(names)} "
                            f"(or their index 0..{len(names) - 1})")
        lay = self.loops[k]
        K = np.zeros(lay["m"] * lay["n_aug"])
        with self._lock:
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
        _check_self_description(library, model, manifest, _describe(self._lib, f"{model}_plant_describe", 4),
                                [len(self.state_names), len(self.input_names), len(self.param_names),
                                 len(info["runtime"])], "plant")
        if len(self.state_names) != 12:
            raise ManifestMismatch(f"{library}: a plant has 12 states, the manifest lists {len(self.state_names)}")
        self._lock = threading.Lock()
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
        self._rt = []
        for r, n in zip(info["runtime"], info.get("runtime_sizes", [None] * len(info["runtime"]))):
            a = np.asarray(runtime_values[r])
            if a.dtype.kind not in "fiu" or a.size != n:
                raise FtgcError(f"plant {model}: run-time input {r!r} must be {n} real numbers, "
                                f"got {a.size} {a.dtype} values")
            self._rt.append(np.ascontiguousarray(a, dtype=float).ravel())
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

    def _set(self, x, u, p, env) -> None:
        self.x[:] = _vector(x, 12, f"plant {self.model} state")
        self.u[:] = _vector(u, len(self.input_names), f"plant {self.model} inputs ({', '.join(self.input_names)})")
        self.p[:] = _vector(p, len(self.param_names), f"plant {self.model} parameters ({', '.join(self.param_names)})")
        if env is not None:
            self.env[:] = _vector(env, len(self.env_names), f"plant {self.model} environment "
                                                            f"({', '.join(self.env_names)})")

    def step(self, x, u, p, dt: float, n_sub: int = 1, env=None) -> np.ndarray:
        """Integrate from x over dt with u, p and the environment held (ZOH); returns the new state (a copy).
        env: the ENV_NAMES vector (wind, its rate, gusts); None keeps the last one set (still air)."""
        if not (isinstance(n_sub, (int, np.integer)) and not isinstance(n_sub, bool) and 1 <= n_sub <= 10_000):
            raise FtgcError(f"plant {self.model}: n_sub must be a whole number of sub-steps in 1..10000, got {n_sub!r}")
        if not (isinstance(dt, (int, float, np.integer, np.floating)) and not isinstance(dt, bool)):
            raise FtgcError(f"plant {self.model}: dt must be a number of seconds, got {dt!r}")
        with self._lock:
            self._set(x, u, p, env)
            self.status = self._stepf(*self._args_head, float(dt), int(n_sub), self._x_ptr)
            return self.x.copy()

    def f(self, x, u, p, env=None) -> np.ndarray:
        """x_dot = f(x, u, p, env) (a copy)."""
        with self._lock:
            self._set(x, u, p, env)
            self.status = self._ff(*self._args_head, self._xdot_ptr)
            return self._xdot.copy()


def _checked_manifest(model: str, allow_stale: bool) -> dict:
    folder = generated_dir(model)
    if not folder.is_dir():
        raise FtgcError(f"generated/{model} does not exist; run `ftgc-gen build {model}`")
    doc = read_manifest(folder)
    verify_files(folder, doc)  # every file's hash, and the layout against the hashed headers
    if not allow_stale and doc["source_hash"] != input_hash(model):
        raise ManifestMismatch(f"generated/{model} is stale: models/{model}, templates/ or the generator changed "
                               f"since it was generated; run `ftgc-gen build {model}`")
    return doc


def _library(model: str, doc: dict, extra_flags: list[str] | None) -> Path:
    """Compile if there is no library yet; an existing file that is not its build record's is refused, not run."""
    from .build import library_path

    if not library_path(model, doc, extra_flags).exists():
        compile_library(model, extra_flags)
    return verified_library(model, doc, extra_flags)


def load_controller(model: str, allow_stale: bool = False, extra_flags: list[str] | None = None) -> GeneratedController:
    with model_lock(check_model_name(model)):
        doc = _checked_manifest(model, allow_stale)
        if not doc["layout"].get("controller"):
            raise FtgcError(f"model '{model}' has no controller (no loops); its generated code is the plant only")
        return GeneratedController(model, _library(model, doc, extra_flags), doc)


def load_plant(model: str, runtime_values: dict[str, np.ndarray] | None = None, allow_stale: bool = False,
               extra_flags: list[str] | None = None) -> GeneratedPlant:
    """Load the generated plant of a model (f and the RK4 step). runtime_values: e.g. {"tables": ...} for GTM."""
    with model_lock(check_model_name(model)):
        doc = _checked_manifest(model, allow_stale)
        if not doc["layout"].get("plant"):
            raise FtgcError(f"model '{model}' has no plant in its generated code")
        return GeneratedPlant(model, _library(model, doc, extra_flags), doc, runtime_values or {})
