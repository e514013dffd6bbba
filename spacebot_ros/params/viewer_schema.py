"""Parameters of the viewer node (docs/visualization.md): the robot's markers and the live
Foxglove view.

``rate`` is also read by the in-process simulator, which writes the same markers into its bags
at the same rate. The marker rate counts simulated time (one MarkerArray every
``round(1 / (rate * run.dt))`` steps), so a lockstep bag holds the same markers at any speed.
"""

from __future__ import annotations

from spacebot_ros.params.spec import ParamSpec, _b, _d, _i, _s

VIEWER_PARAMS: dict[str, ParamSpec] = {
    "rate": _d(50.0, "Markers (/spacebot/robot_markers) per simulated second: one MarkerArray "
               "every round(1 / (rate * run.dt)) steps", 0.0, 1000.0, True),
    "poll_period": _d(0.02, "Wall seconds between two takes of the states that have arrived "
                      "(the viewer wakes at this rate, never once per 1 kHz message)",
                      1e-3, 1.0, True),
    "queue_depth": _i(100000, "Depth of the viewer's state subscriptions (KEEP_LAST): how far "
                      "it may fall behind the loop without missing a marker state", 1,
                      10_000_000),
    "run_info_file": _s("", "JSON file with the run's metadata (bringup writes it): the payload "
                        "drawn is the plant's (payload.*); empty: no payload is drawn"),
    "foxglove.enabled": _b(False, "Serve the graph's topics live over the Foxglove SDK's "
                           "WebSocket server (bringup --foxglove)"),
    "foxglove.host": _s("127.0.0.1", "Address the Foxglove server binds to (bringup "
                        "--foxglove-host); 0.0.0.0 exposes it to the network"),
    "foxglove.port": _i(8765, "TCP port of the Foxglove server (bringup --foxglove PORT); "
                        "0: any free port", 0, 65535),
    "foxglove.rate": _d(50.0, "Most messages per simulated second forwarded live per state "
                        "topic (joint states, base twist, reference, torques); markers go at "
                        "their own rate", 0.0, 1000.0, True),
}
