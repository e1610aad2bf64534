"""antisway's controllers from Python, through the C ABI (include/antisway.h) and ctypes.

The shared library is the one `cargo build -p antisway-ffi` writes (target/debug or
target/release/libantisway_ffi.so); give its path, or set ANTISWAY_FFI_LIB. No other
dependency. The controller is built from the same TOML text as the files in controllers/, so a
Python simulator (MuJoCo's, say) runs the very controller antisway simulated, bit for bit.

    from antisway_ctl import Controller
    c = Controller(open("controllers/paper_pid.toml").read(), sample_period=0.001,
                   limits=(1.0, -1.0471975511965976, 1.0471975511965976), library=PATH)
    speed, fault = c.step(time=t, dt=0.001, body_offset=d, body_offset_rate=v,
                          forearm_pitch=p, rear_pitch=(q, r))
"""
import ctypes
import os


class Measurement(ctypes.Structure):
    _fields_ = [("time", ctypes.c_double), ("dt", ctypes.c_double),
                ("body_offset", ctypes.c_double), ("body_offset_rate", ctypes.c_double),
                ("forearm_pitch", ctypes.c_double), ("has_rear_pitch", ctypes.c_int32),
                ("rear_pitch", ctypes.c_double), ("rear_rate", ctypes.c_double)]


class Command(ctypes.Structure):
    _fields_ = [("forearm_speed", ctypes.c_double), ("fault", ctypes.c_int32)]


class Limits(ctypes.Structure):
    _fields_ = [("max_speed", ctypes.c_double), ("min_angle", ctypes.c_double),
                ("max_angle", ctypes.c_double)]


FAULTS = {0: None, 1: "invalid measurement", 2: "non-finite output", 3: "missing plan"}


def load(library=None):
    """The shared library, with its functions' signatures declared."""
    path = library or os.environ.get("ANTISWAY_FFI_LIB")
    if not path:
        raise ValueError("give the path of libantisway_ffi.so (or set ANTISWAY_FFI_LIB)")
    lib = ctypes.CDLL(path)
    lib.antisway_controller_new.restype = ctypes.c_void_p
    lib.antisway_controller_new.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p,
                                            ctypes.c_double, Limits, ctypes.c_char_p,
                                            ctypes.c_size_t]
    lib.antisway_controller_step.restype = ctypes.c_int32
    lib.antisway_controller_step.argtypes = [ctypes.c_void_p, ctypes.POINTER(Measurement),
                                             ctypes.POINTER(Command)]
    lib.antisway_controller_reset.argtypes = [ctypes.c_void_p]
    lib.antisway_controller_gains.restype = ctypes.c_int32
    lib.antisway_controller_gains.argtypes = [ctypes.c_void_p] + [ctypes.POINTER(ctypes.c_double)] * 3
    lib.antisway_controller_free.argtypes = [ctypes.c_void_p]
    lib.antisway_version.restype = ctypes.c_char_p
    return lib


class Controller:
    """One antisway controller (see the module docs)."""

    def __init__(self, controller_toml, sample_period, limits, robot_toml=None,
                 fuzzy_text=None, library=None):
        self._c = None
        self._lib = load(library)
        err = ctypes.create_string_buffer(1024)
        enc = lambda s: None if s is None else s.encode()
        self._c = self._lib.antisway_controller_new(
            enc(controller_toml), enc(robot_toml), enc(fuzzy_text), sample_period,
            Limits(*limits), err, len(err))
        if not self._c:
            raise ValueError(err.value.decode())
        self._m = Measurement()
        self._cmd = Command()

    def step(self, time, dt, body_offset, body_offset_rate, forearm_pitch, rear_pitch=None):
        """ω (rad/s) and the fault (None or its name) for one sample (SI units)."""
        m = self._m
        m.time, m.dt, m.body_offset, m.body_offset_rate = time, dt, body_offset, body_offset_rate
        m.forearm_pitch = forearm_pitch
        if rear_pitch is None:
            m.has_rear_pitch, m.rear_pitch, m.rear_rate = 0, 0.0, 0.0
        else:
            m.has_rear_pitch = 1
            m.rear_pitch, m.rear_rate = rear_pitch
        if self._lib.antisway_controller_step(self._c, ctypes.byref(m), ctypes.byref(self._cmd)):
            raise RuntimeError("antisway_controller_step refused its arguments")
        return self._cmd.forearm_speed, FAULTS.get(self._cmd.fault, self._cmd.fault)

    def gains(self):
        """(Kp, Ki, Kd) used at the last step, or None for a law without PID gains."""
        g = [ctypes.c_double() for _ in range(3)]
        if self._lib.antisway_controller_gains(self._c, *[ctypes.byref(x) for x in g]):
            return tuple(x.value for x in g)
        return None

    def reset(self):
        self._lib.antisway_controller_reset(self._c)

    def close(self):
        if getattr(self, "_c", None):
            self._lib.antisway_controller_free(self._c)
            self._c = None

    def __del__(self):
        self.close()
