"""The real Kinova Gen3 Lite in low-level current mode, through Kinova's ``kortex_api``.

002 ch. 4.1.1: Kortex's high-level mode only takes positions and velocities; its
low-level mode takes a motor current per actuator at 1 kHz, without the high-level
protections. ``KortexArm`` is that low-level side behind ``CurrentModeArm``, so the
adapter that runs on the simulated plant runs here unchanged.

What the arm is told, in order (the calls and their names are Kinova's: the
``108-Gen3_torque_control`` example and ``utilities.py`` of Kinovarobotics/kortex, and
the client that ran 002's experiments on a Gen3 Lite, tud-amr/mobile-manipulator-compliance
``kinova/kortex_client.py``; docs/kinova.md compares the two point by point):

connect (when the run is built; the arm stays in high-level servoing, its own hold)
  1. TCP transport to port 10000 (configuration calls) and UDP to 10001 (the 1 kHz
     cyclic channel), a ``RouterClient`` and a session (``CreateSessionInfo``) on each.
  2. The actuators' device ids from ``DeviceManager.ReadAllDevices`` (actuator device
     types, in their ``order``): on the Gen3 Lite they are not simply 1..6 (002's
     client hard-codes 1, 2, 3, 4, 5, 7).
  3. One ``RefreshFeedback`` (it answers in any servoing mode): as many actuators as
     expected, none reporting a fault (``fault_bank_a``), every joint (folded as read,
     below) within ``start_tolerance`` of ``start_q`` (the task's start configuration,
     where the simulated arm starts and the run is planned from), or the arm is
     refused here, before any mode is switched.
start (as the loop begins: the stall watchdog runs from here to the first ``write``)
  4. ``connect`` if not done yet; a fresh ``RefreshFeedback``, checked again (faults and
     the start pose: the arm may have been moved since); every
     actuator's command starts at what it measures (position, velocity, and the current
     it draws now) so that nothing jumps.
  5. Every actuator ``SetControlMode(POSITION)`` (still in single-level servoing, as
     002's client does), then ``SetServoingMode(LOW_LEVEL_SERVOING)``, a first frame
     through ``Refresh``, then per actuator: its command re-aligned to the newest
     measurement, a frame, and ``SetControlMode(CURRENT)`` for its device id.
each cycle (``write``)
  the currents into ``current_motor``, position and velocity copied from the newest
  feedback (002's client does so every cycle, Kinova's example for the position: a lost
  link then ends in a following-error fault and the actuator's own position hold rather
  than in a runaway), ``frame_id`` + 1 (wrapping at 65535; ``command_id`` is left at 0,
  as 002's client left both), ``Refresh`` paced to the period. A fault bit in any
  actuator's feedback faults the arm on the cycle it arrives.
stop (idempotent; on normal exit, on a fault, on Ctrl-C, on SIGTERM, from
``atexit``/``__exit__``)
  every actuator back to ``POSITION`` (its command first aligned to the measurement),
  ``SetServoingMode(SINGLE_LEVEL_SERVOING)`` (the high level, which holds position),
  both sessions closed, both transports disconnected. Every step runs even when an
  earlier one failed; the failures are kept in ``stop_errors``.

Watchdog: a cycle is *missed* when ``Refresh`` raises or returns more than one period
after its deadline. ``max_missed`` missed cycles in a row, a non-finite current
command, or ``max_missed`` periods without any ``write`` (a stalled controller; a
background thread watches) fault the arm: it is stopped at once, ``read()`` then returns
non-finite readings (the safety supervisor turns them into a fault, as with the
AdeptOne link) and ``write()`` sends nothing. Counts are in ``stats``.

Units at this interface are SI (rad, rad/s, A). Kortex reports degrees in [0, 360) and
degrees per second; every reading is folded into (-180, 180] on its own (the Gen3 Lite's
joint ranges, at most ±154°, lie inside it; 002's client folds at the range's top), so
no history can shift a joint by a turn.

``kortex_api`` is optional: Kinova ships it as a wheel, not on PyPI. Without it,
constructing ``KortexArm`` raises ``KortexUnavailable`` with the install line.
"""

from __future__ import annotations

