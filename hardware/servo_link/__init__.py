"""The servo link: motor commands out, encoders and the wrist wrench back, over UDP.

protocol.py  the wire format (versioned; the packet tables are there)
client.py    ``UdpServoClient``: the controller's side, a motor-space Robot
servo.py     ``Servo``: the servo computer's rules (period tags, safe action, watchdog)
emulator.py  ``serve``: a Servo over the MuJoCo plant on a real-time clock, own process
realtime.py  collector off, tight sleeps, optional SCHED_FIFO for the 1 kHz loops
"""

from .client import LinkError, LinkStats, UdpServoClient
from .protocol import VERSION, ProtocolError, parse_link
from .servo import Servo

__all__ = ["VERSION", "LinkError", "LinkStats", "ProtocolError", "Servo", "UdpServoClient", "parse_link"]
