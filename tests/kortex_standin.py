"""A stand-in for Kinova's ``kortex_api``: the modules, classes, messages and enums
``hardware/kinova_kortex.py`` imports, backed by a small simulated Gen3 Lite that records
every call in order.

Only what the backend uses, with the names, signatures and values of the real API
(Kinovarobotics/Kinova-kortex2_Gen3_G3L: api_python docs and examples, and the wheel's
generated ``client_stubs``). Behaviour copied from the real arm where it is documented:

- messages are closed like protobuf messages: setting a field that does not exist
  raises ``AttributeError`` (so a misspelt field fails a test instead of vanishing);
- repeated fields grow through ``add()``;
- positions are reported in degrees in [0, 360), velocities in degrees per second,
  currents in amperes;
- ``BaseCyclic.Refresh`` outside low-level servoing raises (Kortex answers
  WRONG_SERVOING_MODE); ``RefreshFeedback`` works in any mode. The client that ran 002's
  experiments sends ``Refresh(command)`` only while its controller is connected in low
  level and not changing servoing mode, ``RefreshFeedback()`` otherwise, and takes a
  ``KServerException`` from ``Refresh`` as control lost
  (tud-amr/mobile-manipulator-compliance, ``kinova_compliant_control/kinova/kortex_client.py``,
  ``KortexClient._refresh``);
- as the real arm did for the client that ran 002's experiments
  (tud-amr/mobile-manipulator-compliance, ``kinova/kortex_client.py``): ``SetControlMode
  (POSITION)`` is accepted in single-level servoing (that client sets it on every
  actuator before switching to low level; CURRENT only after), frames are taken whatever
  their ``frame_id`` and ``command_id`` (that client never sets either), actuator ``flags``
  1 enables servoing, the device ids are 1, 2, 3, 4, 5, 7, and a tripped actuator shows
  in its feedback's ``fault_bank_a`` (that client stops its controller on any bit);
- ControlMode values POSITION 1, CURRENT 4; ServoingMode SINGLE_LEVEL 2, LOW_LEVEL 3;
  DeviceTypes BIG 3, SMALL 4, INTERCONNECT 5, GRIPPER 6, MEDIUM 7.

The plant is deliberately crude (each actuator in current mode turns at a speed
proportional to its current above the one that held it in position mode; in position mode it stays where it is commanded); it exists
to check what the backend sends, not physics. A *jump* is recorded whenever an
actuator is switched to another control mode or handed a position command that differs
from where it is.
"""

from __future__ import annotations

import sys
import types

POSITION, CURRENT = 1, 4
SINGLE_LEVEL_SERVOING, LOW_LEVEL_SERVOING = 2, 3
DEVICE_TYPES = dict(UNSPECIFIED_DEVICE_TYPE=0, BASE=1, VISION=2, BIG_ACTUATOR=3,
                    SMALL_ACTUATOR=4, INTERCONNECT=5, GRIPPER=6, MEDIUM_ACTUATOR=7,
                    XBIG_ACTUATOR=8)
CONTROL_MODES = dict(NONE=0, POSITION=1, VELOCITY=2, TORQUE=3, CURRENT=4, CUSTOM=5)


class KServerException(Exception):
    """What Kortex raises when the arm refuses a call."""


class Message:
    """A closed record, like a protobuf message: unknown fields are an error."""

    __slots__ = ()
    _defaults: dict = {}

    def __init__(self, **kw):
        for k, v in self._defaults.items():
            object.__setattr__(self, k, v() if callable(v) else v)
        for k, v in kw.items():
            setattr(self, k, v)

    def snapshot(self) -> dict:
        return {k: getattr(self, k) for k in self._defaults}


def message(name: str, **defaults):
    return type(name, (Message,), {"__slots__": tuple(defaults), "_defaults": defaults})


class Repeated(list):
    def __init__(self, kind):
        super().__init__()
        self.kind = kind

    def add(self):
        item = self.kind()
        self.append(item)
        return item


