"""Finds and loads lol's shared library (liblol.so) and declares its C functions for ctypes."""

import ctypes
import glob
import os

_HERE = os.path.dirname(os.path.abspath(__file__))
_REPO = os.path.abspath(os.path.join(_HERE, "..", "..", ".."))


def _candidates():
    """Where to look, in order: $LOL_LIBRARY, next to this package, the build tree."""
    env = os.environ.get("LOL_LIBRARY")
    if env:
        yield env
    for name in ("liblol.so", "liblol.so.0.1", "liblol.dylib"):
        yield os.path.join(_HERE, name)
    patterns = [os.path.join(_REPO, "build", "liblol.so"),
                os.path.join(_REPO, "build", "*", "liblol.so"),
                os.path.join(_REPO, "build*", "liblol.so")]
    for pattern in patterns:
        for path in sorted(glob.glob(pattern)):
            yield path


def load():
    tried = []
    for path in _candidates():
        tried.append(path)
        if not os.path.exists(path):
            continue
        try:
            return ctypes.CDLL(path)
        except OSError as error:
            tried[-1] = f"{path} ({error})"
    raise OSError(
        "lol: could not find the shared library liblol.so. Set LOL_LIBRARY to its path, put it "
        "next to the lol package, or build the repository (scripts/test.sh or cmake). Tried:\n  "
        + "\n  ".join(tried))


class Shape(ctypes.Structure):
    _fields_ = [("batch", ctypes.c_int64), ("channels", ctypes.c_int64),
                ("height", ctypes.c_int64), ("width", ctypes.c_int64), ("layout", ctypes.c_int32)]


class Options(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_uint32), ("value_lo", ctypes.c_float),
                ("value_hi", ctypes.c_float), ("gradient_operator", ctypes.c_int32),
                ("edge_threshold", ctypes.c_float), ("cone_sharpness", ctypes.c_float),
                ("sigma_gate", ctypes.c_float), ("lambda_", ctypes.c_float),
                ("reduction", ctypes.c_int32), ("num_threads", ctypes.c_int32),
                ("check_finite", ctypes.c_int32)]


class RadiusOptions(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_uint32), ("quantile", ctypes.c_float),
                ("mask_threshold", ctypes.c_float), ("symmetric", ctypes.c_int32),
                ("max_radius", ctypes.c_int32)]


class MaskOptions(ctypes.Structure):
    _fields_ = [("struct_size", ctypes.c_uint32), ("reference_radius", ctypes.c_int32),
                ("reference_quantile", ctypes.c_float), ("rate_lo", ctypes.c_float),
                ("rate_hi", ctypes.c_float), ("min_value", ctypes.c_float),
                ("min_count", ctypes.c_int64)]


_f = ctypes.POINTER(ctypes.c_float)
_i32 = ctypes.POINTER(ctypes.c_int32)
_handle = ctypes.c_void_p


def declare(lib):
    c = ctypes
    signatures = {
        "lol_status_string": (c.c_char_p, [c.c_int]),
        "lol_last_error": (c.c_char_p, []),
        "lol_version_string": (c.c_char_p, []),
        "lol_simd_target": (c.c_char_p, []),
        "lol_options_default": (None, [c.POINTER(Options)]),
        "lol_radius_options_default": (None, [c.POINTER(RadiusOptions)]),
        "lol_mask_options_default": (None, [c.POINTER(MaskOptions)]),
        "lol_edges": (c.c_int, [c.POINTER(Options), c.POINTER(Shape), _f, _f]),
        "lol_edges_backward": (c.c_int, [c.POINTER(Options), c.POINTER(Shape), _f, _f, _f]),
        "lol_dilate": (c.c_int, [c.POINTER(Shape), _f, c.c_int32, _f]),
        "lol_dilate_backward": (c.c_int, [c.POINTER(Shape), _f, c.c_int32, _f, _f]),
        "lol_loss": (c.c_int, [c.POINTER(Options), c.POINTER(Shape), _f, _f, _f, _i32, _f, _f, _f,
                               _f, _f]),
        "lol_light_cone_radius": (c.c_int, [c.POINTER(Options), c.POINTER(RadiusOptions),
                                            c.POINTER(Shape), _f, _f, _f, _i32]),
        "lol_radius_histogram_create": (c.c_int, [c.POINTER(_handle)]),
        "lol_radius_histogram_destroy": (None, [_handle]),
        "lol_radius_histogram_add": (c.c_int, [_handle, _i32, c.c_int64]),
        "lol_radius_histogram_merge": (c.c_int, [_handle, _handle]),
        "lol_radius_histogram_quantile": (c.c_int, [_handle, c.c_float, _i32]),
        "lol_radius_histogram_total": (c.c_int, [_handle, c.POINTER(c.c_int64)]),
        "lol_mask_estimator_create": (c.c_int, [c.POINTER(MaskOptions), c.c_int64, c.c_int64,
                                                c.POINTER(_handle)]),
        "lol_mask_estimator_destroy": (None, [_handle]),
        "lol_mask_estimator_add": (c.c_int, [_handle, c.POINTER(Options), c.POINTER(Shape), _f,
                                             _f]),
        "lol_mask_estimator_merge": (c.c_int, [_handle, _handle]),
        "lol_mask_estimator_save": (c.c_int, [_handle, c.c_void_p, c.c_size_t,
                                              c.POINTER(c.c_size_t)]),
        "lol_mask_estimator_load": (c.c_int, [c.c_void_p, c.c_size_t, c.POINTER(_handle)]),
        "lol_mask_estimator_finalize": (c.c_int, [_handle, _f, _i32]),
    }
    for name, (restype, argtypes) in signatures.items():
        function = getattr(lib, name)
        function.restype = restype
        function.argtypes = argtypes
    return lib
