"""The PRISM paper's published numbers, transcribed from its Results section.

Keys are this toolkit's condition ids (A*+GAN -> ``gan+astar`` and so on, see
``PAPER_NAMES``).  Values are ``(mean, sd)`` across the paper's five
estimate-level evaluations; success in percent, steps and excess in moves.
Sources: Table 1 (per randomness level), Table 3 (overall), Table 2 (direct
world-model evaluation), the Figure 3 regression (slope, R^2) and the overall
excess path quoted in "Excess Geometric Path Length".
"""

from __future__ import annotations

#: The paper's method names for our condition ids, in the paper's table order.
PAPER_NAMES: dict[str, str] = {
    "gan+astar": "A*+GAN",
    "memory+astar": "Memory-only A*",
    "no-memory+astar": "A*+GAN, no memory",
    "dqn-no-memory": "DQN, no memory",
    "dqn-memory": "DQN+memory",
    "dqn-gan": "DQN+GAN",
}

METRIC_NAMES: dict[str, str] = {
    "success_rate": "Success rate (%)",
    "steps_all": "All-episode steps",
    "steps_success": "Successful-episode steps",
    "excess_path": "Successful-episode excess path",
}

# Table 1: condition -> randomness -> (success, steps_all, steps_success, excess), each (mean, sd).
_T1 = {
    "gan+astar": {
        0.00: ((100.00, 0.00), (9.11, 1.76), (9.11, 1.76), (3.95, 1.76)),
        0.25: ((99.80, 0.27), (9.32, 1.08), (9.14, 0.95), (3.92, 0.95)),
        0.50: ((100.00, 0.00), (10.53, 1.14), (10.53, 1.14), (4.99, 1.14)),
        0.75: ((100.00, 0.00), (12.87, 0.78), (12.87, 0.78), (6.79, 0.78)),
        1.00: ((99.30, 0.27), (14.45, 0.52), (13.96, 0.61), (7.45, 0.60)),
    },
    "memory+astar": {
        0.00: ((100.00, 0.00), (10.14, 0.00), (10.14, 0.00), (4.98, 0.00)),
        0.25: ((99.50, 0.00), (10.41, 0.00), (9.96, 0.00), (4.75, 0.00)),
        0.50: ((100.00, 0.00), (11.69, 0.00), (11.69, 0.00), (6.14, 0.00)),
        0.75: ((99.70, 0.45), (13.36, 0.00), (13.30, 0.08), (7.23, 0.07)),
        1.00: ((98.80, 0.76), (14.92, 0.43), (14.36, 0.49), (7.87, 0.49)),
    },
    "no-memory+astar": {
        0.00: ((96.90, 2.86), (11.58, 2.83), (8.74, 1.79), (3.63, 1.77)),
        0.25: ((96.40, 2.61), (12.44, 2.77), (9.17, 1.66), (4.02, 1.65)),
        0.50: ((95.70, 2.75), (14.19, 2.68), (10.32, 1.79), (4.85, 1.78)),
        0.75: ((89.80, 6.94), (20.00, 4.88), (10.82, 1.96), (4.97, 1.79)),
        1.00: ((85.90, 13.35), (25.32, 9.29), (12.65, 3.80), (6.54, 3.36)),
    },
    "dqn-no-memory": {
        0.00: ((20.90, 11.98), (79.84, 11.50), (3.41, 0.44), (0.04, 0.04)),
        0.25: ((22.90, 10.31), (77.88, 9.89), (3.29, 0.35), (0.03, 0.04)),
        0.50: ((19.30, 9.20), (81.30, 8.90), (3.10, 0.29), (0.02, 0.03)),
        0.75: ((16.80, 8.30), (83.72, 8.01), (3.03, 0.23), (0.04, 0.06)),
        1.00: ((14.70, 7.34), (85.75, 7.10), (3.05, 0.19), (0.03, 0.07)),
    },
    "dqn-memory": {
        0.00: ((18.50, 10.98), (82.22, 10.48), (3.64, 0.87), (0.28, 0.20)),
        0.25: ((18.20, 10.84), (82.48, 10.35), (3.46, 0.70), (0.29, 0.08)),
        0.50: ((16.40, 11.03), (84.18, 10.60), (3.59, 0.61), (0.14, 0.13)),
        0.75: ((18.00, 11.08), (82.69, 10.62), (3.69, 0.53), (0.27, 0.11)),
        1.00: ((14.40, 10.00), (86.18, 9.54), (3.93, 1.03), (0.25, 0.28)),
    },
    "dqn-gan": {
        0.00: ((7.60, 6.34), (92.77, 6.06), (4.92, 1.13), (1.86, 1.64)),
        0.25: ((7.60, 6.01), (92.66, 5.80), (3.43, 1.09), (0.98, 1.08)),
        0.50: ((9.10, 7.25), (91.28, 6.95), (4.31, 2.42), (1.62, 2.34)),
        0.75: ((8.40, 4.05), (91.94, 4.01), (4.53, 2.53), (1.88, 2.52)),
        1.00: ((5.70, 4.37), (94.47, 4.23), (2.82, 0.56), (0.12, 0.17)),
    },
}

_ORDER = ("success_rate", "steps_all", "steps_success", "excess_path")

#: Table 1 as {condition: {randomness: {metric: (mean, sd)}}}.
TABLE1: dict[str, dict[float, dict[str, tuple[float, float]]]] = {
    cond: {level: dict(zip(_ORDER, vals)) for level, vals in levels.items()}
    for cond, levels in _T1.items()
}

