"""The servo computer's side of the link as logic only: no socket, no clock.

``Servo`` takes datagrams (``receive``) and runs periods (``step``); the emulator
(emulator.py) feeds it from a socket on a real-time clock, the tests feed it directly.
The rules a servo engineer would set:

- a command is applied only in the period it was computed for (its ``period`` field is
  the seq of the state it was computed from); one that comes after its period has begun
  is late and is dropped, never applied later;
- a period with no fresh command runs the servo's *safe action* (its local gravity hold
  and damping: the arm neither falls nor keeps the last torque), flagged MISSED;
- after ``watchdog`` missed periods in a row the servo latches FAULT and brakes (holds
  the position where it faulted) until the controller says HELLO again;
- before the first command of a session the plant is frozen (an emulator's stand-in for
  a braked arm), so simulated time starts when the controller's loop does.
"""

from __future__ import annotations

import math

from .protocol import (BYE, CLIPPED, CMD, CMD_MAGIC, FAULT, HEADER, HELLO, HOLD, IDLE, MISSED, PING,
                       STATE, VERSION, encode_state)


class Servo:
    """One session at a time. ``plant`` is a motor-space Robot (read/write/set_enabled,
    dt, n); ``safe_action(psi, dpsi, brake_at)`` returns the raw motor command of the
    servo's own fallback (``brake_at`` None: gravity hold + damping; a position: brake
    there); ``limit``: the servo's own |command| limits (it echoes min(theirs, ours))."""

    def __init__(self, plant, safe_action, *, watchdog: int = 10, limit=None):
        self.plant = plant
        self.safe_action = safe_action
        self.watchdog = watchdog
        self.n = plant.n
        self.dt = plant.dt
        self.own_limit = tuple([math.inf] * self.n if limit is None else map(float, limit))
        self.limit = self.own_limit
        self.client = None
        self.idle = True          # session open, no command yet: plant frozen
        self.faulted = False
        self.closed = False       # BYE received
        self.seq = 0              # periods run in this session: the state's seq
        self.last_cmd_seq = 0
        self.heartbeat = 0
        self._pending = None      # (seq, t_send, command) for period self.seq
        self._hold_request = False
        self._brake_at = None
        self._ack, self._t_echo = 0, 0.0
        self._flags = 0
        self._enable = (1 << self.n) - 1
        self._in_a_row = 0
        self._state = plant.read()
        self.buf = bytearray(STATE.size)
        self.missed_at: list[int] = []
        self.counts = dict(periods=0, applied=0, missed=0, late=0, lost=0, out_of_order=0,
                           holds=0, braked=0, clipped=0, bad=0, other_version=0, watchdog_faults=0)

    @property
    def command_in(self) -> bool:
        """The command for the coming period (``seq``) has arrived."""
        return self._pending is not None

    # -- datagrams in --------------------------------------------------------------------

    def receive(self, data, addr) -> str | None:
        """Take one datagram. Returns what the emulator should do now: "reply" (send the
        current state to ``addr``), "armed" (the first command came: start the clock),
        "bye", or None."""
        c = self.counts
        if len(data) < HEADER.size:
            c["bad"] += 1
            return None
        magic, version = HEADER.unpack_from(data)
        if magic != CMD_MAGIC:
            c["bad"] += 1
            return None
        if version != VERSION or len(data) != CMD.size:
            # answer in our version: the controller can then say who speaks what
            c["other_version" if version != VERSION else "bad"] += 1
            return "reply" if version != VERSION else None
        (_, _, flags, seq, period, heartbeat, t_send, enable,
         c0, c1, c2, c3, l0, l1, l2, l3) = CMD.unpack_from(data)
        if flags & HELLO:
            self._open(addr, seq, (l0, l1, l2, l3))
            return "reply"
        if addr != self.client:
            c["bad"] += 1
            return None
        if seq <= self.last_cmd_seq:
            c["out_of_order"] += 1
            return None
        if seq > self.last_cmd_seq + 1:
            c["lost"] += seq - self.last_cmd_seq - 1
        self.last_cmd_seq = seq
        self.heartbeat = heartbeat
        if flags & PING:
            return None
        if flags & BYE:
            self.closed = True
            self._brake_at = self._state.q.copy()
            return "bye"
        if flags & HOLD:
            self._set_limit((l0, l1, l2, l3))
            if self.idle:
                return "reply"
            self._hold_request = True
            return None
        if period < self.seq:
            c["late"] += 1
            return None
        if period > self.seq:    # computed from a state we never sent: not ours to run
            c["bad"] += 1
            return None
        self._set_limit((l0, l1, l2, l3))
        if enable != self._enable:
            self._enable = enable
            self.plant.set_enabled([(enable >> k) & 1 for k in range(self.n)])
        self._pending = (seq, t_send, (c0, c1, c2, c3))
        if self.idle:
            self.idle = False
            return "armed"
        return None

    def _open(self, addr, seq, limit) -> None:
        self.client = addr
        self.idle, self.faulted, self.closed = True, False, False
        self.last_cmd_seq = seq
        self._pending, self._hold_request, self._brake_at = None, False, None
        self._in_a_row = 0
        self._set_limit(limit)

    def _set_limit(self, requested) -> None:
        if requested != self.limit:
            self.limit = tuple(min(abs(r), o) for r, o in zip(requested, self.own_limit))

    # -- one period ----------------------------------------------------------------------

    def step(self) -> None:
        """Run the period ``self.seq``: its command if one came in time, else the safe
        action; then the plant advances by dt and the state for ``seq + 1`` is ready."""
        c = self.counts
        s = self._state
        pending, self._pending = self._pending, None
        flags = 0
        if self.faulted or self.closed:
            u = self.safe_action(s.q, s.dq, self._brake_at)
            c["braked"] += 1
        elif self._hold_request:
            # the controller asks to hold (it faulted, or it has nothing for us): brake
            self._hold_request = False
            if self._brake_at is None:
                self._brake_at = s.q.copy()
            u = self.safe_action(s.q, s.dq, self._brake_at)
            c["holds"] += 1
            self._ack, self._t_echo = 0, 0.0
        elif pending is None:
            u = self.safe_action(s.q, s.dq, None)
            flags |= MISSED
            c["missed"] += 1
            if len(self.missed_at) < 20:
                self.missed_at.append(self.seq)     # for reports: where the misses were
            self._in_a_row += 1
            self._ack, self._t_echo = 0, 0.0
            if self._in_a_row >= self.watchdog:
                self.faulted = True
                self._brake_at = s.q.copy()
                c["watchdog_faults"] += 1
        else:
            self._ack, self._t_echo, cmd = pending
            self._in_a_row = 0
            self._brake_at = None
            lim = self.limit
            u = [min(max(v, -m), m) for v, m in zip(cmd, lim)]
            if u != list(cmd):
                flags |= CLIPPED
                c["clipped"] += 1
            c["applied"] += 1
        self.plant.write(u)
        self._state = self.plant.read()
        self.seq += 1
        c["periods"] += 1
        self._flags = flags

    # -- the state out -------------------------------------------------------------------

    def packet(self) -> bytearray:
        """The current state as a STATE datagram (in the preallocated buffer)."""
        s, c = self._state, self.counts
        flags = self._flags | (FAULT if self.faulted else 0) | (IDLE if self.idle else 0)
        return encode_state(self.buf, flags, self.seq, self._ack, self.heartbeat, s.t,
                            self._t_echo, s.q.tolist(), s.dq.tolist(), s.wrench.tolist(),
                            self.limit, (c["late"], c["lost"], c["out_of_order"], c["missed"]))