import atexit
import collections
import collections.abc
import importlib
import math
import os
import signal
import threading
import time
from dataclasses import dataclass
from types import SimpleNamespace
from urllib.parse import parse_qsl, urlparse

import numpy as np

from chamfer.params import Param

from .current_mode import ActuatorFeedback, CurrentModeArm

TCP_PORT = 10000   # Kortex: configuration and high-level calls
UDP_PORT = 10001   # Kortex: BaseCyclic at 1 kHz
DEFAULT_IP = "192.168.1.10"
FRAME_ID_MAX = 65535
SERVO_ENABLE = 1   # ActuatorCyclic CommandFlags: servoing enabled
STOP_CALL_TIMEOUT_MS = 1000   # each configuration call while handing back (Kinova: 1000 for CloseSession)
ACTUATOR_TYPES = ("BIG_ACTUATOR", "MEDIUM_ACTUATOR", "SMALL_ACTUATOR", "XBIG_ACTUATOR")

# What a ``kortex://`` link's query may set (``kortex://admin@IP?start_tolerance=3deg``),
# written with units, checked against these on parsing.
LINK_PARAMS = {
    "start_tolerance": Param(
        "angle", math.radians(5.0), positive=True,
        doc="how far any joint may stand from the task's start pose when the arm is "
            "connected and again as current mode begins; farther, the arm is refused"),
    "startup_timeout": Param(
        "time", 0.5, positive=True,
        doc="how long after current mode is entered the first current command may take"),
    "max_current": Param(
        "number", None, positive=True,
        doc="every actuator's current command clipped to this many amperes (A, a plain "
            "number); not set: no clip here"),
}

INSTALL_HINT = (
    "the real Kinova backend needs Kinova's kortex_api, which is not installed: "
    "download the wheel from Kinova's artifactory "
    "(https://artifactory.kinovaapps.com/artifactory/generic-public/kortex/API/2.6.0/"
    "kortex_api-2.6.0.post3-py3-none-any.whl) and run "
    "`pip install protobuf==3.20.3 deprecated && "
    "pip install kortex_api-2.6.0.post3-py3-none-any.whl --no-deps`")


class KortexUnavailable(RuntimeError):
    """kortex_api is not importable; the message says how to install it."""


class KortexError(RuntimeError):
    """The arm cannot be brought into current mode (wrong actuator count, a call failed)."""


def load_kortex_api() -> SimpleNamespace:
    """The kortex_api names this backend uses, imported where Kinova's examples import
    them from (so a stand-in in ``sys.modules`` is found the same way)."""
    # Kinova's own utilities.py does this for Python >= 3.10: the wheel's protobuf 3.x
    # still looks for these two names in ``collections``.
    for name in ("MutableMapping", "MutableSequence"):
        if not hasattr(collections, name):
            setattr(collections, name, getattr(collections.abc, name))
    try:
        imp = importlib.import_module
        stubs = "kortex_api.autogen.client_stubs."
        messages = imp("kortex_api.autogen.messages")
        return SimpleNamespace(
            TCPTransport=imp("kortex_api.TCPTransport").TCPTransport,
            UDPTransport=imp("kortex_api.UDPTransport").UDPTransport,
            RouterClient=imp("kortex_api.RouterClient").RouterClient,
            RouterClientSendOptions=imp("kortex_api.RouterClient").RouterClientSendOptions,
            SessionManager=imp("kortex_api.SessionManager").SessionManager,
            BaseClient=imp(stubs + "BaseClientRpc").BaseClient,
            BaseCyclicClient=imp(stubs + "BaseCyclicClientRpc").BaseCyclicClient,
            ActuatorConfigClient=imp(stubs + "ActuatorConfigClientRpc").ActuatorConfigClient,
            DeviceManagerClient=imp(stubs + "DeviceManagerClientRpc").DeviceManagerClient,
            Session_pb2=messages.Session_pb2,
            Base_pb2=messages.Base_pb2,
            BaseCyclic_pb2=messages.BaseCyclic_pb2,
            ActuatorConfig_pb2=messages.ActuatorConfig_pb2,
            Common_pb2=messages.Common_pb2,
        )
    except ImportError as e:   # ModuleNotFoundError, or a submodule the wheel lacks
        raise KortexUnavailable(f"{INSTALL_HINT} ({e})") from None
    except AttributeError as e:  # an installed kortex_api without a name used here
        raise KortexUnavailable(f"kortex_api is installed but lacks {e}; {INSTALL_HINT}") from None


