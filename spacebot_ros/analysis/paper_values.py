"""The paper's reference results: Tables 3-6 (the paper's Section 6), window 5-40 s.

Kept as data so ``spacebot analyze --paper`` can set them beside a run's numbers. The paper's
"mean square" columns are in degrees (deg/s for the spacecraft), which only a root mean square
can be; we compare them with our RMS. Table 5/6's unit column says deg; it is read as deg/s.
"""

from __future__ import annotations

from dataclasses import dataclass

WINDOW_S: tuple[float, float] = (5.0, 40.0)
"""The window (s) over which the paper's Tables 3-6 are computed."""


@dataclass(frozen=True)
class PaperScheme:
    """One of the paper's four control schemes and its published results."""

    key: str  # S1..S4
    controller: str  # our controller.scheme value for the same scheme (config/schemes/)
    title: str  # the paper's column heading
    short: str  # a narrow column heading
    mean_error_deg: tuple[float, float, float, float]  # Table 3, joints 1-4
    ms_error_deg: tuple[float, float, float, float]  # Table 4 (steady-state "mean square")
    mean_omega_deg_s: float  # Table 5
    ms_omega_deg_s: float  # Table 6


SCHEMES: dict[str, PaperScheme] = {
    s.key: s
    for s in (
        PaperScheme(
            "S1",
            "s1_rbf",
            "Adaptive control via RBF",
            "RBF",
            (0.268, 0.432, 0.124, -0.091),
            (0.371, 0.418, 0.241, 0.201),
            -0.217,
            0.402,
        ),
        PaperScheme(
            "S2",
            "s2_elm",
            "Adaptive control via ELM",
            "ELM",
            (-0.195, 0.386, 0.175, -0.781),
            (0.429, 0.301, 0.215, 0.187),
            -0.191,
            0.381,
        ),
        PaperScheme(
            "S3",
            "s3_robust_elm",
            "Robust adaptive control via ELM",
            "robust ELM",
            (0.121, 0.258, 0.117, 0.069),
            (0.381, 0.309, 0.161, 0.182),
            -0.187,
            0.392,
        ),
        PaperScheme(
            "S4",
            "s4_pso_elm",
            "Proposed control (PSO-ELM)",
            "proposed",
            (0.117, 0.252, 0.112, 0.059),
            (0.374, 0.307, 0.151, 0.181),
            -0.172,
            0.378,
        ),
    )
}

_ALIASES: dict[str, str] = {
    **{k.lower(): k for k in SCHEMES},
    **{s.controller: s.key for s in SCHEMES.values()},  # s1_rbf .. s4_pso_elm
    **{s.controller.split("_", 1)[1]: s.key for s in SCHEMES.values()},  # rbf .. pso_elm
    "rbf_adaptive": "S1",
    "elm_robust": "S3",
    "proposed": "S4",
    "pso-elm": "S4",
    "psoelm": "S4",
}
PRESET_SUFFIXES = ("_1khz", "_paper")  # config/schemes/<scheme>_<variant>.yaml, run.name too


def scheme_key(name: str | None) -> str | None:
    """S1..S4 for a scheme name; None if not the paper's.

    Takes the project's controller.scheme values (``s4_pso_elm``), its preset names
    (``s4_pso_elm_1khz``, ``s4_pso_elm_paper``, as config/schemes/ names them), the paper's
    keys (``S4``) and short names (``pso_elm``, ``proposed``).
    """
    if not name:
        return None
    text = str(name).strip().lower()
    if text.endswith(".yaml"):
        text = text.rsplit("/", 1)[-1][: -len(".yaml")]
    for suffix in PRESET_SUFFIXES:
        if text.endswith(suffix) and text[: -len(suffix)] in _ALIASES:
            text = text[: -len(suffix)]
    return _ALIASES.get(text)


def paper_table_values(key: str) -> dict[str, list[float]]:
    """One scheme's Tables 3-6 in the layout of our metrics (per-joint lists, ω0 as 1-lists)."""
    s = SCHEMES[key]
    return {
        "table3": list(s.mean_error_deg),
        "table4": list(s.ms_error_deg),
        "table5": [s.mean_omega_deg_s],
        "table6": [s.ms_omega_deg_s],
    }
