"""MuJoCo's C step functions through ctypes, for compiled loops that run without Python.

numba calls them directly when they are passed in as arguments (as globals
they would keep numba from caching the loop).
"""

import ctypes
import os

import mujoco

_LIB = ctypes.CDLL(os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}"))


def _function(name: str):
    f = getattr(_LIB, name)
    f.argtypes = [ctypes.c_void_p, ctypes.c_void_p]  # (const mjModel*, mjData*)
    f.restype = None
    return f


mj_step = _function("mj_step")
mj_step1 = _function("mj_step1")
mj_step2 = _function("mj_step2")