@dataclass
class CycleStats:
    """What the cyclic channel did; ``missed_in_a_row`` feeds the watchdog."""

    cycles: int = 0            # Refresh calls made by write()
    refresh_errors: int = 0    # Refresh raised (timeout, KServerException, ...)
    late: int = 0              # Refresh returned more than one period after its deadline
    missed_in_a_row: int = 0
    max_missed_in_a_row: int = 0
    stalls: int = 0            # the stall thread found no write for max_missed periods
    router_errors: int = 0     # reported through RouterClient's error callback
    session_timeouts: int = 0  # SessionManager's keep-alive found the arm silent
    worst_cycle_s: float = 0.0  # longest Refresh round trip seen

    def as_dict(self) -> dict:
        return dict(vars(self))


def _wrap180(deg: float) -> float:
    """Fold an angle in degrees into (-180, 180]."""
    d = math.fmod(deg, 360.0)
    if d > 180.0:
        d -= 360.0
    elif d <= -180.0:
        d += 360.0
    return d


class KortexArm(CurrentModeArm):
    """The Gen3 Lite's ``n`` actuators in Kortex low-level current mode at period ``dt``.

    ``api`` is the namespace ``load_kortex_api()`` returns (tests pass a stand-in; by
    default the real package is imported). ``clock``/``sleep`` pace the cycle (monotonic
    time by default). ``device_ids`` overrides the discovered actuator ids.
    ``max_current`` (A, scalar or per actuator) clips every command if given.
    ``stall_thread=False`` leaves out the background stall watchdog.
    ``start_q`` (rad, one per joint): where the arm must stand, each joint within
    ``start_tolerance`` (rad), at connect and at start; ``None`` checks nothing (an arm
    driven on its own, not by a task).

    ``connect()`` opens the sessions and checks the arm without commanding it (what can
    fail early); ``start()`` enters current mode, as late as the loop allows: from then
    on the arm is without its own position hold and the watchdog counts. Kinova's
    torque example does the same: it connects and moves the arm in high level first,
    and enters low level only when its cyclic loop begins (``InitCyclic``).
    """

    def __init__(self, ip: str = DEFAULT_IP, username: str = "admin", password: str = "admin",
                 *, n: int = 6, dt: float = 0.001, max_missed: int = 10,
                 device_ids=None, max_current=None, cyclic_timeout_ms: int = 3,
                 session_inactivity_timeout_ms: int = 10000,
                 connection_inactivity_timeout_ms: int = 2000,
                 stall_thread: bool = True,
                 startup_timeout: float = LINK_PARAMS["startup_timeout"].default,
                 handle_sigterm: bool = True, start_q=None,
                 start_tolerance: float = LINK_PARAMS["start_tolerance"].default,
                 api=None, clock=time.monotonic, sleep=time.sleep, log=print):
        self.api = api if api is not None else load_kortex_api()
        self.ip, self.username, self.password = ip, username, password
        self.n, self.dt = n, dt
        self.max_missed = max_missed
        self.device_ids = None if device_ids is None else [int(i) for i in device_ids]
        self.max_current = None if max_current is None else np.broadcast_to(
            np.asarray(max_current, float), (n,)).copy()
        self.cyclic_timeout_ms = cyclic_timeout_ms
        self.session_timeouts = (session_inactivity_timeout_ms, connection_inactivity_timeout_ms)
        self.stall_thread = stall_thread
        self.startup_timeout = startup_timeout   # s allowed from start() to the first write
        self.handle_sigterm = handle_sigterm
        self.start_q = None if start_q is None else np.asarray(start_q, float).reshape(n)
        problem = LINK_PARAMS["start_tolerance"].problem(start_tolerance)
        if problem:
            raise ValueError(f"start_tolerance {start_tolerance!r} {problem}")
        self.start_tolerance = float(start_tolerance)
        self._old_sigterm = self._on_sigterm = None
        self.clock, self.sleep, self.log = clock, sleep, log

        self.stats = CycleStats()
        self.faulted = False
        self.fault_reason: str | None = None
        self.stop_errors: list[str] = []
        self._connected = self._started = self._stopped = False
        self._live = False                   # in current mode, every actuator switched
        self._low_level = False              # servoing switched to LOW_LEVEL by us
        self._mode_touched: set[int] = set()  # actuator indices we may have switched
        self._transports: list = []
        self._sessions: list = []
        self._lock = threading.RLock()       # one Refresh or stop at a time
        self._stall_stop = threading.Event()
        self._stall: threading.Thread | None = None
        self._feedback = None
        self._t0 = 0.0
        self._t_feedback = 0.0
        self._deadline: float | None = None
        self._last_write = 0.0
        self._written = False
        self.last_error: Exception | None = None
        self._actuator_fault: str | None = None

    # ---------------------------------------------------------------- lifecycle
    def __enter__(self) -> "KortexArm":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def connect(self) -> None:
        """Open both sessions and check the arm (its actuators, none in fault), leaving it
        in high-level servoing; a one-line ``KortexError`` (everything opened closed
        again) when it cannot be reached, refuses the login, or is not the arm expected.
        From here ``stop()`` (``atexit``, SIGTERM) closes what is open."""
        if self._connected:
            return
        self._connected = True
        atexit.register(self.stop)
        self._catch_sigterm()
        try:
            # unreachable, refused, wrong login: one line
            self._one_line(self._connect, f"cannot connect to the Kinova at {self.ip} "
                                          f"(ports {TCP_PORT}/{UDP_PORT}) as {self.username!r}")
            self._one_line(self._check_arm, f"the Kinova at {self.ip} could not be read")
        except BaseException:     # a failed call, a wrong arm, or Ctrl-C half way
            self.stop()
            raise

    def start(self) -> None:
        """Enter low-level current mode (``connect`` first if not done): the first
        ``write`` is due within ``startup_timeout``. An arm that refuses is handed back
        and faulted (``read`` NaN from then on) and the ``KortexError`` raised."""
        if self._started:
            raise KortexError("KortexArm.start() called twice; make a new KortexArm")
        self.connect()
        if self._stopped:
            raise KortexError("KortexArm.start() after stop(); make a new KortexArm")
        self._started = True
        try:
            self._one_line(self._enter_current_mode,
                           f"the Kinova at {self.ip} refused low-level current mode")
        except Exception as e:    # refused: handed back, a fault from here on
            self._t0 = self._t_feedback = self.clock()
            self._fault(str(e))
            raise
        except BaseException:     # Ctrl-C half way: what was switched goes back
            self.stop()
            raise
        self._live = True
        self._last_write = self.clock()
        if self.stall_thread:
            self._stall = threading.Thread(target=self._watch_stall, name="kortex-stall",
                                           daemon=True)
            self._stall.start()

    @staticmethod
    def _one_line(step, what: str) -> None:
        """``step()``, any failure of it but our own ``KortexError`` one line: ``what``,
        the exception's type and message."""
        try:
            step()
        except KortexError:
            raise
        except Exception as e:
            raise KortexError(f"{what}: {type(e).__name__}: {e}".replace("\n", " ")) from e

    def _connect(self) -> None:
        a = self.api
        tcp, udp = a.TCPTransport(), a.UDPTransport()
        tcp_router = a.RouterClient(tcp, self._router_error)
        udp_router = a.RouterClient(udp, self._router_error)
        for transport, router, port in ((tcp, tcp_router, TCP_PORT), (udp, udp_router, UDP_PORT)):
            transport.connect(self.ip, port)
            self._transports.append(transport)
            info = a.Session_pb2.CreateSessionInfo()
            info.username = self.username
            info.password = self.password
            info.session_inactivity_timeout, info.connection_inactivity_timeout = self.session_timeouts
            # the session's keep-alive thread calls this when the arm went silent for the
            # session inactivity timeout (the cyclic watchdog normally fires long before)
            manager = a.SessionManager(router, connectionTimeoutCallback=self._session_timeout)
            manager.CreateSession(info)
            self._sessions.append(manager)
        self.base = a.BaseClient(tcp_router)
        self.actuator_config = a.ActuatorConfigClient(tcp_router)
        self.base_cyclic = a.BaseCyclicClient(udp_router)
        self._device_manager = a.DeviceManagerClient(tcp_router)
        self._send_options = a.RouterClientSendOptions()
        self._send_options.andForget = False
        self._send_options.delay_ms = 0
        self._send_options.timeout_ms = self.cyclic_timeout_ms

    def _discover_device_ids(self) -> list[int]:
        types = {getattr(self.api.Common_pb2, name) for name in ACTUATOR_TYPES
                 if hasattr(self.api.Common_pb2, name)}
        handles = self._device_manager.ReadAllDevices().device_handle
        found = sorted((h.order, h.device_identifier) for h in handles if h.device_type in types)
        return [device_id for _, device_id in found]

    def _check_arm(self) -> None:
        """The actuators' ids (found unless given) and one feedback of them, checked."""
        ids = self.device_ids if self.device_ids is not None else self._discover_device_ids()
        if len(ids) != self.n:
            raise KortexError(f"expected {self.n} actuators, the arm reports {len(ids)} "
                              f"(device ids {ids})")
        self.device_ids = ids
        self._take_checked(self.base_cyclic.RefreshFeedback())

    def _take_checked(self, feedback) -> None:
        if len(feedback.actuators) != self.n:
            raise KortexError(f"expected {self.n} actuators in the cyclic feedback, "
                              f"got {len(feedback.actuators)}")
        self._take(feedback)
        if self._actuator_fault:
            raise KortexError(f"{self._actuator_fault}: clear the arm's faults (Kinova's Web "
                              "App, or Base.ClearFaults) before current mode")
        self._check_start_pose()

    def _check_start_pose(self) -> None:
        """Every joint, as read (folded into (-180, 180] deg: what the controller will
        see), within ``start_tolerance`` of ``start_q`` folded the same way: low-level
        servoing starts where the arm stands, and the task's frame, fixture and plan
        assume the start pose."""
        if self.start_q is None:
            return
        want = np.array([_wrap180(d) for d in np.degrees(self.start_q)])
        off = np.degrees(self._q) - want
        k = int(np.argmax(np.abs(off)))
        tol = math.degrees(self.start_tolerance)
        if not abs(off[k]) <= tol:     # a non-finite reading is refused too
            angles = ", ".join(f"{d:.1f}" for d in want)
            raise KortexError(
                f"the Kinova at {self.ip} is not at the task's start pose: joint {k + 1} is "
                f"{abs(off[k]):.1f} deg from it (at {math.degrees(self._q[k]):.1f} deg, "
                f"start {want[k]:.1f} deg, tolerance {tol:.1f} deg: the link's "
                f"?start_tolerance=ANGLE): move the arm to ({angles}) deg in high-level servoing "
                "(Kinova's Web App: its angular jog, or a joint-angle action) and run again")

    def _enter_current_mode(self) -> None:
        a = self.api
        ids = self.device_ids
        # the arm may have moved or faulted since connect (high level, the Web App)
        self._take_checked(self.base_cyclic.RefreshFeedback())
        self.command = a.BaseCyclic_pb2.Command()
        for k in range(self.n):
            c = self.command.actuators.add()
            c.flags = SERVO_ENABLE
        self._align_to_measured(current_too=True)

        # every actuator in position mode first, whatever it was left in (002's client:
        # start_LLC), so that low-level servoing starts holding where the arm is
        position = a.ActuatorConfig_pb2.ControlModeInformation()
        position.control_mode = a.ActuatorConfig_pb2.ControlMode.Value("POSITION")
        for device_id in ids:
            self.actuator_config.SetControlMode(position, device_id)
        servo = a.Base_pb2.ServoingModeInformation()
        servo.servoing_mode = a.Base_pb2.LOW_LEVEL_SERVOING
        self._low_level = True            # from here on stop() must go back
        self.base.SetServoingMode(servo)
        self._refresh_now()                # the first frame, equal to the measurement

        current = a.ActuatorConfig_pb2.ControlModeInformation()
        current.control_mode = a.ActuatorConfig_pb2.ControlMode.Value("CURRENT")
        for k, device_id in enumerate(ids):
            # each actuator switches with its command equal to its newest measurement
            self._realign()
            if self._actuator_fault:
                raise KortexError(self._actuator_fault)
            self._mode_touched.add(k)
            self.actuator_config.SetControlMode(current, device_id)
        self._t0 = self.clock()
        self._t_feedback = self._t0

    # ---------------------------------------------------------------- the cycle
    def read(self) -> ActuatorFeedback:
        if self.faulted or not self._live:
            # no usable reading (a fault, or not in current mode yet): NaN, and time goes on a period per read (as on the
            # AdeptOne link), so a run loop waiting out its fault hold still ends
            self._t_feedback += self.dt
            nan = np.full(self.n, np.nan)
            return ActuatorFeedback(self._t_feedback - self._t0, nan, nan.copy(), nan.copy())
        fb = self._feedback
        return ActuatorFeedback(self._t_feedback - self._t0, self._q.copy(),
                                np.radians([a.velocity for a in fb.actuators]),
                                np.array([a.current_motor for a in fb.actuators], float))

    def write(self, current) -> None:
        c = np.asarray(current, float)
        with self._lock:
            if self.faulted or self._stopped:
                return                       # never command an arm we handed back
            if not self._live:
                raise KortexError("KortexArm.write() before start(): the arm is not in current mode")
            if c.shape != (self.n,) or not np.all(np.isfinite(c)):
                self._fault(f"current command {c!r} is not {self.n} finite values")
                return
            if self.max_current is not None:
                c = np.clip(c, -self.max_current, self.max_current)
            try:
                self._cycle(c)
            except (KeyboardInterrupt, SystemExit):    # Ctrl-C, or SIGTERM (below)
                self.stop()
                raise
            self._last_write = self.clock()
            self._written = True

    def _cycle(self, c: np.ndarray) -> None:
        now = self.clock()
        if self._deadline is None:
            self._deadline = now
        wait = self._deadline - now
        if wait > 2e-4:
            self.sleep(wait - 2e-4)          # sleep most of it, spin the rest
        while self.clock() < self._deadline:
            pass
        self._align_to_measured(current_too=False)
        for k in range(self.n):
            self.command.actuators[k].current_motor = float(c[k])
        t_sent = self.clock()
        missed = False
        try:
            self._refresh_now()
        except Exception as e:               # a timeout, KServerException, a lost socket
            self.stats.refresh_errors += 1
            missed = True
            self.last_error = e
        t_back = self.clock()
        if self._actuator_fault and not missed:
            self._fault(self._actuator_fault)    # the actuator's own protection tripped
            return
        self.stats.cycles += 1
        self.stats.worst_cycle_s = max(self.stats.worst_cycle_s, t_back - t_sent)
        if t_back - self._deadline > self.dt:
            self.stats.late += 1
            missed = True
            self._deadline = t_back          # resynchronise; never send a burst to catch up
        self._deadline += self.dt
        if missed:
            self.stats.missed_in_a_row += 1
            self.stats.max_missed_in_a_row = max(self.stats.max_missed_in_a_row,
                                                 self.stats.missed_in_a_row)
            if self.stats.missed_in_a_row >= self.max_missed:
                self._fault(f"watchdog: {self.stats.missed_in_a_row} cycles in a row missed "
                            f"({self.stats.refresh_errors} Refresh errors, {self.stats.late} late)")
        else:
            self.stats.missed_in_a_row = 0

    def _refresh_now(self) -> None:
        """One frame out (frame id + 1), the feedback it returns in."""
        cmd = self.command
        cmd.frame_id = (cmd.frame_id + 1) % (FRAME_ID_MAX + 1)
        self._take(self.base_cyclic.Refresh(cmd, 0, self._send_options))

    def _take(self, feedback) -> None:
        self._feedback = feedback
        self._t_feedback = self.clock()
        self._q = np.radians([_wrap180(a.position) for a in feedback.actuators])
        bad = [k for k, a in enumerate(feedback.actuators) if a.fault_bank_a]
        self._actuator_fault = None if not bad else "; ".join(
            f"actuator {k + 1} (device {self._device(k)}) reports fault bank A "
            f"0x{feedback.actuators[k].fault_bank_a:x}" for k in bad)

    def _realign(self) -> None:
        """A fresh measurement, then a frame that commands exactly it: what every
        actuator is sent right before its control mode changes (the configuration call
        before it took milliseconds, during which actuators in current mode moved)."""
        self._take(self.base_cyclic.RefreshFeedback(0, self._send_options))
        self._align_to_measured(current_too=True)
        self._refresh_now()

    def _align_to_measured(self, current_too: bool) -> None:
        for cmd, fb in zip(self.command.actuators, self._feedback.actuators):
            cmd.position = fb.position       # degrees, as Kortex reports them
            cmd.velocity = fb.velocity       # degrees per second
            if current_too:
                cmd.current_motor = fb.current_motor

    def _device(self, k: int):
        return self.device_ids[k] if self.device_ids and k < len(self.device_ids) else "?"

    # ---------------------------------------------------------------- faults and stop
    def _fault(self, reason: str) -> None:
        if not self.faulted:
            self.faulted = True
            self.fault_reason = reason
            self.log(f"kortex: {reason}; returning the arm to high-level servoing")
        self.stop()

    def _watch_stall(self) -> None:
        limit = self.max_missed * self.dt
        while not self._stall_stop.wait(limit / 2):
            allowed = limit if self._written else max(limit, self.startup_timeout)
            if self.clock() - self._last_write <= allowed:
                continue
            with self._lock:    # re-checked under the lock: a write may just have landed
                if self._stopped:
                    return
                if self.clock() - self._last_write > allowed:
                    self.stats.stalls += 1
                    self._fault(f"watchdog: no current command for {allowed * 1e3:.0f} ms "
                                "(the controller stalled)")
                    return

    def _catch_sigterm(self) -> None:
        """``kill`` ends Python without ``atexit`` or ``finally``; while the arm is ours,
        SIGTERM raises SystemExit instead, so the arm is handed back on the way out.
        Only from the main thread and only over the default handler (a program that
        installed its own keeps it)."""
        if not self.handle_sigterm or threading.current_thread() is not threading.main_thread():
            return
        if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
            return

        def on_sigterm(signum, frame):
            if self._stopped:          # handed back already (by the watchdog thread)
                self._release_sigterm()
                os.kill(os.getpid(), signum)   # so the default action happens after all
                return
            raise SystemExit(128 + signum)
        self._old_sigterm = signal.signal(signal.SIGTERM, on_sigterm)
        self._on_sigterm = on_sigterm

    def _release_sigterm(self) -> None:
        """Put back the handler ours replaced, if ours is the one in force: a handler
        installed over ours since (a run's stop handling, around its loop) stays until
        its owner puts ours back, and ours then hands on to the default."""
        if self._old_sigterm is None or threading.current_thread() is not threading.main_thread():
            return
        if signal.getsignal(signal.SIGTERM) is self._on_sigterm:
            signal.signal(signal.SIGTERM, self._old_sigterm)
            self._old_sigterm = None

    def _router_error(self, exception) -> None:
        self.stats.router_errors += 1

    def _session_timeout(self) -> None:
        self.stats.session_timeouts += 1

    def stop(self) -> None:
        """Hand the arm back to the high level; safe to call any number of times."""
        with self._lock:
            if self._stopped:
                self._release_sigterm()   # stopped from the watchdog thread, which could not
            if self._stopped or not self._connected:
                self._stopped = self._stopped or not self._connected
                return
            self._stopped = True
            self._stall_stop.set()
            interrupted = None
            a = self.api

            def step(what, call):
                nonlocal interrupted
                try:
                    call()
                except (KeyboardInterrupt, SystemExit) as e:     # finish handing back first
                    interrupted = e
                    self.stop_errors.append(f"{what}: interrupted")
                except Exception as e:
                    self.stop_errors.append(f"{what}: {type(e).__name__}: {e}")

            # Configuration calls default to a 10 s timeout; handing back must stay quick
            # when the link is gone (6 actuators x 3 tries x 10 s would be minutes).
            quick = a.RouterClientSendOptions()
            quick.timeout_ms = STOP_CALL_TIMEOUT_MS
            if self._mode_touched:
                position = a.ActuatorConfig_pb2.ControlModeInformation()
                position.control_mode = a.ActuatorConfig_pb2.ControlMode.Value("POSITION")

                for k in sorted(self._mode_touched):
                    # as on the way in: a fresh frame at the measurement right before each
                    # switch, so the position loop takes over where the actuator is
                    step("align commands before POSITION", self._realign)
                    step(f"SetControlMode(POSITION) on device {self.device_ids[k]}",
                         lambda d=self.device_ids[k]: self._retry(
                             lambda: self.actuator_config.SetControlMode(position, d, quick)))
            if self._low_level:
                servo = a.Base_pb2.ServoingModeInformation()
                servo.servoing_mode = a.Base_pb2.SINGLE_LEVEL_SERVOING
                step("SetServoingMode(SINGLE_LEVEL_SERVOING)",
                     lambda: self._retry(lambda: self.base.SetServoingMode(servo, 0, quick)))
            for manager in reversed(self._sessions):
                step("CloseSession", lambda m=manager: m.CloseSession(quick))
            for transport in reversed(self._transports):
                step("disconnect", transport.disconnect)
            try:
                atexit.unregister(self.stop)
            except Exception:
                pass
            self._release_sigterm()
            if self.stop_errors:
                self.log("kortex: stop: " + "; ".join(self.stop_errors))
            if interrupted is not None:
                raise interrupted

    @staticmethod
    def _retry(call, tries: int = 2):
        for k in range(tries):
            try:
                return call()
            except Exception:
                if k == tries - 1:
                    raise


