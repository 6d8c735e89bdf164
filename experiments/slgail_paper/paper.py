"""The paper's reported numbers (Hu et al., Biomimetics 2024, Tables 2–4), the values to beat.

Layout: ``PAPER_RESULTS[env][algorithm][metric]`` is a 3-tuple (X, Y, Z for errors in metres; joints
1, 2, 3 for AAT in N·m). The paper reports AAT only for DFENV.
"""

from __future__ import annotations

ALGORITHMS = ("SAC", "SAC-GAIL", "SAC-LSTM", "SL-GAIL")

PAPER_RESULTS: dict[str, dict[str, dict[str, tuple[float, float, float]]]] = {
    "DFENV": {
        "SAC": {"aae": (0.0123, 0.0088, 0.0081), "aat": (3.5349, 3.4609, 2.9630), "rmse": (0.0158, 0.0206, 0.0099)},
        "SAC-GAIL": {"aae": (0.0044, 0.0123, 0.0081), "aat": (1.9642, 2.6186, 2.3313), "rmse": (0.0112, 0.0240, 0.0088)},
        "SAC-LSTM": {"aae": (0.0062, 0.0072, 0.0063), "aat": (2.2820, 1.8884, 0.9714), "rmse": (0.0110, 0.0213, 0.0116)},
        "SL-GAIL": {"aae": (0.0058, 0.0066, 0.0038), "aat": (1.1057, 0.7469, 0.4388), "rmse": (0.0101, 0.01975, 0.0052)},
    },
    "DENV": {
        "SAC": {"aae": (0.0176, 0.0137, 0.0099), "rmse": (0.0221, 0.0274, 0.0128)},
        "SAC-GAIL": {"aae": (0.0061, 0.0177, 0.0102), "rmse": (0.0123, 0.0279, 0.0124)},
        "SAC-LSTM": {"aae": (0.0098, 0.0118, 0.0098), "rmse": (0.0124, 0.0234, 0.0127)},
        "SL-GAIL": {"aae": (0.0059, 0.0066, 0.0042), "rmse": (0.0102, 0.0196, 0.0052)},
    },
}
