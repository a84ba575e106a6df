"""Camera drivers: recorded scans played back, and Kinect-family RGB-D cameras through Open3D.

A colour image depends on which lamps are on. Cameras learn it from the
rig's lights driver through ``context.shared[LAMP_STATE_KEY]``: a callable
returning ``(light 1 on, light 2 on)`` that the lights drivers of this
package family (``cia401_lights``, ``recorded_lights``) publish when they are
built. A camera without a publisher in its rig takes both lamps as off.
"""

from __future__ import annotations

LAMP_STATE_KEY = "lamp_state"


def lamp_state(context) -> tuple[bool, bool]:
    """The lamps as the rig's lights driver last confirmed them; (False, False) without one."""
    source = context.shared.get(LAMP_STATE_KEY) if context is not None else None
    if source is None:
        return (False, False)
    on = tuple(bool(x) for x in source())
    return (on[0], on[1])