class Enum:
    def __init__(self, values: dict):
        self.values = values

    def Value(self, name: str) -> int:
        return self.values[name]

    def Name(self, value: int) -> str:
        return {v: k for k, v in self.values.items()}[value]


ActuatorCommand = message("ActuatorCommand", command_id=0, flags=0, position=0.0, velocity=0.0,
                          torque_joint=0.0, current_motor=0.0)
ActuatorFeedbackMsg = message("ActuatorFeedback", command_id=0, status_flags=0, jitter_comm=0,
                              position=0.0, velocity=0.0, torque=0.0, current_motor=0.0,
                              voltage=24.0, temperature_motor=30.0, temperature_core=35.0,
                              fault_bank_a=0, fault_bank_b=0, warning_bank_a=0,
                              warning_bank_b=0)
Command = message("Command", frame_id=0, actuators=lambda: Repeated(ActuatorCommand),
                  interconnect=None)
Feedback = message("Feedback", actuators=lambda: Repeated(ActuatorFeedbackMsg), base=None,
                   interconnect=None)
CreateSessionInfo = message("CreateSessionInfo", username="", password="",
                            session_inactivity_timeout=0, connection_inactivity_timeout=0)
ServoingModeInformation = message("ServoingModeInformation", servoing_mode=0)
ControlModeInformation = message("ControlModeInformation", control_mode=0)
DeviceHandle = message("DeviceHandle", device_type=0, device_identifier=0, order=0)
DeviceHandles = message("DeviceHandles", device_handle=lambda: Repeated(DeviceHandle))


class FakeClock:
    """Simulated monotonic time: reading it moves it on by a microsecond (so a spin-wait
    ends), ``sleep`` moves it on by the time slept."""

    def __init__(self, t: float = 100.0):
        self.t = t

    def __call__(self) -> float:
        self.t += 1e-6
        return self.t

    def sleep(self, s: float) -> None:
        self.t += max(s, 0.0)


