"""The live view: ``ironing run|debug|replay ... --serve [HOST:]PORT`` serves one web page that follows the session.

The page (``static/``: plain HTML, CSS and JavaScript, no build step, nothing
fetched from the internet) draws the tree coloured by status with the
running path and its feedback, the blackboard with what changed on the last
tick, and the cloth: the height map and light images, the detected bumps and
wrinkles with P, the plans, the iron and the simulated ground truth. In
``debug`` and ``replay`` its buttons send the terminal's commands to the same
session. Modules:

- :mod:`.server`: HTTP and server-sent events, one bounded queue per browser;
- :mod:`.view`: :class:`LiveView`, the run observer and its publisher thread;
- :mod:`.frames`: snapshots (tick thread) and frames (publisher thread);
- :mod:`.scene`, :mod:`.images`, :mod:`.values`: the cloth, its pictures, blackboard values;
- :mod:`.commands`: the terminal's and the browser's commands as one stream.

The frame format (``ironing-live/1``) is in docs/live.md.
"""

from .server import parse_address
from .view import LiveView

__all__ = ["LiveView", "parse_address"]
