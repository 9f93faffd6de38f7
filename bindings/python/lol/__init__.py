"""lol: the Lieb-Robinson locality loss, from Python, through lol's C ABI (ctypes; no compiled
extension). NumPy entry points live here; PyTorch ones in ``lol.torch``.

Arrays are float32 (B, C, H, W) in NCHW (default) or NHWC (``layout="nhwc"``); the static mask is
(H, W); radius and sigma have one entry per sample. Options are keyword arguments named as in
DESIGN.md: ``value_lo``, ``value_hi``, ``gradient_operator`` ("sobel" | "central"),
``edge_threshold``, ``cone_sharpness``, ``sigma_gate``, ``lam`` (lambda), ``reduction``
("mean" | "sum"), ``num_threads``, ``check_finite``. A library failure raises ``lol.LolError``
carrying the library's message.
"""

import ctypes
import numbers

import numpy as np

from . import _library

__all__ = ["LolError", "loss", "edges", "dilate", "light_cone_radius", "MaskEstimator",
           "RadiusHistogram", "version", "simd_target"]

_lib = _library.declare(_library.load())

_STATUS_NAMES = {1: "invalid argument", 2: "bad shape", 3: "non-finite input",
                 4: "out of memory", 5: "internal error"}


class LolError(RuntimeError):
    """A status from the library, with its message (lol_last_error)."""

    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


def _check(status):
    if status != 0:
        raise LolError(status, _lib.lol_last_error().decode("utf-8", "replace"))


def _by_address(name, *argtypes):
    """The library's function `name` once more, declared with these argument types: arrays as
    addresses (ints), structs by reference. A call then makes no ctypes pointer objects (a few
    microseconds each against tens for the library's work on a small frame)."""
    function = _lib._FuncPtr((name, _lib))
    function.restype = ctypes.c_int
    function.argtypes = argtypes
    return function


_OPTIONS = ctypes.POINTER(_library.Options)
_SHAPE = ctypes.POINTER(_library.Shape)
_ADDRESS = ctypes.c_void_p
# lol.edges and lol.dilate on these, with the option struct from the cache, against the ctypes
# pointers they made before (both versions in one process, medians of 2000 interleaved calls):
# lol.edges took 0.76x on a (1, 3, 64, 64) frame and 0.63x on (1, 1, 16, 16), lol.dilate
# 0.83-0.90x and 0.75x.
_edges_by_address = _by_address("lol_edges", _OPTIONS, _SHAPE, _ADDRESS, _ADDRESS)
_dilate_by_address = _by_address("lol_dilate", _SHAPE, _ADDRESS, ctypes.c_int32, _ADDRESS)
_loss_by_address = _by_address("lol_loss", _OPTIONS, _SHAPE, *[_ADDRESS] * 9)
_light_cone_radius_by_address = _by_address(
    "lol_light_cone_radius", _OPTIONS, ctypes.POINTER(_library.RadiusOptions), _SHAPE,
    *[_ADDRESS] * 4)


def version():
    return _lib.lol_version_string().decode()


def simd_target():
    return _lib.lol_simd_target().decode()


_LAYOUTS = {"nchw": 0, "nhwc": 1}
_OPERATORS = {"sobel": 0, "central": 1}
_REDUCTIONS = {"mean": 0, "sum": 1}
_OPTION_NAMES = ("value_lo", "value_hi", "gradient_operator", "edge_threshold", "cone_sharpness",
                 "sigma_gate", "lam", "reduction", "num_threads", "check_finite")