class StandInArm:
    """The simulated Gen3 Lite and the recorder of the calls made to it.

    ``refresh_errors``: indices of ``Refresh`` calls (0 = the first) that raise a timeout;
    ``late``: {index: seconds} that ``Refresh`` call takes; ``interrupt_at``: the index of
    a ``Refresh`` that raises KeyboardInterrupt; ``fail``: {call name: exception} raised
    by that call every time."""

    def __init__(self, n: int = 6, device_ids=(1, 2, 3, 4, 5, 7),
                 start_deg=(350.0, 15.0, 80.0, 300.0, 2.0, 179.0),
                 hold_current=(0.4, 1.1, 0.6, 0.2, 0.15, 0.05), clock=None,
                 deg_per_s_per_amp: float = 200.0, rtt: float = 2e-4,
                 config_latency: float = 0.005):
        self.n = n
        self.device_ids = list(device_ids)
        self.position = list(start_deg)[:n]
        self.velocity = [0.0] * n
        self.current = list(hold_current)[:n]
        self.hold_current = list(hold_current)[:n]
        self.mode = {d: POSITION for d in self.device_ids}
        self.servoing = SINGLE_LEVEL_SERVOING
        self.clock = clock or FakeClock()
        self.gain = deg_per_s_per_amp
        self.rtt = rtt
        self.following_error_deg = 5.0
        self.jump_deg = 0.5           # a mode switch this far from the command is a jump
        self.config_latency = config_latency   # s a configuration call (TCP) takes
        self.calls: list[tuple] = []
        self.frames: list[dict] = []      # every Refresh command, as sent
        self.jumps: list[str] = []
        self.last_command: dict | None = None
        self.refresh_errors: set[int] = set()
        self.late: dict[int, float] = {}
        self.interrupt_at: int | None = None
        self.sigterm_at: int | None = None
        self.fail: dict[str, BaseException] = {}
        self.fault_bank_a: dict[int, int] = {}   # actuator index -> fault bits it reports
        self.connected: dict[int, bool] = {}
        self.sessions_open = 0
        self.session_timeout_callbacks: list = []
        self._refreshes = 0

    def record(self, name, *args):
        self.calls.append((name, *args))
        if name in self.fail:
            raise self.fail[name]

    def names(self) -> list[str]:
        return [c[0] for c in self.calls]

    # ---- what the arm does
    def feedback(self) -> Feedback:
        fb = Feedback()
        for k in range(self.n):
            a = fb.actuators.add()
            a.position = self.position[k] % 360.0
            a.velocity = self.velocity[k]
            a.current_motor = self.current[k]
            a.fault_bank_a = self.fault_bank_a.get(k, 0)
        return fb

    def refresh(self, command: Command, device_id, options) -> Feedback:
        index = self._refreshes
        self._refreshes += 1
        snap = {"frame_id": command.frame_id,
                "actuators": [a.snapshot() for a in command.actuators],
                "timeout_ms": options.timeout_ms,
                "modes": [self.mode[d] for d in self.device_ids]}
        self.record("BaseCyclic.Refresh", command.frame_id)
        if self.servoing != LOW_LEVEL_SERVOING:
            raise KServerException("WRONG_SERVOING_MODE: must be low level servoing mode")
        self.clock.sleep(self.rtt + self.late.get(index, 0.0))
        if index == self.interrupt_at:
            raise KeyboardInterrupt
        if index == self.sigterm_at:
            import os
            import signal
            os.kill(os.getpid(), signal.SIGTERM)   # as `kill PID` from a shell
        if index in self.refresh_errors:
            raise TimeoutError("Refresh timed out")
        self.frames.append(snap)
        self.last_command = snap
        for k, d in enumerate(self.device_ids):
            a = snap["actuators"][k]
            if self.mode[d] == CURRENT:
                # the actuator still checks its position command: a stale one is a
                # following error (Kinova's example keeps it at the measurement)
                if abs(_diff(a["position"], self.position[k])) > self.following_error_deg:
                    self.jumps.append(f"frame {command.frame_id}: actuator {k} following error")
                # the holding current balances the load (gravity): the rest accelerates
                self.current[k] = a["current_motor"]
                self.velocity[k] = self.gain * (a["current_motor"] - self.hold_current[k])
            else:
                if abs(_diff(a["position"], self.position[k])) > self.jump_deg:
                    self.jumps.append(f"frame {command.frame_id}: actuator {k} position "
                                      f"commanded {a['position']:.3f}, at {self.position[k]:.3f}")
                self.position[k] = a["position"] % 360.0
                self.velocity[k] = 0.0
                self.current[k] = self.hold_current[k]
        self.advance(0.001)
        return self.feedback()

    def advance(self, seconds: float) -> None:
        """Actuators in current mode keep turning while the arm answers other calls."""
        for k, d in enumerate(self.device_ids):
            if self.mode[d] == CURRENT:
                self.position[k] = (self.position[k] + self.velocity[k] * seconds) % 360.0

    def set_control_mode(self, info, device_id, timeout_ms=10000):
        self.record("ActuatorConfig.SetControlMode", info.control_mode, device_id, timeout_ms)
        k = self.device_ids.index(device_id)
        if self.servoing != LOW_LEVEL_SERVOING:
            if info.control_mode != POSITION:
                raise KServerException("control mode changes other than POSITION need "
                                       "low-level servoing")
            # the high level holds the arm: position mode there is where it already is
            self.advance(self.config_latency)
            self.mode[device_id] = POSITION
            return
        self.advance(self.config_latency / 2)    # the call reaches the arm
        last = self.last_command["actuators"][k] if self.last_command else None
        if last is None or abs(_diff(last["position"], self.position[k])) > self.jump_deg:
            self.jumps.append(f"mode change on device {device_id} with a stale position command")
        elif info.control_mode == CURRENT and abs(last["current_motor"] - self.current[k]) > 1e-9:
            self.jumps.append(f"CURRENT on device {device_id}: command {last['current_motor']}"
                              f" A, drawing {self.current[k]} A")
        self.mode[device_id] = info.control_mode
        if info.control_mode == POSITION and last is not None:
            # the position loop takes over at the last commanded position
            self.position[k] = last["position"] % 360.0
            self.velocity[k] = 0.0
            self.current[k] = self.hold_current[k]
        self.advance(self.config_latency / 2)    # and its answer comes back

    # ---- the modules
    def modules(self) -> dict[str, types.ModuleType]:
        arm = self

        class TCPTransport:
            name = "TCPTransport"
            kind = "tcp"

            def connect(self, ip, port):
                arm.record(f"{self.name}.connect", ip, port)
                self.port = port
                arm.connected[port] = True

            def disconnect(self):
                arm.record(f"{self.name}.disconnect")
                arm.connected[self.port] = False

        class UDPTransport(TCPTransport):
            name = "UDPTransport"
            kind = "udp"

        class RouterClientSendOptions:
            def __init__(self):
                self.andForget = False
                self.delay_ms = 0
                self.timeout_ms = 10000

            def getTimeoutInSecond(self):
                return self.timeout_ms / 1000

        class RouterClient:
            def __init__(self, transport, errorCallback=None):
                self.transport = transport
                self.errorCallback = errorCallback

        class SessionManager:
            def __init__(self, router, connectionTimeoutCallback=None):
                self.router = router
                arm.session_timeout_callbacks.append(connectionTimeoutCallback)

            def CreateSession(self, info):
                arm.record("SessionManager.CreateSession", self.router.transport.kind,
                           info.snapshot())
                arm.sessions_open += 1

            def CloseSession(self, options=None):
                arm.record("SessionManager.CloseSession", self.router.transport.kind,
                           _timeout(options))
                arm.sessions_open -= 1

        class BaseClient:
            def __init__(self, router):
                assert router.transport.kind == "tcp", "BaseClient belongs on the TCP router"

            def SetServoingMode(self, info, deviceId=0, options=None):
                arm.record("Base.SetServoingMode", info.servoing_mode, _timeout(options))
                arm.servoing = info.servoing_mode

            def GetServoingMode(self, deviceId=0, options=None):
                arm.record("Base.GetServoingMode")
                return ServoingModeInformation(servoing_mode=arm.servoing)

        class BaseCyclicClient:
            def __init__(self, router):
                assert router.transport.kind == "udp", "BaseCyclic belongs on the UDP router"

            def Refresh(self, command, deviceId=0, options=RouterClientSendOptions()):
                return arm.refresh(command, deviceId, options)

            def RefreshFeedback(self, deviceId=0, options=None):
                arm.record("BaseCyclic.RefreshFeedback")
                return arm.feedback()

        class ActuatorConfigClient:
            def __init__(self, router):
                assert router.transport.kind == "tcp"

            def SetControlMode(self, controlmodeinformation, deviceId=0, options=None):
                arm.set_control_mode(controlmodeinformation, deviceId, _timeout(options))

        class DeviceManagerClient:
            def __init__(self, router):
                assert router.transport.kind == "tcp"

            def ReadAllDevices(self, deviceId=0, options=None):
                arm.record("DeviceManager.ReadAllDevices")
                handles = DeviceHandles()
                base = handles.device_handle.add()
                base.device_type, base.device_identifier, base.order = DEVICE_TYPES["BASE"], 0, 0
                sizes = ["MEDIUM_ACTUATOR", "BIG_ACTUATOR", "MEDIUM_ACTUATOR",
                         "SMALL_ACTUATOR", "SMALL_ACTUATOR", "SMALL_ACTUATOR"]
                # listed out of order, with the interconnect between them
                for k in reversed(range(arm.n)):
                    h = handles.device_handle.add()
                    h.device_type = DEVICE_TYPES[sizes[k % len(sizes)]]
                    h.device_identifier = arm.device_ids[k]
                    h.order = k + 1
                inter = handles.device_handle.add()
                inter.device_type, inter.device_identifier, inter.order = \
                    DEVICE_TYPES["INTERCONNECT"], 6, 7
                return handles

        def module(name, **attrs):
            m = types.ModuleType(name)
            m.__dict__.update(attrs)
            return m

        enum_module = lambda name, values, **extra: module(name, **values, **extra)  # noqa: E731
        stubs = "kortex_api.autogen.client_stubs."
        msgs = "kortex_api.autogen.messages."
        Session_pb2 = module(msgs + "Session_pb2", CreateSessionInfo=CreateSessionInfo)
        Base_pb2 = enum_module(msgs + "Base_pb2",
                               dict(UNSPECIFIED_SERVOING_MODE=0,
                                    SINGLE_LEVEL_SERVOING=SINGLE_LEVEL_SERVOING,
                                    LOW_LEVEL_SERVOING=LOW_LEVEL_SERVOING, BYPASS_SERVOING=4),
                               ServoingModeInformation=ServoingModeInformation)
        BaseCyclic_pb2 = module(msgs + "BaseCyclic_pb2", Command=Command, Feedback=Feedback,
                                ActuatorCommand=ActuatorCommand,
                                ActuatorFeedback=ActuatorFeedbackMsg)
        ActuatorConfig_pb2 = enum_module(msgs + "ActuatorConfig_pb2", CONTROL_MODES,
                                         ControlMode=Enum(CONTROL_MODES),
                                         ControlModeInformation=ControlModeInformation)
        Common_pb2 = enum_module(msgs + "Common_pb2", DEVICE_TYPES)
        messages = module("kortex_api.autogen.messages", Session_pb2=Session_pb2,
                          Base_pb2=Base_pb2, BaseCyclic_pb2=BaseCyclic_pb2,
                          ActuatorConfig_pb2=ActuatorConfig_pb2, Common_pb2=Common_pb2)
        return {
            "kortex_api": module("kortex_api"),
            "kortex_api.TCPTransport": module("kortex_api.TCPTransport", TCPTransport=TCPTransport),
            "kortex_api.UDPTransport": module("kortex_api.UDPTransport", UDPTransport=UDPTransport),
            "kortex_api.RouterClient": module("kortex_api.RouterClient", RouterClient=RouterClient,
                                              RouterClientSendOptions=RouterClientSendOptions),
            "kortex_api.SessionManager": module("kortex_api.SessionManager",
                                                SessionManager=SessionManager),
            "kortex_api.autogen": module("kortex_api.autogen"),
            "kortex_api.autogen.client_stubs": module("kortex_api.autogen.client_stubs"),
            stubs + "BaseClientRpc": module(stubs + "BaseClientRpc", BaseClient=BaseClient),
            stubs + "BaseCyclicClientRpc": module(stubs + "BaseCyclicClientRpc",
                                                  BaseCyclicClient=BaseCyclicClient),
            stubs + "ActuatorConfigClientRpc": module(stubs + "ActuatorConfigClientRpc",
                                                      ActuatorConfigClient=ActuatorConfigClient),
            stubs + "DeviceManagerClientRpc": module(stubs + "DeviceManagerClientRpc",
                                                     DeviceManagerClient=DeviceManagerClient),
            "kortex_api.autogen.messages": messages,
            msgs + "Session_pb2": Session_pb2, msgs + "Base_pb2": Base_pb2,
            msgs + "BaseCyclic_pb2": BaseCyclic_pb2,
            msgs + "ActuatorConfig_pb2": ActuatorConfig_pb2, msgs + "Common_pb2": Common_pb2,
        }

    def install(self, monkeypatch) -> None:
        """Put the stand-in modules into ``sys.modules`` for one test."""
        for name in [m for m in sys.modules if m == "kortex_api" or m.startswith("kortex_api.")]:
            monkeypatch.delitem(sys.modules, name)
        for name, mod in self.modules().items():
            monkeypatch.setitem(sys.modules, name, mod)


def _timeout(options) -> int:
    """The timeout a call was given (RouterClientSendOptions' default: 10000 ms)."""
    return 10000 if options is None else options.timeout_ms


def _diff(a: float, b: float) -> float:
    """a - b in degrees, folded into (-180, 180]."""
    d = (a - b) % 360.0
    return d - 360.0 if d > 180.0 else d