#: Table 3 (overall): success (mean, sd), all-episode steps (mean, sd), success range (min, max).
TABLE3: dict[str, dict[str, tuple[float, float]]] = {
    "gan+astar": {"success_rate": (99.82, 0.04), "steps_all": (11.26, 0.92), "success_range": (99.8, 99.9)},
    "memory+astar": {"success_rate": (99.60, 0.22), "steps_all": (12.10, 0.09), "success_range": (99.3, 99.9)},
    "no-memory+astar": {"success_rate": (92.94, 5.08), "steps_all": (16.71, 3.34),
                        "success_range": (87.9, 100.0)},
    "dqn-no-memory": {"success_rate": (18.92, 9.23), "steps_all": (81.70, 8.90), "success_range": (7.5, 30.4)},
    "dqn-memory": {"success_rate": (17.10, 10.55), "steps_all": (83.55, 10.09), "success_range": (5.2, 33.2)},
    "dqn-gan": {"success_rate": (7.68, 5.38), "steps_all": (92.62, 5.21), "success_range": (3.2, 14.5)},
}

#: Overall successful-episode excess path quoted in the text (Table 3 has no excess column).
OVERALL_EXCESS: dict[str, tuple[float, float]] = {
    "gan+astar": (5.42, 0.94),
    "memory+astar": (6.19, 0.09),
}

#: Figure 3: linear fit of (DQN+memory - A*+GAN) all-episode steps against randomness.
FIGURE3 = {"slope": -2.43, "r2": 0.38}

#: Differences of overall condition means quoted in the Results text: (a, b, metric, a - b, where).
DIFFERENCES: tuple[tuple[str, str, str, float, str], ...] = (
    ("gan+astar", "memory+astar", "steps_all", -0.85, "Step Efficiency Comparison"),
    ("no-memory+astar", "gan+astar", "success_rate", -6.88, "Ablation: Role of Memory"),
    ("no-memory+astar", "gan+astar", "steps_all", 5.45, "Ablation: Role of Memory"),
    ("dqn-memory", "dqn-no-memory", "success_rate", -1.82, "Ablation: Role of Memory"),
    ("dqn-memory", "dqn-no-memory", "steps_all", 1.86, "Ablation: Role of Memory"),
)

#: Matched estimate-by-estimate comparisons quoted in the text: (a, b, metric, a below b, ties, a above b).
MATCHED: tuple[tuple[str, str, str, int, int, int], ...] = (
    ("gan+astar", "memory+astar", "steps_all", 5, 0, 0),
    ("gan+astar", "memory+astar", "success_rate", 0, 1, 4),
    ("dqn-gan", "dqn-memory", "success_rate", 5, 0, 0),
    ("dqn-gan", "dqn-memory", "steps_all", 0, 0, 5),
)

#: Table 2 metric keys (as in worldmodel-eval.json), their headings, and whether they are percentages.
TABLE2_METRICS: dict[str, tuple[str, bool]] = {
    "unknown_cell_accuracy": ("Unknown-cell accuracy (%)", True),
    "macro_iou": ("Macro IoU", False),
    "wall_precision": ("Wall precision (%)", True),
    "wall_recall": ("Wall recall (%)", True),
    "goal_top1": ("Unseen-goal top-1 (%)", True),
    "goal_error": ("Goal error (cells)", False),
    "brier": ("Brier", False),
    "ece": ("ECE", False),
}

_T2_ROWS = (
    (69.80, 0.275, 74.20, 74.00, 25.50, 2.35, 0.600, 0.070),
    (72.40, 0.298, 75.80, 76.20, 29.00, 2.10, 0.550, 0.090),
    (71.20, 0.287, 75.00, 75.10, 27.80, 2.20, 0.570, 0.060),
    (73.10, 0.306, 76.30, 77.00, 30.20, 1.95, 0.530, 0.080),
    (72.00, 0.294, 75.50, 76.00, 28.60, 2.05, 0.540, 0.070),
)
_T2_MEAN = ((71.70, 1.26), (0.292, 0.012), (75.36, 0.80), (75.66, 1.15), (28.22, 1.75), (2.13, 0.15),
            (0.558, 0.028), (0.074, 0.011))

#: Table 2: {"gan-1": {metric: value}, ...}, percentages in percent.
TABLE2_CHECKPOINTS: dict[str, dict[str, float]] = {
    f"gan-{i + 1}": dict(zip(TABLE2_METRICS, row)) for i, row in enumerate(_T2_ROWS)
}
#: Table 2's last row: {metric: (mean, sd)} across the five checkpoints.
TABLE2_MEAN: dict[str, tuple[float, float]] = dict(zip(TABLE2_METRICS, _T2_MEAN))


def table1(condition: str, randomness: float) -> dict[str, tuple[float, float]] | None:
    """The paper's Table 1 entries for one condition and level (None where the paper has none)."""
    for level, values in TABLE1.get(condition, {}).items():
        if abs(level - randomness) < 1e-9:
            return values
    return None


__all__ = [
    "DIFFERENCES",
    "FIGURE3",
    "MATCHED",
    "METRIC_NAMES",
    "OVERALL_EXCESS",
    "PAPER_NAMES",
    "TABLE1",
    "TABLE2_CHECKPOINTS",
    "TABLE2_MEAN",
    "TABLE2_METRICS",
    "TABLE3",
    "table1",
]