def _integer(value, name, bits=32):
    """value as a Python int if it is an integer (not a bool) that fits a signed `bits`-bit C
    field, else TypeError/ValueError naming it: ctypes and numpy would wrap it silently."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an int, not {type(value).__name__}")
    value = int(value)
    if not -2**(bits - 1) <= value < 2**(bits - 1):
        raise ValueError(f"{name} = {value} does not fit in int{bits}")
    return value


def _integers(values, name):
    """A 1-d array of integers as a contiguous int32 array, or TypeError/ValueError naming it."""
    array = np.atleast_1d(np.asarray(values))
    if array.size == 0 and array.ndim == 1:
        return np.empty(0, np.int32)  # [] is float64 to numpy: no values, nothing to refuse
    if array.dtype.kind not in "iu":
        raise TypeError(f"{name} must hold integers, not {array.dtype}")
    if array.size and (array.min() < -2**31 or array.max() >= 2**31):
        raise ValueError(f"{name} entries must fit in int32 (found {array.min()} .. {array.max()})")
    return np.ascontiguousarray(array, dtype=np.int32)


def _options(**kwargs):
    o = _library.Options()
    _lib.lol_options_default(ctypes.byref(o))
    for name, value in kwargs.items():
        if name not in _OPTION_NAMES:
            raise TypeError(f"unknown option {name!r}; the options are {', '.join(_OPTION_NAMES)}")
        if name == "gradient_operator":
            if value not in _OPERATORS:
                raise ValueError(f"gradient_operator must be 'sobel' or 'central', not {value!r}")
            o.gradient_operator = _OPERATORS[value]
        elif name == "reduction":
            if value not in _REDUCTIONS:
                raise ValueError(f"reduction must be 'mean' or 'sum', not {value!r}")
            o.reduction = _REDUCTIONS[value]
        elif name in ("num_threads",):
            o.num_threads = _integer(value, "num_threads")
        elif name == "check_finite":
            o.check_finite = 1 if bool(value) else 0
        else:
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TypeError(f"{name} must be a number, not {type(value).__name__}")
            setattr(o, "lambda_" if name == "lam" else name, float(value))
    return o


def _frames(array, name, ndim=4):
    """A C-contiguous float32 ndarray of `ndim` dimensions, or TypeError/ValueError naming it."""
    if not isinstance(array, np.ndarray):
        raise TypeError(f"{name} must be a numpy.ndarray, not {type(array).__name__}")
    if array.dtype != np.float32:
        raise TypeError(f"{name} must be float32, not {array.dtype}")
    if array.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimensions, not {array.ndim} (shape "
                         f"{tuple(array.shape)})")
    return np.ascontiguousarray(array)


def _shape(array, layout):
    return _shape_of(array.shape, layout)


def _fp(array):
    return None if array is None else array.ctypes.data_as(ctypes.POINTER(ctypes.c_float))


def _ip(array):
    return array.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))


def _per_sample(value, batch, name, integer):
    """An int/float or a 1-d array of `batch` entries, as a contiguous int32/float32 array."""
    if isinstance(value, numbers.Number) and not isinstance(value, bool):
        if integer and not isinstance(value, numbers.Integral):
            raise TypeError(f"{name} must be an int or an integer array, not {value!r}")
        if integer:
            value = _integer(value, name)
        return np.full(batch, value, dtype=np.int32 if integer else np.float32)
    array = np.asarray(value)
    if integer and array.dtype.kind not in "iu":
        raise TypeError(f"{name} must hold integers, not {array.dtype}")
    if not integer and array.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold numbers, not {array.dtype}")
    if array.shape != (batch,):
        raise ValueError(f"{name} must have shape ({batch},) (one entry per sample), not "
                         f"{tuple(array.shape)}")
    if integer:
        return _integers(array, name)
    return np.ascontiguousarray(array, dtype=np.float32)


def loss(pred, prev, radius, sigma=None, mask=None, layout="nchw", grad=True, **options):
    """L, per-sample emerge and vanish (unweighted), and dL/dpred (or None when grad=False)."""
    pred = _frames(pred, "pred")
    prev = _frames(prev, "prev")
    if mask is not None:
        mask = _frames(mask, "mask", ndim=2)
    value = np.empty((), np.float32)
    emerge, vanish, gradient = _loss(
        pred.shape, pred.ctypes.data, prev.shape, prev.ctypes.data,
        None if mask is None else mask.shape, None if mask is None else mask.ctypes.data, radius,
        sigma, layout, options, value.ctypes.data, _new_gradient if grad else None, True)
    return float(value), emerge, vanish, gradient


def _new_gradient(dims):
    out = np.empty(dims, np.float32)
    return out, out.ctypes.data


def _loss(pred_dims, pred_address, prev_dims, prev_address, mask_dims, mask_address, radius,
          sigma, layout, options, value_address, new_gradient, per_sample):
    """loss on arrays already checked to be float32 and contiguous, given by their dimensions
    (tuples) and addresses. L goes to the float32 at value_address; new_gradient(dims) returns
    (the float32 gradient, its address), or is None for the value only; per_sample=False leaves
    emerge and vanish out (None). Returns (emerge, vanish, gradient)."""
    if prev_dims != pred_dims:
        raise ValueError(f"prev must have pred's shape {pred_dims}, not {prev_dims}")
    shape = _shape_of(pred_dims, layout)
    radius = _per_sample(radius, shape.batch, "radius", integer=True)
    sigma = None if sigma is None else _per_sample(sigma, shape.batch, "sigma", integer=False)
    if mask_dims is not None and mask_dims != (shape.height, shape.width):
        raise ValueError(f"mask must have shape (H, W) = ({shape.height}, {shape.width}), not "
                         f"{mask_dims}")
    o = _options_cached(options)
    emerge = np.empty(shape.batch, np.float32) if per_sample else None
    vanish = np.empty(shape.batch, np.float32) if per_sample else None
    gradient, gradient_address = (None, None) if new_gradient is None else new_gradient(pred_dims)
    _check(_loss_by_address(o, shape, pred_address, prev_address, mask_address,
                            radius.ctypes.data, None if sigma is None else sigma.ctypes.data,
                            value_address, None if emerge is None else emerge.ctypes.data,
                            None if vanish is None else vanish.ctypes.data, gradient_address))
    return emerge, vanish, gradient


def edges(x, layout="nchw", **options):
    """E(x), shaped like x."""
    x = _frames(x, "x")
    shape = _shape(x, layout)
    o = _options_cached(options)
    out = np.empty_like(x)
    _check(_edges_by_address(o, shape, x.ctypes.data, out.ctypes.data))
    return out


def dilate(a, radius, layout="nchw"):
    """Dilate_radius(a), shaped like a."""
    a = _frames(a, "a")
    radius = _integer(radius, "radius")
    shape = _shape(a, layout)
    out = np.empty_like(a)
    _check(_dilate_by_address(shape, a.ctypes.data, radius, out.ctypes.data))
    return out


def _radius_options(quantile=1.0, mask_threshold=0.5, symmetric=False, max_radius=-1):
    o = _library.RadiusOptions()
    _lib.lol_radius_options_default(ctypes.byref(o))
    o.quantile = float(quantile)
    o.mask_threshold = float(mask_threshold)
    o.symmetric = 1 if symmetric else 0
    o.max_radius = _integer(max_radius, "max_radius")
    return o


# The per-call cost of the small entry points (the radius of one transition is tens of
# microseconds) is mostly building the option structs: they are built once per distinct set of
# keyword values and reused (the library only reads them). Keys carry each value's type, and
# floats by their bits (-0.0 and 0.0 stay apart); a value that is not hashable is not cached, and
# a set of values that raises is never stored, so every error is raised as before.
_CACHE_LIMIT = 256
_options_cache = {}
_radius_options_cache = {}


def _key_of(value):
    return value.hex() if type(value) is float else (type(value), value)


def _cached(cache, build, key, *args, **kwargs):
    try:
        found = cache.get(key)
    except TypeError:  # unhashable: build it every time
        return build(*args, **kwargs)
    if found is None:
        found = build(*args, **kwargs)
        if len(cache) >= _CACHE_LIMIT:
            cache.clear()
        cache[key] = found
    return found


def _options_cached(options):
    key = tuple((name, _key_of(value)) for name, value in options.items())
    return _cached(_options_cache, _options, key, **options)


def _radius_options_cached(quantile, mask_threshold, symmetric, max_radius):
    key = (_key_of(quantile), _key_of(mask_threshold), _key_of(symmetric), _key_of(max_radius))
    return _cached(_radius_options_cache, _radius_options, key, quantile, mask_threshold,
                   symmetric, max_radius)


def _shape_of(dims, layout):
    if layout not in _LAYOUTS:
        raise ValueError(f"layout must be 'nchw' or 'nhwc', not {layout!r}")
    b, x, y, z = dims
    if layout == "nchw":
        return _library.Shape(b, x, y, z, 0)
    return _library.Shape(b, z, x, y, 1)


def _light_cone_radius(prev_dims, prev_address, next_dims, next_address, mask_dims, mask_address,
                       layout, new_out, quantile, mask_threshold, symmetric, max_radius, options):
    """light_cone_radius on arrays already checked to be float32 and contiguous, given by their
    dimensions (tuples) and addresses; new_out(batch) returns (the int32 output, its address)."""
    if next_dims != prev_dims:
        raise ValueError(f"next must have prev's shape {prev_dims}, not {next_dims}")
    shape = _shape_of(prev_dims, layout)
    if mask_dims is not None and mask_dims != (shape.height, shape.width):
        raise ValueError(f"mask must have shape (H, W) = ({shape.height}, {shape.width}), not "
                         f"{mask_dims}")
    ro = _radius_options_cached(quantile, mask_threshold, symmetric, max_radius)
    o = _options_cached(options)
    out, out_address = new_out(shape.batch)
    _check(_light_cone_radius_by_address(o, ro, shape, prev_address, next_address, mask_address,
                                         out_address))
    return out


def _new_radii(batch):
    out = np.empty(batch, np.int32)
    return out, out.ctypes.data


def light_cone_radius(prev, next, mask=None, layout="nchw", quantile=1.0, mask_threshold=0.5,
                      symmetric=False, max_radius=-1, **options):
    """r_t per transition prev[b] -> next[b] (int32 array of B entries)."""
    prev = _frames(prev, "prev")
    next = _frames(next, "next")
    if mask is not None:
        mask = _frames(mask, "mask", ndim=2)
    return _light_cone_radius(prev.shape, prev.ctypes.data, next.shape, next.ctypes.data,
                              None if mask is None else mask.shape,
                              None if mask is None else mask.ctypes.data, layout, _new_radii,
                              quantile, mask_threshold, symmetric, max_radius, options)


class RadiusHistogram:
    """A mergeable histogram of radii with a quantile query (the dataset radius)."""

    def __init__(self):
        handle = ctypes.c_void_p()
        _check(_lib.lol_radius_histogram_create(ctypes.byref(handle)))
        self._handle = handle

    def __del__(self):
        if getattr(self, "_handle", None):
            _lib.lol_radius_histogram_destroy(self._handle)
            self._handle = None

    def add(self, radii):
        radii = _integers(radii, "radii")
        _check(_lib.lol_radius_histogram_add(self._handle, _ip(radii), radii.size))

    def merge(self, other):
        _check(_lib.lol_radius_histogram_merge(self._handle, other._handle))

    def quantile(self, q):
        out = ctypes.c_int32()
        _check(_lib.lol_radius_histogram_quantile(self._handle, float(q), ctypes.byref(out)))
        return out.value

    @property
    def total(self):
        out = ctypes.c_int64()
        _check(_lib.lol_radius_histogram_total(self._handle, ctypes.byref(out)))
        return out.value


class MaskEstimator:
    """The static-source mask accumulator: add batches of transitions, merge shards, save/load,
    finalize into M. Options as in DESIGN.md: reference_radius (-1), reference_quantile, rate_lo,
    rate_hi, min_value, min_count."""

    def __init__(self, height, width, _handle=None, **mask_options):
        self.height, self.width = _integer(height, "height", 64), _integer(width, "width", 64)
        if _handle is not None:
            self._handle = _handle
            return
        o = _library.MaskOptions()
        _lib.lol_mask_options_default(ctypes.byref(o))
        for name, value in mask_options.items():
            if not hasattr(o, name) or name == "struct_size":
                raise TypeError(f"unknown mask option {name!r}")
            if name in ("reference_radius", "min_count"):
                value = _integer(value, name, 64 if name == "min_count" else 32)
            elif isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TypeError(f"{name} must be a number, not {type(value).__name__}")
            setattr(o, name, value)
        handle = ctypes.c_void_p()
        _check(_lib.lol_mask_estimator_create(ctypes.byref(o), self.height, self.width,
                                              ctypes.byref(handle)))
        self._handle = handle

    def __del__(self):
        if getattr(self, "_handle", None):
            _lib.lol_mask_estimator_destroy(self._handle)
            self._handle = None

    def add(self, prev, next, layout="nchw", **options):
        prev = _frames(prev, "prev")
        next = _frames(next, "next")
        if next.shape != prev.shape:
            raise ValueError(f"next must have prev's shape {prev.shape}, not {next.shape}")
        shape = _shape(prev, layout)
        _check(_lib.lol_mask_estimator_add(self._handle, ctypes.byref(_options(**options)),
                                           ctypes.byref(shape), _fp(prev), _fp(next)))

    def merge(self, other):
        _check(_lib.lol_mask_estimator_merge(self._handle, other._handle))

    def save(self):
        size = ctypes.c_size_t()
        _check(_lib.lol_mask_estimator_save(self._handle, None, 0, ctypes.byref(size)))
        buffer = ctypes.create_string_buffer(size.value)
        _check(_lib.lol_mask_estimator_save(self._handle, buffer, size.value, ctypes.byref(size)))
        return buffer.raw[:size.value]

    @classmethod
    def load(cls, data):
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise TypeError(f"data must be bytes, not {type(data).__name__}")
        data = bytes(data)
        handle = ctypes.c_void_p()
        _check(_lib.lol_mask_estimator_load(data, len(data), ctypes.byref(handle)))
        # The sizes are in the buffer's header: read them back through finalize's shape.
        height = int.from_bytes(data[16:24], "little")
        width = int.from_bytes(data[24:32], "little")
        return cls(height, width, _handle=handle)

    def finalize(self):
        """(M as a float32 (H, W) array, the reference radius used)."""
        mask = np.empty((self.height, self.width), np.float32)
        radius = ctypes.c_int32()
        _check(_lib.lol_mask_estimator_finalize(self._handle, _fp(mask), ctypes.byref(radius)))
        return mask, radius.value