def make_kortex_arm(ip: str | None = None, username: str | None = None,
                    password: str | None = None, **kw) -> KortexArm:
    """Factory for a registry (``--robot kinova-real``): a ``KortexArm``, not yet connected.

    The address and login come from the arguments, else from ``CHAMFER_KINOVA_IP``,
    ``CHAMFER_KINOVA_USER`` and ``CHAMFER_KINOVA_PASSWORD`` (so no password goes on a
    command line), else Kinova's factory defaults. Raises ``KortexUnavailable`` (a
    one-line RuntimeError, which ``chamfer run`` reports as one line, exit 2) when
    kortex_api is missing."""
    env = os.environ.get
    return KortexArm(ip or env("CHAMFER_KINOVA_IP", DEFAULT_IP),
                     username or env("CHAMFER_KINOVA_USER", "admin"),
                     password or env("CHAMFER_KINOVA_PASSWORD", "admin"), **kw)


def arm_for_link(link: str, **kw) -> KortexArm:
    """The arm a ``--link kortex://[USER@]IP[?NAME=VALUE&...]`` names (for the Kinova
    robot factory: the simulated plant without a link, this with one). The query sets
    ``LINK_PARAMS`` with units (``?start_tolerance=3deg``). The password comes from
    ``CHAMFER_KINOVA_PASSWORD``; a malformed link or value is a one-line ValueError."""
    u = urlparse(link)
    if u.scheme != "kortex" or not u.hostname or u.port or u.path not in ("", "/"):
        raise ValueError(f"link {link!r}: expected kortex://IP or kortex://USER@IP "
                         f"(Kortex's own ports {TCP_PORT}/{UDP_PORT} are used)")
    return make_kortex_arm(u.hostname, u.username, u.password, **(kw | link_settings(link, u.query)))


def link_settings(link: str, query: str) -> dict:
    """``LINK_PARAMS`` as a link's query writes them, in SI; anything else one line."""
    # the unit table is a leaf module, but importing it runs automata's package (the task
    # compiler), which hardware must not load (DESIGN.md: it knows nothing of tasks):
    # taken only when a link is read, under a run that has loaded it already
    from chamfer.automata.units import UnitError, parse_value

    settings = {}
    try:
        pairs = parse_qsl(query, keep_blank_values=True, strict_parsing=bool(query))
    except ValueError:
        pairs = [(query, None)]
    for name, text in pairs:
        param = LINK_PARAMS.get(name)
        where = f"link {link!r}: {name}"
        if param is None or text is None:
            raise ValueError(f"link {link!r}: {name!r} is not NAME=VALUE with NAME one of "
                             f"{', '.join(LINK_PARAMS)}")
        if name in settings:
            raise ValueError(f"{where} given twice")
        try:
            value = parse_value(text, param.quantity, what=where)
        except UnitError as e:
            raise ValueError(str(e) if str(e).startswith(where) else f"{where}: {e}") from None
        problem = param.problem(value)
        if problem:
            raise ValueError(f"{where} {problem} (got {text!r})")
        settings[name] = value
    return settings
