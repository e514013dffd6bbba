"""plan-compare's bags: the simulator's topics plus the planner's identifier state (Fig. 7),
written only with --bags."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

import numpy as np

from spacebot_ros.params import Params

# --------------------------------------------------------------------------- Fig. 7 recording
IDENTIFIER_TOPIC = "/spacebot/identifier_state"
IDENTIFIER_TYPE = "spacebot_msgs/msg/IdentifierState"


class IdentifierStateEncoder:
    """Fast CDR of spacebot_msgs/IdentifierState for a fixed layout (per run), ~2 us a message.

    rosbags serializes one in ~120 us, too slow for 1 kHz; as ``bag.encode.TemplateEncoder``
    does for the standard topics, serialize once with sentinels and patch the float64 fields,
    the stamp and n_samples (a uint64) at their offsets.
    """

    _N_SENTINEL = 0x0123456789ABCDEF

    def __init__(
        self, kind: str, reading: str, n_theta: int, rows: int, cols: int, n_eps1: int, n_eps2: int
    ) -> None:
        from spacebot_ros.bag import encode

        self.sizes = (n_theta, n_eps1, n_eps2)
        store = encode.TYPESTORE
        msg_cls = store.types[IDENTIFIER_TYPE]

        def build(sec: int, nsec: int, v: np.ndarray) -> bytes:
            a, b = n_theta, n_theta + n_eps1
            msg = msg_cls(
                header=encode.header(sec * 1_000_000_000 + nsec),
                kind=kind,
                reading=reading,
                theta_hat=np.asarray(v[:a]),
                rows=rows,
                cols=cols,
                eps1=np.asarray(v[a:b]),
                eps2=np.asarray(v[b:-1]),
                trace_pn=float(v[-1]),
                n_samples=self._N_SENTINEL,
            )
            return store.serialize_cdr(msg, IDENTIFIER_TYPE)

        self.template = encode.TemplateEncoder(build, n_theta + n_eps1 + n_eps2 + 1)
        self.n_at = self.template.template.find(struct.pack("<Q", self._N_SENTINEL))
        if self.n_at < 0:
            raise ValueError("n_samples sentinel not found in the IdentifierState template")

    def __call__(self, t_ns: int, diag: dict[str, Any]) -> bytes:
        values = np.concatenate(
            (
                np.ravel(diag["theta_hat"]),
                np.ravel(diag["eps1"]),
                np.ravel(diag["eps2"]),
                [float(diag["trace_pn"])],
            )
        )
        buf = bytearray(self.template(t_ns, values))
        struct.pack_into("<Q", buf, self.n_at, int(diag["n_samples"]))
        return bytes(buf)


def layout_key(diag: dict[str, Any]) -> tuple[Any, ...]:
    return (
        diag["kind"],
        diag["reading"],
        int(np.size(diag["theta_hat"])),
        int(diag["rows"]),
        int(diag["cols"]),
        len(diag["eps1"]),
        len(diag["eps2"]),
    )


def recording_simulator(params: Params, planner: Any, controller: Any, diag_every: int) -> Any:
    """A Simulator that also records the planner's ``diagnostics()`` as IdentifierState.

    Until the simulator records planner internals itself (then this adds nothing): it is the
    in-process counterpart of what the planner node will publish.
    """
    from spacebot_ros import msg_schemas
    from spacebot_ros.bag import encode, topics
    from spacebot_ros.sim.simulator import Simulator

    already = any(spec.msgtype == IDENTIFIER_TYPE for spec in topics.TOPICS.values())
    spec = getattr(topics, "GRAPH_TOPICS", {}).get("identifier_state") or topics.TopicSpec(
        IDENTIFIER_TOPIC, IDENTIFIER_TYPE
    )
    if already or diag_every <= 0 or not hasattr(planner, "diagnostics"):
        return Simulator(params, planner, controller)
    if IDENTIFIER_TYPE not in encode.TYPESTORE.types:
        msg_schemas.register_types(encode.TYPESTORE)

    class _Recording(Simulator):
        def _open_bag(self, bag_root: str | Path):  # noqa: ANN202 - base class signature
            bag = super()._open_bag(bag_root)
            bag.add_topic(spec)
            self._id_encoders: dict[tuple[Any, ...], IdentifierStateEncoder] = {}
            self._id_count = 0
            return bag

        def _record(self, bag, t_ns, meas, ref, tau, mom) -> None:  # noqa: ANN001
            super()._record(bag, t_ns, meas, ref, tau, mom)
            self._id_count += 1
            if (self._id_count - 1) % diag_every:
                return
            diag = self.planner.diagnostics()
            key = layout_key(diag)
            enc = self._id_encoders.get(key)
            if enc is None:
                enc = self._id_encoders[key] = IdentifierStateEncoder(*key)
            bag.write(spec.name, t_ns, enc(t_ns, diag))

    return _Recording(params, planner, controller)


